"""Arc-length tables of regular parametric plane curves (Bézier curves, splines).

A :class:`TabulatedCurve` is a :class:`~steerpath.segment.Segment` given by a parametric
curve P(t), t in [t_0, t_1] (a subclass evaluates P and its first three t-derivatives at
arrays of t), reparametrised by arc length s through two tables built once:

* **s(t)**: 8-point Gauss-Legendre quadrature of |P'(t)| over intervals of t that start at
  the subclass's breakpoints and are halved wherever an interval and its two halves disagree
  by more than 1e-13 (relative); s -> t is inverted by Newton's method inside one interval.
* **the frame table**: per interval, quintic Hermite polynomials in s of x(s), y(s) and
  psi_t(s), each matching the exact value and first two s-derivatives at both of its nodes
  (position, unit tangent and curvature vector; psi_t, Cc and dCc/ds), so Cc = psi_t' and
  dCc/ds = psi_t'' within the table, all three continuous across nodes. The intervals are
  the cells of a uniform grid in s, doubled while many of them miss the tolerance, then
  halved one by one where they still miss it (each cell a binary tree of intervals), so a
  hook refines only the few intervals around it. An interval meets the tolerance when, at
  its midpoint, the position is within ``tolerance`` [m] and the tangent angle within
  ``tolerance`` [rad] of the exact curve there.

A query costs the same on every curve away from refined intervals (a cell, three
polynomials) and one step more per halving inside them.
Curves whose table would need more than :data:`MAX_INTERVALS` intervals (a near-cusp, or a
hook far too sharp for the curve's size) are refused with the curvature and where it peaks;
so are curves farther than :data:`MAX_COORDINATE` from the origin. Units: m, rad.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .errors import InvalidParameter, check_array, check_point, describe
from .geometry import _new
from .segment import MIN_SEGMENT_LENGTH, PathFrame, Point, Segment

#: largest |coordinate| [m] of a tabulated curve: beyond, a float resolves positions only
#: to about 2e-7 m (and the table to 16 times that)
MAX_COORDINATE = 1e9

#: most intervals a frame table may have (about 1 kB each in memory)
MAX_INTERVALS = 16384

#: most halvings of one cell of the grid (its shortest interval is 2^-MAX_DEPTH of it)
MAX_DEPTH = 30

#: the grid starts with this many cells and doubles while more than 1/32 of them miss
_FIRST_CELLS = 16
_MAX_CELLS = 4096

_EPS = np.finfo(float).eps

# Chebyshev points (first kind) on [-1, 1] and the map from values there to coefficients
_CHEB_N = 16
_CHEB_X = np.cos(np.pi * (np.arange(_CHEB_N) + 0.5) / _CHEB_N)
_CHEB_T = np.cos(np.outer(np.arange(_CHEB_N), np.pi * (np.arange(_CHEB_N) + 0.5) / _CHEB_N)) * 2.0 / _CHEB_N
_CHEB_T[0] *= 0.5

Derivatives = Callable[[np.ndarray, int], list[np.ndarray]]


def quintic(f0, d0, a0, f1, d1, a1):
    """Coefficients c0..c5 of the quintic p on [0, 1] with p, p', p'' = ``f0``, ``d0``,
    ``a0`` at 0 and ``f1``, ``d1``, ``a1`` at 1 (floats or numpy arrays, elementwise)."""
    gap = f1 - f0 - d0 - 0.5 * a0
    slope = d1 - d0 - a0
    bend = a1 - a0
    return (f0, d0, 0.5 * a0, 10.0 * gap - 4.0 * slope + 0.5 * bend,
            -15.0 * gap + 7.0 * slope - bend, 6.0 * gap - 3.0 * slope + 0.5 * bend)


def curve_points(points: object, noun: str) -> list[Point]:
    """``points`` as (x, y) tuples, refused unless an array of two or more points (the error
    names ``points``, or ``points[i]`` for point i, and calls them ``noun``)."""
    items = check_array(points, "points", "an array of [x, y] pairs")
    pts = [check_point(p, f"points[{i}]") for i, p in enumerate(items)]
    if len(pts) < 2:
        raise InvalidParameter("points", f"at least 2 {noun}", f"{len(pts)} point{'' if len(pts) == 1 else 's'}")
    return pts


class TabulatedCurve(Segment):
    """Base class of the curves tabulated by arc length (see the module docstring).

    A subclass sets ``points`` (its defining points), ``_breaks`` (increasing curve parameters: the ends and any places where
    P''' may jump), ``_origin`` (a point near the curve, [m]), ``_extent`` (the largest
    |coordinate| [m]) and ``_size`` (the largest distance of a defining point from the
    first, [m]), implements ``_derivatives(t, order)`` -> [P, P', ..., P^(order)] (arrays of
    shape (m, 2) at the parameters ``t``), then calls :meth:`_tabulate`.
    ``max_table_error`` is the largest position error [m] found at the midpoints.
    """

    points: tuple[Point, ...]
    _breaks: np.ndarray
    _origin: tuple[float, float]
    _extent: float
    _size: float
    _key = "points"  # the parameter named in errors

    def _derivatives(self, t: np.ndarray, order: int) -> list[np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    # -- building ----------------------------------------------------------
    def _tabulate(self, tolerance: float) -> None:
        """Check the curve, build both tables, set length, start, end and directions."""
        if self._size < MIN_SEGMENT_LENGTH:
            raise InvalidParameter(self._key, "control points that are not all equal", self._describe_points())
        if self._extent > MAX_COORDINATE:
            raise InvalidParameter(
                self._key, f"coordinates within +-{MAX_COORDINATE:g} m of the origin (beyond, floats "
                "resolve a position only to 2e-7 m or worse)", f"a coordinate of {self._extent:.3g} m")
        self._check_regular()
        self._arc_table()
        self.length = float(self._cum[-1])
        self._tolerance = max(tolerance, 16.0 * _EPS * self._extent)
        self._frame_table(self._tolerance)
        first, last = self.local(0.0), self.local(self.length)
        self.start, self.end = (first.x, first.y), (last.x, last.y)
        self.start_direction, self.end_direction = first.tangent_angle, last.tangent_angle

    def _describe_points(self) -> str:
        return describe([list(q) for q in self.points])

    def _speed(self, t: np.ndarray) -> np.ndarray:
        d = self._derivatives(t, 1)[1]
        return np.hypot(d[:, 0], d[:, 1])

    def _check_regular(self) -> None:
        """Refuse a curve whose derivative nearly vanishes (|P'| < 1e-6 size): a cusp."""
        b = self._breaks
        per = 64 + 8 * getattr(self, "degree", 3)
        ts = np.concatenate([np.linspace(a, c, per + 1)[:-1] for a, c in zip(b[:-1], b[1:])] + [b[-1:]])
        speeds = self._speed(ts)
        k = int(np.argmin(speeds))
        lo, hi = ts[max(k - 1, 0)], ts[min(k + 1, len(ts) - 1)]
        g = (math.sqrt(5.0) - 1.0) / 2.0
        speed = lambda t: float(self._speed(np.array([t]))[0])  # noqa: E731
        for _ in range(60):  # golden-section search for the minimum of |P'| near the coarse one
            c, d = hi - g * (hi - lo), lo + g * (hi - lo)
            if speed(c) < speed(d):
                hi = d
            else:
                lo = c
        tmin = min((0.5 * (lo + hi), float(ts[k])), key=speed)
        if speed(tmin) < 1e-6 * self._size:
            p = self._derivatives(np.array([tmin]), 0)[0][0]
            t, x, y = (round(float(v), 9) + 0.0 for v in (tmin, *p))  # + 0.0: no "-0"
            raise InvalidParameter(
                self._key, "a regular curve (B'(t) != 0)",
                f"derivative vanishing at t = {t:.6g}, point [{x:.6g}, {y:.6g}] "
                "(a cusp: split the curve there into two segments)")

    def _speed_series(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Chebyshev coefficients (rows) of |P'(t)| (b - a) / 2 on each interval [lo, hi] of
        t, in x = 2 (t - lo) / (hi - lo) - 1, from its values at the Chebyshev points."""
        t = lo[:, None] + (hi - lo)[:, None] * (0.5 * (_CHEB_X[None, :] + 1.0))
        values = self._speed(t.ravel()).reshape(t.shape) * (0.5 * (hi - lo))[:, None]
        return values @ _CHEB_T.T

    def _arc_table(self) -> None:
        """Intervals of t (``_edges``), the Chebyshev series of the arc length from each
        interval's start (``_series``, rows) and the arc length at the interval ends
        (``_cum``)."""
        b = self._breaks
        per = 4 + getattr(self, "degree", 3) // 8
        lo = np.concatenate([np.linspace(a, c, per + 1)[:-1] for a, c in zip(b[:-1], b[1:])])
        hi = np.append(lo[1:], b[-1])
        done = []
        floor = None  # an absolute budget per unit of t: 1e-13 of the length over the whole
        for _ in range(60):
            coef = self._speed_series(lo, hi)
            size = np.abs(coef).sum(axis=1)
            if floor is None:
                floor = 1e-13 * size.sum() / (b[-1] - b[0])
            tail = np.abs(coef[:, -3:]).sum(axis=1)
            mid = 0.5 * (lo + hi)
            bad = (tail > 1e-12 * size) & (tail > floor * (hi - lo)) & (mid > lo) & (mid < hi)
            done.append((lo[~bad], hi[~bad], coef[~bad]))
            if not bad.any() or bad.sum() > 20_000:  # (more: rounding noise, not the curve)
                done.append((lo[bad], hi[bad], coef[bad]))
                break
            lo, hi = np.concatenate([lo[bad], mid[bad]]), np.concatenate([mid[bad], hi[bad]])
        else:  # t resolved to 2^-60 of the first intervals: keep what there is
            done.append((lo, hi, coef))
        starts = np.concatenate([d[0] for d in done])
        order = np.argsort(starts, kind="stable")
        self._edges = np.append(starts[order], b[-1])
        speed = np.concatenate([d[2] for d in done])[order]
        self._rate = speed
        self._series = np.polynomial.chebyshev.chebint(speed.T, lbnd=-1.0).T
        self._cum = np.concatenate([[0.0], np.cumsum(self._series.sum(axis=1))])  # T_k(1) = 1

    def _locate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The interval index of each parameter ``t`` and its x in [-1, 1] there."""
        e = self._edges
        i = np.clip(np.searchsorted(e, t, side="right") - 1, 0, len(e) - 2)
        return i, np.clip(2.0 * (t - e[i]) / (e[i + 1] - e[i]) - 1.0, -1.0, 1.0)

    def _t_of_s(self, s: np.ndarray) -> np.ndarray:
        """The curve parameters at arc lengths ``s`` [m]: Newton's method on the arc-length
        series of the interval that holds s."""
        edges, cum = self._edges, self._cum
        i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(edges) - 2)
        series, rate = self._series[i], self._rate[i]
        target = s - cum[i]
        span = cum[i + 1] - cum[i]
        x = np.clip(2.0 * target / np.where(span > 0.0, span, 1.0) - 1.0, -1.0, 1.0)
        for _ in range(50):
            step = (_clenshaw(series, x) - target) / np.maximum(_clenshaw(rate, x), 1e-300)
            new = np.clip(x - step, -1.0, 1.0)
            moved = np.abs(new - x) > 4.0 * _EPS
            x = new
            if not moved.any():
                break
        return edges[i] + 0.5 * (x + 1.0) * (edges[i + 1] - edges[i])

    def _exact(self, t: np.ndarray) -> np.ndarray:
        """Columns x, y, atan2 of P', Cc, dCc/ds of the curve at parameters ``t``."""
        p, d1, d2, d3 = self._derivatives(t, 3)
        dx, dy, ddx, ddy = d1[:, 0], d1[:, 1], d2[:, 0], d2[:, 1]
        sp2 = dx * dx + dy * dy
        sp = np.sqrt(sp2)
        cross = dx * ddy - dy * ddx
        # dCc/dt = (P' x P''') / |P'|^3 - 3 (P' x P'') (P'.P'') / |P'|^5 ; dCc/ds = dCc/dt / |P'|
        dcc = (dx * d3[:, 1] - dy * d3[:, 0]) / (sp2 * sp) - 3.0 * cross * (dx * ddx + dy * ddy) / (sp2 * sp2 * sp)
        return np.stack([p[:, 0], p[:, 1], np.arctan2(dy, dx), cross / (sp2 * sp), dcc / sp], axis=1)

    def _frame_table(self, tolerance: float) -> None:
        grid = _Grid(self.length)
        cache: dict[float, np.ndarray] = {}
        t_end = float(self._breaks[-1])
        while True:
            lo, hi, mid = grid.intervals()
            missing = np.setdiff1d(np.concatenate([lo, hi, mid]), np.fromiter(cache, float, len(cache)))
            if len(missing):
                ts = self._t_of_s(missing)
                ts[missing >= self.length] = t_end  # the last node is the curve's own end
                ts[missing <= 0.0] = float(self._breaks[0])
                for s, row in zip(missing, self._exact(ts)):
                    cache[float(s)] = row
            nodes = np.unique(np.concatenate([lo, hi]))
            frames = _unwrap(nodes, np.array([cache[float(s)] for s in nodes]))
            at = dict(zip(nodes.tolist(), frames))
            f0 = np.array([at[s] for s in lo.tolist()])
            f1 = np.array([at[s] for s in hi.tolist()])
            rows = _rows(hi - lo, f0, f1)
            exact = np.array([cache[s] for s in mid.tolist()])
            pos, ang = _midpoint_errors(rows, exact)
            bad = (pos >= tolerance) | (ang >= tolerance)
            if not bad.any():
                break
            if not grid.refine(bad):
                self._refuse(cache)
        self.max_table_error = float(pos.max())
        self._store(grid, rows)

    def _refuse(self, cache: dict[float, np.ndarray]) -> None:
        s = np.fromiter(cache, float, len(cache))
        frames = np.array(list(cache.values()))
        k = int(np.argmax(np.abs(frames[:, 3])))
        t = float(self._t_of_s(s[k:k + 1])[0])
        x, y, _, cc, _ = frames[k]
        raise InvalidParameter(
            self._key, f"a curve whose frame table (tolerance {self._tolerance:.3g}) fits in "
            f"{MAX_INTERVALS} intervals of at least 2^-{MAX_DEPTH} of a cell",
            f"curvature up to {abs(cc):.3g} 1/m (radius {1.0 / max(abs(cc), 1e-300):.3g} m) at t = {t:.6g}, "
            f"point [{x:.6g}, {y:.6g}], on a curve of {self.length:.3g} m (a near-cusp or a hook too "
            "sharp for its size: split the curve there into two segments, or move its control points)")

    def _store(self, grid: "_Grid", rows: np.ndarray) -> None:
        """The table for :meth:`local`: per cell, a row (27 floats) or a binary tree of them."""
        self._cells = grid.cells
        self._inv_h = 1.0 / grid.cell
        self._table = grid.trees(list(map(tuple, rows.tolist())))
        self._node_s = grid.nodes()

    # -- queries -------------------------------------------------------------
    def local(self, u: float) -> PathFrame:
        """The frame at arc length ``u`` [m] from the start, from the table (see the module
        docstring)."""
        x = u * self._inv_h
        k = int(x)
        if k < 0:
            k = 0
        elif k >= self._cells:
            k = self._cells - 1
        x -= k
        row = self._table[k]
        try:
            (x0, x1, x2, x3, x4, x5, y0, y1, y2, y3, y4, y5, p0, p1, p2, p3, p4, p5,
             d1, d2, d3, d4, d5, a2, a3, a4, a5) = row
        except ValueError:  # a refined cell: a binary tree of rows
            row, x = _descend(row, x)
            (x0, x1, x2, x3, x4, x5, y0, y1, y2, y3, y4, y5, p0, p1, p2, p3, p4, p5,
             d1, d2, d3, d4, d5, a2, a3, a4, a5) = row
        return _new(PathFrame, (x0 + x * (x1 + x * (x2 + x * (x3 + x * (x4 + x * x5)))),
                                y0 + x * (y1 + x * (y2 + x * (y3 + x * (y4 + x * y5)))),
                                p0 + x * (p1 + x * (p2 + x * (p3 + x * (p4 + x * p5)))),
                                d1 + x * (d2 + x * (d3 + x * (d4 + x * d5))),
                                a2 + x * (a3 + x * (a4 + x * a5))))

    @property
    def table_nodes(self) -> np.ndarray:
        """Arc lengths [m] of the frame table's nodes, increasing, from 0 to length."""
        return self._node_s.copy()

    def arc_length_at(self, t: float) -> float:
        """The arc length s [m] from the start to the curve parameter ``t`` (clamped to the
        curve's parameter range)."""
        i, x = self._locate(np.array([float(t)]))
        return float(self._cum[i[0]] + _clenshaw(self._series[i], x)[0])


def _descend(tree: tuple, x: float) -> tuple[tuple, float]:
    """The row of the interval of ``tree`` (pairs of halves down to rows) that holds x in
    [0, 1], and x scaled to that interval."""
    while len(tree) == 2:
        x += x
        if x >= 1.0:
            x -= 1.0
            tree = tree[1]
        else:
            tree = tree[0]
    return tree, x


def _clenshaw(coef: np.ndarray, x: np.ndarray) -> np.ndarray:
    """sum_k coef[:, k] T_k(x) for each row of ``coef`` at its own ``x``."""
    b1 = np.zeros_like(x)
    b2 = np.zeros_like(x)
    x2 = 2.0 * x
    for k in range(coef.shape[1] - 1, 0, -1):
        b1, b2 = coef[:, k] + x2 * b1 - b2, b1
    return coef[:, 0] + x * b1 - b2


class _Grid:
    """The intervals of a frame table: ``cells`` uniform cells of ``cell`` metres on [0,
    length], each the root of a binary tree of intervals (a leaf of depth d is 2^-d of its
    cell). Nodes are computed one way only (a dyadic fraction of a cell, times the cell), so
    a node shared by two rounds or two cells is the same float."""

    def __init__(self, length: float):
        self.length = length
        self._uniform(_FIRST_CELLS)

    def _uniform(self, cells: int) -> None:
        self.cells = cells
        self.cell = self.length / cells
        self.k = np.arange(cells, dtype=np.int64)      # each leaf's cell,
        self.num = np.zeros(cells, dtype=np.int64)     # its index among the 2^depth of its cell
        self.depth = np.zeros(cells, dtype=np.int64)   # and its depth, in order along s

    def _s(self, num: np.ndarray, den: np.ndarray) -> np.ndarray:
        s = (num / den) * self.cell
        return np.where(num == self.cells * den, self.length, s)

    def intervals(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arrays of every interval's start, end and midpoint [m], in order."""
        den = np.left_shift(1, self.depth)
        num = self.k * den + self.num
        return self._s(num, den), self._s(num + 1, den), self._s(2 * num + 1, 2 * den)

    def nodes(self) -> np.ndarray:
        """Every node [m], increasing."""
        lo, hi, _ = self.intervals()
        return np.append(lo, hi[-1])

    def refine(self, bad: np.ndarray) -> bool:
        """Refine where the intervals flagged ``bad`` are: double the grid while more than
        1/32 of the intervals of an unrefined grid are bad, else halve each bad interval.
        False when that would exceed :data:`MAX_INTERVALS` or :data:`MAX_DEPTH`."""
        if not self.depth.any() and bad.sum() * 32 > self.cells and self.cells < _MAX_CELLS:
            self._uniform(2 * self.cells)
            return True
        reps = np.where(bad, 2, 1)
        k, num, depth = (np.repeat(a, reps) for a in (self.k, self.num, self.depth))
        second = np.zeros(len(k), dtype=bool)
        second[np.cumsum(reps)[bad] - 1] = True  # the right half of each split interval
        split = np.repeat(bad, reps)
        self.num = np.where(split, 2 * num + second, num)
        self.depth = depth + split
        self.k = k
        return bool(len(k) <= MAX_INTERVALS and self.depth.max() <= MAX_DEPTH)

    def trees(self, rows: list[tuple[float, ...]]) -> list:
        """Per cell, its leaves' ``rows`` (in order) as a binary tree of pairs: a cell that
        is one interval is its row, a split one the pair (left half, right half)."""
        depth = self.depth.tolist()
        pos = 0

        def build(level: int):
            nonlocal pos
            if depth[pos] == level:
                pos += 1
                return rows[pos - 1]
            left = build(level + 1)
            return (left, build(level + 1))

        return [build(0) for _ in range(self.cells)]


def _unwrap(s: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """``frames`` at the increasing nodes ``s`` with psi_t continuous: each step the one
    nearest the trapezoid rule's turn (Cc averaged over the step)."""
    out = frames.copy()
    if len(s) > 1:
        raw = frames[:, 2]
        turn = 0.5 * (frames[1:, 3] + frames[:-1, 3]) * np.diff(s)
        step = turn + (np.diff(raw) - turn + math.pi) % (2.0 * math.pi) - math.pi
        out[1:, 2] = raw[0] + np.cumsum(step)
    return out


def _rows(h: np.ndarray, f0: np.ndarray, f1: np.ndarray) -> np.ndarray:
    """Per interval of length ``h`` [m] between exact frames ``f0`` and ``f1`` (columns x,
    y, psi_t, Cc, dCc/ds): the quintic coefficients in x = (s - s0) / h of x(s), y(s),
    psi_t(s), then those of psi_t'(s) and psi_t''(s) pre-scaled (27 columns)."""
    x0, y0, p0, k0, r0 = f0.T
    x1, y1, p1, k1, r1 = f1.T
    c, sn, c1, s1 = np.cos(p0), np.sin(p0), np.cos(p1), np.sin(p1)
    h2 = h * h
    cols = []
    for a0, d0, b0, a1, d1, b1 in ((x0, c, -k0 * sn, x1, c1, -k1 * s1),
                                   (y0, sn, k0 * c, y1, s1, k1 * c1),
                                   (p0, k0, r0, p1, k1, r1)):
        cols.extend(quintic(a0, h * d0, h2 * b0, a1, h * d1, h2 * b1))
    q = cols[12:]
    cols += [q[1] / h, 2.0 * q[2] / h, 3.0 * q[3] / h, 4.0 * q[4] / h, 5.0 * q[5] / h,
             2.0 * q[2] / h2, 6.0 * q[3] / h2, 12.0 * q[4] / h2, 20.0 * q[5] / h2]
    return np.stack(cols, axis=1)


def _midpoint_errors(rows: np.ndarray, exact: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and tangent-angle [rad] errors of the table ``rows`` at their interval
    midpoints against the ``exact`` frames there."""
    x = np.array([1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125])
    px, py, pp = rows[:, 0:6] @ x, rows[:, 6:12] @ x, rows[:, 12:18] @ x
    pos = np.hypot(px - exact[:, 0], py - exact[:, 1])
    ang = np.abs((pp - exact[:, 2] + math.pi) % (2.0 * math.pi) - math.pi)
    return pos, ang


__all__ = ["MAX_COORDINATE", "MAX_DEPTH", "MAX_INTERVALS", "TabulatedCurve", "curve_points", "quintic"]
