"""Chassis limits (robot.max_base_speed, max_yaw_rate, max_base_accel): one constraint object
each, kept in the closed loop and counted by T* and T*_acc, against closed forms; and a
PathPlanner file's global constraints taking that shape."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from steerpath import Arc, ConstantHeading, Gains, Line, LinearHeading, Path, Pose2d, Robot, TangentHeading, simulate
from steerpath.constraints import BaseAccel, BaseSpeed, YawRate
from steerpath.scenario import ScenarioError, parse_scenario

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]


def test_each_limit_is_one_constraint_object():
    robot = Robot(IMORO, 0.105, 0.05, 0.4, max_base_speed=0.03, max_yaw_rate=0.2, max_base_accel=0.01)
    kinds = {type(c): c.limit for c in robot.constraints}
    assert kinds[BaseSpeed] == 0.03 and kinds[YawRate] == 0.2 and kinds[BaseAccel] == 0.01
    assert robot.has_acceleration_bounds and not Robot(IMORO, 0.105, 0.05, 0.4, max_base_speed=0.03).has_acceleration_bounds
    with pytest.raises(Exception, match="max_yaw_rate"):
        Robot(IMORO, 0.105, 0.05, 0.4, max_yaw_rate=0.0)


def test_base_speed_cap_in_the_loop_and_in_t_star():
    """A 3 m line at a cap below the wheels' bound: v <= cap in every period, T* = L / cap."""
    robot = Robot(IMORO, 0.105, 0.05, 0.4, max_base_speed=0.02)
    path = Path([Line((0.0, 0.0), (3.0, 0.0))])
    r = simulate(robot, path, ConstantHeading(0.4), Gains(), Pose2d(0.0, 0.0, 0.4), 0.01, 400)
    assert r.reached_end and r.column("v").max() <= 0.02 * (1 + 1e-12)
    assert r.summary()["max_base_speed_ratio"] == pytest.approx(1.0, rel=1e-12)
    assert r.summary()["lower_bound_time"] == pytest.approx(3.0 / 0.02, rel=1e-9)
    assert r.traversal_time == pytest.approx(3.0 / 0.02, abs=0.02)


def test_yaw_rate_cap_with_a_tangent_heading():
    """On an arc of radius 1 m with a tangent heading omega = v / R: a yaw-rate cap of
    0.02 rad/s (below the wheels' own limit) makes v <= 0.02 m/s there, T* = L / 0.02 on it."""
    robot = Robot(IMORO, 0.105, 0.05, 0.4, max_yaw_rate=0.02)
    path = Path([Arc((0.0, 0.0), 0.0, 1.0, 1.2)])
    heading = TangentHeading(path)
    r = simulate(robot, path, heading, Gains(), Pose2d(0.0, 0.0, 0.0), 0.01, 400)
    assert r.reached_end
    assert np.abs(r.column("omega")).max() <= 0.02 * (1 + 1e-9)
    assert r.summary()["max_yaw_rate_ratio"] == pytest.approx(1.0, rel=1e-9)
    assert r.summary()["lower_bound_time"] == pytest.approx(1.2 / 0.02, rel=1e-9)


@pytest.mark.parametrize("heading", [ConstantHeading(0.0), "tangent"])
def test_base_acceleration_from_rest_to_rest(heading):
    """A line into an arc: the chassis speed measured from the poses changes by at most 1.01 x
    the bound per second, the run starts and ends at rest, and on the line alone T*_acc is
    the trapezoid L / v + v / a."""
    path = Path([Line((0.0, 0.0), (3.0, 0.0)), Arc((3.0, 0.0), 0.0, 1.0, 1.5)])
    heading = TangentHeading(path) if heading == "tangent" else heading
    robot = Robot(IMORO, 0.105, 0.05, 0.4, max_base_accel=0.01)
    r = simulate(robot, path, heading, Gains(), Pose2d(0.0, 0.0, 0.0), 0.01, 400)
    assert r.reached_end
    speed = np.hypot(np.diff(r.column("x")), np.diff(r.column("y"))) / 0.01
    assert speed[0] <= 0.01 * 0.01 * 1.01 and np.abs(np.diff(speed)).max() / 0.01 <= 0.01 * 1.01
    ratio = r.summary()["max_base_accel_ratio"]  # (from the commands, start from rest included)
    assert ratio == pytest.approx(max(np.abs(np.diff(np.concatenate([[0.0], r.column("v")])))) / 0.01 / 0.01)
    assert 0.98 < ratio <= 1.0 + 1e-9
    assert r.traversal_time <= 1.01 * r.summary()["lower_bound_time_accel"]
    from steerpath.lower_bound import lower_bound_accel

    line = Path([Line((0.0, 0.0), (3.0, 0.0))])
    assert lower_bound_accel(robot, line, ConstantHeading(0.0), 1e-3).time == pytest.approx(3.0 / 0.05 + 0.05 / 0.01,
                                                                                            rel=1e-6)


