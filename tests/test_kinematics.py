"""Wheel kinematics and pose integration against independent computations.

Body frame: x forward, y left; twists (vx, vy [m/s], omega [rad/s]); wheel states
(angle [rad] in the body frame, signed ground speed [m/s]).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath import ForwardKinematics, Pose2d, Twist2d, WheelState, inverse_kinematics
from steerpath.kinematics import wheel_velocities


def random_robot(rng, n: int) -> list[tuple[float, float]]:
    """n distinct wheel positions within 0.8 m of Q, at least 5 cm apart."""
    while True:
        pts = rng.uniform(-0.8, 0.8, size=(n, 2))
        gaps = np.linalg.norm(pts[:, None] - pts[None, :], axis=-1) + np.eye(n)
        if gaps.min() > 0.05:
            return [tuple(map(float, p)) for p in pts]


def random_twist(rng) -> Twist2d:
    return Twist2d(*rng.uniform(-0.5, 0.5, 2), float(rng.uniform(-2.0, 2.0)))


def contact_velocity(l, twist):
    """Rigid-body velocity of the body point l: v + omega x l (2-D)."""
    return np.array([twist.vx - twist.omega * l[1], twist.vy + twist.omega * l[0]])


@pytest.mark.parametrize("n", range(2, 9))
def test_forward_inverts_inverse(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(25):
        wheels = random_robot(rng, n)
        fk = ForwardKinematics(wheels)
        tw = random_twist(rng)
        states = inverse_kinematics(wheels, tw)
        for l, st in zip(wheels, states):
            u = contact_velocity(l, tw)
            assert st.speed == pytest.approx(np.hypot(*u), abs=1e-15)
            assert st.speed >= 0.0
            if st.speed > 1e-12:
                assert math.atan2(u[1], u[0]) == pytest.approx(st.angle, abs=1e-12)
        back = fk.twist(states)
        np.testing.assert_allclose(back, tw, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [2, 3, 4, 6, 8])
def test_forward_is_least_squares(n):
    """Inconsistent wheel velocities: the twist minimising the velocity residual."""
    rng = np.random.default_rng(7 * n)
    for _ in range(20):
        wheels = random_robot(rng, n)
        fk = ForwardKinematics(wheels)
        states = [WheelState(float(rng.uniform(-np.pi, np.pi)), float(rng.uniform(-0.4, 0.4)))
                  for _ in range(n)]
        # independent least squares: rows v + omega J l_i = u_i
        a = np.vstack([[[1.0, 0.0, -ly], [0.0, 1.0, lx]] for lx, ly in wheels])
        b = np.concatenate([[s.speed * math.cos(s.angle), s.speed * math.sin(s.angle)] for s in states])
        x, *_ = np.linalg.lstsq(a, b, rcond=None)
        got = np.array(fk.twist(states))
        np.testing.assert_allclose(got, x, rtol=0, atol=1e-12)
        # optimality: the residual is orthogonal to the columns, and perturbations cost more
        res = a @ got - b
        np.testing.assert_allclose(a.T @ res, 0.0, atol=1e-12)
        for d in np.eye(3) * 1e-4:
            assert np.sum((a @ (got + d) - b) ** 2) > np.sum(res**2)


def test_forward_needs_two_distinct_wheels():
    with pytest.raises(ValueError):
        ForwardKinematics([(0.3, 0.1), (0.3, 0.1)])


def test_wheel_velocities_rigid_body():
    wheels = [(0.3, 0.2), (-0.1, 0.5)]
    tw = Twist2d(0.1, -0.2, 0.7)
    for (lx, ly), u in zip(wheels, wheel_velocities(wheels, tw)):
        # the relative velocity of two body points is omega J (l_a - l_b)
        np.testing.assert_allclose(u, contact_velocity((lx, ly), tw), atol=1e-16)
    u0, u1 = (np.array(u) for u in wheel_velocities(wheels, tw))
    d = np.subtract(wheels[0], wheels[1])
    np.testing.assert_allclose(u0 - u1, 0.7 * np.array([-d[1], d[0]]), atol=1e-15)


def test_reversal_choice():
    """With previous angles and reversal the new angle is within pi/2 of the previous
    one, the speed sign flips on a half turn, and the velocity vector is unchanged."""
    rng = np.random.default_rng(3)
    flips = 0
    for _ in range(200):
        n = int(rng.integers(2, 7))
        wheels = random_robot(rng, n)
        tw = random_twist(rng)
        prev = list(rng.uniform(-10.0, 10.0, n))
        plain = inverse_kinematics(wheels, tw)
        rev = inverse_kinematics(wheels, tw, previous=prev, reversal=True)
        norev = inverse_kinematics(wheels, tw, previous=prev, reversal=False)
        for l, p, a, r, q in zip(wheels, prev, plain, rev, norev):
            u = contact_velocity(l, tw)
            assert abs(r.angle - p) <= 0.5 * math.pi + 1e-12
            assert abs(q.angle - p) <= math.pi + 1e-12
            assert q.speed >= 0.0
            np.testing.assert_allclose(r.speed * np.array([math.cos(r.angle), math.sin(r.angle)]), u, atol=1e-14)
            np.testing.assert_allclose(q.speed * np.array([math.cos(q.angle), math.sin(q.angle)]), u, atol=1e-14)
            assert abs(r.speed) == pytest.approx(a.speed, abs=1e-15)
            # the angles are equivalent to the plain ones modulo pi (2 pi without reversal)
            assert math.remainder(q.angle - a.angle, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
            k = math.remainder(r.angle - a.angle, 2 * math.pi)
            if r.speed < 0.0:
                flips += 1
                assert abs(abs(k) - math.pi) < 1e-12
                assert abs(q.angle - p) > 0.5 * math.pi - 1e-12  # the half turn was the longer way
            else:
                assert abs(k) < 1e-12
    assert flips > 100  # both branches exercised


def test_zero_speed_wheel_keeps_previous_angle():
    wheels = [(0.5, 0.0), (-0.5, 0.0)]
    tw = Twist2d(0.0, 0.3, 0.6)  # the ICR is on wheel 2's axis: (0.3 + 0.6 * -0.5) = 0
    states = inverse_kinematics(wheels, tw, previous=[0.1, 2.5])
    assert states[1] == WheelState(2.5, 0.0)
    assert inverse_kinematics(wheels, tw)[1] == WheelState(0.0, 0.0)


def rk4_pose(pose: Pose2d, twist: Twist2d, dt: float, steps: int) -> np.ndarray:
    """Fine RK4 integration of x_dot = R(theta) (vx, vy), theta_dot = omega."""
    def f(z):
        c, s = math.cos(z[2]), math.sin(z[2])
        return np.array([c * twist.vx - s * twist.vy, s * twist.vx + c * twist.vy, twist.omega])
    z = np.array(pose, dtype=float)
    h = dt / steps
    for _ in range(steps):
        k1 = f(z)
        k2 = f(z + 0.5 * h * k1)
        k3 = f(z + 0.5 * h * k2)
        k4 = f(z + h * k3)
        z = z + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return z


@pytest.mark.parametrize("twist,dt", [
    (Twist2d(0.3, -0.1, 0.8), 1.7),
    (Twist2d(-0.2, 0.4, -2.5), 3.0),
    (Twist2d(0.5, 0.2, 0.0), 2.0),
    (Twist2d(0.5, 0.2, 1e-10), 2.0),
    (Twist2d(0.0, 0.0, 1.3), 0.9),
])
def test_pose_exp_matches_integration(twist, dt):
    start = Pose2d(0.4, -1.1, 2.2)
    got = start.exp(twist, dt)
    ref = rk4_pose(start, twist, dt, 2000)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    assert isinstance(got, Pose2d)


def test_pose_exp_composes():
    """A constant twist over dt1 + dt2 is the same as dt1 then dt2."""
    p = Pose2d(1.0, 2.0, -0.3)
    tw = Twist2d(0.2, 0.1, 0.9)
    np.testing.assert_allclose(p.exp(tw, 0.7).exp(tw, 1.1), p.exp(tw, 1.8), atol=1e-14)
