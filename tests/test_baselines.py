"""Baselines: WPILib-style desaturation, greedy steering slew limit, cautious constant
speed; and agreement of steerpath's own swerve kinematics with robotpy-wpimath."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath import (Bezier, LinearHeading, Line, Path, Robot, SmoothstepHeading, Twist2d,
                       WheelState, simulate)
from steerpath.baselines import (DesaturateFollower, SlewLimitedFollower, _OwnSwerve, constant_speed,
                                 desaturate_wheel_speeds, optimize_state)
from steerpath.lower_bound import lower_bound

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]


def test_desaturate_scales_all_wheels_together_and_copies():
    states = (WheelState(0.1, 0.08), WheelState(1.0, -0.02), WheelState(-2.0, 0.04))
    out = desaturate_wheel_speeds(states, 0.05)
    assert states[0].speed == 0.08  # input untouched
    assert max(abs(s.speed) for s in out) == pytest.approx(0.05)
    assert [s.speed / o.speed for s, o in zip(out, states)] == pytest.approx([0.625] * 3)
    assert [s.angle for s in out] == [s.angle for s in states]
    assert desaturate_wheel_speeds(states, 1.0) == states


def test_optimize_reverses_beyond_a_quarter_turn():
    st = optimize_state(WheelState(3.0, 0.2), 0.0)
    assert st.angle == pytest.approx(3.0 - math.pi) and st.speed == -0.2
    st = optimize_state(WheelState(1.0, 0.2), 0.0)
    assert st == WheelState(1.0, 0.2)
    st = optimize_state(WheelState(-3.0, 0.2), 6.0)  # continuous angles: stays near 6.0
    assert abs(st.angle - 6.0) <= math.pi / 2 and st.speed == -0.2
    assert (math.cos(st.angle) * st.speed, math.sin(st.angle) * st.speed) == pytest.approx(
        (math.cos(-3.0) * 0.2, math.sin(-3.0) * 0.2))


def test_own_kinematics_agree_with_wpimath():
    """On random twists and current angles, steerpath's inverse kinematics, desaturation and
    optimisation give WPILib's module states to 1e-12."""
    pytest.importorskip("wpimath")
    from steerpath.baselines import _WpilibSwerve

    rng = np.random.default_rng(7)
    for _ in range(200):
        wheels = [tuple(map(float, p)) for p in rng.uniform(-0.5, 0.5, (4, 2))]
        own, wpi = _OwnSwerve(wheels), _WpilibSwerve(wheels)
        twist = Twist2d(*map(float, rng.normal(0, 0.1, 3)))
        current = [float(a) for a in rng.uniform(-7, 7, 4)]
        vmax = float(rng.uniform(0.02, 0.2))
        for cur in (None, current):
            a = own.module_states(twist, vmax, cur)
            b = wpi.module_states(twist, vmax, cur)
            for sa, sb in zip(a, b):
                assert sa.speed == pytest.approx(sb.speed, abs=1e-12)
                # compare directions of the velocity vectors (angles may differ by 2 pi)
                assert math.remainder(sa.angle - sb.angle, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def _straight_spin():
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    path = Path([Line((0, 0), (1.2, 0))])
    return robot, path, LinearHeading(0.0, math.pi, path.length)


def test_constant_speed_is_the_slowest_bound():
    robot, path, heading = _straight_spin()
    ctl = constant_speed(robot, path, heading)
    res = simulate(robot, path, heading, controller=ctl)
    lb = lower_bound(robot, path, heading, ds=1e-3)
    v = res.column("v")[:-2]
    assert np.allclose(v, lb.min_speed, rtol=1e-12)
    assert res.reached_end
    assert np.max(np.abs(res.wheel_columns("steer_rate"))) <= robot.max_steer_rate * (1 + 1e-3)
    assert res.traversal_time > 3 * lb.time  # what the bounded-velocity solution saves here


def test_desaturate_breaks_the_steering_bound_and_deviates():
    """Steering ignored: the set-points demand more than the steering actuators give, the
    plant lags, the wheels slip, and the robot leaves the path further than steerpath."""
    robot, path, heading = _straight_spin()
    ours = simulate(robot, path, heading)
    res = simulate(robot, path, heading, controller=DesaturateFollower(robot, path, heading))
    assert res.reached_end
    assert np.max(np.abs(res.wheel_columns("speed"))) <= robot.max_drive_speed * (1 + 1e-12)
    slew = np.max(np.abs(np.diff(res.wheel_columns("phi"), axis=0))) / res.dt
    assert slew > 2 * robot.max_steer_rate
    assert res.summary()["measured_max_steer_ratio"] > 2
    assert np.max(np.abs(res.column("ye"))) > 100 * np.max(np.abs(ours.column("ye")))


def test_slew_limit_keeps_set_points_within_the_rate():
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    path = Path([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
    heading = SmoothstepHeading(0.0, 2 * math.pi, path.length)
    res = simulate(robot, path, heading, controller=SlewLimitedFollower(robot, path, heading))
    assert res.reached_end
    slew = np.max(np.abs(np.diff(res.wheel_columns("phi"), axis=0))) / res.dt
    assert slew <= robot.max_steer_rate * (1 + 1e-9)
    # the speeds are kept: the drive bound is met, the steering one is not met by the motion
    assert np.max(np.abs(res.wheel_columns("speed"))) == pytest.approx(robot.max_drive_speed)
    assert res.summary()["measured_max_steer_ratio"] > 1.5
