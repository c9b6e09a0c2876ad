"""Closed-loop behaviour: bounds, optimality of the speed choice, singular passes,
junctions, spot turns and the path end, measured on simulated runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath import (Arc, Bezier, ConstantHeading, Gains, Line, LinearHeading, Mode, Path,
                       PathFollower, Pose2d, Robot, SmoothstepHeading, TangentHeading, simulate)
from steerpath.analysis import pose_measured_rates
from steerpath.lower_bound import lower_bound

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
SINGULAR = [[0.4, 0.3], [-0.4, 0.3], [-0.4, -0.3], [0.4, -0.3]]


def imoro(reversal: bool = True) -> Robot:
    return Robot(IMORO, 0.105, 0.05, 0.4, reversal)


def bezier_spin() -> tuple[Path, SmoothstepHeading]:
    path = Path([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
    return path, SmoothstepHeading(0.0, 2 * math.pi, path.length)


def singular_pass(reversal: bool):
    robot = Robot(SINGULAR, 0.1, 0.2, 1.0, reversal)
    path = Path([Line((0, 0), (math.pi / 2, 0))])
    return robot, path, LinearHeading(0.0, math.pi, path.length)


def assert_clean(res):
    assert np.all(np.isfinite(res.data)), "NaN or inf in the log"


def assert_commanded_bounds(res, tol=1e-9):
    r = res.robot
    assert np.max(np.abs(res.wheel_columns("speed"))) <= r.max_drive_speed * (1 + tol)
    assert np.max(np.abs(res.wheel_columns("steer_rate"))) <= r.max_steer_rate * (1 + tol)


def assert_no_angle_jumps(res):
    """Consecutive commanded wheel angles never move by more than a steering step
    (a pi jump in one period is what the state machine must prevent)."""
    phi = res.wheel_columns("phi")
    step = np.max(np.abs(np.diff(phi, axis=0)))
    assert step <= 1.5 * res.robot.max_steer_rate * res.dt


@pytest.fixture(scope="module")
def offset_run():
    path, heading = bezier_spin()
    return simulate(imoro(), path, heading, Gains(3.0, 0.6, 3.0, 0.05), Pose2d(-0.10, -0.15, 0.2))


@pytest.fixture(scope="module")
def zero_error_run():
    path, heading = bezier_spin()
    return simulate(imoro(), path, heading)


def test_commanded_bounds_hold(offset_run, zero_error_run):
    for res in (offset_run, zero_error_run):
        assert res.reached_end
        assert_clean(res)
        assert_commanded_bounds(res)


def test_pose_measured_bounds_hold(offset_run, zero_error_run):
    """Measured from the poses alone at dt = 10 ms, the bounds hold to 0.1 %."""
    for res in (offset_run, zero_error_run):
        speed, rate = pose_measured_rates(res)
        assert np.max(speed) <= 1.001 * res.robot.max_drive_speed
        assert np.nanmax(rate) <= 1.001 * res.robot.max_steer_rate


def test_look_ahead_removes_the_zero_order_hold_overshoot():
    """With a plain zero-order hold (no look-ahead, no catch-up) the start-of-period speed
    choice overshoots the steering bound by O(dt) (docs/controller.md, Discretisation: 0.2-0.4 % at 10 ms); with
    them the overshoot is O(dt^2)."""
    path, heading = bezier_spin()
    robot = imoro()
    ratios = {}
    for look_ahead in (False, True):
        follower = PathFollower(robot, path, heading, look_ahead=look_ahead, catch_up=look_ahead)
        res = simulate(robot, path, heading, controller=follower)
        ratios[look_ahead] = res.summary()["measured_max_steer_ratio"]
    assert 1.001 < ratios[False] < 1.01
    assert ratios[True] < 1.0005


def test_look_ahead_switched_off_after_construction_is_honoured():
    """look_ahead and catch_up are read every period: switched off on a built follower, each
    period commands the plain hold, v times the drive speeds per unit v of the state at its
    start (wheel_rates there), not the extrapolated mean of the period."""
    from steerpath import KinematicPlant, PlantState
    from steerpath.follower import wheel_rates

    path, heading = bezier_spin()
    robot = imoro()
    plant = KinematicPlant(robot)
    for switched in (False, True):
        follower = PathFollower(robot, path, heading)
        if switched:
            follower.look_ahead = follower.catch_up = False
        f0 = path.frame(0.0)
        pose, state, worst = Pose2d(f0.x, f0.y, 0.0), None, 0.0
        for _ in range(300):
            _, _, terms = follower.target(pose)
            cmd = follower.update(pose, 0.01)
            held = [cmd.base_speed * d for d in wheel_rates(robot.wheels, terms, pose.theta).drive]
            worst = max(worst, max(abs(abs(a) - b) for a, b in zip(cmd.speeds, held)))
            state = state or PlantState(pose, cmd.angles, (0.0,) * robot.n_wheels)
            state = plant.step(state, cmd, 0.01)
            pose = state.pose
        if switched:
            assert worst < 1e-15
        else:  # the look-ahead's mean differs from the start state's rates
            assert worst > 1e-9


def test_fused_period_commands_the_quadratic_mean_of_three_states():
    """In a period that keeps its guess (no LookAhead._corrected), each wheel's commanded drive speed
    is v times the mean over the period of the quadratic through its drive speeds per unit v
    at the start states of the period and of the two before it (wheel_rates there, the
    distances from the commanded v), computed here with numpy; and that differs from the
    linear extrapolation from two states, which the test would otherwise not tell apart."""
    from steerpath import KinematicPlant, PlantState
    from steerpath.follower import wheel_rates

    path, heading = bezier_spin()
    robot = imoro()
    plant = KinematicPlant(robot)
    follower = PathFollower(robot, path, heading)
    slow = []
    corrected = follower.speed._corrected
    follower.speed._corrected = lambda *a, **k: slow.append(1) or corrected(*a, **k)
    f0 = path.frame(0.0)
    pose, state, history, dt = Pose2d(f0.x, f0.y, 0.0), None, [], 0.01
    checked, worst, curve = 0, 0.0, 0.0
    for _ in range(400):
        _, _, terms = follower.target(pose)
        drive = wheel_rates(robot.wheels, terms, pose.theta).drive
        n_slow = len(slow)
        cmd = follower.update(pose, dt)
        if cmd.mode != Mode.TRACK:
            break
        if len(slow) == n_slow and len(history) >= 2:  # a fused period, two tracked before it
            (d_before, v_before), (d_last, v_last) = history[-2:]
            d1, d2 = v_last * dt, v_before * dt
            xs = [-d1 - d2, -d1, 0.0]
            h = d1  # the guess: the period runs as far as the last one (dt constant)
            for i in range(robot.n_wheels):
                quad = np.polyint(np.polyfit(xs, [d_before[i], d_last[i], drive[i]], 2))
                line = np.polyint(np.polyfit(xs[1:], [d_last[i], drive[i]], 1))
                want = (np.polyval(quad, h) - np.polyval(quad, 0.0)) / h
                worst = max(worst, abs(abs(cmd.speeds[i]) - cmd.base_speed * want))
                curve = max(curve, cmd.base_speed * abs(want - (np.polyval(line, h) - np.polyval(line, 0.0)) / h))
            checked += 1
        history.append((drive, cmd.base_speed))
        state = state or PlantState(pose, cmd.angles, (0.0,) * robot.n_wheels)
        state = plant.step(state, cmd, dt)
        pose = state.pose
    assert checked > 300
    assert worst < 1e-12
    assert curve > 1e3 * max(worst, 1e-16)


def test_pose_measurement_sees_a_broken_bound():
    """Test of the test: a plant running twice as fast as allowed is caught."""
    path, heading = bezier_spin()
    res = simulate(imoro(), path, heading, t_max=5.0)
    fast = Robot(IMORO, 0.105, 0.025, 0.2)
    res.robot = fast
    speed, rate = pose_measured_rates(res)
    assert np.max(speed) > 1.5 * fast.max_drive_speed


def test_one_actuator_at_its_bound(offset_run):
    """After the errors settle, on >= 95 % of moving steps some actuator is at >= 0.999
    of its bound: the speed choice is the largest admissible one."""
    res = offset_run
    r = res.robot
    ratio = np.maximum(np.max(np.abs(res.wheel_columns("speed")), axis=1) / r.max_drive_speed,
                       np.max(np.abs(res.wheel_columns("steer_rate")), axis=1) / r.max_steer_rate)
    err = np.hypot(res.column("xe"), res.column("ye"))
    settled = np.argmax(err < 1e-3)
    assert settled > 0
    moving = (res.column("v") > 0)[settled:-2]  # the last period lands s on L with a smaller v
    at_bound = (ratio >= 0.999)[settled:-2]
    assert moving.sum() > 1000
    assert np.mean(at_bound[moving]) >= 0.95


def test_demo_offset_converges(offset_run):
    s = offset_run.summary()
    assert s["reached_end"]
    assert s["final_position_error"] < 2e-3
    assert s["final_heading_error"] < 1e-2
    assert s["final_s"] == offset_run.path.length


def test_zero_error_time_near_lower_bound(zero_error_run):
    # docs/controller.md, Reference values: T* = 104.080264 s for bezier_spin (independent computation)
    assert zero_error_run.traversal_time == pytest.approx(104.080264, rel=2e-3)


@pytest.mark.parametrize("reversal, t_star", [(False, 21.549813), (True, 15.268827)])
def test_exact_singular_pass(reversal, t_star):
    """The ICR crosses both front steering axes exactly: no NaN, no hang, bounds held,
    end reached; without reversal the front wheels stop and steer pi at the cusp."""
    robot, path, heading = singular_pass(reversal)
    res = simulate(robot, path, heading, t_max=60.0)
    assert res.reached_end
    assert_clean(res)
    assert_commanded_bounds(res)
    assert_no_angle_jumps(res)
    assert res.traversal_time == pytest.approx(t_star, rel=3e-3)
    reorient = res.summary()["reorientation_time"]
    if reversal:
        assert reorient == 0.0
        assert np.any(res.wheel_columns("speed") < 0)  # the front wheels reverse
    else:
        # the ICR crosses the two front axes one after the other: two half turns
        assert reorient == pytest.approx(2 * math.pi / robot.max_steer_rate, abs=4 * res.dt)
        assert np.all(res.wheel_columns("speed") >= 0)


def test_near_singular_pass_slows_down():
    """A line while the heading turns by pi: the ICR passes close to the front wheels,
    the speed drops there and the steering rate sits at its bound."""
    robot = imoro(reversal=False)
    path = Path([Line((0, 0), (1.2, 0))])
    res = simulate(robot, path, LinearHeading(0.0, math.pi, path.length), t_max=200.0)
    assert res.reached_end
    assert_clean(res)
    assert_commanded_bounds(res)
    v = res.column("v")[:-2]  # without the last period, which lands s on L with a smaller v
    assert v.min() < 0.2 * v.max()
    slow = v < 0.2 * v.max()
    steer = np.max(np.abs(res.wheel_columns("steer_rate")[:-2]), axis=1)
    assert np.all(steer[slow] >= 0.999 * robot.max_steer_rate)


def corner_path() -> Path:
    return Path([Line((0, 0), (1.0, 0)), Line((1.0, 0), (1.0, 1.0)),
                 Arc((1.0, 1.0), math.pi / 2, 0.5, math.pi / 2)])


@pytest.mark.parametrize("reversal", [True, False])
def test_corner_stops_and_reorients(reversal):
    robot = imoro(reversal)
    path = corner_path()
    res = simulate(robot, path, ConstantHeading(0.0), t_max=300.0)
    assert res.reached_end
    assert_clean(res)
    assert_commanded_bounds(res)
    assert_no_angle_jumps(res)
    modes = np.array(res.modes)
    s = res.column("s")
    re = modes == Mode.REORIENT
    assert re.any()
    # re-orientation happens only at the 90 degree corner, stopped (v = 0, wheels still)
    assert np.allclose(s[re], path.junctions[0].s)
    assert np.all(res.column("v")[re] == 0) and np.all(res.wheel_columns("speed")[re] == 0)
    # at the corner with constant heading every wheel turns by +90 degrees (or -90 with reversal);
    # steering together at the bound takes (pi/2) / max_steer_rate
    expected = (math.pi / 2) / robot.max_steer_rate
    assert re.sum() * res.dt == pytest.approx(expected, abs=1.5 * res.dt)


def test_tangent_heading_corner_spot_turn():
    """A corner with tangent heading: stop, steer to the spot-turn set-up, turn in place
    by the corner angle within the drive bound, steer back, continue."""
    robot = imoro()
    path = Path([Line((0, 0), (1.0, 0)), Line((1.0, 0), (1.0, 1.0))])
    res = simulate(robot, path, TangentHeading(path), t_max=300.0)
    assert res.reached_end
    assert_clean(res)
    assert_commanded_bounds(res)
    assert_no_angle_jumps(res)
    modes = np.array(res.modes)
    turn = modes == Mode.SPOT_TURN
    assert turn.any()
    theta = res.column("theta")
    i0, i1 = np.flatnonzero(turn)[[0, -1]]
    assert theta[i1 + 1] - theta[i0] == pytest.approx(math.pi / 2, abs=1e-9)
    x, y = res.column("x"), res.column("y")
    assert np.hypot(x[i0:i1 + 2] - x[i0], y[i0:i1 + 2] - y[i0]).max() < 1e-9  # in place
    omega_max = robot.max_drive_speed / robot.max_wheel_distance
    assert np.max(np.abs(res.column("omega")[turn])) <= omega_max * (1 + 1e-12)
    assert turn.sum() * res.dt == pytest.approx((math.pi / 2) / omega_max, abs=res.dt)
    assert res.summary()["final_heading_error"] < 1e-6


def test_smooth_junction_needs_no_stop():
    """Line into a tangential arc with a smooth heading: the wheel angles are continuous,
    so the robot passes the junction without re-orienting."""
    path = Path([Line((0, 0), (0.5, 0)), Arc((0.5, 0), 0.0, 1.0, 1.0)])
    res = simulate(imoro(), path, SmoothstepHeading(0.0, 1.0, path.length), t_max=300.0)
    assert res.reached_end
    assert Mode.REORIENT not in res.modes
    assert_commanded_bounds(res)
    # the period that reaches the joint ends on it (no period straddles the jump of the
    # steering rates), but the robot never stops: the joint costs less than one period
    assert np.all(res.column("v")[:-1] > 0)
    t_star = lower_bound(res.robot, path, res.heading, ds=1e-4).time
    assert res.traversal_time <= t_star * 1.001 + 2 * res.dt


def test_target_waits_when_far_behind():
    """Starting 0.8 m behind the path start, ks = k1 xe + cos(sigma) < 0: the target waits
    at s = 0 (never runs back) until the robot catches up, then the run converges."""
    path, heading = bezier_spin()
    res = simulate(imoro(), path, heading, Gains(3.0, 0.6, 3.0, 0.05), Pose2d(-0.8, 0.0, 0.0))
    s = res.column("s")
    assert np.all(s >= 0) and np.all(np.diff(s) >= 0)
    assert s[50] == 0.0
    assert res.reached_end
    assert res.summary()["final_position_error"] < 2e-3


def test_follower_standalone_loop():
    """The controller runs with no simulator: pose in, commands out, until finished."""
    robot = imoro()
    path = Path([Line((0, 0), (0.2, 0))])
    follower = PathFollower(robot, path, ConstantHeading(0.0))
    pose = Pose2d(0.0, 0.0, 0.0)
    for _ in range(10_000):
        cmd = follower.update(pose, 0.02)
        pose = pose.exp(cmd.body_twist(pose.theta), 0.02)
        if follower.finished:
            break
    assert follower.finished
    assert follower.path_parameter == path.length
    assert pose.x == pytest.approx(0.2, abs=1e-9)
    done = follower.update(pose, 0.02)
    assert done.mode == Mode.DONE and done.base_speed == 0.0


def test_fault_pose_commands_a_stop():
    path, heading = bezier_spin()
    follower = PathFollower(imoro(), path, heading)
    follower.update(Pose2d(0.0, 0.0, 0.0), 0.01)
    cmd = follower.update(Pose2d(math.nan, 0.0, 0.0), 0.01)
    assert cmd.mode == Mode.FAULT
    assert cmd.base_speed == 0.0 and all(sp == 0.0 for sp in cmd.speeds)
    assert all(math.isfinite(a) for a in cmd.angles)
    again = follower.update(Pose2d(0.0, 0.0, 0.0), 0.01)
    assert again.mode == Mode.TRACK and again.base_speed > 0


# ----------------------------------------------------------------- the plant

def _reference_step(robot, state, cmd, dt, substeps=1, lag=0.0):
    """KinematicPlant.step as its docstring states it, built from the kinematics module
    (least-squares twist of the wheel velocities) and Pose2d.exp (constant-twist arc)."""
    from steerpath.geometry import WheelState, wrap_angle
    from steerpath.kinematics import ForwardKinematics

    fk = ForwardKinematics(robot.wheels)
    follow = 1.0 - math.exp(-dt / lag) if lag > 0 else 1.0
    cap = robot.max_steer_rate * dt
    vmax = robot.max_drive_speed
    rates, mean_speeds, end_speeds = [], [], []
    for i in range(robot.n_wheels):
        turn = follow * wrap_angle(cmd.angles[i] + cmd.steer_rates[i] * dt - state.wheel_angles[i])
        rates.append(min(max(turn, -cap), cap) / dt)
        target = min(max(cmd.speeds[i], -vmax), vmax)
        start = state.wheel_speeds[i] if lag > 0 else target
        end = start + follow * (target - start)
        mean_speeds.append(0.5 * (start + end))
        end_speeds.append(end)
    pose, h = state.pose, dt / substeps
    for m in range(substeps):
        tau = (m + 0.5) * h
        wheels = [WheelState(a + r * tau, v) for a, r, v in zip(state.wheel_angles, rates, mean_speeds)]
        pose = pose.exp(fk.twist(wheels), h)
    return pose, [a + r * dt for a, r in zip(state.wheel_angles, rates)], end_speeds


@pytest.mark.parametrize("substeps, lag", [(1, 0.0), (3, 0.0), (1, 0.05), (4, 0.02)])
def test_plant_step_matches_its_definition(substeps, lag):
    """Random commands, many beyond the bounds (saturated drives, rate-limited steering,
    set-points a few turns away): the fused step equals the kinematics-module version."""
    from steerpath import KinematicPlant, PlantState
    from steerpath.follower import TrackingErrors, WheelCommands

    robot = Robot(SINGULAR + [[0.1, 0.0]], 0.1, 0.3, 1.5)
    plant = KinematicPlant(robot, substeps=substeps, lag=lag)
    rng = np.random.default_rng(7)
    errors = TrackingErrors(0.0, 0.0, 0.0, 0.0)
    for _ in range(300):
        n = robot.n_wheels
        dt = float(rng.uniform(0.002, 0.2))
        state = PlantState(Pose2d(*rng.normal(0, 2, 3)), tuple(rng.normal(0, 4, n)),
                           tuple(rng.uniform(-0.3, 0.3, n)))
        cmd = WheelCommands(tuple(rng.normal(0, 10, n)), tuple(rng.uniform(-0.6, 0.6, n)),
                            tuple(rng.normal(0, 2, n)), 0.0, 0.0, 0.0, 0.0, errors, Mode.TRACK)
        got = plant.step(state, cmd, dt)
        pose, angles, speeds = _reference_step(robot, state, cmd, dt, substeps, lag)
        assert np.allclose(got.pose, pose, rtol=0, atol=1e-12)
        assert np.allclose(got.wheel_angles, angles, rtol=0, atol=1e-12)
        assert np.allclose(got.wheel_speeds, speeds, rtol=0, atol=1e-15)
        assert np.all(np.abs(np.subtract(got.wheel_angles, state.wheel_angles)) <= robot.max_steer_rate * dt * (1 + 1e-12))


def test_plant_rigid_motions_are_exact():
    """Wheel commands of one rigid motion: a spot turn about Q moves the heading by omega dt
    and Q not at all; a translation moves Q by v dt along its direction in the world."""
    from steerpath import KinematicPlant, PlantState
    from steerpath.follower import TrackingErrors, WheelCommands

    robot = imoro()
    plant = KinematicPlant(robot)
    errors = TrackingErrors(0.0, 0.0, 0.0, 0.0)
    omega, dt = 0.05, 0.1
    angles = tuple(math.atan2(lx, -ly) for lx, ly in IMORO)          # tangent to circles about Q
    speeds = tuple(omega * math.hypot(lx, ly) for lx, ly in IMORO)   # |l_i| omega
    state = PlantState(Pose2d(1.0, 2.0, 0.3), angles, (0.0,) * 4)
    cmd = WheelCommands(angles, speeds, (0.0,) * 4, 0.0, 0.0, omega, 0.0, errors, Mode.SPOT_TURN)
    out = plant.step(state, cmd, dt)
    assert out.pose.theta == pytest.approx(0.3 + omega * dt, abs=1e-15)
    assert math.hypot(out.pose.x - 1.0, out.pose.y - 2.0) < 1e-15
    direction = 0.7  # body frame
    state = PlantState(Pose2d(1.0, 2.0, 0.3), (direction,) * 4, (0.0,) * 4)
    cmd = WheelCommands((direction,) * 4, (0.04,) * 4, (0.0,) * 4, 0.04, 1.0, 0.0, 0.0, errors, Mode.TRACK)
    out = plant.step(state, cmd, dt)
    assert out.pose.x == pytest.approx(1.0 + 0.004 * math.cos(1.0), abs=1e-15)
    assert out.pose.y == pytest.approx(2.0 + 0.004 * math.sin(1.0), abs=1e-15)
    assert out.pose.theta == pytest.approx(0.3, abs=1e-15)


def test_speed_recovers_at_once_after_a_near_stop():
    """A bound that holds v near 0 for a few periods (1e-9 m/s, e.g. an external speed-limit
    zone): once lifted, v is back at the drive bound within 2 periods on a straight line, not
    doubling from 1e-9 for 25 periods; the commanded drive speeds stay within the bound."""
    from steerpath import ConstantHeading, Line, PathFollower, Pose2d, Robot, Twist2d
    from steerpath import Path as SPath
    from steerpath.bounds import DriveSpeedBound, SteerRateBound

    class Pause:
        def __init__(self):
            self.k = 0

        def max_base_speed(self, rates):
            return 1e-9 if 20 <= self.k < 25 else math.inf

    robot = Robot(((0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2)), 0.1, 0.05, 0.4)
    pause = Pause()
    follower = PathFollower(robot, SPath([Line((0, 0), (5, 0))]), ConstantHeading(0.0),
                            bounds=[DriveSpeedBound(0.05), SteerRateBound(0.4), pause])
    pose, speeds = Pose2d(0.0, 0.0, 0.0), []
    for k in range(40):
        pause.k = k
        cmd = follower.update(pose, 0.01)
        assert max(map(abs, cmd.speeds)) <= 0.05 * (1 + 1e-12)
        speeds.append(cmd.base_speed)
        pose = pose.exp(Twist2d(cmd.base_speed, 0.0, 0.0), 0.01)
    assert speeds[24] == pytest.approx(1e-9)
    assert speeds[26] == pytest.approx(0.05, rel=1e-9)


@pytest.mark.parametrize("accel", [False, True])
def test_junctions_land_only_where_the_wheels_see_a_jump(accel):
    """One rule with and without acceleration bounds: a curvature-continuous (G2) junction,
    here a line into a spline leaving along it and out into a line again, is crossed at the
    bound v*(s) (before, the period landing on it ran at 0.41 v*); a line into an arc at a
    constant heading (the steering rates jump) is landed on exactly without acceleration
    bounds, and passed within a period at the speed the plan caps with them."""
    from steerpath import Spline

    robot = Robot(IMORO, 0.105, 0.05, 0.4, max_drive_accel=0.05 if accel else None,
                  max_steer_accel=0.5 if accel else None)
    spline = Spline([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]], start_direction=0.0, end_direction=0.0)
    smooth = Path([Line((-1.0123, 0.0), (0.0, 0.0)), spline, Line(spline.end, (spline.end[0] + 1.0, spline.end[1]))])
    assert [j.continuity for j in smooth.junctions] == [2, 2]
    heading = ConstantHeading(0.3)
    r = simulate(robot, smooth, heading, Gains(), Pose2d(-1.0123, 0.0, 0.3), 0.01, 300)
    assert r.reached_end
    s, v = r.column("s"), r.column("v")
    lb = lower_bound(robot, smooth, heading, ds=1e-4)
    ratio = v[:-1] / np.interp(0.5 * (s[1:] + s[:-1]), lb.s, lb.speed)
    cruise = (s[:-1] > 0.2) & (s[:-1] < smooth.length - 0.2)  # (past the ramps of the acceleration bounds)
    assert ratio[cruise].min() > 0.999
    for j in smooth.junctions:
        assert np.min(np.abs(s - smooth.segment_start(j.index))) > 1e-6  # no period ends on it

    kinked = Path([Line((0.0, 0.0), (1.0, 0.0)), Arc((1.0, 0.0), 0.0, 1.0, 0.5)])
    r = simulate(robot, kinked, heading, Gains(), Pose2d(0.0, 0.0, 0.3), 0.01, 300)
    landed = np.min(np.abs(r.column("s") - 1.0)) < 1e-12
    assert r.reached_end and landed == (not accel)  # (with them it is passed at the capped speed)
    if accel:
        summary = r.summary()
        assert summary["max_drive_accel_ratio"] <= 1.0 + 1e-9 and summary["max_steer_accel_ratio"] <= 1.0 + 1e-9
