"""Planar paths parametrised by arc length s [m], in the world frame.

Segments (:class:`Line`, :class:`Arc`, :class:`Bezier`) are chained into a
:class:`Path`. Every query answers, for a path parameter s in [0, L]:
position P(s), tangent angle psi_t(s) [rad] (unwrapped along and across
segments), signed curvature Cc(s) = psi_t'(s) [1/m] (> 0 turns left) and its
derivative Cc'(s) [1/m^2]. Scalar queries use plain ``math`` for speed in a
control loop; the array helpers loop over them.
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple, Sequence

import numpy as np

from .errors import InvalidParameter, check_array, check_number, check_point, describe
from .geometry import TWO_PI, _new, nearest_equivalent, wrap_angle

Point = tuple[float, float]



class PathFrame(NamedTuple):
    """The path at one s: position (x, y) [m], ``tangent_angle`` psi_t [rad],
    ``curvature`` Cc [1/m] and ``curvature_rate`` dCc/ds [1/m^2]."""

    x: float
    y: float
    tangent_angle: float
    curvature: float
    curvature_rate: float


#: shortest segment [m] accepted (a shorter one is degenerate)
MIN_SEGMENT_LENGTH = 1e-9


class Segment:
    """A regular curve piece. ``local(u)`` evaluates it at arc length u in [0, length],
    with the tangent angle continuous along the piece, starting at
    ``start_direction`` wrapped to [-pi, pi)."""

    length: float
    start: Point
    end: Point
    start_direction: float
    end_direction: float

    def local(self, u: float) -> PathFrame:  # pragma: no cover - interface
        """The frame (world frame) at arc length ``u`` [m] in [0, length] from the start."""
        raise NotImplementedError


class Line(Segment):
    """Straight segment from ``start`` to ``end`` [m]."""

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
        self._k = math.copysign(1.0 / self.radius, self.angle)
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

    def __repr__(self) -> str:
        return (f"Arc(start={self.start}, direction={self.direction}, "
                f"radius={self.radius}, angle={self.angle})")


# 8-point Gauss-Legendre nodes and weights on [0, 1]
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = tuple(float(0.5 * (x + 1.0)) for x in _GL_X)
_GL_W = tuple(float(0.5 * w) for w in _GL_W)


def _horner(coeffs: tuple[float, ...], t: float) -> float:
    acc = 0.0
    for c in coeffs:
        acc = acc * t + c
    return acc


class Bezier(Segment):
    """Bézier curve of any degree >= 1 through its control ``points`` [m],
    reparametrised by arc length.

    The frame is read from a table in s: per interval of a uniform grid, quintic
    Hermite polynomials of x(s), y(s) and psi_t(s), each matching the exact value and first
    two s-derivatives at both nodes (position, unit tangent and curvature vector; psi_t, Cc
    and dCc/ds), so Cc = psi_t' and dCc/ds = psi_t'' exactly within the table and all three
    are continuous across nodes. The nodes' curve parameters come from an exact
    Gauss-Legendre inversion of the arc length, and the grid is refined until, at every
    interval midpoint, the position is within ``tolerance`` [m] and the tangent angle within
    ``tolerance`` [rad] of the exact curve there. The curve must be regular (B'(t) != 0).
    """

    def __init__(self, points: Sequence[Sequence[float]], tolerance: float = 1e-9):
        items = check_array(points, "points", "an array of [x, y] pairs")
        pts = [check_point(p, f"points[{i}]") for i, p in enumerate(items)]
        if len(pts) < 2:
            raise InvalidParameter("points", "at least 2 control points",
                                   f"{len(pts)} point{'' if len(pts) == 1 else 's'}")
        tolerance = check_number(tolerance, "tolerance", "> 0")
        self.points = tuple(pts)
        self.start, self.end = pts[0], pts[-1]
        self.degree = len(pts) - 1
        n = self.degree
        bern = np.zeros((n + 1, n + 1))  # bern[k] = coefficients of t^j of Bernstein k
        for k in range(n + 1):
            for j in range(k, n + 1):
                bern[k, j] = math.comb(n, j) * math.comb(j, k) * (-1) ** (j - k)
        p = np.array(pts)
        mono = bern.T @ p  # row j: coefficient of t^j
        polys = []
        for comp in range(2):
            c = np.polynomial.Polynomial(mono[:, comp])
            polys.append([tuple(float(v) for v in c.deriv(m).coef[::-1]) if m <= n else (0.0,)
                          for m in range(4)])
        self._px, self._py = polys
        self._check_regular()
        self._build_table(tolerance)
        self.start_direction = self._psi_start  # atan2: already in [-pi, pi]
        self.end_direction = self.local(self.length).tangent_angle

    # -- raw curve in t -------------------------------------------------
    def _d(self, m: int, t: float) -> tuple[float, float]:
        return _horner(self._px[m], t), _horner(self._py[m], t)

    def _speed(self, t: float) -> float:
        dx, dy = self._d(1, t)
        return math.hypot(dx, dy)

    def _exact(self, t: float, ref: float) -> tuple[float, ...]:
        """x, y, psi_t (the angle nearest ``ref``), Cc and dCc/ds of the curve at parameter t."""
        (x, y), (dx, dy), (ddx, ddy), (d3x, d3y) = (self._d(m, t) for m in range(4))
        sp2 = dx * dx + dy * dy
        sp = math.sqrt(sp2)
        cross = dx * ddy - dy * ddx
        # dCc/dt = (B' x B''') / |B'|^3 - 3 (B' x B'') (B'.B'') / |B'|^5 ; dCc/ds = dCc/dt / |B'|
        dcc_dt = (dx * d3y - dy * d3x) / (sp2 * sp) - 3.0 * cross * (dx * ddx + dy * ddy) / (sp2 * sp2 * sp)
        return x, y, nearest_equivalent(math.atan2(dy, dx), ref), cross / (sp2 * sp), dcc_dt / sp

    def _check_regular(self) -> None:
        ts = np.linspace(0.0, 1.0, 64 * self.degree + 1)
        speeds = np.array([self._speed(t) for t in ts])
        chord = max(math.hypot(q[0] - self.points[0][0], q[1] - self.points[0][1])
                    for q in self.points)
        if chord < MIN_SEGMENT_LENGTH:
            raise InvalidParameter("points", "control points that are not all equal",
                                   describe([list(p) for p in self.points]))
        k = int(np.argmin(speeds))
        # refine the minimum of |B'| by golden-section search around the coarse minimum
        a, b = ts[max(k - 1, 0)], ts[min(k + 1, len(ts) - 1)]
        g = (math.sqrt(5) - 1) / 2
        for _ in range(60):
            c, d = b - g * (b - a), a + g * (b - a)
            if self._speed(c) < self._speed(d):
                b = d
            else:
                a = c
        tmin = 0.5 * (a + b)
        if self._speed(tmin) < 1e-6 * chord:
            t, x, y = (round(v, 9) + 0.0 for v in (tmin, *self._d(0, tmin)))  # + 0.0: no "-0"
            raise InvalidParameter(
                "points", "a regular curve (B'(t) != 0)",
                f"derivative vanishing at t = {t:.6g}, point [{x:.6g}, {y:.6g}] "
                "(a cusp: split the curve there into two segments)")

    def _arc(self, t0: float, t1: float) -> float:
        h = t1 - t0
        return h * sum(w * self._speed(t0 + h * x) for x, w in zip(_GL_X, _GL_W))

    def _build_table(self, tolerance: float) -> None:
        m = 64 * self.degree
        tg = [i / m for i in range(m + 1)]
        cum = [0.0]
        for i in range(m):
            cum.append(cum[-1] + self._arc(tg[i], tg[i + 1]))
        self.length = cum[-1]

        def exact_t(s: float) -> float:
            i = min(max(bisect.bisect_right(cum, s) - 1, 0), m - 1)
            t = tg[i] + (s - cum[i]) / max(self._speed(tg[i]), 1e-300)
            t = min(max(t, tg[i]), tg[i + 1])
            for _ in range(30):
                f = cum[i] + self._arc(tg[i], t) - s
                step = f / self._speed(t)
                t = min(max(t - step, tg[i]), tg[i + 1])
                if abs(step) < 1e-15:
                    break
            return t

        dx, dy = self._d(1, 0.0)
        self._psi_start = math.atan2(dy, dx)
        nodes = max(16, int(self.length / 0.02))
        while True:
            h = self.length / nodes
            frames, psi = [], self._psi_start
            for k in range(nodes + 1):
                frames.append(self._exact(exact_t(k * h) if k < nodes else 1.0, psi))
                psi = frames[-1][2]
            self._set_table(h, frames)
            worst = worst_angle = 0.0
            for k in range(nodes):
                x, y, psi, _, _ = self._exact(exact_t((k + 0.5) * h), frames[k][2])
                f = self.local((k + 0.5) * h)
                worst = max(worst, math.hypot(f.x - x, f.y - y))
                worst_angle = max(worst_angle, abs(f.tangent_angle - psi))
            if (worst < tolerance and worst_angle < tolerance) or nodes > 2**18:
                break
            nodes *= 2
        self.max_table_error = worst

    def _set_table(self, h: float, frames: list[tuple[float, ...]]) -> None:
        """Store the table of the frame: node spacing ``h`` [m] and the exact frames (x, y,
        psi_t, Cc, dCc/ds) at the nodes, as per interval k the quintic Hermite coefficients
        in x = s / h - k of x(s), y(s), psi_t(s), with psi_t'(s) and psi_t''(s) pre-scaled."""
        self._h, self._inv_h, self._nodes = h, 1.0 / h, len(frames) - 1
        h2 = h * h
        table = []
        for (x0, y0, p0, k0, r0), (x1, y1, p1, k1, r1) in zip(frames, frames[1:]):
            c, sn, c1, s1 = math.cos(p0), math.sin(p0), math.cos(p1), math.sin(p1)
            row = []
            for f0, d0, a0, f1, d1, a1 in ((x0, c, -k0 * sn, x1, c1, -k1 * s1),
                                           (y0, sn, k0 * c, y1, s1, k1 * c1),
                                           (p0, k0, r0, p1, k1, r1)):
                row.extend(_quintic(f0, h * d0, h2 * a0, f1, h * d1, h2 * a1))
            q0, q1, q2, q3, q4, q5 = row[12:]
            row += [q1 / h, 2.0 * q2 / h, 3.0 * q3 / h, 4.0 * q4 / h, 5.0 * q5 / h,
                    2.0 * q2 / h2, 6.0 * q3 / h2, 12.0 * q4 / h2, 20.0 * q5 / h2]
            table.append(tuple(row))
        self._table = table

    def local(self, u: float) -> PathFrame:
        """The frame at arc length ``u`` [m] from the first control point, from the table
        (see the class docstring)."""
        x = u * self._inv_h
        k = int(x)
        if k < 0:
            k = 0
        elif k >= self._nodes:
            k = self._nodes - 1
        x -= k
        (x0, x1, x2, x3, x4, x5, y0, y1, y2, y3, y4, y5, p0, p1, p2, p3, p4, p5,
         d1, d2, d3, d4, d5, a2, a3, a4, a5) = self._table[k]
        return _new(PathFrame, (x0 + x * (x1 + x * (x2 + x * (x3 + x * (x4 + x * x5)))),
                                y0 + x * (y1 + x * (y2 + x * (y3 + x * (y4 + x * y5)))),
                                p0 + x * (p1 + x * (p2 + x * (p3 + x * (p4 + x * p5)))),
                                d1 + x * (d2 + x * (d3 + x * (d4 + x * d5))),
                                a2 + x * (a3 + x * (a4 + x * a5))))

    def point_at_parameter(self, t: float) -> Point:
        """B(t) for the curve parameter t in [0, 1] (not arc length)."""
        return self._d(0, t)

    def __repr__(self) -> str:
        return f"Bezier(points={[list(p) for p in self.points]})"


def _quintic(f0: float, d0: float, a0: float, f1: float, d1: float, a1: float) -> tuple[float, ...]:
    """Coefficients c0..c5 of the quintic p on [0, 1] with p, p', p'' = f0, d0, a0 at 0 and
    f1, d1, a1 at 1."""
    gap = f1 - f0 - d0 - 0.5 * a0
    slope = d1 - d0 - a0
    bend = a1 - a0
    return (f0, d0, 0.5 * a0, 10.0 * gap - 4.0 * slope + 0.5 * bend,
            -15.0 * gap + 7.0 * slope - bend, 6.0 * gap - 3.0 * slope + 0.5 * bend)


class Junction(NamedTuple):
    """A boundary between segments ``index - 1`` and ``index`` at path parameter
    ``s`` [m]; ``turn`` [rad] is the tangent jump (0 for a tangential joint)."""

    s: float
    index: int
    turn: float


class Path:
    """Segments chained end to start, parametrised by total arc length s in [0, length].

    ``Path(segments, continuity_tolerance)`` refuses a segment that does not start
    where the previous one ends. At a junction the right-hand segment answers
    (s belongs to [s_k, s_k+1)), unless ``segment`` is given to ``frame``.
    """

    def __init__(self, segments: Sequence[Segment], continuity_tolerance: float = 1e-9):
        items = check_array(segments, "segments", "an array of segments (Line, Arc, Bezier)")
        if not items:
            raise InvalidParameter("segments", "at least one segment", describe(items))
        for i, seg in enumerate(items):
            if not isinstance(seg, Segment):
                raise InvalidParameter(f"segments[{i}]", "a segment (Line, Arc, Bezier)", describe(seg))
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
                junctions.append(Junction(s, i, target - prev_end_dir))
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


__all__ = ["Arc", "Bezier", "Junction", "Line", "Path", "PathFrame", "Segment", "TWO_PI"]
