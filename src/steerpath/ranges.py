"""The ranges of the values a scenario may hold (docs/scenario.md, "Accepted ranges").

Outside them a scenario would not run: a value overflows (a wheel at 1e200 m, a heading
span of 1e308 rad), underflows or stalls the loop (a control period of 5e-324 s, a
``t_max`` of 1e308 s), or costs far more than it is worth (a Bezier of degree 1000, whose
arc-length table takes minutes to converge in floating point; a path of 20,000 curves). The scenario loader refuses such a
value before any object is built, naming the range:
``sim.dt: expected a finite number in [1e-06, 10] (s), found 5e-324``.

A :class:`Range` refuses only finite numbers that satisfy its ``rule`` (e.g. ``> 0``) and
lie outside [lo, hi]: values of the wrong type, NaN, inf and values that break the rule are
left to the constructors, whose messages name that rule. Units: SI (m, rad, s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from .errors import RULES, InvalidParameter, _to_float, describe, is_number


@dataclass(frozen=True)
class Range:
    """Finite numbers in [lo, hi] (``unit``: their unit, for the message); ``rule``: the
    constructor's own rule (a key of :data:`steerpath.errors.RULES`), left to it."""

    lo: float
    hi: float
    unit: str = ""
    rule: str = ""

    @property
    def bounds(self) -> str:
        """``"[lo, hi] (unit)"``."""
        return f"[{self.lo:g}, {self.hi:g}]" + (f" ({self.unit})" if self.unit else "")

    @property
    def text(self) -> str:
        """The rule as an error message states it."""
        rule = f" {self.rule}" if self.rule not in ("", ">= 0", "> 0") else ""
        return f"a finite number{rule} in {self.bounds}"

    def refuses(self, value: object) -> bool:
        """True when ``value`` is a finite number that passes ``rule`` but lies outside [lo, hi]."""
        if not is_number(value):
            return False
        v = _to_float(value)
        return math.isfinite(v) and RULES[self.rule](v) and not self.lo <= v <= self.hi

    def check(self, value: object, key: str) -> None:
        """Raise :class:`~steerpath.errors.InvalidParameter` naming ``key`` where
        :meth:`refuses` ``value``."""
        if self.refuses(value):
            raise InvalidParameter(key, self.text, describe(value))


def check_items(value: object, key: str, ranges: Sequence[Range], expected: str) -> None:
    """Refuse the array ``value`` (e.g. a point [x, y]) when it has one item per range of
    ``ranges`` and an item that its range :meth:`~Range.refuses`: InvalidParameter naming
    ``key``, with ``expected`` wording the rule. Anything else (not an array, another
    length) is left to the constructors."""
    if isinstance(value, (list, tuple)) and len(value) == len(ranges):
        if any(r.refuses(v) for r, v in zip(ranges, value)):
            raise InvalidParameter(key, expected, describe(value))


#: path coordinates (segment ends, control points, arc starts), the start position and
#: pose-jump displacements [m]: at 1e6 m a float still resolves 1.2e-10 m
COORDINATE = Range(-1e6, 1e6, "m")
#: absolute angles and heading values [rad] (heading from/to/value/offset, start theta,
#: arc direction, pose-jump dtheta): at 1e6 rad a float still resolves 1.2e-10 rad
ANGLE = Range(-1e6, 1e6, "rad")
#: body-frame wheel coordinates [m]
WHEEL_COORDINATE = Range(-1e3, 1e3, "m")
WHEEL_RADIUS = Range(1e-6, 1e3, "m", "> 0")
DRIVE_SPEED = Range(1e-6, 1e3, "m/s", "> 0")
STEER_RATE = Range(1e-6, 1e3, "rad/s", "> 0")
DRIVE_ACCEL = Range(1e-6, 1e6, "m/s^2", "> 0")
STEER_ACCEL = Range(1e-6, 1e6, "rad/s^2", "> 0")
ARC_RADIUS = Range(1e-6, 1e6, "m", "> 0")
#: an arc's signed turning angle [rad] (1,591 turns at most)
ARC_ANGLE = Range(-1e4, 1e4, "rad", "!= 0")
#: the same angles given in degrees (a key ending in ``_deg``): inside ANGLE and ARC_ANGLE
#: once converted
ANGLE_DEG = Range(-5e7, 5e7, "deg")
ARC_ANGLE_DEG = Range(-5e5, 5e5, "deg", "!= 0")
#: a PathPlanner path's field_size (length and width) [m]
FIELD_SIZE = Range(1e-6, 1e6, "m", "> 0")
#: degrees of a range in radians, for the keys given in degrees
DEGREES = {ANGLE: ANGLE_DEG, ARC_ANGLE: ARC_ANGLE_DEG}
#: the per-metre gains k1, k3 [1/m]
GAIN = Range(1e-6, 1e6, "1/m", "> 0")
#: the cross-track boundary layer epsilon [m]
BOUNDARY_LAYER = Range(1e-9, 1e6, "m", "> 0")
#: control periods: sim.dt, faults.dt_min, faults.dt_max [s]
PERIOD = Range(1e-6, 10.0, "s", "> 0")
T_MAX = Range(1e-6, 1e7, "s", "> 0")
#: the arrival tolerances at the path end: sim.position_tolerance [m], sim.heading_tolerance [rad]
POSITION_TOLERANCE = Range(1e-9, 1e3, "m", "> 0")
HEADING_TOLERANCE = Range(1e-9, 3.2, "rad", "> 0")
#: times of fault events (pose jumps, invalid-pose spans) [s]
EVENT_TIME = Range(0.0, 1e7, "s", ">= 0")

