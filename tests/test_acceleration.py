"""Acceleration bounds in the closed loop, and one constraint set read by every consumer.

The figures checked: every command's change per period from the log (the first from rest,
the last to rest) against max_drive_accel * dt and max_steer_accel * dt; traversal times
against T*_acc (steerpath.lower_bound.lower_bound_accel, itself checked against toppra in
tests/test_planner.py); and, for the one-set rule, each consumer's behaviour under custom
constraints measured from its own outputs.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from steerpath import (ConstantHeading, DriveSpeedBound, Faults, KinematicPlant, Line, Mode, PathFollower,
                       PlantState, Pose2d, Robot, SteerRateBound, TangentHeading, WheelState, simulate)
from steerpath import Path as SPath
from steerpath.analysis import command_accelerations, measured_bound_ratios
from steerpath.commands import POSITION_TOLERANCE
from steerpath.baselines import DesaturateFollower, SlewLimitedFollower
from steerpath.constraints import DriveSpeed, SteerRate, YawRate
from steerpath.lower_bound import lower_bound, lower_bound_accel
from steerpath.planner import ramp_rate
from steerpath.scenario import load_scenario, parse_scenario

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
FIXTURES = Path(__file__).resolve().parent / "fixtures"
IMORO = ((0.3275, 0.1675), (-0.3275, 0.1675), (-0.3275, -0.1675), (0.3275, -0.1675))


def with_accel(robot: Robot, scale: float = 1.0) -> Robot:
    return dataclasses.replace(robot, max_drive_accel=0.05 * scale, max_steer_accel=0.5 * scale)


def accel_ratios(res) -> tuple[float, float]:
    drive, steer = command_accelerations(res)
    return float(drive.max() / res.robot.max_drive_accel), float(steer.max() / res.robot.max_steer_accel)


# -- one constraint set -------------------------------------------------------------------


def test_custom_steering_bound_is_kept_at_corners_and_in_spot_turns():
    """The issue's case: bounds of 0.05 m/s and 0.2 rad/s on a robot whose max_steer_rate is
    0.4: the re-orientations at the corner steer at 0.2 rad/s (they used to at 0.4), and with a
    tangent heading the spot turn's wheel speeds stay within 0.05 m/s."""
    sc = load_scenario(EXAMPLES / "corner.toml")
    for heading in (sc.heading, TangentHeading(sc.path)):
        follower = PathFollower(sc.robot, sc.path, heading, sc.gains,
                                bounds=[DriveSpeedBound(0.05), SteerRateBound(0.2)])
        res = simulate(sc.robot, sc.path, heading, sc.gains, controller=follower, t_max=600)
        assert res.reached_end
        rates = np.abs(res.wheel_columns("steer_rate"))
        reorient = np.array([m == Mode.REORIENT for m in res.modes])
        assert reorient.any()
        assert rates[reorient].max() == pytest.approx(0.2, rel=1e-12)  # at the custom bound, not 0.4
        assert rates.max() <= 0.2 * (1 + 1e-12)
        assert np.abs(res.wheel_columns("speed")).max() <= 0.05 * (1 + 1e-12)


def test_per_wheel_limits_follow_for_free():
    """Different motors per wheel: drive limits (0.02, 0.05, 0.05, 0.03) m/s. The commanded
    speed of each wheel stays within its own limit, one of them at it; the plant, given the
    same set, saturates each wheel at its own limit; T* under the set is the T* of a robot
    whose every wheel has the slowest limit only on straight crab motion (all wheels move
    alike), where it must equal length / 0.02."""
    limits = [0.02, 0.05, 0.05, 0.03]
    robot = Robot(IMORO, 0.1, 0.05, 0.4)
    path, heading = SPath([Line((0.0, 0.0), (0.4, 0.0))]), ConstantHeading(0.7)
    bounds = [DriveSpeed(limits), SteerRate(0.4)]
    follower = PathFollower(robot, path, heading, bounds=bounds)
    res = simulate(robot, path, heading, controller=follower)
    speeds = np.abs(res.wheel_columns("speed"))
    assert np.all(speeds <= np.array(limits) * (1 + 1e-12))
    assert speeds.max(axis=0)[0] == pytest.approx(0.02, rel=1e-9)
    assert lower_bound(robot, path, heading, 1e-3, constraints=bounds).time == pytest.approx(0.4 / 0.02, rel=1e-9)
    plant = KinematicPlant(robot, constraints=bounds)
    cmd = follower.update(Pose2d(0.0, 0.0, 0.7), 0.01)._replace(speeds=(1.0, 1.0, 1.0, 1.0))
    out = plant.step(PlantState(Pose2d(0.0, 0.0, 0.7), cmd.angles, (0.0,) * 4), cmd, 0.01)
    assert out.wheel_speeds == tuple(limits)


def test_yaw_rate_constraint_caps_the_spot_turn_and_the_tracking():
    """A chassis yaw-rate limit (0.05 rad/s) is one more object: the spot turn at a tangent
    corner turns at it, and no tracking command turns faster."""
    sc = load_scenario(EXAMPLES / "tangent_corner.toml")
    bounds = [*sc.robot.constraints, YawRate(0.05)]
    follower = PathFollower(sc.robot, sc.path, sc.heading, sc.gains, bounds=bounds)
    res = simulate(sc.robot, sc.path, sc.heading, sc.gains, controller=follower, t_max=900)
    omega = np.abs(res.column("omega"))
    turning = np.array([m == Mode.SPOT_TURN for m in res.modes])
    assert res.reached_end and turning.any()
    assert omega.max() <= 0.05 * (1 + 1e-12)
    assert np.median(omega[turning]) == pytest.approx(0.05, rel=1e-12)


