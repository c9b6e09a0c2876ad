"""Planar geometry value types and angle helpers.

Frames follow REP-103: x forward, y left, angles counter-clockwise, SI units
(metres, radians, seconds). All value types are immutable; operations return
new objects.
"""

from __future__ import annotations

import math
from typing import NamedTuple

TWO_PI = 2.0 * math.pi

#: tuple.__new__(Cls, values) builds a NamedTuple without its Python-level __new__ (about
#: twice as fast); used where a value is built every control period
_new = tuple.__new__


def wrap_angle(angle: float) -> float:
    """Wrap an angle [rad] to [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


def wrap_half_turn(angle: float) -> float:
    """Wrap an angle [rad] to [-pi/2, pi/2): the difference of two wheel
    directions when a wheel may reverse (a direction and its opposite are one
    steering angle)."""
    return (angle + 0.5 * math.pi) % math.pi - 0.5 * math.pi


def nearest_equivalent(angle: float, reference: float, period: float = TWO_PI) -> float:
    """The angle congruent to ``angle`` modulo ``period`` that is nearest ``reference``."""
    return reference + ((angle - reference + 0.5 * period) % period - 0.5 * period)


class Pose2d(NamedTuple):
    """Pose of the body reference point Q in the world frame.

    x, y [m]; theta [rad], the body heading, counter-clockwise from world x.
    """

    x: float
    y: float
    theta: float

    def is_finite(self) -> bool:
        """True when every component is a finite number."""
        return math.isfinite(self.x) and math.isfinite(self.y) and math.isfinite(self.theta)

    def exp(self, twist: Twist2d, dt: float) -> Pose2d:
        """The pose reached after holding a body-frame ``twist`` for ``dt`` seconds
        (exact integration of a constant twist: a circular arc)."""
        dtheta = twist.omega * dt
        dx, dy = twist.vx * dt, twist.vy * dt
        if abs(dtheta) < 1e-9:
            # second-order series of sin(a)/a and (1 - cos a)/a
            s = 1.0 - dtheta * dtheta / 6.0
            c = 0.5 * dtheta
        else:
            s = math.sin(dtheta) / dtheta
            c = (1.0 - math.cos(dtheta)) / dtheta
        bx = s * dx - c * dy
        by = c * dx + s * dy
        ct, st = math.cos(self.theta), math.sin(self.theta)
        return Pose2d(self.x + ct * bx - st * by, self.y + st * bx + ct * by, self.theta + dtheta)


class Twist2d(NamedTuple):
    """Body-frame twist: vx, vy [m/s] velocity of Q in body axes; omega [rad/s] yaw rate."""

    vx: float
    vy: float
    omega: float


class WheelState(NamedTuple):
    """One wheel: steering ``angle`` [rad] in the body frame and signed ground
    ``speed`` [m/s] along that angle (negative when the wheel drives backwards)."""

    angle: float
    speed: float