# [plant] of type "mujoco": the physical robot
MASS = Range(1e-3, 1e5, "kg", "> 0")
YAW_INERTIA = Range(1e-6, 1e6, "kg m^2", "> 0")
FRICTION = Range(1e-2, 1e2, "", "> 0")
PHYSICS_STEP = Range(1e-5, 1e-2, "s", "> 0")
POSITION_NOISE = Range(0.0, 1e3, "m", ">= 0")
HEADING_NOISE = Range(0.0, 1e3, "rad", ">= 0")
ACTUATOR_LAG = Range(0.0, 1e3, "s", ">= 0")
#: the controller's latency compensation (steerpath.filters.LatencyCompensation)
LATENCY = Range(0.0, 1.0, "s", ">= 0")
#: the delay of the steering set-points (steerpath.filters.SteeringDelay)
STEERING_DELAY = Range(0.0, 1.0, "s", ">= 0")

#: most control periods a run may take: sim.t_max / sim.dt (or / faults.dt_min)
MAX_STEPS = 10**7
#: most wheels of a robot
MAX_WHEELS = 64
#: most control points of a Bezier segment (degree 399): measured on random and alternating
#: control points, a Bezier of up to 700 builds its arc-length table in at most 2 s, but
#: from about 800 the rounding noise of |B'| can keep the table refining for 20 s to minutes
#: (benchmarks/scenario_limits.py)
MAX_BEZIER_POINTS = 400
#: most points of all the curves of a path together (Bezier control points, spline points,
#: 4 per cubic of a PathPlanner file): the curves take about 1 to 2 ms per point to build,
#: so loading a path stays within seconds
MAX_CURVE_POINTS = 4000
#: most arc-length table intervals of all the curves of a path together (about 1 kB each
#: in memory: at most about 300 MB)
MAX_TABLE_INTERVALS = 2**18
#: most segments of a path ([[path]] tables, a PathPlanner file's cubics): with acceleration
#: bounds the controller and T*_acc look at every junction once, about 1 ms each
MAX_SEGMENTS = 5000
#: most keyframes of a heading (a PathPlanner file's: its rotation targets and two more);
#: with acceleration bounds each one is looked at like a junction
MAX_KEYFRAMES = 1000
#: smallest gap [m] between consecutive keyframes of a heading (theta_d'' grows like 1 / gap^2)
MIN_KEYFRAME_GAP = 1e-6
#: longest path [m]
MAX_PATH_LENGTH = 1e7
#: TOML integers (faults.seed) are 64-bit
SEED_RANGE = (-2**63, 2**63 - 1)
#: longest scenario name [characters]
MAX_NAME_LENGTH = 256


__all__ = ["ACTUATOR_LAG", "ANGLE", "ANGLE_DEG", "ARC_ANGLE", "ARC_ANGLE_DEG", "ARC_RADIUS", "BOUNDARY_LAYER",
           "COORDINATE", "DEGREES", "DRIVE_ACCEL", "DRIVE_SPEED", "EVENT_TIME", "FIELD_SIZE", "GAIN", "HEADING_NOISE",
           "MAX_BEZIER_POINTS", "MAX_CURVE_POINTS", "MAX_KEYFRAMES", "MAX_NAME_LENGTH", "MAX_PATH_LENGTH",
           "HEADING_TOLERANCE", "MAX_SEGMENTS", "MAX_STEPS", "MAX_TABLE_INTERVALS", "MAX_WHEELS", "MIN_KEYFRAME_GAP", "PERIOD", "POSITION_NOISE", "POSITION_TOLERANCE", "Range",
           "SEED_RANGE", "STEER_ACCEL", "STEER_RATE", "T_MAX", "WHEEL_COORDINATE", "WHEEL_RADIUS", "check_items"]
