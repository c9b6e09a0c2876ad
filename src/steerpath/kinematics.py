"""Wheel kinematics of a rigid body on independently steered wheels.

Inverse: body twist -> each wheel's steering angle and ground speed.
Forward: measured wheel angles and speeds -> body twist, by least squares
(exact when the wheel velocities are those of one rigid motion; the best fit
otherwise, e.g. for odometry with slip or noise).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .geometry import TWO_PI, Twist2d, WheelState

Wheels = Sequence[tuple[float, float]]


def wheel_velocities(wheels: Wheels, twist: Twist2d) -> list[tuple[float, float]]:
    """Body-frame ground velocity [m/s] of each steering axis: v + omega J l_i.

    ``wheels``: the steering-axis positions l_i = (x, y) [m] in the body frame; ``twist``:
    the body twist (vx, vy [m/s], omega [rad/s]) in the body frame.
    """
    return [(twist.vx - twist.omega * ly, twist.vy + twist.omega * lx) for lx, ly in wheels]


def inverse_kinematics(wheels: Wheels, twist: Twist2d,
                       previous: Sequence[float] | None = None,
                       reversal: bool = True) -> tuple[WheelState, ...]:
    """Wheel states that realise ``twist`` (body frame) for steering axes at ``wheels``
    ((x, y) [m], body frame).

    Speeds are >= 0 unless ``reversal`` is on and ``previous`` angles are given:
    then each wheel takes whichever of phi, phi + pi is nearer its previous angle,
    with the sign of its speed to match. A wheel with zero speed keeps its previous
    angle (0 without one).
    """
    out = []
    for i, (ux, uy) in enumerate(wheel_velocities(wheels, twist)):
        speed = math.hypot(ux, uy)
        prev = None if previous is None else previous[i]
        if speed == 0.0:
            out.append(WheelState(0.0 if prev is None else prev, 0.0))
            continue
        angle = math.atan2(uy, ux)
        if prev is not None:
            angle, sign = nearest_wheel_direction(angle, prev, reversal)
            speed *= sign
        out.append(WheelState(angle, speed))
    return tuple(out)


def nearest_wheel_direction(angle: float, previous: float, reversal: bool) -> tuple[float, float]:
    """The steering angle equivalent to ``angle`` [rad] nearest ``previous``, and the drive
    sign: modulo 2 pi (sign +1), or with ``reversal`` modulo pi (sign -1 for the half turn)."""
    a = previous + ((angle - previous + math.pi) % TWO_PI - math.pi)
    if reversal:
        if a - previous > _HALF_PI:
            return a - math.pi, -1.0
        if a - previous < -_HALF_PI:
            return a + math.pi, -1.0
    return a, 1.0


_HALF_PI = 0.5 * math.pi


def spot_turn_setup(wheels: Sequence[tuple[float, float]], turn: float, current: Sequence[float]) -> list[float]:
    """The wheel angles [rad] of a spot turn about Q by ``turn`` [rad] (sign only): each wheel
    at ``wheels`` (l_i [m], body frame) along sign(turn) J l_i; a wheel at Q keeps its angle
    from ``current``."""
    sign = 1.0 if turn > 0 else -1.0
    return [math.atan2(sign * lx, -sign * ly) if lx or ly else c for (lx, ly), c in zip(wheels, current)]


class ForwardKinematics:
    """Least-squares body twist from wheel states, for a fixed wheel layout ``wheels``
    (steering-axis positions l_i = (x, y) [m] in the body frame; at least 2 distinct).

    Solves min over (vx, vy, omega) of sum_i |v + omega J l_i - u_i|^2 with
    u_i = speed_i (cos angle_i, sin angle_i). The pseudo-inverse is precomputed.
    """

    def __init__(self, wheels: Wheels):
        a = np.zeros((2 * len(wheels), 3))
        for i, (lx, ly) in enumerate(wheels):
            a[2 * i] = (1.0, 0.0, -ly)
            a[2 * i + 1] = (0.0, 1.0, lx)
        if np.linalg.matrix_rank(a) < 3:
            raise ValueError("wheels: expected at least 2 distinct wheel positions")
        pinv = np.linalg.pinv(a)
        self.rows = tuple(tuple(float(v) for v in row) for row in pinv)
        """The pseudo-inverse, 3 rows (vx, vy, omega) of 2n floats: (vx, vy, omega) =
        rows . (u_1x, u_1y, ..., u_nx, u_ny)."""

    def twist_from_velocities(self, velocities: Sequence[tuple[float, float]]) -> Twist2d:
        """Body twist from body-frame wheel ground velocities [(ux, uy), ...]."""
        r0, r1, r2 = self.rows
        vx = vy = om = 0.0
        for i, (ux, uy) in enumerate(velocities):
            j = 2 * i
            vx += r0[j] * ux + r0[j + 1] * uy
            vy += r1[j] * ux + r1[j + 1] * uy
            om += r2[j] * ux + r2[j + 1] * uy
        return Twist2d(vx, vy, om)

    def twist(self, states: Sequence[WheelState]) -> Twist2d:
        """Body twist from wheel states (angle [rad], signed speed [m/s])."""
        return self.twist_from_velocities(
            [(st.speed * math.cos(st.angle), st.speed * math.sin(st.angle)) for st in states])