def test_baselines_read_the_robots_constraint_set():
    """The desaturation baselines desaturate to the robot set's drive limit and the slew limit
    moves each set-point at its steering limit: with a per-wheel set on the robot... the robot
    is the source: a robot whose max_steer_rate is 0.1 slews at 0.1."""
    sc = load_scenario(EXAMPLES / "corner.toml")
    slow = dataclasses.replace(sc.robot, max_steer_rate=0.1)
    res = simulate(slow, sc.path, sc.heading, sc.gains, controller=SlewLimitedFollower(slow, sc.path, sc.heading),
                   t_max=200)
    assert np.abs(res.wheel_columns("steer_rate")).max() == pytest.approx(0.1, rel=1e-12)
    res = simulate(slow, sc.path, sc.heading, sc.gains, controller=DesaturateFollower(slow, sc.path, sc.heading),
                   t_max=200)
    assert np.abs(res.wheel_columns("speed")).max() == pytest.approx(slow.max_drive_speed, rel=1e-12)


# -- the discrete ramp ----------------------------------------------------------------------


def test_ramp_rate_lands_exactly_within_its_bounds():
    """Rest to rest over random distances: every period's change of the rate is within
    accel dt, the rate within its limit, the motion ends exactly on the distance and at rest,
    in at most three periods more than the continuous trapezoid (2.69 the most seen in 2,000
    random cases: about a period is lost at each end, starting from and landing at rest)."""
    rng = np.random.default_rng(4)
    for _ in range(300):
        dist, limit, acc, dt = rng.uniform(1e-4, 3.0), rng.uniform(0.05, 2.0), rng.uniform(0.05, 5.0), 0.01
        pos, w, steps = 0.0, 0.0, 0
        while True:
            nxt = ramp_rate(dist - pos, w, limit, acc, dt)
            assert abs(nxt - w) <= acc * dt * (1 + 1e-9) and 0.0 <= nxt <= limit * (1 + 1e-12)
            w = nxt
            pos += w * dt
            steps += 1
            if w >= (dist - pos + w * dt) / dt * (1 - 1e-12):  # landed this period
                break
            assert steps < 100_000
        assert pos == pytest.approx(dist, abs=1e-12)
        assert w <= acc * dt * (1 + 1e-9)  # the step to rest keeps the bound too
        trapezoid = dist / limit + limit / acc if dist >= limit ** 2 / acc else 2 * math.sqrt(dist / acc)
        assert steps * dt <= trapezoid + 3 * dt + 1e-9


# -- the closed loop ------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["bezier_spin", "corner", "six_wheel", "singular_pass", "straight_spin",
                                  "tangent_corner"])
@pytest.mark.parametrize("scale", [1.0, 0.1])
def test_closed_loop_keeps_the_acceleration_bounds_and_nears_t_acc(name, scale):
    """Started on the path: commanded accelerations within the bounds (start and stop
    included), velocity bounds as without, T within 1 % of T*_acc at the iMoro-like limits
    (0.05 m/s^2, 0.5 rad/s^2) and within 2 % at 0.1x, not below it by more than a period, and
    the pose-measured rates within 1 % of the bounds."""
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    robot = with_accel(sc.robot, scale)
    res = simulate(robot, sc.path, sc.heading, sc.gains, None, sc.dt, 3 * sc.t_max)
    assert res.reached_end
    drive, steer = accel_ratios(res)
    assert drive <= 1.0 + 1e-9 and steer <= 1.0 + 1e-9
    s = res.summary()
    assert s["max_drive_accel_ratio"] == pytest.approx(drive) and s["max_steer_accel_ratio"] == pytest.approx(steer)
    assert s["max_drive_ratio"] <= 1 + 1e-9 and s["max_steer_ratio"] <= 1 + 1e-9
    t_acc = lower_bound_accel(robot, sc.path, sc.heading, 1e-3).time
    assert s["lower_bound_time_accel"] == pytest.approx(t_acc)
    assert t_acc - 2 * sc.dt <= res.traversal_time <= (1.01 if scale == 1.0 else 1.02) * t_acc
    measured = measured_bound_ratios(res)
    assert measured["drive"] <= 1.01 and measured["steer"] <= 1.01


@pytest.mark.parametrize("scale", [1.0, 0.1])
def test_an_exact_cusp_without_wheel_reversal_is_a_planned_stop(scale):
    """singular_pass with wheel_reversal = false: two wheels' tracks reverse inside the line
    (their ICR crosses them), so each must stop and steer half a turn there. With
    acceleration bounds the plan brakes to rest at each cusp (it used to find out only past
    it: 400x the drive bound, then 17 cm of coasting): every command within the bounds, the
    pose-measured rates within 1 %, the errors below 0.01 mm, exactly two re-orientations,
    and T within 1 % (2 % at 0.1x) of T*_acc, which stops there too."""
    sc = load_scenario(EXAMPLES / "singular_pass.toml")
    robot = dataclasses.replace(with_accel(sc.robot, scale), wheel_reversal=False)
    res = simulate(robot, sc.path, sc.heading, sc.gains, None, sc.dt, 3 * sc.t_max)
    assert res.reached_end
    assert max(accel_ratios(res)) <= 1 + 1e-9
    measured = measured_bound_ratios(res)
    assert measured["drive"] <= 1.01 and measured["steer"] <= 1.01
    assert max(np.abs(res.column("xe")).max(), np.abs(res.column("ye")).max()) < 1e-5
    modes = res.modes
    assert sum(m == Mode.REORIENT and (k == 0 or modes[k - 1] != m) for k, m in enumerate(modes)) == 2
    t_acc = lower_bound_accel(robot, sc.path, sc.heading, 1e-3).time
    assert t_acc - 2 * sc.dt <= res.traversal_time <= (1.01 if scale == 1.0 else 1.02) * t_acc