def _pathplanner_file(tmp_path, glob):
    data = {"version": "2025.0", "waypoints": [
        {"anchor": {"x": 1.0, "y": 1.0}, "prevControl": None, "nextControl": {"x": 2.0, "y": 1.0}},
        {"anchor": {"x": 4.0, "y": 1.5}, "prevControl": {"x": 3.0, "y": 1.5}, "nextControl": None}],
        "rotationTargets": [], "constraintZones": [], "pointTowardsZones": [], "eventMarkers": [],
        "globalConstraints": glob, "goalEndState": {"velocity": 0.0, "rotation": 30.0},
        "reversed": False, "folder": None, "idealStartingState": {"velocity": 0.0, "rotation": 0.0},
        "useDefaultConstraints": False}
    (tmp_path / "a.path").write_text(json.dumps(data))


def _scenario(tmp_path, extra="", robot_extra=""):
    return parse_scenario(f'[robot]\nwheels = {IMORO}\nwheel_radius = 0.05\nmax_drive_speed = 4.0\n'
                          f'max_steer_rate = 10.0\n{robot_extra}\n[[path]]\ntype = "pathplanner"\nfile = "a.path"\n{extra}\n'
                          '[heading]\ntype = "pathplanner"\n', "x.toml", base_dir=tmp_path)


def test_pathplanner_global_constraints_bound_the_chassis(tmp_path):
    _pathplanner_file(tmp_path, {"maxVelocity": 2.5, "maxAcceleration": 1.5, "maxAngularVelocity": 180.0,
                                 "maxAngularAcceleration": 360.0, "nominalVoltage": 12.0, "unlimited": False})
    s = _scenario(tmp_path, robot_extra="max_base_speed = 2.0")
    assert s.robot.max_base_speed == 2.0  # the tighter of the robot's and the file's
    assert s.robot.max_base_accel == 1.5 and s.robot.max_yaw_rate == pytest.approx(math.pi)
    assert s.robot.max_yaw_accel == pytest.approx(2.0 * math.pi)
    assert not any("maxAngularAcceleration" in w for w in s.warnings)
    again = parse_scenario(s.to_toml(), "again.toml")  # the scenario as run needs no file
    assert again.robot == s.robot
    r = s.run()
    assert r.reached_end and r.column("v").max() <= 2.0 * (1 + 1e-12)
    speed = np.hypot(np.diff(r.column("x")), np.diff(r.column("y"))) / s.dt
    assert np.abs(np.diff(speed)).max() / s.dt <= 1.5 * 1.01
    assert r.traversal_time <= 1.01 * r.summary()["lower_bound_time_accel"]
    assert r.summary()["max_yaw_accel_ratio"] <= 1.01
    plain = _scenario(tmp_path, extra="apply_constraints = false")
    assert plain.robot.max_base_speed is None and plain.robot.max_base_accel is None and plain.robot.max_yaw_rate is None
    assert plain.robot.max_yaw_accel is None


def test_unlimited_and_bad_global_constraints(tmp_path):
    _pathplanner_file(tmp_path, {"maxVelocity": 2.5, "maxAcceleration": 1.5, "unlimited": True})
    assert _scenario(tmp_path).robot.max_base_speed is None
    _pathplanner_file(tmp_path, {"maxVelocity": 0.0, "maxAcceleration": 1.5, "unlimited": False})
    with pytest.raises(ScenarioError, match=r"globalConstraints\.maxVelocity: expected a number > 0"):
        _scenario(tmp_path)
    _pathplanner_file(tmp_path, {"maxVelocity": 2.5, "unlimited": False})
    with pytest.raises(ScenarioError, match=r"path\[0\]\.apply_constraints: expected true or false"):
        _scenario(tmp_path, extra='apply_constraints = "yes"')


