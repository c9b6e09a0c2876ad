"""steerpath.loop.ControlLoop: its commands against the same chain wired by hand (pose filter
with the last command, measured wheels taken forward, follower, command filter), through a
noisy closed loop; no filters is the follower itself; simulate runs its filters through it;
refusals and reset."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from steerpath import (ControlLoop, InvalidParameter, KinematicPlant, LatencyCompensation, PathFollower, PlantState,
                       Pose2d, PoseFilter, SteeringDelay, simulate)
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def _scenario():
    return load_scenario(ROOT / "examples" / "frc_accel.toml")


def _follower(sc):
    return PathFollower(sc.robot, sc.path, sc.heading, sc.gains)


def _measured(rng, pose):
    return Pose2d(pose.x + rng.normal(0.0, 0.002), pose.y + rng.normal(0.0, 0.002), pose.theta + rng.normal(0.0, 0.004))


def _period(sc, k: int) -> float:
    """The k-th period [s]: the scenario's, jittering by up to 30 %."""
    return sc.dt * (1.0 + 0.3 * math.sin(1.7 * k))


def _closed_loop(sc, step, periods=150):
    """Run ``step(measured pose, wheels or None, k) -> command`` for the period _period(sc, k)
    against a kinematic plant with pose noise (seed fixed), the wheels measured from the plant
    from the third period on."""
    rng, plant, state, out = np.random.default_rng(7), KinematicPlant(sc.robot), None, []
    f0 = sc.path.frame(0.0)
    pose = Pose2d(f0.x + 0.02, f0.y - 0.03, sc.heading.evaluate(0.0, f0).theta + 0.05)
    for k in range(periods):
        wheels = None if state is None or k < 3 else tuple(zip(state.wheel_angles, state.wheel_speeds))
        cmd = step(_measured(rng, pose), wheels, k)
        out.append(cmd)
        state = state or PlantState(pose, cmd.angles, (0.0,) * sc.robot.n_wheels)
        state = plant.step(state, cmd, _period(sc, k))
        pose = state.pose
    return out


def test_the_loop_is_the_chain_wired_by_hand():
    """Pose filter (fed the last command sent and its period), wheels through the delay's
    undelayed, follower, delay: the same commands, bit for bit, in a noisy closed loop with
    acceleration bounds, measured wheels and a period that changes every time."""
    sc = _scenario()
    loop = ControlLoop(_follower(sc), LatencyCompensation(0.01, inner=PoseFilter(0.2, 0.2), robot=sc.robot),
                       SteeringDelay(0.01))
    got = _closed_loop(sc, lambda pose, wheels, k: loop.update(pose, _period(sc, k), wheels=wheels))

    follower, pose_filter, delay = _follower(sc), LatencyCompensation(0.01, inner=PoseFilter(0.2, 0.2),
                                                                      robot=sc.robot), SteeringDelay(0.01)
    sent = []

    def by_hand(pose, wheels, k):
        pose = pose_filter.update(pose, sent[-1] if sent else None, _period(sc, k - 1))
        if wheels is not None:
            wheels = delay.undelayed(wheels)
        sent.append(delay.update(follower.update(pose, _period(sc, k), wheels=wheels), _period(sc, k)))
        return sent[-1]

    want = _closed_loop(sc, by_hand)
    assert [c.mode for c in got] == [c.mode for c in want]
    for a, b in zip(got, want):
        assert (a.angles, a.speeds, a.steer_rates, a.base_speed) == (b.angles, b.speeds, b.steer_rates, b.base_speed)
    assert max(abs(c.base_speed) for c in got) > 0.5  # (it moved: the filters had work)
    assert loop.last is got[-1] and loop.last_dt == _period(sc, 149)


def test_without_filters_the_loop_is_the_follower():
    sc = _scenario()
    loop, alone = ControlLoop(_follower(sc)), _follower(sc)
    got = _closed_loop(sc, lambda pose, wheels, k: loop.update(pose, sc.dt, wheels=wheels))
    want = _closed_loop(sc, lambda pose, wheels, k: alone.update(pose, sc.dt, wheels=wheels))
    assert [(c.angles, c.speeds, c.steer_rates) for c in got] == [(c.angles, c.speeds, c.steer_rates) for c in want]


def test_simulate_runs_its_filters_as_the_loop_does():
    """simulate(pose_filter=, command_filter=) logs the commands a ControlLoop gives on the
    poses simulate's kinematic plant produces, wired by hand."""
    sc = _scenario()
    res = simulate(sc.robot, sc.path, sc.heading, sc.gains, dt=sc.dt, t_max=0.6,
                   pose_filter=PoseFilter(0.3, 0.3), command_filter=SteeringDelay(0.015))
    loop = ControlLoop(_follower(sc), PoseFilter(0.3, 0.3), SteeringDelay(0.015))
    plant, state = KinematicPlant(sc.robot), None
    f0 = sc.path.frame(0.0)
    pose = Pose2d(f0.x, f0.y, sc.heading.evaluate(0.0, f0).theta)
    rows = []
    for _ in range(len(res.data)):
        cmd = loop.update(pose, sc.dt)
        rows.append(cmd.speeds + cmd.steer_rates)
        state = state or PlantState(pose, cmd.angles, (0.0,) * sc.robot.n_wheels)
        state = plant.step(state, cmd, sc.dt)
        pose = state.pose
    n = sc.robot.n_wheels
    logged = np.column_stack([res.column(f"{q}_{i + 1}") for q in ("speed", "steer_rate") for i in range(n)])
    assert len(rows) > 20
    np.testing.assert_array_equal(logged, np.array(rows))