@pytest.mark.parametrize("offset", [(0.0, 0.01, 0.0), (0.05, -0.05, 0.1), (0.0, 0.0, 0.3)])
def test_cusps_without_reversal_from_an_offset_start(offset):
    """singular_pass without wheel reversal, started off the path: where the errors are too
    large for the cusp to be exact (the ICR misses the wheel), the wheel's own direction
    decides; every command within the acceleration bounds, the pose-measured rates within 1 %
    (braking before an unplanned stop scales every wheel alike: wheels ramped one by one
    pulled apart, 4.7x the steering bound measured from the poses at a 1 cm start)."""
    sc = load_scenario(EXAMPLES / "singular_pass.toml")
    robot = dataclasses.replace(with_accel(sc.robot), wheel_reversal=False)
    res = simulate(robot, sc.path, sc.heading, sc.gains, Pose2d(*offset), sc.dt, 3 * sc.t_max)
    assert res.reached_end
    assert max(accel_ratios(res)) <= 1 + 1e-9
    measured = measured_bound_ratios(res)
    assert measured["drive"] <= 1.01 and measured["steer"] <= 1.01


def _frc_slow():
    """frc_accel (4.7 m, 4.5 m/s drives) at 0.05 m/s^2 and 0.5 rad/s^2: the plan's horizon
    (a replan period and four braking distances at the speed bound, about 800 m) is far
    longer than the path."""
    sc = load_scenario(EXAMPLES / "frc_accel.toml")
    return sc, with_accel(sc.robot)


def _ends_at_rest(res) -> None:
    """The run ended DONE with every command at rest, the step to it within the bounds."""
    assert res.reached_end and res.modes[-1] == Mode.DONE
    speeds = np.abs(res.wheel_columns("speed"))
    assert speeds[-1].max() == 0.0 and np.abs(res.wheel_columns("steer_rate"))[-1].max() == 0.0
    assert max(accel_ratios(res)) <= 1.0 + 1e-6


def test_a_horizon_far_longer_than_the_path_brakes_to_rest_at_the_end():
    """The plan's nodes used to be 3.4 m apart there (240 over the horizon): it missed the
    braking, the target landed on the end at 0.21 m/s and the run was DONE in 17.2 s, below
    T*_acc (20.64 s), the robot still rolling. Before a halt the prediction's step is now at
    most the target's distance to it over HALT_NODES: the end is reached at rest, the
    commands within the bounds, T within 1 % of T*_acc and not below it by more than a
    period."""
    sc, robot = _frc_slow()
    res = simulate(robot, sc.path, sc.heading, sc.gains, None, sc.dt, 100.0)
    _ends_at_rest(res)
    t_acc = lower_bound_accel(robot, sc.path, sc.heading, 1e-3).time
    assert t_acc - 2 * sc.dt <= res.traversal_time <= 1.01 * t_acc
    assert res.summary()["final_position_error"] < 1e-4


def test_landing_on_the_end_still_rolling_is_not_done(monkeypatch):
    """Without the prediction's resolution before a halt (HALT_NODES made useless, and the
    nodes spread over the whole horizon, hundreds of metres past the end, as they once were)
    the plan misses the braking at the end as it used to. The follower then does not report
    DONE while rolling: it brakes at the bounds, passes the end, and comes back to it (the
    arrival), so the run ends at rest on the end, later than T*_acc."""
    import steerpath.prediction as prediction

    monkeypatch.setattr(prediction, "HALT_NODES", 1e-300)
    run = prediction.Predictor.run

    def coarse(self, pose, s, floor, segment, stop_index, angles, length, step, speed=None):
        return run(self, pose, s, floor, segment, stop_index, angles, length, max(step, length / 240), speed)

    monkeypatch.setattr(prediction.Predictor, "run", coarse)
    sc, robot = _frc_slow()
    res = simulate(robot, sc.path, sc.heading, sc.gains, None, sc.dt, 100.0)
    _ends_at_rest(res)
    assert res.column("x").max() > sc.path.frame(sc.path.length).x + 0.1  # it overshot while braking
    assert res.summary()["final_position_error"] <= POSITION_TOLERANCE
    assert res.traversal_time > lower_bound_accel(robot, sc.path, sc.heading, 1e-3).time


def test_braking_scales_every_wheel_alike():
    """follower._slowed against brute force: the factor k keeps every speed's and rate's
    change (1 - k)|x| within its bound times dt, and no smaller k does (k - 1e-9 breaks one,
    or k is 0)."""
    from steerpath.follower import _slowed

    rng = np.random.default_rng(3)
    for _ in range(500):
        n, dt = int(rng.integers(1, 7)), float(rng.uniform(0.001, 0.05))
        speeds, rates = rng.normal(0, 1, n) * rng.integers(0, 2, n), rng.normal(0, 2, n)
        da, sa = rng.uniform(0.01, 20, n), rng.uniform(0.01, 50, n)
        k = _slowed(list(speeds), list(da), list(rates), list(sa), dt)
        assert 0.0 <= k < 1.0

        def keeps(f):
            return (np.all((1 - f) * np.abs(speeds) <= da * dt * (1 + 1e-12))
                    and np.all((1 - f) * np.abs(rates) <= sa * dt * (1 + 1e-12)))

        assert keeps(k)
        assert k == 0.0 or not keeps(k - 1e-9)