def _zone_closed_form(length, zone, vmax, accel):
    """Rest-to-rest time on a straight translation at vmax with a slower zone [a, b] at cap:
    velocity bounds only (accel None), or trapezoids at ``accel`` between the speed levels."""
    (a, b), cap = zone[:2], zone[2]
    if accel is None:
        return a / vmax + (b - a) / cap + (length - b) / vmax
    ramp = lambda v0, v1: ((v1 - v0) / accel, (v1 * v1 - v0 * v0) / (2 * accel))  # noqa: E731
    (t_up, d_up), (t_down, d_down) = ramp(0.0, vmax), ramp(cap, vmax)
    return (t_up + (a - d_up - d_down) / vmax + t_down + (b - a) / cap + t_down
            + (length - b - d_down - d_up) / vmax + t_up)


@pytest.mark.parametrize("accel", [None, 0.01])
def test_a_speed_zone_in_the_loop_and_in_both_minimum_times(accel):
    """A 3 m line with a zone at 0.02 m/s over s = 1.0003..2.0007 (off the 1 mm grid): T*
    and T*_acc against their closed forms; in the loop v <= the cap in every period whose
    travel enters the zone, the poses move no faster in it, and T is within 1 % of the bound
    (with a base acceleration bound also the poses' dv/dt within 1.01 of it)."""
    zone = (1.0003, 2.0007, 0.02)
    robot = Robot(IMORO, 0.105, 0.05, 0.4, max_base_accel=accel, speed_zones=[zone])
    path = Path([Line((0.0, 0.0), (3.0, 0.0))])
    r = simulate(robot, path, ConstantHeading(0.3), Gains(), Pose2d(0.0, 0.0, 0.3), 0.01, 400)
    summary = r.summary()
    assert r.reached_end
    assert summary["lower_bound_time"] == pytest.approx(_zone_closed_form(3.0, zone, 0.05, None), rel=1e-9)
    bound = summary["lower_bound_time"]
    if accel is not None:
        assert summary["lower_bound_time_accel"] == pytest.approx(_zone_closed_form(3.0, zone, 0.05, accel),
                                                                  rel=1e-4)
        bound = summary["lower_bound_time_accel"]
    s, v = r.column("s"), r.column("v")
    touching = (s[1:] > zone[0] + 1e-12) & (s[:-1] <= zone[1])  # (a period may end on its start)
    assert v[:-1][touching].max() <= zone[2] * (1 + 1e-12)
    x, y = r.column("x"), r.column("y")
    speed = np.hypot(np.diff(x), np.diff(y)) / 0.01
    inside = (x[:-1] >= zone[0]) & (x[1:] <= zone[1])  # (the robot on the line: x is its arc length)
    assert speed[inside].max() <= zone[2] * (1 + 1e-6)
    assert r.traversal_time <= 1.01 * bound
    if accel is not None:
        assert np.abs(np.diff(speed)).max() / 0.01 <= 1.01 * accel