class _NoFinished:
    path_parameter = 0.0

    def update(self, pose, dt):
        raise AssertionError("not to be called")


@pytest.mark.parametrize("controller", [object(), _NoFinished()])
def test_simulate_refuses_a_controller_without_update_finished_or_path_parameter(controller):
    sc = _scenario()
    with pytest.raises(InvalidParameter, match="controller"):
        simulate(sc.robot, sc.path, sc.heading, controller=controller)


def test_simulate_starts_the_filters_it_is_given_afresh():
    """The same PoseFilter and SteeringDelay objects in two runs: the second is the first (the
    filters are reset at the start, not left at the first run's end)."""
    sc = _scenario()
    pose_filter, delay = PoseFilter(0.1, 0.1), SteeringDelay(0.01)
    runs = [simulate(sc.robot, sc.path, sc.heading, sc.gains, dt=sc.dt, t_max=1.0, pose_filter=pose_filter,
                     command_filter=delay) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].data, runs[1].data)


def test_an_unusable_period_is_a_fault_and_not_the_next_ones_period():
    """dt NaN: the follower's fault command (speeds 0); the next period, with a good dt, runs
    and its pose filter predicts over the last good period."""
    sc = _scenario()
    f0 = sc.path.frame(0.0)
    pose = Pose2d(f0.x, f0.y, sc.heading.evaluate(0.0, f0).theta)
    loop = ControlLoop(_follower(sc), PoseFilter(0.5, 0.5))
    loop.update(pose, sc.dt)
    fault = loop.update(pose, math.nan)
    assert fault.mode.name == "FAULT" and max(map(abs, fault.speeds)) == 0.0
    assert loop.last_dt == sc.dt
    assert loop.update(pose, sc.dt).mode.name == "TRACK"


class _Returns:
    def __init__(self, value):
        self.value = value

    def update(self, *args, **kwargs):
        return self.value


@pytest.mark.parametrize("part", ["follower", "command_filter"])
def test_a_part_that_returns_no_command_is_named(part):
    sc = _scenario()
    parts = {"follower": _follower(sc), part: _Returns(None)}
    loop = ControlLoop(parts["follower"], command_filter=parts.get("command_filter"))
    f0 = sc.path.frame(0.0)
    with pytest.raises(InvalidParameter, match=part):
        loop.update(Pose2d(f0.x, f0.y, 0.0), sc.dt)


@pytest.mark.parametrize("wheels", ["abcd", [None] * 4, [("a", 1.0)] * 4, 5])
def test_measured_wheels_that_are_not_wheels_are_refused_through_the_delay(wheels):
    sc = _scenario()
    loop = ControlLoop(_follower(sc), command_filter=SteeringDelay(0.01))
    f0 = sc.path.frame(0.0)
    with pytest.raises(InvalidParameter, match="wheels"):
        loop.update(Pose2d(f0.x, f0.y, 0.0), sc.dt, wheels=wheels)


def test_reset_forgets_the_last_command_and_resets_the_filters():
    sc = _scenario()
    loop = ControlLoop(_follower(sc), PoseFilter(0.1, 0.1))
    loop.update(Pose2d(0.0, 0.0, 0.0), sc.dt)
    assert loop.update(Pose2d(1.0, 0.0, 0.0), sc.dt) is loop.last
    assert loop.pose_filter.estimate.x == pytest.approx(0.1, abs=0.02)  # filtered: moved by about g
    loop.reset()
    assert loop.last is None and loop.last_dt is None and loop.pose_filter.estimate is None
    loop.update(Pose2d(1.0, 0.0, 0.0), sc.dt)
    assert loop.pose_filter.estimate == Pose2d(1.0, 0.0, 0.0)  # taken as it is again


@pytest.mark.parametrize("kwargs, field", [
    ({"follower": object()}, "follower"),
    ({"pose_filter": PoseFilter}, "pose_filter"),
    ({"command_filter": SteeringDelay}, "command_filter"),
    ({"command_filter": "delay"}, "command_filter"),
])
def test_what_is_not_a_follower_or_a_filter_is_refused_by_name(kwargs, field):
    sc = _scenario()
    args = {"follower": _follower(sc), **kwargs}
    with pytest.raises(InvalidParameter, match=field):
        ControlLoop(**args)


class _ReturnsADict:
    """A controller whose update answers with something other than WheelCommands."""

    finished = False
    path_parameter = 0.0

    def update(self, pose, dt):
        return {"speeds": (0.0,) * 4}


@pytest.mark.parametrize("filtered", [False, True])
def test_simulate_refuses_a_controller_whose_update_is_not_wheel_commands(filtered):
    """Called directly (no filters) or through the ControlLoop (a pose filter): the answer is
    refused by name, not met by an AttributeError further on."""
    sc = _scenario()
    kw = {"pose_filter": PoseFilter(0.1, 0.1)} if filtered else {}
    with pytest.raises(InvalidParameter, match="follower" if filtered else "controller") as info:
        simulate(sc.robot, sc.path, sc.heading, controller=_ReturnsADict(), **kw)
    assert "WheelCommands" in str(info.value) and "dict" in str(info.value)