@pytest.mark.parametrize("name,yaw_accel,accel", [("pathplanner_route", 0.05, False), ("pathplanner_route", 0.3, False),
                                                   ("pathplanner_route", 3.0, False), ("pathplanner_route", 6.0, False),
                                                   ("frc_accel", 3.0, False), ("bezier_spin", 0.01, True),
                                                   ("straight_spin", 0.005, True)])
def test_a_yaw_acceleration_bound_holds_in_the_closed_loop(name, yaw_accel, accel):
    """robot.max_yaw_accel (a YawAccel), binding (T*_acc longer than without it): every
    command's yaw rate v kb changes by at most the bound times the period (computed here
    from the logged omega, the first from rest), within 1 % (where a velocity bound falls
    faster than the yaw may slow, the velocity bound wins: up to 1.5x measured on bezier_spin
    at 0.004 rad/s^2, a change of 2e-5 rad/s in a period), and T is within 1 % of T*_acc. At
    0.05 and 0.3 rad/s^2 the route's horizon reaches hundreds of metres past its end (its
    nodes once spaced as if all of it were there, 1.3 m apart: 19x and 1.4x, T below T*_acc)."""
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    base = with_accel(sc.robot) if accel else sc.robot
    robot = dataclasses.replace(base, max_yaw_accel=yaw_accel)
    res = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, 3 * sc.t_max)
    assert res.reached_end
    steps = np.abs(np.diff(np.r_[0.0, res.column("omega")])) / sc.dt
    assert steps.max() / yaw_accel <= 1.01
    assert res.summary()["max_yaw_accel_ratio"] == pytest.approx(steps.max() / yaw_accel)
    t_acc = lower_bound_accel(robot, sc.path, sc.heading, 1e-3).time
    assert t_acc > 1.005 * lower_bound_accel(base, sc.path, sc.heading, 1e-3).time  # (it binds)
    assert t_acc - 2 * sc.dt <= res.traversal_time <= 1.01 * t_acc


def test_a_yaw_bound_holds_before_a_corner_far_from_the_end():
    """The PathPlanner route, then a 90 degree corner (the robot halts there) and 300 m of line:
    at 0.05 rad/s^2 the horizon reaches far past the corner, where the prediction ends; its
    nodes spread over the way to the corner keep the yaw bound on the route (1.0000x
    measured; spread over the rest of the path, 19x as before the fix)."""
    from steerpath import KeyframesHeading

    sc = load_scenario(EXAMPLES / "pathplanner_route.toml")
    end = sc.path.frame(sc.path.length)
    a = end[2] + 0.5 * math.pi
    tail = Line((end.x, end.y), (end.x + 300 * math.cos(a), end.y + 300 * math.sin(a)))
    path = SPath(list(sc.path.segments) + [tail])
    heading = KeyframesHeading(list(sc.heading.keyframes) + [(path.length, sc.heading.keyframes[-1][1])],
                               blend="cosine", shortest=True)
    robot = dataclasses.replace(sc.robot, max_yaw_accel=0.05)
    res = simulate(robot, path, heading, sc.gains, None, sc.dt, 25.0)
    s, omega = res.column("s"), res.column("omega")
    route = s[1:] < sc.path.length - 1e-9
    assert route.sum() > 1000 and not route[-1]  # (it passed the corner)
    assert (np.abs(np.diff(omega)) / sc.dt / 0.05)[route].max() <= 1.01


def test_a_plan_from_far_behind_has_about_its_nodes():
    """A 5 mm robot 10 m behind its target near the end of a 1 m line, a yaw bound of 1e-6
    rad/s^2 (a horizon of tens of km): the plan's nodes spread over Q's 10 m, about
    HorizonConfig.nodes of them (14,000 when the step before the end followed the target's
    last centimetre)."""
    size = 0.005
    robot = Robot(wheels=[(size, size), (-size, size), (-size, -size), (size, -size)], wheel_radius=0.05,
                  max_drive_speed=0.05, max_steer_rate=10.0, max_yaw_accel=1e-6)
    path = SPath([Line((0.0, 0.0), (1.0, 0.0))])
    for s in (0.0, 0.9, 0.99):
        follower = PathFollower(robot, path, ConstantHeading(0.0))
        follower.reset(s)
        follower.update(Pose2d(s - 10.0, 0.0, 0.0), 0.001)
        assert follower.horizon.plans == 1
        assert 100 <= len(follower.horizon.grid) <= 2 * follower.horizon.config.nodes


@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_a_start_off_the_path_is_not_replanned_every_few_periods(dt):
    """The PathPlanner route started 1 m to the side: the errors change fast along the plan
    (by centimetres between its nodes) but as predicted; compared with the prediction between
    its nodes (not with the node ahead, which replanned every third period at 10 ms and every
    third at 1 ms), the run plans a few times, keeps its bounds and ends at rest."""
    sc = load_scenario(EXAMPLES / "pathplanner_route.toml")
    f0 = sc.path.frame(0.0)
    start = Pose2d(f0.x - math.sin(f0[2]), f0.y + math.cos(f0[2]), sc.heading.evaluate(0.0, f0).theta)
    follower = PathFollower(sc.robot, sc.path, sc.heading, sc.gains)
    res = simulate(sc.robot, sc.path, sc.heading, sc.gains, start, dt, 10.0, controller=follower)
    assert res.reached_end
    assert follower.horizon.plans <= 10 < len(res.data) / 20
    s = res.summary()
    assert max(s["max_base_accel_ratio"], s["max_yaw_accel_ratio"]) <= 1.01


