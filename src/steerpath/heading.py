"""Desired heading profiles theta_d(s) over a path's arc length s [m].

Each profile answers ``evaluate(s, frame)`` -> :class:`HeadingSample` with
theta_d [rad], theta_d' [rad/m] and theta_d'' [rad/m^2]. ``frame`` is the
:class:`~steerpath.paths.PathFrame` at s; only :class:`TangentHeading` uses it,
and it is computed from the path when omitted.
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple, Sequence

import numpy as np

from .errors import InvalidParameter, check_array, check_bool, check_number, check_numbers, describe
from .geometry import TWO_PI, _new
from .paths import Path, PathFrame
from .segment import Segment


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

    def evaluate_array(self, s: np.ndarray, frames: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` at every arc length of the 1-D array ``s`` [m], with the path's
        frames there (``frames``, shape (len(s), 5), as :meth:`steerpath.paths.Path.segment_frames`):
        shape (len(s), 3). Profiles with a closed form override this with array arithmetic."""
        return np.array([self.evaluate(v, PathFrame(*f)) for v, f in zip(np.asarray(s, dtype=float).tolist(),
                                                                           np.asarray(frames).tolist())],
                        dtype=float).reshape(-1, 3)

    def affine_rate(self, start: float, end: float, segment: Segment) -> float | None:
        """theta_d' [rad/m] where theta_d is affine in s all over [``start``, ``end``] [m] of
        a path whose piece there is ``segment`` (theta_d'' = 0, no breakpoint inside); None
        where it is not, or not known (the default). The minimum-time grids use it to
        evaluate only one interval of a piece along which the robot moves rigidly."""
        return None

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

    def evaluate_array(self, s: np.ndarray, frames: np.ndarray) -> np.ndarray:
        """(value, 0, 0) at every arc length of ``s`` [m]; ``frames`` are not used."""
        out = np.zeros((len(s), 3))
        out[:, 0] = self.value
        return out

    def affine_rate(self, start: float, end: float, segment: Segment) -> float | None:
        """0 on any span [``start``, ``end``] [m] of any ``segment``: the heading is constant."""
        return 0.0

    def __repr__(self) -> str:
        return f"ConstantHeading(value={self.value})"


def shortest_turn(angle: float, previous: float) -> float:
    """``angle`` [rad] as the congruent angle (mod 2 pi) within pi of ``previous``:
    unchanged, to the bit, when it already is (so unwrapping twice changes nothing)."""
    if abs(angle - previous) <= math.pi:
        return angle
    return angle - TWO_PI * round((angle - previous) / TWO_PI)


