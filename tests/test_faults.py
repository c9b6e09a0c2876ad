"""Faults in the loop: invalid and jumping poses, pose noise, actuator lag, period jitter.
The commands must stay within the bounds, contain no NaN, and the robot must recover."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath import Bezier, Gains, Mode, Path, PathFollower, Pose2d, Robot, SmoothstepHeading, simulate
from steerpath.errors import InvalidParameter
from steerpath.faults import FaultInjector, Faults
from steerpath.geometry import wrap_angle

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
GAINS = Gains(2.0, 0.6, 2.0, 0.05)


def setup():
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    path = Path([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
    return robot, path, SmoothstepHeading(0.0, 2 * math.pi, path.length)


def run(faults, t_max=400.0, **tolerances):
    robot, path, heading = setup()
    return simulate(robot, path, heading, GAINS, faults=faults, t_max=t_max, **tolerances)


def assert_commands_within_bounds(res):
    r = res.robot
    cmd = np.hstack([res.wheel_columns("phi"), res.wheel_columns("speed"), res.wheel_columns("steer_rate"),
                     res.data[:, 5:7]])
    assert np.all(np.isfinite(cmd)), "NaN or inf in a command"
    assert np.max(np.abs(res.wheel_columns("speed"))) <= r.max_drive_speed * (1 + 1e-9)
    assert np.max(np.abs(res.wheel_columns("steer_rate"))) <= r.max_steer_rate * (1 + 1e-9)
    # the steering set-points are continuous: no jump beyond what the rate allows
    dt = np.diff(res.column("t"))[:, None]
    assert np.all(np.abs(np.diff(res.wheel_columns("phi"), axis=0)) <= r.max_steer_rate * dt * (1 + 1e-9) + 1e-12)


def test_invalid_poses_stop_and_recover():
    """A localisation drop-out: the controller holds (v = 0, wheels where they are), says so
    in its mode, and carries on when poses return."""
    res = run(Faults(invalid_poses=((20.0, 22.0),)))
    t = res.column("t")
    during = (t >= 20.0) & (t < 22.0)
    modes = np.array(res.modes)
    assert np.all(modes[during] == Mode.FAULT)
    assert np.all(res.column("v")[during] == 0) and np.all(res.wheel_columns("speed")[during] == 0)
    phi = res.wheel_columns("phi")[during]
    assert np.all(phi == phi[0])  # wheels held
    assert np.all(modes[t >= 22.0][:-1] == Mode.TRACK)
    assert res.reached_end
    assert_commands_within_bounds(res)
    # the drop-out costs its own length in time, no more than a few periods besides
    clean = run(Faults())
    assert res.traversal_time == pytest.approx(clean.traversal_time + 2.0, abs=0.05)


def test_infinite_pose_is_a_fault_too():
    robot, path, heading = setup()
    follower = PathFollower(robot, path, heading)
    follower.update(Pose2d(0, 0, 0), 0.01)
    for bad in (Pose2d(math.inf, 0, 0), Pose2d(0, 0, -math.inf), Pose2d(0, math.nan, 0)):
        cmd = follower.update(bad, 0.01)
        assert cmd.mode == Mode.FAULT and cmd.base_speed == 0.0
        assert all(map(math.isfinite, cmd.angles + cmd.speeds + cmd.steer_rates))
    assert follower.update(Pose2d(0, 0, 0), math.nan).mode == Mode.FAULT  # a bad period too
    assert follower.update(Pose2d(0, 0, 0), 0.01).mode == Mode.TRACK


@pytest.mark.parametrize("jump", [(0.5, 0.0, 0.0), (0.0, -0.5, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)])
def test_pose_jump_within_bounds_and_reconverges(jump):
    res = run(Faults(pose_jumps=((30.0, *jump),)))
    assert res.reached_end
    assert_commands_within_bounds(res)
    t = res.column("t")
    after = t >= 30.0
    err = np.hypot(res.column("xe"), res.column("ye")) + np.abs(res.column("theta_e"))
    e_jump = err[after][0]
    assert e_jump > 0.4  # the controller saw the jump
    assert err[-1] < e_jump / 50  # and re-converged


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_noise_and_lag_bounded_error(lag):
    """Gaussian pose noise (5 mm, 0.01 rad), with and without 50 ms actuator lag: the
    commands keep every bound, the tracking error stays bounded, the end is reached (the
    arrival tolerances at 4 sigma of the noise: the follower checks the measured pose)."""
    res = run(Faults(position_noise=0.005, heading_noise=0.01, actuator_lag=lag, seed=11),
              position_tolerance=0.02, heading_tolerance=0.04)
    assert res.reached_end
    assert_commands_within_bounds(res)
    late = res.column("s") > 0.2 * res.path.length
    assert np.max(np.abs(res.column("ye")[late])) < 0.05
    assert np.max(np.abs(res.column("theta_e")[late])) < 0.1
    assert res.summary()["final_position_error"] < 0.02
    clean = run(Faults())
    assert res.traversal_time < 1.3 * clean.traversal_time


def test_actuator_lag_alone():
    res = run(Faults(actuator_lag=0.05))
    assert res.reached_end
    assert_commands_within_bounds(res)
    s = res.summary()
    assert s["final_position_error"] < 2e-3
    assert s["measured_max_drive_ratio"] <= 1.01 and s["measured_max_steer_ratio"] <= 1.05


def test_period_jitter_bounds_hold():
    res = run(Faults(dt_min=0.005, dt_max=0.02, seed=5))
    assert res.reached_end
    dt = np.diff(res.column("t"))
    assert dt.min() >= 0.005 - 1e-12 and dt.max() <= 0.02 + 1e-12 and dt.std() > 0.002
    assert_commands_within_bounds(res)
    s = res.summary()
    assert s["measured_max_drive_ratio"] <= 1.01 and s["measured_max_steer_ratio"] <= 1.01
    assert s["final_position_error"] < 1e-3


def test_noise_is_repeatable_with_a_seed():
    a = run(Faults(position_noise=0.005, heading_noise=0.01, seed=3), t_max=5.0)
    b = run(Faults(position_noise=0.005, heading_noise=0.01, seed=3), t_max=5.0)
    c = run(Faults(position_noise=0.005, heading_noise=0.01, seed=4), t_max=5.0)
    assert np.array_equal(a.data, b.data) and not np.array_equal(a.data, c.data)


def test_injector_measures_with_the_stated_noise():
    inj = FaultInjector(Faults(position_noise=0.005, heading_noise=0.01, seed=1), 0.01)
    samples = np.array([inj.measure(Pose2d(1.0, 2.0, 0.5), 0.0) for _ in range(20000)])
    assert samples[:, 0].std() == pytest.approx(0.005, rel=0.03)
    assert samples[:, 2].std() == pytest.approx(0.01, rel=0.03)
    assert samples[:, 1].mean() == pytest.approx(2.0, abs=2e-4)


@pytest.mark.parametrize("kwargs, key", [
    ({"position_noise": -1.0}, "position_noise"), ({"heading_noise": math.nan}, "heading_noise"),
    ({"actuator_lag": "0.05"}, "actuator_lag"), ({"dt_min": 0.01}, "dt_max"),
    ({"dt_min": 0.02, "dt_max": 0.01}, "dt_max"), ({"dt_min": 0.0, "dt_max": 0.01}, "dt_min"),
    ({"pose_jumps": ((1.0, 0.0, 0.0),)}, "pose_jumps[0]"), ({"invalid_poses": ((2.0, 1.0),)}, "invalid_poses[0]"),
    ({"seed": 1.5}, "seed")])
def test_faults_validation(kwargs, key):
    with pytest.raises(InvalidParameter) as err:
        Faults(**kwargs)
    assert str(err.value).startswith(f"{key}: expected")


def test_heading_error_wrapped_after_a_large_jump():
    res = run(Faults(pose_jumps=((10.0, 0.0, 0.0, 3.0),)), t_max=20.0)
    th = res.column("theta_e")
    assert np.all(np.abs(th) <= math.pi)
    assert np.allclose(th, [wrap_angle(v) for v in th])


@pytest.mark.parametrize("case", ["approach", "spot turn start", "spot turn", "spot turn end"])
def test_a_dropped_pose_mid_manoeuvre_keeps_the_acceleration_bounds(case):
    """Invalid poses (a localisation drop-out) while a manoeuvre is under way, with
    acceleration bounds: the hold ramps the wheels down at the bounds, and the manoeuvre then
    goes on from what the hold commanded, not from where it left off (a re-orientation of an
    arrival approach restarted from rates of before the drop-out, a set-point 0.03 rad away:
    35x the steering-acceleration bound and 7.3x the rate bound; a spot turn from its old yaw
    rate: 39-100x the drive bound). Every command within every bound; the end reached."""
    import dataclasses
    from pathlib import Path as FilePath

    from steerpath.scenario import load_scenario

    examples = FilePath(__file__).resolve().parents[1] / "examples"
    if case == "approach":  # (the adversarial review's case: an arrival approach re-orienting)
        sc = load_scenario(examples / "corner.toml")
        robot = dataclasses.replace(sc.robot, max_drive_accel=0.05, max_steer_accel=0.5, wheel_reversal=False,
                                    steer_angle_limits=(0.0, 3 * math.pi))
        f0 = sc.path.frame(0.0)
        start, span = Pose2d(f0.x, f0.y + 0.4, sc.heading.evaluate(0.0, f0).theta + 1.2), (30.12, 30.62)
    else:  # tangent_corner's spot turn runs from 24.6 s to 37.1 s
        sc = load_scenario(examples / "tangent_corner.toml")
        robot = dataclasses.replace(sc.robot, max_drive_accel=0.05, max_steer_accel=0.5)
        start, span = sc.start, {"spot turn start": (26.0, 26.5), "spot turn": (30.0, 31.0),
                                 "spot turn end": (36.5, 36.9)}[case]
    res = simulate(robot, sc.path, sc.heading, sc.gains, start, sc.dt, 3 * sc.t_max,
                   faults=Faults(invalid_poses=(span,)))
    s = res.summary()
    assert res.reached_end
    for key in ("max_drive_accel_ratio", "max_steer_accel_ratio", "max_drive_ratio", "max_steer_ratio"):
        assert s[key] <= 1 + 1e-9, key