def test_pathplanner_constraint_zones_are_speed_zones(tmp_path):
    """The file's zone (waypoint-relative 0.25..0.75 of its one cubic) at its arc lengths,
    shifted by a line before the file's path; apply_constraints = false leaves it out."""
    from steerpath.pathplanner import load_pathplanner

    _pathplanner_file(tmp_path, {"maxVelocity": 2.5, "unlimited": False})
    data = json.loads((tmp_path / "a.path").read_text())
    data["constraintZones"] = [{"name": "slow", "minWaypointRelativePos": 0.25, "maxWaypointRelativePos": 0.75,
                                "constraints": {"maxVelocity": 0.8, "maxAcceleration": 1.0}},
                               {"name": "none", "minWaypointRelativePos": 0.5, "maxWaypointRelativePos": 0.5,
                                "constraints": {"maxVelocity": 0.5}}]
    (tmp_path / "a.path").write_text(json.dumps(data))
    pp = load_pathplanner(tmp_path / "a.path")
    cubic = pp.segments[0]
    assert [(z.start, z.end, z.max_velocity) for z in pp.zones] == [
        pytest.approx((cubic.arc_length_at(0.25), cubic.arc_length_at(0.75), 0.8))]
    text = " | ".join(pp.warnings)
    assert "constraintZones[1] is ignored: it covers no stretch" in text and "limit the speed only" in text
    s = parse_scenario(f'[robot]\nwheels = {IMORO}\nwheel_radius = 0.05\nmax_drive_speed = 4.0\nmax_steer_rate = 10.0\n'
                       '[[path]]\ntype = "line"\nfrom = [0.0, 1.0]\nto = [1.0, 1.0]\n'
                       '[[path]]\ntype = "pathplanner"\nfile = "a.path"\n[heading]\ntype = "constant"\nvalue = 0.0\n',
                       "x.toml", base_dir=tmp_path)
    assert s.robot.speed_zones == (pytest.approx((1.0 + cubic.arc_length_at(0.25), 1.0 + cubic.arc_length_at(0.75),
                                                  0.8)),)
    assert parse_scenario(s.to_toml(), "again.toml").robot == s.robot
    r = s.run()
    ss, v = r.column("s"), r.column("v")
    z0, z1, cap = s.robot.speed_zones[0]
    assert r.reached_end and v[:-1][(ss[1:] > z0 + 1e-12) & (ss[:-1] <= z1)].max() <= cap * (1 + 1e-12)
    assert _scenario(tmp_path, extra="apply_constraints = false").robot.speed_zones is None


def test_pathplanner_limits_beside_steering_angle_limits_and_odd_files(tmp_path):
    """A file's maxAcceleration beside robot.steer_angle_limits: both apply (the unwinding
    stops are planned, tests/test_angle_limits.py), the run keeps the wheels inside and the
    base acceleration bound; apply_constraints = false leaves the file's limits out. A string
    'unlimited' is refused; a maxAngularAcceleration of 0 is not, and applies no bound (a
    warning says so); a negative one is refused."""
    _pathplanner_file(tmp_path, {"maxVelocity": 2.5, "maxAcceleration": 1.5, "unlimited": False})
    s = _scenario(tmp_path, robot_extra="steer_angle_limits = [-3.2, 3.2]")
    assert s.robot.max_base_accel == 1.5 and s.robot.steer_angle_limits == ((-3.2, 3.2),) * s.robot.n_wheels
    r = s.run()
    phi = r.wheel_columns("phi")
    assert r.reached_end and -3.2 - 1e-9 <= phi.min() and phi.max() <= 3.2 + 1e-9
    assert r.summary()["max_base_accel_ratio"] <= 1.01
    s = _scenario(tmp_path, extra="apply_constraints = false", robot_extra="steer_angle_limits = [-3.2, 3.2]")
    assert s.robot.max_base_accel is None and s.robot.steer_angle_limits is not None
    _pathplanner_file(tmp_path, {"maxVelocity": 2.5, "unlimited": "false"})
    with pytest.raises(ScenarioError, match=r"globalConstraints\.unlimited: expected true or false"):
        _scenario(tmp_path)
    _pathplanner_file(tmp_path, {"maxVelocity": 2.5, "maxAngularAcceleration": 0.0, "unlimited": False})
    s = _scenario(tmp_path)
    assert s.robot.max_base_speed == 2.5 and s.robot.max_yaw_accel is None
    assert any("maxAngularAcceleration (0 deg/s^2) is not applied (0: no bound)" in w for w in s.warnings)
    _pathplanner_file(tmp_path, {"maxVelocity": 2.5, "maxAngularAcceleration": -5.0, "unlimited": False})
    with pytest.raises(ScenarioError, match=r"globalConstraints\.maxAngularAcceleration: expected a number >= 0"):
        _scenario(tmp_path)