def test_closed_loop_from_an_offset_start_keeps_every_bound():
    """The iMoro demo (18 cm and 0.2 rad off at the start) with acceleration bounds: commands
    within every bound, the end reached, and the time within 1 % of the same run without
    acceleration bounds plus what T*_acc adds to T*."""
    sc = load_scenario(EXAMPLES / "imoro_demo.toml")
    robot = with_accel(sc.robot)
    res = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    plain = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    assert res.reached_end and max(accel_ratios(res)) <= 1 + 1e-9
    extra = lower_bound_accel(robot, sc.path, sc.heading, 1e-3).time - lower_bound(sc.robot, sc.path, sc.heading, 1e-3).time
    assert res.traversal_time <= 1.01 * (plain.traversal_time + extra)


def test_a_1cm_pose_jump_in_a_steering_dip_is_replanned_within_the_bounds():
    """bezier_spin at 30 s, where the steering rates dip: a 1 cm jump of the measured pose
    (relocalisation). The plan is made again (the errors left the prediction), and every
    command stays within 1 % of the acceleration bounds at nominal limits."""
    sc = load_scenario(EXAMPLES / "bezier_spin.toml")
    for scale, limit in ((1.0, 1.01), (0.1, 1.01)):
        robot = with_accel(sc.robot, scale)
        follower = PathFollower(robot, sc.path, sc.heading, sc.gains)
        res = simulate(robot, sc.path, sc.heading, sc.gains, controller=follower, t_max=400,
                       faults=Faults(pose_jumps=((30.0, 0.0, 0.01, 0.0),)))
        assert res.reached_end
        assert max(accel_ratios(res)) <= limit
        assert follower.horizon.plans > res.traversal_time  # > 1 per second: the jump replanned


def test_an_unplanned_stop_to_steer_brakes_within_the_bounds():
    """A heading jump of 0.5 rad while rolling at full speed: the wheels' directions jump,
    so they must stop to steer. With acceleration bounds the robot first brakes at them (it
    used to stop in one period: 100x the drive bound), then re-orients from rest, and the end
    is still reached."""
    sc = load_scenario(EXAMPLES / "straight_crab.toml")
    robot = with_accel(sc.robot)
    res = simulate(robot, sc.path, sc.heading, sc.gains, t_max=200, faults=Faults(pose_jumps=((10.0, 0.0, 0.0, 0.5),)))
    assert res.reached_end
    assert max(accel_ratios(res)) <= 1.0 + 1e-9
    speeds = np.abs(res.wheel_columns("speed")).max(axis=1)
    first = res.modes.index(Mode.REORIENT)
    assert speeds[first] == 0.0 and speeds[first - 1] <= robot.max_drive_accel * sc.dt
    # the braking took as many periods as the drive bound needs from the speed before the jump
    jump = int(round(10.0 / sc.dt))
    assert first - jump >= speeds[jump - 1] / (robot.max_drive_accel * sc.dt) - 2


def test_a_braking_hold_reports_the_motion_of_its_wheels():
    """The same unplanned stop: while the wheels brake (the rows between the jump and the
    re-orientation), the logged base speed and yaw rate are the twist those wheels make
    (ForwardKinematics of the logged speeds at the angles each period ends at), falling to 0
    with them, not 0 at once while they still roll."""
    from steerpath.kinematics import ForwardKinematics

    sc = load_scenario(EXAMPLES / "straight_crab.toml")
    robot = with_accel(sc.robot)
    res = simulate(robot, sc.path, sc.heading, sc.gains, t_max=200, faults=Faults(pose_jumps=((10.0, 0.0, 0.0, 0.5),)))
    jump, first = int(round(10.0 / sc.dt)), res.modes.index(Mode.REORIENT)
    fk = ForwardKinematics(robot.wheels)
    angles, speeds, rates = (res.wheel_columns(c) for c in ("phi", "speed", "steer_rate"))
    v, omega = res.column("v"), res.column("omega")
    braking = [k for k in range(jump, first) if np.abs(speeds[k]).max() > 0.0]
    assert len(braking) > 5
    for k in braking:
        ends = angles[k] + rates[k] * sc.dt
        vx, vy, w = fk.twist_from_velocities(list(zip(speeds[k] * np.cos(ends), speeds[k] * np.sin(ends))))
        assert v[k] == pytest.approx(math.hypot(vx, vy), rel=1e-12) and omega[k] == pytest.approx(w, abs=1e-12)
    assert v[braking[0]] > 0.5 * v[jump - 1] and np.all(np.diff(v[braking]) <= 1e-12)


