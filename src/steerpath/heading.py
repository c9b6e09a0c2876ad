"""Desired heading profiles theta_d(s) over a path's arc length s [m].

Each profile answers ``evaluate(s, frame)`` -> :class:`HeadingSample` with
theta_d [rad], theta_d' [rad/m] and theta_d'' [rad/m^2]. ``frame`` is the
:class:`~steerpath.paths.PathFrame` at s; only :class:`TangentHeading` uses it,
and it is computed from the path when omitted.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import InvalidParameter, check_number, describe
from .geometry import _new
from .paths import Path, PathFrame


class HeadingSample(NamedTuple):
    """The desired heading at one s: ``theta`` = theta_d [rad] (world frame, CCW), its first
    ``rate`` d/ds [rad/m] and second ``acceleration`` d2/ds2 [rad/m^2]."""

    theta: float
    rate: float
    acceleration: float


class HeadingProfile:
    """Base class: subclasses implement ``evaluate(s, frame=None)``.

    ``breakpoints``: the s [m] where theta_d or theta_d' jumps inside the profile; the
    follower stops there to re-orient (evaluate answers the left-hand side at a breakpoint).
    ``kinks``: the s [m] where theta_d'' jumps (the steering rates jump there).
    """

    breakpoints: tuple[float, ...] = ()
    kinks: tuple[float, ...] = ()

    def evaluate(self, s: float, frame: PathFrame | None = None) -> HeadingSample:  # pragma: no cover
        """theta_d and its derivatives at arc length ``s`` [m]; ``frame``: the path frame
        at s when the caller has it (only :class:`TangentHeading` needs it)."""
        raise NotImplementedError

    def samples(self, s) -> np.ndarray:
        """Array form: shape (..., 3) of (theta_d, theta_d', theta_d'') at every arc length
        in the array ``s`` [m]."""
        arr = np.asarray(s, dtype=float)
        return np.array([self.evaluate(v) for v in arr.ravel()], dtype=float).reshape(arr.shape + (3,))


class ConstantHeading(HeadingProfile):
    """theta_d(s) = value [rad]."""

    def __init__(self, value: float):
        self.value = check_number(value, "value")

    def evaluate(self, s: float, frame: PathFrame | None = None) -> HeadingSample:
        """(value, 0, 0) at every ``s`` [m]; ``frame`` is not used."""
        return HeadingSample(self.value, 0.0, 0.0)

    def __repr__(self) -> str:
        return f"ConstantHeading(value={self.value})"


class _Blend(HeadingProfile):
    """theta_d = start + (end - start) * b(u), u = s / length in [0, 1]; constant beyond."""

    def __init__(self, start: float, end: float, length: float):
        self.start = check_number(start, "start")
        self.end = check_number(end, "end")
        self.length = check_number(length, "length", "> 0")
        change = self.end - self.start
        self._scale = (change, change / self.length, change / self.length**2)

    @staticmethod
    def _blend(u: float) -> tuple[float, float, float]:  # pragma: no cover - interface
        raise NotImplementedError

    @property
    def kinks(self) -> tuple[float, ...]:
        return (self.length,) if self.start != self.end else ()

    def evaluate(self, s: float, frame: PathFrame | None = None) -> HeadingSample:
        change, rate, acceleration = self._scale
        u = s / self.length  # (not s * (1 / length): one ulp past the end must be past it)
        if not 0.0 <= u <= 1.0:  # held constant beyond the ends
            return HeadingSample(self.start if u < 0.0 else self.end, 0.0, 0.0)
        b, db, ddb = self._blend(u)
        return _new(HeadingSample, (self.start + change * b, rate * db, acceleration * ddb))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(start={self.start}, end={self.end}, length={self.length})"


class LinearHeading(_Blend):
    """theta_d = start + (end - start) s / length; constant beyond, so theta_d' jumps at
    s = length (a breakpoint)."""

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """(length,) where theta_d' jumps to 0, or () when start == end."""
        return (self.length,) if self.start != self.end else ()

    @staticmethod
    def _blend(u: float) -> tuple[float, float, float]:
        return u, 1.0, 0.0


class SmoothstepHeading(_Blend):
    """theta_d = start + (end - start)(3u^2 - 2u^3), u = s / length: zero rate at both ends."""

    @staticmethod
    def _blend(u: float) -> tuple[float, float, float]:
        return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u), 6.0 - 12.0 * u


class TangentHeading(HeadingProfile):
    """theta_d = psi_t(s) + offset: the body faces along the path (plus a fixed offset [rad]).

    theta_d' = Cc and theta_d'' = Cc', so the heading jumps at corners and its
    rate jumps wherever the curvature does.
    """

    def __init__(self, path: Path, offset: float = 0.0):
        if not isinstance(path, Path):
            raise InvalidParameter("path", "a Path", describe(path))
        self.path = path
        self.offset = check_number(offset, "offset")

    def evaluate(self, s: float, frame: PathFrame | None = None) -> HeadingSample:
        """(psi_t + offset, Cc, Cc') at arc length ``s`` [m], from ``frame`` when given (it
        must be the path's frame at s), else from the path."""
        f = self.path.frame(s) if frame is None else frame
        return _new(HeadingSample, (f.tangent_angle + self.offset, f.curvature, f.curvature_rate))

    def __repr__(self) -> str:
        return f"TangentHeading(offset={self.offset})"