@pytest.mark.parametrize("limit", ["max_base_accel", "max_drive_accel"])
def test_a_cusp_is_a_stop_under_acceleration_bounds(limit):
    """Out along a line and straight back, wheel reversal on: the wheels need not steer, but
    the velocity reverses, so under an acceleration bound the robot stops at the cusp. T*_acc
    is two rest-to-rest legs, 2 (L / v + v / a) = 2.0 s, and the loop takes it."""
    robot = Robot([[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]], 0.05, 1.0, 2.0, **{limit: 2.0})
    path = Path([Line((0.0, 0.0), (0.5, 0.0)), Line((0.5, 0.0), (0.0, 0.0))])
    r = simulate(robot, path, ConstantHeading(0.0), Gains(), Pose2d(0.0, 0.0, 0.0), 0.01, 20)
    summary = r.summary()
    assert summary["lower_bound_time_accel"] == pytest.approx(2 * (0.5 / 1.0 + 1.0 / 2.0), rel=1e-6)
    assert r.reached_end and r.traversal_time <= 1.01 * summary["lower_bound_time_accel"]
    speed = np.hypot(np.diff(r.column("x")), np.diff(r.column("y"))) / 0.01
    assert np.abs(np.diff(speed)).max() / 0.01 <= 2.0 * 1.01


def test_a_heading_breakpoint_is_a_stop_of_t_star_accel():
    """theta_d' jumps at s = 1 (a linear heading ending mid-line): the wheels must stop and
    re-steer there, so T*_acc is at least two rest-to-rest legs of 1 m, each a triangle at
    a = 0.5 m/s^2 (1 m/s is not reached): 2 x 2 sqrt(1 / a);
    the loop halts there too and ends within 1 % of T*_acc."""
    robot = Robot([[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]], 0.05, 1.0, 2.0, max_base_accel=0.5)
    path = Path([Line((0.0, 0.0), (2.0, 0.0))])
    r = simulate(robot, path, LinearHeading(0.0, 1.0, 1.0), Gains(), Pose2d(0.0, 0.0, 0.0), 0.01, 60)
    t_acc = r.summary()["lower_bound_time_accel"]
    legs = 2 * 2 * math.sqrt(1.0 / 0.5)
    assert legs < t_acc < legs + 1.0  # (plus the re-orientation)
    assert "reorient" in r.modes and r.reached_end and r.traversal_time <= 1.01 * t_acc


@pytest.mark.parametrize("dt", [0.02, 0.005])
def test_yaw_rate_cap_holds_over_each_period(dt):
    """A spline under a tangent heading: kb changes along every period, so the cap is kept on
    its mean over the period, not just at the start; the yaw rate measured from the poses
    stays within 1.001 of the cap (it reached 1.058 at dt = 0.02 when only the period's start
    was bounded)."""
    from steerpath import Spline

    robot = Robot([[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]], 0.05, 1.0, 6.0, max_yaw_rate=0.3)
    path = Path([Spline([(0, 0), (1, 0.5), (2, 0), (3, 0.5)])])
    r = simulate(robot, path, TangentHeading(path), Gains(), None, dt, 100)
    omega = np.abs(np.diff(np.unwrap(r.column("theta")))) / dt
    assert r.reached_end and omega.max() <= 0.3 * 1.001
    assert r.traversal_time <= 1.01 * r.summary()["lower_bound_time"] + 2 * dt


def test_the_baselines_take_the_chassis_limits():
    """WPILib-style desaturation drives at the chassis speed limit when it is below the wheels'
    (a trajectory generator's max velocity), and the trapezoid baseline is compared for a
    robot whose only acceleration bound is the chassis's, at that bound."""
    from steerpath.baselines import DesaturateFollower, TrapezoidFollower
    from steerpath.compare import methods_for

    robot = Robot(IMORO, 0.105, 0.05, 0.4, max_base_speed=0.03, max_base_accel=0.01)
    path = Path([Arc((0.0, 0.0), 0.0, 2.0, 1.0)])
    follower = DesaturateFollower(robot, path, ConstantHeading(0.0), Gains())
    r = simulate(robot, path, ConstantHeading(0.0), Gains(), Pose2d(0.0, 0.0, 0.0), 0.01, 300, controller=follower)
    assert r.column("v").max() <= 0.03 * (1 + 1e-12) and r.column("v").max() >= 0.03 * (1 - 1e-9)
    assert "trapezoid" in methods_for(robot) and "trapezoid" not in methods_for(Robot(IMORO, 0.105, 0.05, 0.4))
    assert TrapezoidFollower(robot, path, ConstantHeading(0.0)).max_accel == 0.01