def test_absent_acceleration_keys_leave_the_run_as_before():
    """Without max_drive_accel / max_steer_accel the follower has no plan, the summary no
    acceleration keys, and the scenario as run no new keys; with them, all are there."""
    text = (EXAMPLES / "straight_crab.toml").read_text()
    plain = parse_scenario(text)
    assert "max_drive_accel" not in plain.to_toml()
    assert PathFollower(plain.robot, plain.path, plain.heading).horizon is None
    s = simulate(plain.robot, plain.path, plain.heading, dt=plain.dt, t_max=60).summary()
    assert not {"max_drive_accel_ratio", "max_steer_accel_ratio", "lower_bound_time_accel"} & set(s)
    accel = parse_scenario(text.replace("[robot]", "[robot]\nmax_drive_accel = 0.05"))
    assert "max_drive_accel = 0.05" in accel.to_toml() and accel.robot.max_steer_accel is None
    s = simulate(accel.robot, accel.path, accel.heading, dt=accel.dt, t_max=60).summary()
    assert {"max_drive_accel_ratio", "lower_bound_time_accel"} <= set(s) and "max_steer_accel_ratio" not in s


@pytest.mark.parametrize("key, value", [("max_drive_accel", 0.0), ("max_steer_accel", -1.0),
                                        ("max_drive_accel", "1"), ("max_steer_accel", float("inf"))])
def test_bad_acceleration_keys_are_refused_by_name(key, value):
    from steerpath.scenario import ScenarioError, scenario_from_dict
    import tomllib

    data = tomllib.loads((EXAMPLES / "straight_crab.toml").read_text())
    data["robot"][key] = value
    with pytest.raises(ScenarioError, match=f"robot.{key}: expected a finite number > 0"):
        scenario_from_dict(data)


def test_plant_executes_no_more_than_the_acceleration_bounds():
    """The kinematic plant of a robot with acceleration bounds moves each drive speed and
    steering rate by at most limit * dt a period, whatever it is commanded."""
    robot = with_accel(Robot(IMORO, 0.1, 0.5, 2.0))
    plant = KinematicPlant(robot)
    follower = PathFollower(robot, SPath([Line((0, 0), (1, 0))]), ConstantHeading(0.0))
    cmd = follower.update(Pose2d(0, 0, 0), 0.01)
    state = PlantState(Pose2d(0, 0, 0), cmd.angles, (0.0,) * 4)
    jump = cmd._replace(speeds=(0.4,) * 4, steer_rates=(1.5,) * 4)
    out = plant.step(state, jump, 0.01)
    assert out.wheel_speeds == pytest.approx((0.05 * 0.01,) * 4)
    assert out.wheel_rates == pytest.approx((0.5 * 0.01,) * 4)


def test_step_interval_against_a_grid_of_speeds():
    """horizon.step_interval against a brute force over a fine grid of v: the speeds that keep
    every |c_i v - p_i| <= room_i are exactly those in [lowest, highest] (to the grid's
    spacing), with unbounded rooms (inf) and zero coefficients among the quantities; none at
    all when a quantity with a zero coefficient must move."""
    from steerpath.horizon import step_interval

    rng = np.random.default_rng(7)
    v = np.linspace(0.0, 5.0, 200_001)
    spacing = v[1] - v[0]
    empty = 0
    for _ in range(150):
        n = 4
        c = rng.normal(0.0, 1.0, n)
        c[rng.random(n) < 0.2] = 0.0
        p = rng.normal(0.0, 1.0, n)
        room = rng.uniform(0.05, 2.0, n)
        room[rng.random(n) < 0.2] = math.inf
        ok = np.all(np.abs(c[None, :] * v[:, None] - p[None, :]) <= room[None, :], axis=1)
        lo, hi = step_interval(c.tolist(), p.tolist(), room.tolist())
        if not ok.any():
            empty += 1
            assert lo > hi or lo > v[-1]
            continue
        assert lo == pytest.approx(v[ok][0], abs=spacing)
        assert min(hi, v[-1]) == pytest.approx(v[ok][-1], abs=spacing)
        assert ok.sum() == pytest.approx((min(hi, v[-1]) - lo) / spacing + 1, abs=2)  # one interval
    assert 0 < empty < 150


@pytest.mark.parametrize("limits", [dict(max_drive_accel=0.05, max_steer_accel=0.5),
                                    dict(max_drive_accel=2.0, max_steer_accel=None, max_base_accel=0.7),
                                    dict(max_drive_accel=None, max_steer_accel=3.0),
                                    dict(max_drive_accel=0.5, max_steer_accel=2.0, max_yaw_accel=0.8)])
def test_the_braking_speed_is_skipped_only_where_it_cannot_bind(limits):
    """PathFollower._brakes_above (the follower's skip of _braking_speed's pass over the
    wheels) against _braking_speed itself: wherever it says the braking speed is above v, it
    is (the min with it keeps v, to the bit), with per-wheel accelerations (some unbounded),
    jitter, and v on both sides of the braking speed, close to it; and it does skip far from
    the stop."""
    rng = np.random.default_rng(11)
    robot = Robot(IMORO, 0.105, 0.05, 0.4, **limits)
    f = PathFollower(robot, SPath([Line((0.0, 0.0), (3.0, 0.0))]), ConstantHeading(0.0))
    skipped = 0
    for trial in range(3000):
        dt = float(rng.choice([0.001, 0.01, 0.02]))
        if trial % 3 == 0:  # per-wheel limits, some unbounded
            f._drive_accels = tuple(float(a) for a in rng.choice([0.05, 0.3, 4.0, math.inf], 4))
            f._steer_accels = tuple(float(a) for a in rng.choice([0.5, 2.0, 30.0, math.inf], 4))
        else:
            f._drive_accels, f._steer_accels = (f.constraints.limits("drive", 2), f.constraints.limits("steer", 2))
        f._set_period(dt)
        f.horizon.jitter = float(rng.choice([0.0, 0.1, 0.6]))
        drive = [float(x) for x in np.abs(rng.normal(1.0, 0.5, 4))]
        steer = [float(x) for x in rng.normal(0.0, 2.0, 4)]
        drive[int(rng.integers(4))] *= float(rng.choice([1.0, 0.0]))
        if trial % 7 == 0:
            steer = [0.0] * 4
        remaining = float(rng.choice([0.0, 1e-4, 0.01, 0.5, 3.0])) * float(rng.uniform(0.5, 1.5))
        yaw = float(rng.choice([0.0, rng.normal(0.0, 3.0)]))
        braking = f._braking_speed(remaining, drive, steer, yaw, dt)
        for v in (braking * (1.0 + float(rng.normal(0.0, 1e-6))), braking * (1.0 - 1e-12), braking * 0.3,
                  braking * 1.5, float(rng.uniform(0.0, 2.0))):
            if not 0.0 < v < math.inf:
                continue
            if f._brakes_above(remaining, max(drive), max(map(abs, steer)), yaw, v, dt):
                skipped += 1
                assert braking > v and min(v, braking) == v
    assert skipped > 1500


