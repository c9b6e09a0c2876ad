"""The ranges of the values a scenario may hold (docs/scenario.md, "Accepted ranges").

Outside them a scenario would not run: a value overflows (a wheel at 1e200 m, a heading
span of 1e308 rad), underflows or stalls the loop (a control period of 5e-324 s, a
``t_max`` of 1e308 s), or costs far more than it is worth (a Bezier of degree 30, whose
arc-length table never converges in floating point). The scenario loader refuses such a
value before any object is built, naming the range:
``sim.dt: expected a finite number in [1e-06, 10] (s), found 5e-324``.

A :class:`Range` refuses only finite numbers that satisfy its ``rule`` (e.g. ``> 0``) and
lie outside [lo, hi]: values of the wrong type, NaN, inf and values that break the rule are
left to the constructors, whose messages name that rule. Units: SI (m, rad, s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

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


class BezierTurn(NamedTuple):
    """How sharply a Bezier turns: ``slowest`` = min |B'(t)| over the largest distance of a
    control point from the first (0 at a cusp); ``sharpness`` = its largest curvature
    [1/m] times its ``length`` [m] (scale-free); ``t`` and ``radius`` [m]: where it turns
    most sharply, and the radius of curvature there."""

    slowest: float
    sharpness: float
    t: float
    radius: float
    length: float


def _bernstein(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The Bezier with control points ``ctrl`` (shape (m + 1, 2)) at the parameters ``t``."""
    m = len(ctrl) - 1
    k = np.arange(m + 1)
    coef = np.array([math.comb(m, j) for j in k], dtype=float)
    basis = coef * t[:, None] ** k * (1.0 - t[:, None]) ** (m - k)
    return basis @ ctrl


def bezier_turn(points: Sequence[Sequence[float]], samples: int = 4097) -> BezierTurn:
    """:class:`BezierTurn` of the Bezier through the control ``points`` [m], from its first
    and second derivatives in Bernstein form on ``samples`` parameters, the slowest point
    refined by golden-section search (a sharp turn is where the curve is slowest)."""
    p = np.asarray(points, dtype=float)
    n = len(p) - 1
    d1 = n * np.diff(p, axis=0)
    d2 = (n - 1) * np.diff(d1, axis=0) if n >= 2 else np.zeros((1, 2))

    def speed(t: float) -> float:
        return float(np.hypot(*_bernstein(d1, np.array([t]))[0]))

    ts = np.linspace(0.0, 1.0, samples)
    v1, v2 = _bernstein(d1, ts), _bernstein(d2, ts)
    speeds = np.hypot(v1[:, 0], v1[:, 1])
    length = float(np.sum(0.5 * (speeds[1:] + speeds[:-1]) * np.diff(ts)))
    k = int(np.argmin(speeds))
    a, b = ts[max(k - 1, 0)], ts[min(k + 1, samples - 1)]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(60):
        c, d = b - g * (b - a), a + g * (b - a)
        if speed(c) < speed(d):
            b = d
        else:
            a = c
    tt = np.append(ts, 0.5 * (a + b))
    v1, v2 = _bernstein(d1, tt), _bernstein(d2, tt)
    sp = np.hypot(v1[:, 0], v1[:, 1])
    chord = float(np.max(np.hypot(*(p - p[0]).T)))
    slowest = float(np.min(sp)) / chord if chord > 0 else 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.abs(v1[:, 0] * v2[:, 1] - v1[:, 1] * v2[:, 0]) / sp**3
    kappa = np.where(sp > 0, kappa, np.inf)
    j = int(np.argmax(kappa))
    return BezierTurn(slowest, float(kappa[j]) * length, float(tt[j]),
                      1.0 / float(kappa[j]) if kappa[j] > 0 else math.inf, length)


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
ARC_RADIUS = Range(1e-6, 1e6, "m", "> 0")
#: an arc's signed turning angle [rad] (1,591 turns at most)
ARC_ANGLE = Range(-1e4, 1e4, "rad", "!= 0")
#: the per-metre gains k1, k3 [1/m]
GAIN = Range(1e-6, 1e6, "1/m", "> 0")
#: the cross-track boundary layer epsilon [m]
BOUNDARY_LAYER = Range(1e-9, 1e6, "m", "> 0")
#: control periods: sim.dt, faults.dt_min, faults.dt_max [s]
PERIOD = Range(1e-6, 10.0, "s", "> 0")
T_MAX = Range(1e-6, 1e7, "s", "> 0")
#: times of fault events (pose jumps, invalid-pose spans) [s]
EVENT_TIME = Range(0.0, 1e7, "s", ">= 0")
POSITION_NOISE = Range(0.0, 1e3, "m", ">= 0")
HEADING_NOISE = Range(0.0, 1e3, "rad", ">= 0")
ACTUATOR_LAG = Range(0.0, 1e3, "s", ">= 0")

#: most control periods a run may take: sim.t_max / sim.dt (or / faults.dt_min)
MAX_STEPS = 10**7
#: most wheels of a robot
MAX_WHEELS = 64
#: most control points of a Bezier segment (degree 7): higher degrees lose the precision
#: its arc-length table needs
MAX_BEZIER_POINTS = 8
#: largest distance [m] of a Bezier's control point from its first one
MAX_BEZIER_EXTENT = 1e3
#: largest curvature times length of a Bezier (its tightest radius of curvature is at least
#: 1/500 of its length): the nodes its arc-length table needs grow like this product
#: (about 20 per unit), a table of about 10,000 nodes, some seconds to build
MAX_BEZIER_SHARPNESS = 500.0
#: longest path [m]
MAX_PATH_LENGTH = 1e7
#: TOML integers (faults.seed) are 64-bit
SEED_RANGE = (-2**63, 2**63 - 1)
#: longest scenario name [characters]
MAX_NAME_LENGTH = 256


__all__ = ["ACTUATOR_LAG", "ANGLE", "ARC_ANGLE", "ARC_RADIUS", "BOUNDARY_LAYER", "BezierTurn", "COORDINATE",
           "DRIVE_SPEED", "EVENT_TIME", "GAIN", "HEADING_NOISE", "MAX_BEZIER_EXTENT", "MAX_BEZIER_POINTS",
           "MAX_BEZIER_SHARPNESS", "MAX_NAME_LENGTH",
           "MAX_PATH_LENGTH", "MAX_STEPS", "MAX_WHEELS", "PERIOD", "POSITION_NOISE", "Range", "SEED_RANGE",
           "STEER_RATE", "T_MAX", "WHEEL_COORDINATE", "WHEEL_RADIUS", "bezier_turn", "check_items"]
