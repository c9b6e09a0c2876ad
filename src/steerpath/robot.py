"""Robot description: wheel layout and actuator bounds."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from .constraints import robot_constraints
from .errors import InvalidParameter, check_array, check_bool, check_number, check_numbers, check_points, describe


#: the optional limits of a Robot, each None or a number > 0, in order of the fields
OPTIONAL_LIMITS = ("max_drive_accel", "max_steer_accel", "max_base_speed", "max_yaw_rate", "max_base_accel",
                   "max_yaw_accel")


@dataclass(frozen=True)
class Robot:
    """A rigid body on n >= 2 independently steered wheels.

    wheels: body-frame position (x forward, y left) [m] of each wheel's steering
        axis, relative to the reference point Q that the path is defined for.
    wheel_radius: [m] > 0, used only to report drive-motor speeds in rad/s.
    max_drive_speed: [m/s] > 0, bound on each wheel's ground speed |v_i|.
    max_steer_rate: [rad/s] > 0, bound on each wheel's steering rate |phi_dot_i|.
    wheel_reversal: when True a wheel may drive backwards (angle + pi) instead of
        steering half a turn; False is the paper's v_i >= 0 behaviour.
    max_drive_accel: [m/s^2] > 0, bound on each wheel's |d v_i / dt|; None: unbounded.
    max_steer_accel: [rad/s^2] > 0, bound on each wheel's |d phi_dot_i / dt|; None: unbounded.
    max_base_speed, max_yaw_rate, max_base_accel, max_yaw_accel: chassis limits, each > 0 or
        None (none): the speed v of Q [m/s], the body's yaw rate |omega| [rad/s], |dv/dt| of
        Q [m/s^2], |d omega / dt| [rad/s^2] (e.g. a PathPlanner file's global constraints).
    speed_zones: ((start, end, max_speed), ...): v <= max_speed [m/s] while the virtual
        target is on [start, end] (arc length of the path [m], start < end; e.g. a
        PathPlanner file's constraint zones); None: none.
    steer_angle_limits: [rad] each wheel's steering angle stays in [min, max] (body frame,
        unwrapped): one (min, max) for every wheel, or one per wheel; None: unlimited. The
        range must hold every direction: max - min >= pi with wheel reversal, 2 pi without.
        Not yet with acceleration bounds.
    footprint: the chassis outline, a polygon of >= 3 body-frame points [m] in order
        (drawing only); None: the convex hull of the wheels (:meth:`outline`).

    :attr:`constraints` holds these limits as constraint objects (:mod:`steerpath.constraints`),
    the one form every consumer reads.
    """

    wheels: tuple[tuple[float, float], ...]
    wheel_radius: float
    max_drive_speed: float
    max_steer_rate: float
    wheel_reversal: bool = True
    max_drive_accel: float | None = None
    max_steer_accel: float | None = None
    steer_angle_limits: tuple[tuple[float, float], ...] | None = None
    footprint: tuple[tuple[float, float], ...] | None = None
    max_base_speed: float | None = None
    max_yaw_rate: float | None = None
    max_base_accel: float | None = None
    speed_zones: tuple[tuple[float, float, float], ...] | None = None
    max_yaw_accel: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "wheels", _wheels(self.wheels))
        if self.footprint is not None:
            points = check_points(self.footprint, "footprint")
            if len(points) < 3:
                raise InvalidParameter("footprint", "at least 3 points (a polygon)", f"{len(points)} points")
            object.__setattr__(self, "footprint", tuple(tuple(p) for p in points))
        for name in ("wheel_radius", "max_drive_speed", "max_steer_rate"):
            object.__setattr__(self, name, check_number(getattr(self, name), name, "> 0"))
        object.__setattr__(self, "wheel_reversal", check_bool(self.wheel_reversal, "wheel_reversal"))
        for name in OPTIONAL_LIMITS:
            if getattr(self, name) is not None:
                object.__setattr__(self, name, check_number(getattr(self, name), name, "> 0"))
        if self.speed_zones is not None:
            object.__setattr__(self, "speed_zones", _speed_zones(self.speed_zones))
        if self.steer_angle_limits is not None:
            object.__setattr__(self, "steer_angle_limits", _angle_limits(
                self.steer_angle_limits, len(self.wheels), self.wheel_reversal, self.has_acceleration_bounds))

    @property
    def constraints(self) -> tuple:
        """The robot's limits as constraint objects: DriveSpeed(max_drive_speed),
        SteerRate(max_steer_rate), and DriveAccel, SteerAccel, BaseSpeed, YawRate, BaseAccel
        and YawAccel for the optional limits given."""
        return robot_constraints(self)

    @property
    def has_acceleration_bounds(self) -> bool:
        """True when the robot bounds a wheel's drive or steering acceleration, or the
        chassis's."""
        return any(c.order == 2 for c in self.constraints)

    @property
    def n_wheels(self) -> int:
        """The number of steered wheels."""
        return len(self.wheels)

    @property
    def max_wheel_distance(self) -> float:
        """Largest |l_i| [m]: the spot-turn rate is max_drive_speed over this."""
        return max(math.hypot(x, y) for x, y in self.wheels)

    def outline(self) -> list[tuple[float, float]]:
        """The chassis outline for drawing, body frame [m]: the footprint when given, else
        the convex hull of the wheel positions (counter-clockwise)."""
        if self.footprint is not None:
            return list(self.footprint)
        pts = sorted(set(self.wheels))
        if len(pts) < 3:
            return list(pts)

        def cross(o, a, b):
            return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

        lower: list = []
        upper: list = []
        for p in pts:
            while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
                lower.pop()
            lower.append(p)
        for p in reversed(pts):
            while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
                upper.pop()
            upper.append(p)
        return lower[:-1] + upper[:-1]


def _speed_zones(value) -> tuple[tuple[float, float, float], ...]:
    items = check_array(value, "speed_zones", "an array of [start, end, max_speed]")
    out = []
    for i, item in enumerate(items):
        start, end, limit = check_numbers(item, f"speed_zones[{i}]", 3, "[start, end, max_speed] (three numbers)")
        if not end > start:
            raise InvalidParameter(f"speed_zones[{i}]", "an end > its start (arc lengths [m])", describe(list(item)))
        out.append((start, end, check_number(limit, f"speed_zones[{i}] max_speed", "> 0")))
    return tuple(out)


#: with acceleration bounds, how much wider [rad] than a flip (pi with wheel reversal, else
#: 2 pi) the steering-angle limits must be: the room to stop before a limit and flip there
#: (steerpath.branches.UNWIND_MARGIN, half of it, on either side)
ACCEL_LIMIT_ROOM = 0.04


def _angle_limits(value, n: int, reversal: bool, braking: bool) -> tuple[tuple[float, float], ...]:
    """``steer_angle_limits`` as one (min, max) per wheel, checked: each at least a flip
    wide (every direction has an angle inside), ACCEL_LIMIT_ROOM more with acceleration
    bounds (``braking``)."""
    key = "steer_angle_limits"
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or not len(value):
        raise InvalidParameter(key, "[min, max] or one [min, max] per wheel [rad]", value)
    pairs = [value] * n if not isinstance(value[0], Sequence) else list(value)
    if len(pairs) != n:
        raise InvalidParameter(key, f"one [min, max] for every wheel or {n} of them", f"{len(pairs)} pairs")
    flip = 'pi' if reversal else '2 pi'
    width = (math.pi if reversal else 2.0 * math.pi) + (ACCEL_LIMIT_ROOM if braking else 0.0)
    out = []
    for i, pair in enumerate(pairs):
        lo, hi = check_numbers(pair, f"{key}[{i}]" if value is not pairs[0] else key, 2, "[min, max] [rad]")
        if hi - lo < width:
            raise InvalidParameter(key, f"max - min >= {flip} + {ACCEL_LIMIT_ROOM} with acceleration bounds (room "
                                   f"to stop before a limit and flip there; wheel {i + 1})" if braking else
                                   f"max - min >= {flip} (every direction must have an angle inside"
                                   f"{' with wheel reversal' if reversal else ''})", [lo, hi])
        out.append((lo, hi))
    return tuple(out)


def _wheels(value: Sequence[Sequence[float]]) -> tuple[tuple[float, float], ...]:
    """At least 2 distinct wheel positions [m], as a tuple of (x, y) float pairs."""
    out = check_points(value, "wheels")
    if len(out) < 2:
        raise InvalidParameter("wheels", "at least 2 wheels", f"{len(out)} wheel{'' if len(out) == 1 else 's'}")
    for i in range(len(out)):
        for j in range(i):
            if math.hypot(out[i][0] - out[j][0], out[i][1] - out[j][1]) < 1e-9:
                raise InvalidParameter(f"wheels[{i}]", f"a position distinct from wheels[{j}]",
                                       describe(list(out[i])))
    return tuple(out)