@pytest.mark.parametrize("drive_accel", [10.0, 20.0, 200.0])
def test_a_robot_that_stops_within_a_period_lands_on_a_corner(drive_accel):
    """A 0.05 m/s robot whose drive can stop within one 10 ms period (10 to 200 m/s^2): the
    target once stopped 5.5e-14 m short of the corner (the rounding of s + ks v dt), the plan
    answered v = 0 there and the follower tracked at rest forever. A target within rounding
    of a stop is on it: the run finishes, in about the time it takes at 5 m/s^2."""
    path = SPath([Line((0.0, 0.0), (1.0, 0.0)), Line((1.0, 0.0), (1.0, 0.8))])
    robot = Robot(IMORO, 0.105, 0.05, 0.4, max_drive_accel=drive_accel, max_steer_accel=10.0)
    res = simulate(robot, path, ConstantHeading(0.0), dt=0.01, t_max=200.0)
    assert res.reached_end and res.modes[-1] == Mode.DONE
    assert res.traversal_time <= 40.5  # 1.8 m at 0.05 m/s is 36 s; the corner adds a stop
    assert max(accel_ratios(res)) <= 1.0 + 1e-9


def test_landing_on_a_corner_still_rolling_brakes_before_the_reorientation():
    """corner with acceleration bounds, the measured heading jumping 0.1 rad 0.3 s before the
    corner: the target lands on the corner while the wheels (their set-points clamped) still
    roll at several periods' change. The re-orientation used to start at once, every drive to
    0 in one period (8.65x the drive bound); the wheels now brake at the bounds first (and the
    robot comes back to the corner if it rolled past)."""
    sc = load_scenario(EXAMPLES / "corner.toml")
    robot = with_accel(sc.robot)
    res = simulate(robot, sc.path, sc.heading, sc.gains, t_max=300, faults=Faults(pose_jumps=((22.8, 0.0, 0.0, 0.1),)))
    assert res.reached_end and Mode.REORIENT in res.modes
    assert max(accel_ratios(res)) <= 1.01


def test_finished_only_with_the_steering_at_rest_too():
    """bezier_spin with acceleration bounds under 2 mm / 2 mrad pose noise: the end was
    reported done while a wheel still steered at 26 periods' change of its steering bound (a
    loop that stops sending at `finished` then stops it at once); every wheel's speed and
    steering rate is now within one period's change of rest at the last command before DONE."""
    sc = load_scenario(EXAMPLES / "bezier_spin.toml")
    robot = with_accel(sc.robot)
    res = simulate(robot, sc.path, sc.heading, sc.gains, t_max=400,
                   faults=Faults(position_noise=0.002, heading_noise=0.002, seed=1))
    assert res.reached_end
    last = res.modes.index(Mode.DONE) - 1
    step = 1.0 + 1e-6
    assert np.abs(res.wheel_columns("speed")[last]).max() <= robot.max_drive_accel * sc.dt * step
    assert np.abs(res.wheel_columns("steer_rate")[last]).max() <= robot.max_steer_accel * sc.dt * step
    assert max(accel_ratios(res)) <= 1.01


FRC_SWERVE = """
[robot]
wheels = [[0.2794, 0.2794], [-0.2794, 0.2794], [-0.2794, -0.2794], [0.2794, -0.2794]]
wheel_radius = 0.0508
max_drive_speed = 4.5
max_steer_rate = 12.0
{limits}

{path}

[sim]
dt = 0.02
t_max = 30
"""
ROTATE_THROUGH = """
[[path]]
type = "pathplanner"
file = "{file}"
alliance = "{alliance}"

[heading]
type = "pathplanner"
"""
LINE_ARC_SPLINE = """
[[path]]
type = "line"
from = [1.0, 1.0]
to = [3.0, 1.0]

[[path]]
type = "arc"
radius = 1.0
angle_deg = 90.0

[[path]]
type = "spline"
points = [[4.0, 2.0], [4.5, 3.5], [3.5, 5.0], [4.0, 6.0]]
end_direction_deg = 90.0

[heading]
type = "keyframes"
keyframes = [ { s = 0.0, angle_deg = 0.0 }, { fraction = 0.5, angle_deg = 90.0 }, { fraction = 1.0, angle = 3.14159 } ]
"""


