"""steerpath.filters.PoseFilter: its error against the alpha filter's closed form, exact
where the prediction is, and what it does to the steering under pose noise.
steerpath.filters.LatencyCompensation: its prediction against the kinematic plant's motion,
and a pose one period late made up in closed loop.
steerpath.filters.SteeringDelay: its set-points against the planned trajectory shifted in
time (interpolated independently), jumps passed on, refusals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from steerpath import (Faults, InvalidParameter, KinematicPlant, LatencyCompensation, PlantState, Pose2d, PoseFilter,
                       SteeringDelay, WheelState, simulate)
from steerpath.commands import Mode, TrackingErrors, WheelCommands
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("gain", [0.5, 0.1, 0.02])
def test_a_still_robots_estimate_has_the_alpha_filters_error(gain):
    """White noise sigma on a robot at rest (no command): the estimate's error has standard
    deviation sigma sqrt(g / (2 - g)) (the stationary variance of e_k = (1 - g) e_k-1 + g n_k)."""
    rng = np.random.default_rng(3)
    f, sigma, errors = PoseFilter(gain, gain), 0.002, []
    for k in range(60000):
        est = f.update(Pose2d(*rng.normal(0.0, sigma, 3)), None, 0.01)
        if k > 2000:
            errors.append(est)
    e = np.array(errors)
    expected = sigma * math.sqrt(gain / (2.0 - gain))
    assert np.std(e, axis=0) == pytest.approx([expected] * 3, rel=0.08)


def test_without_noise_the_filtered_run_is_the_run():
    """The kinematic plant moves nearly by the commanded twist (its wheels also steer within
    the period), so the prediction is close and a filtered run without noise follows the
    poses of the plain run within 0.1 mm (25 um measured), with the same steps."""
    sc = load_scenario(ROOT / "examples" / "bezier_spin.toml")
    plain = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    filtered = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, pose_filter=PoseFilter(0.02, 0.02))
    assert filtered.rows == plain.rows
    assert np.max(np.abs(filtered.data[:, 1:4] - plain.data[:, 1:4])) < 1e-4
    assert filtered.reached_end


def test_under_pose_noise_the_filter_calms_the_steering():
    """The iMoro demo with 2 mm / 2 mrad of pose noise: unfiltered, most tracking periods
    steer at >= 90 % of the bound (the wheels chase the noise); with PoseFilter(0.005) the
    share is that of the clean run (3 %), the end is reached and T is within 1 % of it."""
    sc = load_scenario(ROOT / "examples" / "imoro_demo.toml")

    def share(res):
        rates = np.abs(res.wheel_columns("steer_rate")).max(axis=1) / sc.robot.max_steer_rate
        track = np.array([m == "track" for m in res.modes])
        return np.mean(rates[track] >= 0.9)

    noise = Faults(position_noise=0.002, heading_noise=0.002, seed=1)
    clean = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    raw = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, faults=noise)
    calm = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, faults=noise,
                    pose_filter=PoseFilter(0.005, 0.005))
    assert share(raw) > 0.5
    assert share(calm) <= share(clean) + 0.005
    assert calm.reached_end and calm.traversal_time <= 1.01 * clean.traversal_time


@pytest.mark.parametrize("gains", [(0.0, 0.1), (0.1, 1.5), (math.nan, 0.1), ("a", 0.1)])
def test_gains_outside_zero_one_are_refused(gains):
    with pytest.raises(InvalidParameter):
        PoseFilter(*gains)


def test_a_dropout_passes_through_and_the_estimate_is_kept():
    f = PoseFilter(0.5, 0.5)
    f.update(Pose2d(1.0, 2.0, 0.3), None, 0.01)
    assert math.isnan(f.update(Pose2d(math.nan, 0.0, 0.0), None, 0.01).x)
    assert f.update(Pose2d(1.0, 2.0, 0.3), None, 0.01) == Pose2d(1.0, 2.0, 0.3)


# -- LatencyCompensation ------------------------------------------------------------------

class _Late:
    """A pose filter that hands on the pose measured one period before (the first as it is)."""

    def __init__(self):
        self.last = None

    def update(self, measured, command, dt):
        out = self.last if self.last is not None else measured
        self.last = measured
        return out


def _rigid_command(robot, theta: float, vx: float, vy: float, omega: float) -> WheelCommands:
    """The wheel commands of the body twist (vx, vy, omega) at heading ``theta``: each wheel
    at the direction and speed of its velocity (vx - omega ly, vy + omega lx), not steering."""
    angles, speeds = [], []
    for lx, ly in robot.wheels:
        ux, uy = vx - omega * ly, vy + omega * lx
        angles.append(math.atan2(uy, ux))
        speeds.append(math.hypot(ux, uy))
    n = robot.n_wheels
    return WheelCommands(tuple(angles), tuple(speeds), (0.0,) * n, math.hypot(vx, vy), theta + math.atan2(vy, vx),
                         omega, 0.0, TrackingErrors(0.0, 0.0, 0.0, 0.0), Mode.TRACK)


@pytest.mark.parametrize("twist", [(0.04, 0.0, 0.0), (0.02, -0.01, 0.05), (0.0, 0.01, -0.08)])
def test_the_prediction_is_where_the_plant_takes_the_robot(twist):
    """For wheels that do not steer, the pose taken forward by tau is where the kinematic
    plant (forward kinematics of the wheels, exact integration) puts the robot in tau (the
    twists within the iMoro drives' 0.05 m/s, which the plant would saturate)."""
    sc = load_scenario(ROOT / "examples" / "imoro_demo.toml")
    pose, tau = Pose2d(1.2, -0.4, 0.7), 0.037
    cmd = _rigid_command(sc.robot, pose.theta, *twist)
    moved = KinematicPlant(sc.robot).step(PlantState(pose, cmd.angles, cmd.speeds), cmd, tau).pose
    got = LatencyCompensation(tau).update(pose, cmd, 0.01)
    assert np.allclose(got, moved, rtol=0.0, atol=1e-13)
    assert got != pose


@pytest.mark.parametrize("name", ["frc_accel", "bezier_spin", "speed_zone"])
def test_a_pose_one_period_late_is_made_up(name):
    """The controller fed the pose of one period before: late, it overshoots and tracks worse
    (frc_accel: 101 periods instead of 84, 115 mm off the plain run's path); taken forward by
    the last command over one period, the run is the plain run again: the same number of
    periods and poses within 3 mm (2.8 mm measured on frc_accel, whose wheels steer fast within
    a period; 0.2 um on bezier_spin; exact on speed_zone's straight line)."""
    sc = load_scenario(ROOT / "examples" / f"{name}.toml")
    args = (sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    plain = simulate(*args)
    late = simulate(*args, pose_filter=_Late())
    made_up = simulate(*args, pose_filter=LatencyCompensation(sc.dt, _Late()))

    def off(res):
        n = min(res.rows, plain.rows)
        return float(np.max(np.abs(res.data[:n, 1:3] - plain.data[:n, 1:3])))

    assert made_up.rows == plain.rows and made_up.reached_end
    assert off(made_up) < 3e-3 and off(made_up) < 0.05 * off(late)
    assert late.rows > plain.rows


def test_latency_passes_what_it_cannot_predict():
    """No command yet, a zero latency or a dropout: the pose as it is; with an inner filter,
    its estimate taken forward."""
    sc = load_scenario(ROOT / "examples" / "imoro_demo.toml")
    pose = Pose2d(0.5, 0.2, -0.3)
    cmd = _rigid_command(sc.robot, pose.theta, 0.05, 0.0, 0.1)
    assert LatencyCompensation(0.02).update(pose, None, 0.01) == pose
    assert LatencyCompensation(0.0).update(pose, cmd, 0.01) == pose
    assert math.isnan(LatencyCompensation(0.02).update(Pose2d(math.nan, 0.0, 0.0), cmd, 0.01).x)
    inner = PoseFilter(0.5, 0.5)
    chained = LatencyCompensation(0.02, inner)
    first = chained.update(pose, cmd, 0.01)
    assert first == pose.exp(cmd.body_twist(pose.theta), 0.02)
    second = chained.update(Pose2d(0.6, 0.2, -0.3), cmd, 0.01)
    assert second == inner.estimate.exp(cmd.body_twist(inner.estimate.theta), 0.02)
    assert chained.summary() == {"latency": 0.02}


def test_a_braking_hold_is_predicted_from_its_wheels():
    """A hold under acceleration bounds brakes wheels still rolling while its base speed and
    yaw rate read 0: given the robot, the prediction is the motion of those wheels (as the
    kinematic plant makes it); without, the pose as it is."""
    sc = load_scenario(ROOT / "examples" / "imoro_demo.toml")
    pose, tau = Pose2d(0.3, 0.1, 0.4), 0.02
    rolling = _rigid_command(sc.robot, pose.theta, 0.02, 0.01, 0.04)
    hold = rolling._replace(base_speed=0.0, yaw_rate=0.0, mode=Mode.STOPPED)
    moved = KinematicPlant(sc.robot).step(PlantState(pose, hold.angles, hold.speeds), hold, tau).pose
    assert np.allclose(LatencyCompensation(tau, robot=sc.robot).update(pose, hold, 0.01), moved, rtol=0.0, atol=1e-13)
    assert LatencyCompensation(tau).update(pose, hold, 0.01) == pose
    assert LatencyCompensation(tau, robot=sc.robot).update(pose, rolling, 0.01) == LatencyCompensation(tau).update(
        pose, rolling, 0.01)


@pytest.mark.parametrize("latency", [-0.01, math.nan, math.inf, 1.5, "a", None])
def test_a_latency_outside_zero_one_second_is_refused(latency):
    with pytest.raises(InvalidParameter, match="latency"):
        LatencyCompensation(latency)


@pytest.mark.parametrize("inner", [object(), PoseFilter])
def test_an_inner_filter_that_is_not_one_is_refused(inner):
    with pytest.raises(InvalidParameter, match="inner"):
        LatencyCompensation(0.01, inner=inner)


def test_a_command_that_is_not_one_is_refused():
    with pytest.raises(InvalidParameter, match="command"):
        LatencyCompensation(0.01).update(Pose2d(0.0, 0.0, 0.0), "go", 0.01)


# -- SteeringDelay -------------------------------------------------------------------

def _command(angles, rates, speed=1.0):
    return WheelCommands(tuple(angles), (speed,) * len(angles), tuple(rates), speed, 0.0, 0.0, 0.0,
                         TrackingErrors(0.0, 0.0, 0.0, 0.0), Mode.TRACK)


def _plan(rng, n_periods, wheels=3):
    """A continuous planned steering trajectory: periods of random length and rates; the
    start times, each command's angles (where the last ended) and rates."""
    dts = rng.uniform(0.004, 0.03, n_periods)
    rates = rng.uniform(-3.0, 3.0, (n_periods, wheels))
    starts = np.r_[0.0, np.cumsum(dts)[:-1]]
    angles = np.vstack([np.zeros(wheels), np.cumsum(rates * dts[:, None], axis=0)[:-1]]) + 0.3
    return dts, starts, angles, rates


@pytest.mark.parametrize("delay", [0.001, 0.01, 0.017, 0.05])
def test_the_delayed_set_points_are_the_plan_shifted_in_time(delay):
    """Each command's start angle is the planned trajectory at t - delay and its end at
    t + dt - delay (np.interp on the plan's knots; the plan at rest on its first angles
    before it starts), for periods shorter and longer than the delay; so the commands are
    continuous and each rate a mean of the plan's."""
    rng = np.random.default_rng(5)
    dts, starts, angles, rates = _plan(rng, 60)
    knots_t = np.r_[starts, starts[-1] + dts[-1]]
    knots = np.vstack([angles, angles[-1] + rates[-1] * dts[-1]])
    f = SteeringDelay(delay)
    out = [f.update(_command(a, r), dt) for a, r, dt in zip(angles, rates, dts)]
    for k, (t, dt, c) in enumerate(zip(starts, dts, out)):
        for i in range(angles.shape[1]):
            want_start = np.interp(t - delay, knots_t, knots[:, i])  # (before the start: the first angles)
            want_end = np.interp(t + dt - delay, knots_t, knots[:, i])
            assert c.angles[i] == pytest.approx(want_start, abs=1e-12)
            assert c.angles[i] + c.steer_rates[i] * dt == pytest.approx(want_end, abs=1e-12)
            assert abs(c.steer_rates[i]) <= np.max(np.abs(rates[:, i])) + 1e-12
        if k:
            prev = out[k - 1]
            assert c.angles == pytest.approx([a + r * dts[k - 1] for a, r in zip(prev.angles, prev.steer_rates)],
                                             abs=1e-12)
        assert c.speeds == (1.0,) * 3 and c.base_speed == 1.0


def test_a_long_delay_of_short_periods_is_exact_and_keeps_little():
    """A delay of 0.5 s over 3000 periods of 1-2 ms (the plan's older periods dropped on the
    way): every command still the plan shifted by the delay (np.interp), and the filter
    keeps no more periods than the delay spans plus its PRUNE batch."""
    rng = np.random.default_rng(11)
    n = 3000
    dts = rng.uniform(0.001, 0.002, n)
    rates = np.cumsum(rng.normal(0.0, 0.05, (n, 2)), axis=0)
    starts = np.r_[0.0, np.cumsum(dts)[:-1]]
    angles = np.vstack([np.zeros(2), np.cumsum(rates * dts[:, None], axis=0)[:-1]])
    knots_t, knots = np.r_[starts, starts[-1] + dts[-1]], np.vstack([angles, angles[-1] + rates[-1] * dts[-1]])
    f = SteeringDelay(0.5)
    for k in range(n):
        c = f.update(_command(angles[k], rates[k]), dts[k])
        assert len(f._starts) <= 0.5 / 0.001 + SteeringDelay.PRUNE + 2
        for i in range(2):
            assert c.angles[i] == pytest.approx(np.interp(starts[k] - 0.5, knots_t, knots[:, i]), abs=1e-11)


def test_an_e_stop_is_not_delayed_and_a_nan_rate_counts_as_zero():
    """A STOPPED or FAULT command (an e-stop, an unusable pose) passes as it is, its steering
    rates 0 at once, and the next command starts from rest on its own angles; a non-finite
    planned rate is 0 in the plan (later commands stay finite)."""
    f = SteeringDelay(0.02)
    f.update(_command([0.0], [2.0]), 0.01)
    stop = _command([0.02], [0.0])._replace(mode=Mode.STOPPED)
    assert f.update(stop, 0.01) is stop
    again = f.update(_command([0.02], [1.0]), 0.01)
    assert again.angles == (0.02,) and again.steer_rates == (0.0,)  # (the plan from rest: 0.02 s behind)
    f = SteeringDelay(0.02)
    f.update(_command([0.0], [math.nan]), 0.01)
    later = [f.update(_command([0.0], [1.0]), 0.01) for _ in range(3)]
    assert all(math.isfinite(c.angles[0]) and math.isfinite(c.steer_rates[0]) for c in later)
    assert later[-1].steer_rates[0] == pytest.approx(1.0)


def test_a_jump_of_the_plan_is_passed_on_at_once_and_zero_delay_changes_nothing():
    """A planned set-point that jumps between two commands (a wheel flipped by pi) jumps by
    as much in the delayed commands at the same period's start; with a delay of 0 the
    command is returned as it is."""
    f = SteeringDelay(0.015)
    first = f.update(_command([0.0, 0.0], [2.0, 1.0]), 0.01)
    jumped = f.update(_command([0.02 + math.pi, 0.01], [2.0, 1.0]), 0.01)
    end = [a + r * 0.01 for a, r in zip(first.angles, first.steer_rates)]
    assert jumped.angles[0] - end[0] == pytest.approx(math.pi, abs=1e-12)
    assert jumped.angles[1] == pytest.approx(end[1], abs=1e-12)
    c = _command([0.1], [1.0])
    assert SteeringDelay(0.0).update(c, 0.01) is c


def test_measured_wheels_are_taken_forward_to_the_plan():
    """undelayed(): a wheel that followed the delayed set-points exactly is where the plan
    was a delay ago; taken forward by the plan's travel over the delay it is at the plan's
    current set-point (angles alone or (angle, speed) pairs, speed kept)."""
    f = SteeringDelay(0.015)
    angles, rates = np.array([0.2, -0.1]), np.array([1.5, -2.0])
    for k in range(4):
        c = f.update(_command(angles, rates), 0.01)
        angles, rates = angles + rates * 0.01, rates + 0.5
    followed = [a + r * 0.01 for a, r in zip(c.angles, c.steer_rates)]  # where the wheels are now
    assert f.undelayed(followed) == pytest.approx(tuple(angles), abs=1e-12)
    pairs = f.undelayed([WheelState(followed[0], 0.4), (followed[1], -0.2)])
    assert isinstance(pairs[0], WheelState) and pairs[0].speed == 0.4 and pairs[1][1] == -0.2
    assert (pairs[0].angle, pairs[1][0]) == pytest.approx(tuple(angles), abs=1e-12)


@pytest.mark.parametrize("delay", [-0.01, 1.5, math.nan, "0.01", True])
def test_a_steering_delay_outside_zero_one_second_is_refused(delay):
    with pytest.raises(InvalidParameter, match="delay"):
        SteeringDelay(delay)


def test_steering_delay_refuses_what_is_not_a_command_a_period_or_the_same_wheels():
    f = SteeringDelay(0.01)
    with pytest.raises(InvalidParameter, match="command"):
        f.update((0.0, 1.0), 0.01)
    for dt in (0.0, -0.01, math.inf, True, "0.01", None):
        with pytest.raises(InvalidParameter, match="dt"):
            f.update(_command([0.0], [1.0]), dt)
    f.update(_command([0.0, 0.0], [1.0, 1.0]), 0.01)
    with pytest.raises(InvalidParameter, match="command"):
        f.update(_command([0.0], [1.0]), 0.01)
    with pytest.raises(InvalidParameter, match="wheels"):
        f.undelayed([0.0])
    sc = load_scenario(ROOT / "examples" / "straight_crab.toml")
    with pytest.raises(InvalidParameter, match="command_filter"):
        simulate(sc.robot, sc.path, sc.heading, command_filter=SteeringDelay)