class _Blend(HeadingProfile):
    """theta_d = start + (end - start) * b(u), u = s / length in [0, 1]; constant beyond.
    ``shortest``: ``end`` is first replaced by :func:`shortest_turn` of it from ``start``."""

    def __init__(self, start: float, end: float, length: float, shortest: bool = False):
        self.start = check_number(start, "start")
        self.end = check_number(end, "end")
        self.length = check_number(length, "length", "> 0")
        self.shortest = check_bool(shortest, "shortest")
        if self.shortest:
            self.end = shortest_turn(self.end, self.start)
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

    def evaluate_array(self, s: np.ndarray, frames: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` at every arc length of ``s`` [m] (array arithmetic of the same
        blend); ``frames`` are not used."""
        change, rate, acceleration = self._scale
        u = np.asarray(s, dtype=float) / self.length
        inside = (u >= 0.0) & (u <= 1.0)
        b, db, ddb = (np.broadcast_to(np.asarray(v, dtype=float), u.shape) for v in self._blend(np.clip(u, 0.0, 1.0)))
        out = np.empty((len(u), 3))
        out[:, 0] = np.where(inside, self.start + change * b, np.where(u < 0.0, self.start, self.end))
        out[:, 1] = np.where(inside, rate * db, 0.0)
        out[:, 2] = np.where(inside, acceleration * ddb, 0.0)
        return out

    def affine_rate(self, start: float, end: float, segment: Segment) -> float | None:
        """0 where the span [``start``, ``end``] [m] lies past ``length``, where theta_d is held
        (or where nothing changes at all), whatever the ``segment``; None where it touches the
        blend."""
        return 0.0 if self.start == self.end or start > self.length else None

    def __repr__(self) -> str:
        return f"{type(self).__name__}(start={self.start}, end={self.end}, length={self.length})"


class LinearHeading(_Blend):
    """theta_d = start + (end - start) s / length; constant beyond, so theta_d' jumps at
    s = length (a breakpoint). Arguments as :class:`_Blend`: ``start``, ``end`` [rad],
    ``length`` [m], ``shortest`` (turn the short way)."""

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """(length,) where theta_d' jumps to 0, or () when start == end."""
        return (self.length,) if self.start != self.end else ()

    @staticmethod
    def _blend(u: float) -> tuple[float, float, float]:
        return u, 1.0, 0.0


class SmoothstepHeading(_Blend):
    """theta_d = start + (end - start)(3u^2 - 2u^3), u = s / length: zero rate at both ends.
    Arguments as :class:`_Blend`: ``start``, ``end`` [rad], ``length`` [m], ``shortest``."""

    @staticmethod
    def _blend(u: float) -> tuple[float, float, float]:
        return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u), 6.0 - 12.0 * u


#: the blends of :class:`KeyframesHeading`: b(u), b'(u), b''(u) on u in [0, 1]
BLENDS = {
    "cosine": lambda u: (0.5 - 0.5 * math.cos(math.pi * u), 0.5 * math.pi * math.sin(math.pi * u),
                         0.5 * math.pi * math.pi * math.cos(math.pi * u)),
    "smoothstep": lambda u: (u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u), 6.0 - 12.0 * u),
}

_KEYFRAME = "[s, theta] (two finite numbers)"


def _piece(i: int, s0: float, a0: float, s1: float, a1: float, item: object) -> tuple[float, ...]:
    """(s0, 1 / h, a0, change, change / h, change / h^2) of the blend from keyframe i - 1 at
    (s0, a0) to keyframe i at (s1, a1) [m, rad], h = s1 - s0; refused (InvalidParameter
    naming ``keyframes[i]``, ``item`` as given) where one of them is not a finite number (h
    so small that h^2 underflows, or the rates overflow)."""
    h, change = s1 - s0, a1 - a0
    try:
        piece = (s0, 1.0 / h, a0, change, change / h, change / h**2)
    except ZeroDivisionError:
        piece = (math.inf,)
    if not all(math.isfinite(v) for v in piece):
        raise InvalidParameter(f"keyframes[{i}]", "a keyframe far enough from the previous one for theta_d' = "
                               "change / gap and theta_d'' = change / gap^2 to be finite", describe(item))
    return piece


class KeyframesHeading(HeadingProfile):
    """theta_d through ``keyframes`` [(s_k [m], theta_k [rad]), ...], s_k >= 0 strictly
    increasing: between consecutive keyframes theta_d = theta_k + (theta_k+1 - theta_k)
    b(u), u = (s - s_k) / (s_k+1 - s_k), with the ``blend`` b ``"cosine"`` ((1 - cos pi u) / 2,
    PathPlanner's rotation-target interpolation by distance) or ``"smoothstep"`` (3u^2 -
    2u^3); constant before the first keyframe and after the last.

    Both blends have zero rate at u = 0 and 1, so theta_d and theta_d' are continuous (no
    breakpoint); theta_d'' jumps at a keyframe between two turns (a kink). ``shortest``:
    each angle is first replaced by :func:`shortest_turn` of it from the previous one, so
    the body turns the short way (at most pi) between keyframes.
    """

    def __init__(self, keyframes: Sequence[Sequence[float]], blend: str = "cosine", shortest: bool = False):
        items = check_array(keyframes, "keyframes", "an array of [s, theta] pairs")
        if not items:
            raise InvalidParameter("keyframes", "at least one keyframe [s, theta]", describe(items))
        frames = [check_numbers(k, f"keyframes[{i}]", 2, _KEYFRAME) for i, k in enumerate(items)]
        for i, (s, _) in enumerate(frames):
            if s < 0.0:
                raise InvalidParameter(f"keyframes[{i}]", "an arc length s >= 0", describe(items[i]))
            if i and s <= frames[i - 1][0]:
                raise InvalidParameter(f"keyframes[{i}]", f"an arc length s > {frames[i - 1][0]!r} "
                                       "(keyframes in increasing s)", describe(items[i]))
        if not isinstance(blend, str) or blend not in BLENDS:
            raise InvalidParameter("blend", 'one of "cosine", "smoothstep"', describe(blend))
        self.blend = blend
        self.shortest = check_bool(shortest, "shortest")
        if self.shortest:
            for i in range(1, len(frames)):
                frames[i][1] = shortest_turn(frames[i][1], frames[i - 1][1])
        self.keyframes = tuple((s, theta) for s, theta in frames)
        self._s = [s for s, _ in frames]
        self._b = BLENDS[blend]
        # per interval: s_k, 1 / h, theta_k, change, change / h, change / h^2
        self._pieces = [_piece(i + 1, s0, a0, s1, a1, items[i + 1])
                        for i, ((s0, a0), (s1, a1)) in enumerate(zip(frames, frames[1:]))]

    @property
    def kinks(self) -> tuple[float, ...]:
        """The keyframe s [m] where theta_d'' jumps (from one blend's end to the next's
        start, or to or from a constant)."""
        out = []
        accel = [(p[5] * self._b(0.0)[2], p[5] * self._b(1.0)[2]) for p in self._pieces]
        for k, s in enumerate(self._s):
            left = accel[k - 1][1] if k > 0 else 0.0
            right = accel[k][0] if k < len(accel) else 0.0
            if left != right:
                out.append(s)
        return tuple(out)

    def evaluate(self, s: float, frame: PathFrame | None = None) -> HeadingSample:
        """theta_d, theta_d', theta_d'' at arc length ``s`` [m]; ``frame`` is not used."""
        k = bisect.bisect_right(self._s, s) - 1
        if k < 0:
            return HeadingSample(self.keyframes[0][1], 0.0, 0.0)
        if k >= len(self._pieces):
            return HeadingSample(self.keyframes[-1][1], 0.0, 0.0)
        s0, inv_h, a0, change, rate, accel = self._pieces[k]
        b, db, ddb = self._b((s - s0) * inv_h)
        return _new(HeadingSample, (a0 + change * b, rate * db, accel * ddb))

    def __repr__(self) -> str:
        return f"KeyframesHeading(keyframes={[list(k) for k in self.keyframes]}, blend={self.blend!r}, " \
               f"shortest={self.shortest})"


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

    def evaluate_array(self, s: np.ndarray, frames: np.ndarray) -> np.ndarray:
        """(psi_t + offset, Cc, Cc') from the path's ``frames`` at the arc lengths ``s`` [m]."""
        out = np.array(frames[:, 2:5], dtype=float)
        out[:, 0] += self.offset
        return out

    def affine_rate(self, start: float, end: float, segment: Segment) -> float | None:
        """Cc on [``start``, ``end``] [m] when ``segment`` there has a constant curvature (a line:
        0, an arc: +-1/radius), else None."""
        return segment.curvature

    def __repr__(self) -> str:
        return f"TangentHeading(offset={self.offset})"