@pytest.mark.parametrize("limits, path", [
    ("", "blue"), ("max_drive_accel = 8.0", "blue"), ("max_drive_accel = 8.0\nmax_steer_accel = 100.0", "red"),
    ("max_drive_accel = 8.0\nmax_steer_accel = 80.0\nmax_yaw_rate = 6.0\nmax_base_accel = 3.0", "line_arc_spline")])
def test_a_speed_bound_that_dips_between_two_periods_is_planned_for(limits, path):
    """A PathPlanner route turning the robot through a rotation target (written for this test):
    a wheel's steering rate per unit v spikes at s = 5.118 m, where the first-order speed
    bound dips from 2.3 m/s 5 cm before to 0.067 m/s, narrower than the plan's nodes there (5
    cm) and than a period's travel. The file's chassis limits (4 m/s^2, 720 deg/s^2) were
    broken up to 5.65x (base) and 4.3x (yaw): the prediction stepped over the dip, and the plan
    ignored that the follower holds the speed bound over the whole period ahead. And a
    line-arc-spline route with a base-acceleration bound: past a junction the steering steps
    asked a speed 0.8 mm/s above the base step, which was then dropped (2.2x). Every
    command's acceleration is now within its bounds."""
    if path == "line_arc_spline":
        text = FRC_SWERVE.format(limits=limits, path=LINE_ARC_SPLINE)
    else:
        text = FRC_SWERVE.format(limits=limits, path=ROTATE_THROUGH.format(
            file=(FIXTURES / "pathplanner" / "RotateThrough2025.path").as_posix(), alliance=path))
    sc = parse_scenario(text, "test")
    res = sc.run()
    s = res.summary()
    assert res.reached_end
    ratios = {k: v for k, v in s.items() if k.endswith("accel_ratio")}
    assert ratios and max(ratios.values()) <= 1.01, ratios


@pytest.mark.parametrize("sigma", [0.002, 0.005])
def test_noisy_measured_wheel_angles_do_not_stall_a_reorientation(sigma):
    """corner (0.5 m/s^2, 5 rad/s^2) fed its wheels' measured angles with Gaussian noise: the
    set-points went on from every noisy reading, so the wheels random-walked and the
    re-orientation, which lands every wheel in the same period, took 7706 periods at 0.002 rad
    and never ended at 0.005 rad (393 without noise). A reading within measured_angle_band
    (0.01 rad) of its set-point is taken as the set-point: the run ends, its re-orientation
    within 1.25x of the noise-free one's periods."""
    import random

    sc = load_scenario(EXAMPLES / "corner.toml")
    robot = dataclasses.replace(sc.robot, max_drive_accel=0.5, max_steer_accel=5.0)
    plant, rng, dt = KinematicPlant(robot), random.Random(0), 0.01
    counts = []
    for noise in (0.0, sigma):
        follower = PathFollower(robot, sc.path, sc.heading, sc.gains)
        pose, state, k, reorient = Pose2d(0.0, 0.0, 0.0), None, 0, 0
        while not follower.finished and k < 20000:
            wheels = None if state is None else [WheelState(a + rng.gauss(0.0, noise), s)
                                                 for a, s in zip(state.wheel_angles, state.wheel_speeds)]
            c = follower.update(pose, dt, wheels=wheels)
            reorient += c.mode == Mode.REORIENT
            state = state or PlantState(pose, tuple(c.angles), (0.0,) * robot.n_wheels)
            state = plant.step(state, c, dt)
            pose, k = state.pose, k + 1
        assert follower.finished
        counts.append(reorient)
    assert 0 < counts[1] <= 1.25 * counts[0]


def test_under_period_jitter_the_summary_measures_each_change_over_its_own_period(monkeypatch):
    """corner with acceleration bounds and periods of 5 to 30 ms: the summary's acceleration
    ratios are each command's change over the period it is in force (t_k+1 - t_k), from a loop
    over the log (they divided by the period before and reported 5.6-5.9x on every seed while
    the follower keeps its budget); the same when the log streams in blocks of 7 rows; and
    landed on the corner in a period shorter than the last, the wheels brake before they
    re-orient (2.7x): every seed keeps the bounds."""
    from steerpath.sim import Recorder

    sc = load_scenario(EXAMPLES / "corner.toml")
    robot = with_accel(sc.robot)
    for seed in (4, 7):
        faults = Faults(dt_min=0.005, dt_max=0.03, seed=seed)
        res = simulate(robot, sc.path, sc.heading, sc.gains, dt=0.01, t_max=200, faults=faults)
        t, s = res.column("t"), res.summary()
        for column, limit, key in (("speed", robot.max_drive_accel, "max_drive_accel_ratio"),
                                   ("steer_rate", robot.max_steer_accel, "max_steer_accel_ratio")):
            x = res.wheel_columns(column)
            worst = 0.0
            for k in range(len(t)):
                last = x[k - 1] if k else np.zeros(x.shape[1])
                period = t[k + 1] - t[k] if k + 1 < len(t) else t[k] - t[k - 1]
                worst = max(worst, float(np.abs(x[k] - last).max()) / period)
            assert s[key] == pytest.approx(worst / limit, rel=1e-12)
            assert s[key] <= 1.0 + 1e-9
        monkeypatch.setattr(Recorder, "CHUNK", 7)
        blocks = simulate(robot, sc.path, sc.heading, sc.gains, dt=0.01, t_max=200, faults=faults).summary()
        monkeypatch.undo()
        assert blocks["max_drive_accel_ratio"] == s["max_drive_accel_ratio"]
        assert blocks["max_steer_accel_ratio"] == s["max_steer_accel_ratio"]
