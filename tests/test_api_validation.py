"""The public entry points with extreme and wrong arguments (issue 10, item 10): a clear
InvalidParameter naming the argument, or a FAULT hold for a pose or period out of range;
never another exception, never a non-finite command."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from steerpath import ConstantHeading, InvalidParameter, Line, Mode, PathFollower, Pose2d, Robot, simulate
from steerpath import Path as SPath

ROBOT = Robot([[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]], 0.105, 0.05, 0.4)
PATH = SPath([Line((0.0, 0.0), (1.0, 0.0))])
EXTREMES = [0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e-9, 1e-6, 0.01, 10.0, 10.5, 1e6, 1e9, 1.5e9, 1e300, -1e300,
            1.7976931348623157e308, -1.7976931348623157e308, math.inf, -math.inf, math.nan]
numbers = st.one_of(st.sampled_from(EXTREMES), st.floats(allow_nan=True, allow_infinity=True))


def finite_command(c) -> bool:
    return all(math.isfinite(v) for v in (*c.angles, *c.speeds, *c.steer_rates, c.base_speed, c.yaw_rate,
                                          c.velocity_direction, c.path_parameter))


def follower(accel: bool, warm: int) -> PathFollower:
    """A follower after ``warm`` periods on the path (its set-points and, with acceleration
    bounds, the last command's speeds in place)."""
    robot = dataclasses.replace(ROBOT, max_drive_accel=0.05, max_steer_accel=0.5) if accel else ROBOT
    f = PathFollower(robot, PATH, ConstantHeading(0.0))
    for k in range(warm):
        f.update(Pose2d(0.0005 * k, 0.0, 0.0), 0.01)
    return f


@settings(max_examples=300, deadline=None)
@given(x=numbers, y=numbers, theta=numbers, dt=numbers, accel=st.booleans(), warm=st.sampled_from([0, 30]))
def test_update_with_any_floats_holds_or_commands_finitely(x, y, theta, dt, accel, warm):
    f = follower(accel, warm)
    command = f.update(Pose2d(x, y, theta), dt)
    assert finite_command(command)
    usable = (max(abs(x), abs(y)) <= 1e9 and abs(theta) <= 1e9 and 1e-6 <= dt <= 10.0)
    if not usable:
        assert command.mode == Mode.FAULT
        assert command.speeds == (0.0,) * 4 or accel  # (with acceleration bounds: ramped to rest)
    after = f.update(Pose2d(0.01, 0.0, 0.0), 0.01)  # and the next good period runs on
    assert finite_command(after) and after.mode != Mode.FAULT


@pytest.mark.parametrize("pose, dt", [(("a", 0.0, 0.0), 0.01), ((0.0, 0.0, 0.0), "0.01"), ((0.0, None, 0.0), 0.01)])
def test_update_with_wrong_kinds_names_them(pose, dt):
    with pytest.raises(InvalidParameter, match="pose, dt"):
        PathFollower(ROBOT, PATH, ConstantHeading(0.0)).update(Pose2d(*pose), dt)


@pytest.mark.parametrize("angles, key", [([math.nan] * 4, "wheel_angles[0]"), ([0.0, math.inf, 0.0, 0.0], "wheel_angles[1]"),
                                         ([0.0] * 3, "wheel_angles"), ([0.0, 0.0, 0.0, 2e6], "wheel_angles[3]"),
                                         ([0.0, "x", 0.0, 0.0], "wheel_angles[1]")])
def test_reset_refuses_unusable_wheel_angles(angles, key):
    f = PathFollower(ROBOT, PATH, ConstantHeading(0.0))
    with pytest.raises(InvalidParameter) as err:
        f.reset(0.0, angles)
    assert err.value.key == key
    f.reset(0.0, [0.1, 0.2, 0.3, 0.4])  # a good one is taken, and steers from there
    assert f.wheel_angles == (0.1, 0.2, 0.3, 0.4)
    assert finite_command(f.update(Pose2d(0.0, 0.0, 0.0), 0.01))


@pytest.mark.parametrize("kwargs, key", [({"dt": -1.0}, "dt"), ({"dt": 0.0}, "dt"), ({"dt": 1e300}, "dt"),
                                         ({"dt": math.nan}, "dt"), ({"t_max": math.nan}, "t_max"),
                                         ({"t_max": -1.0}, "t_max"), ({"t_max": 1e9, "dt": 1e-6}, "t_max"),
                                         ({"position_tolerance": 0.0}, "position_tolerance"),
                                         ({"heading_tolerance": math.inf}, "heading_tolerance")])
def test_simulate_refuses_unusable_periods_and_times(kwargs, key):
    with pytest.raises(InvalidParameter) as err:
        simulate(ROBOT, PATH, ConstantHeading(0.0), **kwargs)
    assert err.value.key == key


def test_a_fault_hold_is_at_rest_and_keeps_the_set_points():
    """A NaN pose mid-run: the wheels hold their set-points at zero speed (no acceleration
    bounds), and the next good pose continues from them."""
    f = follower(False, 30)
    before = f.wheel_angles
    hold = f.update(Pose2d(math.nan, 0.0, 0.0), 0.01)
    assert hold.mode == Mode.FAULT and hold.speeds == (0.0,) * 4 and hold.angles == before
    assert np.all(np.isnan([hold.errors.cross_track_error]))


@pytest.mark.parametrize("accel", [False, True])
def test_a_period_ends_where_the_next_command_starts(accel):
    """Command timing: each steering set-point moves at its rate over the period, so
    wheels_at(dt) of one command is the next command's start (wheels) in every tracking
    period of a run through a corner; wheels_at(0) is wheels."""
    robot = dataclasses.replace(ROBOT, max_drive_accel=0.05, max_steer_accel=0.5) if accel else ROBOT
    path = SPath([Line((0.0, 0.0), (0.3, 0.0)), Line((0.3, 0.0), (0.3, 0.3))])
    res = simulate(robot, path, ConstantHeading(0.0), dt=0.02, t_max=100.0)
    assert res.reached_end
    dt = res.dt
    phi, rates = res.wheel_columns("phi"), res.wheel_columns("steer_rate")
    ends = phi[:-1] + rates[:-1] * dt
    assert np.max(np.abs(ends - phi[1:])) < 1e-12
    f = follower(accel, 20)
    c = f.update(Pose2d(0.0, 0.0, 0.0), 0.02)
    assert c.wheels_at(0.0) == c.wheels
    assert [w.angle for w in c.wheels_at(0.02)] == [a + r * 0.02 for a, r in zip(c.angles, c.steer_rates)]
    assert [w.angle for w in f.update(Pose2d(0.0, 0.0, 0.0), 0.02).wheels] == pytest.approx(
        [w.angle for w in c.wheels_at(0.02)], abs=1e-15)


def test_measured_wheel_angles_are_the_set_points_to_go_on_from():
    """update(pose, dt, wheels=...): the command's start angles are the measured ones (as
    the equivalents nearest the set-points: an encoder wrapped by 2 pi gives the same
    command), with speeds; a wrong count or a NaN names the argument."""
    f, g = follower(False, 30), follower(False, 30)
    measured = [a + 0.05 for a in f.wheel_angles]
    c = f.update(Pose2d(0.015, 0.0, 0.0), 0.01, wheels=measured)
    assert c.angles == pytest.approx(measured, abs=1e-12)
    wrapped = [(a + math.pi) % (2 * math.pi) - math.pi + 2 * math.pi * k for a, k in zip(measured, (1, -1, 2, 0))]
    c2 = g.update(Pose2d(0.015, 0.0, 0.0), 0.01, wheels=[(a, 0.01) for a in wrapped])
    assert c2.angles == pytest.approx(c.angles, abs=1e-12) and c2.speeds == pytest.approx(c.speeds, abs=1e-12)
    for bad, key in (([0.0] * 3, "wheels"), ([math.nan, 0.0, 0.0, 0.0], "wheels[0] angle"),
                     ([(0.0, math.inf)] * 4, "wheels[0] speed"), ("abcd", "wheels")):
        with pytest.raises(InvalidParameter) as err:
            f.update(Pose2d(0.015, 0.0, 0.0), 0.01, wheels=bad)
        assert err.value.key == key


@pytest.mark.parametrize("accel", [False, True])
def test_a_loop_fed_the_wheels_measured_state_arrives_within_the_bounds(accel):
    """Steering and drives lagging their commands by 0.1 s (a first-order lag): fed back the
    wheels' real angles and speeds every period, the follower steers each wheel on from
    where it is (the start of each command is the measured angle, or the set-point where the
    two are within measured_angle_band), keeps every commanded
    bound, and the robot arrives (with acceleration bounds: at rest, HorizonConfig.speed_lag)."""
    from steerpath import KinematicPlant, PlantState
    from steerpath.analysis import command_steps

    robot = dataclasses.replace(ROBOT, max_drive_accel=0.05, max_steer_accel=0.5) if accel else ROBOT
    path = SPath([Line((0.0, 0.0), (0.3, 0.0)), Line((0.3, 0.0), (0.3, 0.3))])
    f, plant = PathFollower(robot, path, ConstantHeading(0.0)), KinematicPlant(robot, lag=0.1)
    pose, state, commands, far = Pose2d(0.0, 0.0, 0.0), None, [], 0
    for _ in range(20000):
        wheels = None if state is None else list(zip(state.wheel_angles, state.wheel_speeds or (0.0,) * 4))
        before = f.wheel_angles
        cmd = f.update(pose, 0.01, wheels=wheels)
        if wheels is not None:  # (a wheel measured within measured_angle_band of its set-point: at it)
            band = f.measured_angle_band
            assert cmd.angles == pytest.approx([a if abs(a - p) > band else p for (a, _), p in zip(wheels, before)],
                                               abs=1e-9)
            far += sum(abs(a - p) > band for (a, _), p in zip(wheels, before))
        commands.append(cmd)
        if f.finished:
            break
        state = plant.step(state or PlantState(pose, cmd.angles, (0.0,) * 4), cmd, 0.01)
        pose = state.pose
    assert f.finished and math.hypot(pose.x - 0.3, pose.y - 0.3) <= f.position_tolerance
    assert far > 0  # (some wheel lagged farther than the band: taken at its measured angle)
    speeds = np.array([c.speeds for c in commands])
    rates = np.array([c.steer_rates for c in commands])
    assert np.abs(speeds).max() <= robot.max_drive_speed * (1 + 1e-9)
    assert np.abs(rates).max() <= robot.max_steer_rate * (1 + 1e-9)
    if accel:  # from what the wheels did (the measured speeds) to each command
        t = 0.01 * np.arange(len(commands))
        assert command_steps(t, rates).max() <= robot.max_steer_accel * (1 + 1e-9)
        assert command_steps(t, speeds).max() <= robot.max_drive_accel * (1 + 1e-9)
        # done with the commands at rest and the wheels only their lag behind (a 0.1 s lag
        # trails a ramp at max_drive_accel by 0.1 s of it): the follower ramps from its
        # commands, not from the lagging speeds, which braked 10x slower than planned
        # (DONE at 0.047 m/s, and 19 mm past the corner)
        assert max(abs(s) for _, s in wheels) <= 1.1 * robot.max_drive_accel * 0.1
        assert speeds[-1].tolist() == [0.0] * 4


def test_measured_speeds_within_the_lag_ramp_from_the_command_others_from_the_wheel():
    """With acceleration bounds and measured wheel speeds: a wheel within max_drive_accel x
    speed_lag of its last command (a speed loop's lag) gets a next command within one
    period's change (a dt) of that command; a stalled wheel (measured 0 while commanded at
    speed) one within a (speed_lag + dt) of its measured speed, not of the command."""
    from steerpath import KinematicPlant, PlantState
    from steerpath.horizon import HorizonConfig

    robot = dataclasses.replace(ROBOT, max_drive_accel=0.05, max_steer_accel=0.5)
    path = SPath([Line((0.0, 0.0), (2.0, 0.0))])
    a, dt, lag = robot.max_drive_accel, 0.01, HorizonConfig().speed_lag

    def cruising():
        f, plant = PathFollower(robot, path, ConstantHeading(0.0)), KinematicPlant(robot)
        state = None
        pose = Pose2d(0.0, 0.0, 0.0)
        for _ in range(300):  # 3 s: at 0.05 m/s^2 from rest, 1 s to the 0.05 m/s bound
            cmd = f.update(pose, dt)
            state = plant.step(state or PlantState(pose, cmd.angles, (0.0,) * 4), cmd, dt)
            pose = state.pose
        return f, pose, cmd

    f, pose, cmd = cruising()
    assert min(cmd.speeds) > 0.02
    behind = [(angle, s - 0.8 * a * lag) for angle, s in zip(cmd.angles, cmd.speeds)]
    nxt = f.update(pose, dt, wheels=behind)
    assert max(abs(n - c) for n, c in zip(nxt.speeds, cmd.speeds)) <= a * dt * (1 + 1e-9)
    assert min(n - m for n, (_, m) in zip(nxt.speeds, behind)) > 0.5 * a * lag  # not from the lagging speed
    f, pose, cmd = cruising()
    stalled = [(angle, 0.0) for angle in cmd.angles]
    nxt = f.update(pose, dt, wheels=stalled)
    assert max(abs(n) for n in nxt.speeds) <= a * (lag + dt) * (1 + 1e-9)


@pytest.mark.parametrize("accel", [False, True])
def test_set_path_replans_mid_run_without_a_jump(accel):
    """Half-way along a 2 m line the follower is given a new path, 3 cm to the side and
    bending away: it joins it at the nearest point (checked against a dense brute-force
    search), keeps its set-points (the next command starts where the last one ended), keeps
    every bound (rates; accelerations with them) through the switch, and arrives at the new
    end."""
    from steerpath import Bezier, KinematicPlant, PlantState
    from steerpath.analysis import command_steps
    from steerpath.follower import nearest_point

    robot = dataclasses.replace(ROBOT, max_drive_accel=0.05, max_steer_accel=0.5) if accel else ROBOT
    first = SPath([Line((0.0, 0.0), (2.0, 0.0))])
    second = SPath([Bezier([(-0.5, 0.03), (1.0, 0.03), (1.5, 0.03), (2.0, 0.5)])])
    f, plant = PathFollower(robot, first, ConstantHeading(0.0)), KinematicPlant(robot)
    pose, state, commands, switch = Pose2d(0.0, 0.0, 0.0), None, [], None
    for k in range(30000):
        if switch is None and pose.x >= 0.8:
            switch = k
            f.set_path(second, ConstantHeading(0.0), pose=pose)
            dense = np.linspace(0.0, second.length, 20001)
            xy = np.array([second.position(s) for s in dense])
            brute = dense[int(np.argmin(np.hypot(xy[:, 0] - pose.x, xy[:, 1] - pose.y)))]
            assert f.path_parameter == pytest.approx(brute, abs=second.length / 20000)
            assert nearest_point(second, pose.x, pose.y) == pytest.approx(f.path_parameter, abs=1e-12)
        commands.append(f.update(pose, 0.01))
        if f.finished:
            break
        state = plant.step(state or PlantState(pose, commands[-1].angles, (0.0,) * 4), commands[-1], 0.01)
        pose = state.pose
    assert switch is not None and f.finished and f.path is second
    end = second.frame(second.length)
    assert math.hypot(pose.x - end.x, pose.y - end.y) <= f.position_tolerance
    before, after = commands[switch - 1], commands[switch]
    assert after.angles == pytest.approx([w.angle for w in before.wheels_at(0.01)], abs=1e-12)
    rates = np.array([c.steer_rates for c in commands])
    assert np.abs(rates).max() <= robot.max_steer_rate * (1 + 1e-9)
    if accel:
        t = 0.01 * np.arange(len(commands))
        assert command_steps(t, np.array([c.speeds for c in commands])).max() <= robot.max_drive_accel * (1 + 1e-9)
        assert command_steps(t, rates).max() <= robot.max_steer_accel * (1 + 1e-9)


def test_set_path_checks_its_arguments():
    f = PathFollower(ROBOT, PATH, ConstantHeading(0.0))
    with pytest.raises(InvalidParameter) as err:
        f.set_path(PATH, ConstantHeading(0.0))
    assert err.value.key == "pose"
    with pytest.raises(InvalidParameter) as err:
        f.set_path(PATH, ConstantHeading(0.0), s=2.0)
    assert err.value.key == "s"
    with pytest.raises(InvalidParameter) as err:
        f.set_path("line", ConstantHeading(0.0), s=0.0)
    assert err.value.key == "path"
    f.set_path(PATH, ConstantHeading(0.0), s=0.5)
    assert f.path_parameter == 0.5
