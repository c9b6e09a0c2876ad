"""Planar paths parametrised by arc length s [m], in the world frame.

Segments (:class:`Line`, :class:`Arc`, :class:`~steerpath.bezier.Bezier`,
:class:`~steerpath.spline.Spline`) are chained into a :class:`Path`. Every query answers,
for a path parameter s in [0, L]: position P(s), tangent angle psi_t(s) [rad] (unwrapped
along and across segments), signed curvature Cc(s) = psi_t'(s) [1/m] (> 0 turns left) and
its derivative Cc'(s) [1/m^2]. Scalar queries use plain ``math`` for speed in a control
loop; the array helpers loop over them.
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple, Sequence

import numpy as np

from .bezier import Bezier
from .errors import InvalidParameter, check_array, check_number, check_point, describe
from .geometry import TWO_PI, _new, nearest_equivalent, wrap_angle
from .segment import MIN_SEGMENT_LENGTH, PathFrame, Point, Segment
from .spline import Spline

#: a junction is tangent-continuous (G1) when its tangent turns by at most this [rad]
JUNCTION_ANGLE_TOLERANCE = 1e-9

#: ... and curvature-continuous (G2) when Cc jumps by at most this [1/m] (times the larger
#: |Cc| when that exceeds 1 1/m)
JUNCTION_CURVATURE_TOLERANCE = 1e-6


class Line(Segment):
    """Straight segment from ``start`` to ``end`` [m]."""

    curvature = 0.0

    def __init__(self, start: Sequence[float], end: Sequence[float]):
        self.start = check_point(start, "start")
        self.end = check_point(end, "end")
        dx, dy = self.end[0] - self.start[0], self.end[1] - self.start[1]
        self.length = math.hypot(dx, dy)
        if self.length < MIN_SEGMENT_LENGTH:
            raise InvalidParameter("end", f"a point different from the line's start {describe(list(self.start))}",
                                   describe(list(self.end)))
        self._ux, self._uy = dx / self.length, dy / self.length
        self.start_direction = self.end_direction = math.atan2(dy, dx)

    def local(self, u: float) -> PathFrame:
        """The frame at arc length ``u`` [m] from ``start``: constant tangent, zero curvature."""
        return _new(PathFrame, (self.start[0] + u * self._ux, self.start[1] + u * self._uy,
                                self.start_direction, 0.0, 0.0))

    def local_array(self, u: np.ndarray) -> np.ndarray:
        """:meth:`local` at every arc length of the array ``u`` [m], shape (len(u), 5)."""
        u = np.asarray(u, dtype=float)
        out = np.zeros((len(u), 5))
        out[:, 0] = self.start[0] + u * self._ux
        out[:, 1] = self.start[1] + u * self._uy
        out[:, 2] = self.start_direction
        return out

    def __repr__(self) -> str:
        return f"Line(start={self.start}, end={self.end})"


class Arc(Segment):
    """Circular arc from ``start`` with initial tangent angle ``direction`` [rad],
    ``radius`` [m] > 0 and signed turning ``angle`` [rad] != 0 (> 0 turns left)."""

    def __init__(self, start: Sequence[float], direction: float, radius: float, angle: float):
        self.start = check_point(start, "start")
        direction = check_number(direction, "direction")
        self.radius = check_number(radius, "radius", "> 0")
        self.angle = check_number(angle, "angle", "!= 0")
        if self.radius * abs(self.angle) < MIN_SEGMENT_LENGTH:
            raise InvalidParameter("angle", f"a turning angle with radius * |angle| >= {MIN_SEGMENT_LENGTH} m",
                                   describe(angle))
        self.direction = direction
        self.length = self.radius * abs(self.angle)
        self._k = self.curvature = math.copysign(1.0 / self.radius, self.angle)
        self.start_direction = wrap_angle(direction)
        self.end_direction = self.start_direction + self.angle
        self.end = self.local(self.length)[:2]

    def local(self, u: float) -> PathFrame:
        """The frame at arc length ``u`` [m] from ``start``: psi_t = direction + Cc u,
        Cc = +-1/radius (> 0 turning left), dCc/ds = 0."""
        psi = self.start_direction + self._k * u
        r = 1.0 / self._k
        x = self.start[0] + r * (math.sin(psi) - math.sin(self.start_direction))
        y = self.start[1] - r * (math.cos(psi) - math.cos(self.start_direction))
        return _new(PathFrame, (x, y, psi, self._k, 0.0))

    def local_array(self, u: np.ndarray) -> np.ndarray:
        """:meth:`local` at every arc length of the array ``u`` [m], shape (len(u), 5)."""
        psi = self.start_direction + self._k * np.asarray(u, dtype=float)
        r = 1.0 / self._k
        out = np.empty((len(psi), 5))
        out[:, 0] = self.start[0] + r * (np.sin(psi) - math.sin(self.start_direction))
        out[:, 1] = self.start[1] - r * (np.cos(psi) - math.cos(self.start_direction))
        out[:, 2] = psi
        out[:, 3] = self._k
        out[:, 4] = 0.0
        return out

    def __repr__(self) -> str:
        return (f"Arc(start={self.start}, direction={self.direction}, "
                f"radius={self.radius}, angle={self.angle})")


class Junction(NamedTuple):
    """A boundary between segments ``index - 1`` and ``index`` at path parameter
    ``s`` [m]; ``turn`` [rad] is the tangent jump (0 for a tangential joint),
    ``curvature_jump`` [1/m] the jump of Cc (right minus left) and ``continuity`` the
    order of geometric continuity there: 0 a corner (G0: the tangent jumps), 1 tangent
    continuous (G1: only the curvature jumps), 2 curvature continuous (G2), by
    :data:`JUNCTION_ANGLE_TOLERANCE` and :data:`JUNCTION_CURVATURE_TOLERANCE`."""

    s: float
    index: int
    turn: float
    continuity: int = 0
    curvature_jump: float = 0.0


def _continuity(turn: float, left: float, right: float) -> int:
    """0, 1 or 2 for a junction whose tangent turns by ``turn`` [rad] and whose curvature
    goes from ``left`` to ``right`` [1/m]."""
    if abs(turn) > JUNCTION_ANGLE_TOLERANCE:
        return 0
    return 2 if abs(right - left) <= JUNCTION_CURVATURE_TOLERANCE * max(1.0, abs(left), abs(right)) else 1


class Path:
    """Segments chained end to start, parametrised by total arc length s in [0, length].

    ``Path(segments, continuity_tolerance)`` refuses a segment that does not start
    where the previous one ends. At a junction the right-hand segment answers
    (s belongs to [s_k, s_k+1)), unless ``segment`` is given to ``frame``.
    """

    def __init__(self, segments: Sequence[Segment], continuity_tolerance: float = 1e-9):
        items = check_array(segments, "segments", "an array of segments (Line, Arc, Bezier, Spline)")
        if not items:
            raise InvalidParameter("segments", "at least one segment", describe(items))
        for i, seg in enumerate(items):
            if not isinstance(seg, Segment):
                raise InvalidParameter(f"segments[{i}]", "a segment (Line, Arc, Bezier, Spline)", describe(seg))
        continuity_tolerance = check_number(continuity_tolerance, "continuity_tolerance", ">= 0")
        self.segments = tuple(items)
        starts, offsets, junctions = [], [], []
        s = 0.0
        prev_end_dir = None
        for i, seg in enumerate(self.segments):
            if prev_end_dir is None:
                offset = 0.0
            else:
                gap = math.hypot(seg.start[0] - self.segments[i - 1].end[0],
                                 seg.start[1] - self.segments[i - 1].end[1])
                if gap > continuity_tolerance:
                    raise InvalidParameter(
                        f"segments[{i}]",
                        f"a start at the previous segment's end {describe(list(self.segments[i - 1].end))}",
                        f"{describe(list(seg.start))} ({gap:.3g} m away)")
                target = nearest_equivalent(seg.start_direction, prev_end_dir)
                offset = target - seg.start_direction
                turn = target - prev_end_dir
                left = self.segments[i - 1].local(self.segments[i - 1].length).curvature
                right = seg.local(0.0).curvature
                junctions.append(Junction(s, i, turn, _continuity(turn, left, right), right - left))
            starts.append(s)
            offsets.append(offset)
            s += seg.length
            prev_end_dir = seg.end_direction + offset
        self.length = s
        self._starts = starts
        self._offsets = offsets
        self._pieces = [(s0, seg.length, off, seg.local) for s0, seg, off in zip(starts, self.segments, offsets)]
        self.junctions = tuple(junctions)

    def segment_index(self, s: float) -> int:
        """Index of the segment that answers for s (the right-hand one at a junction)."""
        return min(max(bisect.bisect_right(self._starts, s) - 1, 0), len(self.segments) - 1)

    def frame(self, s: float, segment: int | None = None) -> PathFrame:
        """The path at scalar ``s`` [m], clamped to [0, length]; ``segment`` forces
        which piece answers (e.g. the left-hand one at a junction)."""
        start, length, off, local = self._pieces[self.segment_index(s) if segment is None else segment]
        u = s - start
        f = local(0.0 if u < 0.0 else length if u > length else u)
        return f if off == 0.0 else _new(PathFrame, (f[0], f[1], f[2] + off, f[3], f[4]))

    def segment_frames(self, index: int, s) -> np.ndarray:
        """:meth:`frame` of segment ``index`` at every path parameter of the 1-D array ``s``
        [m] (clamped to the segment): shape (len(s), 5), by the segment's array form."""
        start, length, off, _ = self._pieces[index]
        out = self.segments[index].local_array(np.clip(np.asarray(s, dtype=float) - start, 0.0, length))
        if off != 0.0:
            out[:, 2] += off
        return out

    def segment_start(self, index: int) -> float:
        """Path parameter s [m] where segment ``index`` starts."""
        return self._starts[index]

    def __call__(self, s, order: int = 0) -> np.ndarray:
        """P(s) (order 0), P'(s) = unit tangent (1) or P''(s) = Cc n (2), shape (..., 2)."""
        f = self.frames(s)
        c, sn = np.cos(f[..., 2]), np.sin(f[..., 2])
        if order == 0:
            return f[..., :2]
        if order == 1:
            return np.stack([c, sn], axis=-1)
        if order == 2:
            return f[..., 3:4] * np.stack([-sn, c], axis=-1)
        raise ValueError(f"order: expected 0, 1 or 2, found {order!r}")

    def frames(self, s) -> np.ndarray:
        """Array form of :meth:`frame`: shape (..., 5) of (x, y, psi_t, Cc, Cc') at every arc
        length in the array ``s`` [m]."""
        arr = np.asarray(s, dtype=float)
        out = np.array([self.frame(v) for v in arr.ravel()], dtype=float).reshape(arr.shape + (5,))
        return out

    def position(self, s) -> np.ndarray:
        """P(s) [m], shape (..., 2)."""
        return self.frames(s)[..., :2]

    def tangent_angle(self, s) -> np.ndarray:
        """psi_t(s) [rad], unwrapped."""
        return self.frames(s)[..., 2]

    def curvature(self, s) -> np.ndarray:
        """Cc(s) [1/m], signed (> 0 turns left)."""
        return self.frames(s)[..., 3]

    @property
    def start_direction(self) -> float:
        """Tangent angle psi_t [rad] (world frame, CCW from x) at s = 0."""
        return self.segments[0].start_direction

    @property
    def end(self) -> Point:
        """The last point (x, y) [m] of the path, in the world frame."""
        return self.segments[-1].end

    def __repr__(self) -> str:
        return f"Path({list(self.segments)!r})"


#: a hook: the tangent turns by more than HOOK_TURN [rad] within HOOK_LENGTH [m] of an end
HOOK_LENGTH = 0.05
HOOK_TURN = math.radians(30.0)


class EndTurn(NamedTuple):
    """How the tangent turns near one end of a segment: ``turn`` [rad] (magnitude) over
    ``length`` [m], ``peak_curvature`` the largest |Cc| there [1/m]."""

    turn: float
    length: float
    peak_curvature: float

    @property
    def hook(self) -> bool:
        """Whether it is a hook: turn > HOOK_TURN."""
        return self.turn > HOOK_TURN


def _turn(segment: Segment, a: float, b: float, samples: int) -> tuple[float, float]:
    """(the signed turn of the tangent [rad], the largest |Cc| [1/m]) over [``a``, ``b``] [m]
    of ``segment``, sampled at ``samples`` + 1 points."""
    frames = [segment.local(a + (b - a) * k / samples) for k in range(samples + 1)]
    return frames[-1].tangent_angle - frames[0].tangent_angle, max(abs(f.curvature) for f in frames)


def end_turn(segment: Segment, at_end: bool = True, length: float = HOOK_LENGTH, samples: int = 200) -> EndTurn:
    """The tangent's turn over the last (``at_end``) or first ``length`` [m] of ``segment``
    (all of it when shorter), sampled at ``samples`` + 1 points."""
    a, b = (max(segment.length - length, 0.0), segment.length) if at_end else (0.0, min(length, segment.length))
    turn, peak = _turn(segment, a, b, samples)
    return EndTurn(abs(turn), b - a, peak)


def path_end_turn(path: "Path", length: float = HOOK_LENGTH, samples: int = 200) -> EndTurn:
    """The tangent's turn over the last ``length`` [m] of ``path`` (all of it when shorter),
    over as many segments as that spans: the signed turns within the segments summed (a
    corner between them is not a turn of the tangent along a curve), as a magnitude;
    ``samples`` + 1 points on each segment's part."""
    turn, peak, left = 0.0, 0.0, length
    for seg in reversed(path.segments):
        part = min(left, seg.length)
        t, p = _turn(seg, seg.length - part, seg.length, samples)
        turn, peak, left = turn + t, max(peak, p), left - part
        if left <= 1e-12:
            break
    return EndTurn(abs(turn), length - max(left, 0.0), peak)


__all__ = ["Arc", "Bezier", "EndTurn", "HOOK_LENGTH", "HOOK_TURN", "JUNCTION_ANGLE_TOLERANCE",
           "JUNCTION_CURVATURE_TOLERANCE", "Junction", "Line", "MIN_SEGMENT_LENGTH", "Path", "PathFrame", "Point",
           "Segment", "Spline", "TWO_PI", "end_turn", "path_end_turn"]
