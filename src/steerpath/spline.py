"""A smooth curve through waypoints: the quintic spline of least third-derivative energy.

Through the points P_0..P_N, parametrised by chord length tau (tau_i - tau_(i-1) =
|P_i - P_(i-1)|), each piece a quintic; its value, first and second derivatives at the
points are shared by the pieces on both sides, and the derivatives there are chosen to
minimise E = integral |d^3 P / d tau^3|^2 d tau over the whole curve. The minimiser is C4
in tau at every interior point (the stationarity conditions of E are the continuity of
P''' and P''''), so the curve is curvature continuous (G2) and so is the curvature's
rate (G3): a robot crosses the waypoints without a stop.

End conditions: P'' = 0 at both ends (zero curvature there, so the spline meets a line or
a stop smoothly); an end direction, when given, sets the unit tangent dP/dtau there, else
that tangent is free (chosen by E too). E's Hessian in the unknown derivatives is symmetric
positive definite and banded; it is solved by a banded Cholesky factorisation in O(N).
Units: m, rad.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .arclength import TabulatedCurve, curve_points, quintic
from .errors import InvalidParameter, check_number, describe

_HALF_BAND = 3  # unknowns (d_k, a_k) per point: the energy couples neighbours only


def _energy_matrix() -> np.ndarray:
    """G (6 x 6): the integral over u in [0, 1] of |p'''(u)|^2 = q^T G q for the quintic p
    with p, p', p'' = q[0:3] at 0 and q[3:6] at 1."""
    m3 = np.array([quintic(*e)[3:] for e in np.eye(6)]).T  # q -> (c3, c4, c5)
    # p''' = 6 c3 + 24 c4 u + 60 c5 u^2; Gram matrix of those three terms over [0, 1]
    gram = np.array([[36.0, 72.0, 120.0], [72.0, 192.0, 360.0], [120.0, 360.0, 720.0]])
    return m3.T @ gram @ m3


_G = _energy_matrix()


def _band_cholesky_solve(band: list[list[float]], rhs: np.ndarray) -> np.ndarray:
    """Solve A x = ``rhs`` (shape (n, k)) for the symmetric positive definite A given by its
    lower ``band``: band[j][i] = A[i, i - j], j = 0.._HALF_BAND."""
    n = len(band[0])
    w = _HALF_BAND
    low = [[0.0] * n for _ in range(w + 1)]  # low[j][i] = L[i, i - j]
    for i in range(n):
        for j in range(min(i, w), -1, -1):  # column c = i - j
            c = i - j
            acc = band[j][i]
            for k in range(1, w - j + 1):  # L[i, c - k] L[c, c - k]
                if c - k < 0:
                    break
                acc -= low[j + k][i] * low[k][c]
            if j == 0:
                if not acc > 0.0:
                    raise InvalidParameter("points", "points for which the spline's system is "
                                           "positive definite", "a singular system (points too close together?)")
                low[0][i] = math.sqrt(acc)
            else:
                low[j][i] = acc / low[0][c]
    x = np.array(rhs, dtype=float)
    for i in range(n):  # L y = b
        for j in range(1, min(i, w) + 1):
            x[i] -= low[j][i] * x[i - j]
        x[i] /= low[0][i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        for j in range(1, min(n - 1 - i, w) + 1):
            x[i] -= low[j][i + j] * x[i + j]
        x[i] /= low[0][i]
    return x


def _solve_derivatives(points: np.ndarray, h: np.ndarray, fixed: dict[int, np.ndarray]) -> np.ndarray:
    """d P / d tau and d2 P / d tau2 at every point (shape (N + 1, 2, 2): [k, order - 1, xy])
    minimising the energy, with the unknowns in ``fixed`` (index 2k: first derivative at
    point k, 2k + 1: second) held at the given values."""
    size = 2 * len(points)
    dense_band = np.zeros((_HALF_BAND + 1, size))
    rhs = np.zeros((size, 2))
    for i, hi in enumerate(h):
        scale = np.array([1.0, hi, hi * hi, 1.0, hi, hi * hi])
        g = _G * np.outer(scale, scale) / hi**5
        idx = [2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3]  # unknowns of q[1], q[2], q[4], q[5]
        cols = [1, 2, 4, 5]
        f = np.zeros((6, 2))
        f[0], f[3] = points[i], points[i + 1]
        for a, ia in zip(cols, idx):
            rhs[ia] -= g[a] @ f
            for b, ib in zip(cols, idx):
                if ib <= ia:
                    dense_band[ia - ib, ia] += g[a, b]
    free = [k for k in range(size) if k not in fixed]
    where = {k: n for n, k in enumerate(free)}
    value = np.zeros((size, 2))
    for k, v in fixed.items():
        value[k] = v
    band = [[0.0] * len(free) for _ in range(_HALF_BAND + 1)]
    b = np.zeros((len(free), 2))
    for row in range(size):
        for j in range(_HALF_BAND + 1):
            col = row - j
            if col < 0:
                continue
            a = dense_band[j, row]
            if row in where and col in where:
                r, c = where[row], where[col]
                band[r - c][r] += a  # fixed unknowns are never between free ones here
            elif row in where:
                rhs[row] -= a * value[col]
            elif col in where:
                rhs[col] -= a * value[row]
    for k, n in where.items():
        b[n] = rhs[k]
    value[free] = _band_cholesky_solve(band, b)
    return value.reshape(len(points), 2, 2)


class Spline(TabulatedCurve):
    """The smooth curve through ``points`` [m] (two or more, consecutive ones distinct):
    the quintic spline of the module docstring, tabulated by arc length like a
    :class:`~steerpath.bezier.Bezier` (position and tangent angle within ``tolerance``, m
    and rad, at every table interval's midpoint).

    ``start_direction`` / ``end_direction`` [rad] (world frame, CCW), optional: the tangent
    angle at the first / last point; None leaves it free. The curvature is zero at both ends
    and continuous, with its rate, everywhere: one segment with no junction inside.
    """

    degree = 5

    def __init__(self, points: Sequence[Sequence[float]], start_direction: float | None = None,
                 end_direction: float | None = None, tolerance: float = 1e-9):
        pts = curve_points(points, "points")
        tolerance = check_number(tolerance, "tolerance", "> 0")
        given = [None if d is None else check_number(d, key)
                 for d, key in ((start_direction, "start_direction"), (end_direction, "end_direction"))]
        self.points = tuple(pts)
        self.directions: tuple[float | None, float | None] = (given[0], given[1])
        p = np.array(pts)
        rel = p - p[0]
        h = np.hypot(*np.diff(rel, axis=0).T)
        for i, hi in enumerate(h):
            if hi < 1e-9 * max(1.0, float(np.abs(rel).max())):
                raise InvalidParameter(f"points[{i + 1}]", f"a point different from points[{i}]",
                                       describe(list(pts[i + 1])))
        fixed = {1: np.zeros(2), 2 * len(pts) - 1: np.zeros(2)}  # P'' = 0 at both ends
        for k, d in ((0, given[0]), (2 * len(pts) - 2, given[1])):
            if d is not None:
                fixed[k] = np.array([math.cos(d), math.sin(d)])
        deriv = _solve_derivatives(rel, h, fixed)
        self._coef = self._pieces(rel, h, deriv)
        self._origin = pts[0]
        self._breaks = np.arange(len(pts), dtype=float)
        self._extent = float(np.abs(p).max())
        self._size = float(np.hypot(*rel.T).max())
        self._tabulate(tolerance)

    @staticmethod
    def _pieces(rel: np.ndarray, h: np.ndarray, deriv: np.ndarray) -> np.ndarray:
        """Per piece, the quintic's coefficients in u = (tau - tau_i) / h_i, shape (N, 6, 2)."""
        d, a = deriv[:, 0], deriv[:, 1]
        hh = h[:, None]
        c = quintic(rel[:-1], hh * d[:-1], hh * hh * a[:-1], rel[1:], hh * d[1:], hh * hh * a[1:])
        return np.stack(c, axis=1)

    def _derivatives(self, t: np.ndarray, order: int) -> list[np.ndarray]:
        """[P, dP/dt, ..., d^order P / dt^order] at the parameters ``t`` in [0, N] (piece i
        is t in [i, i + 1]), each of shape (len(t), 2)."""
        t = np.asarray(t, dtype=float)
        i = np.clip(np.floor(t).astype(np.int64), 0, len(self._coef) - 1)
        u = (t - i)[:, None]
        c = self._coef[i]  # (m, 6, 2)
        out = []
        for r in range(order + 1):
            acc = np.zeros((len(t), 2))
            for j in range(5, r - 1, -1):  # Horner on the r-th derivative's coefficients
                acc = acc * u + c[:, j] * (math.factorial(j) / math.factorial(j - r))
            out.append(acc)
        out[0] = out[0] + np.array(self._origin)
        return out

    def __repr__(self) -> str:
        return (f"Spline(points={[list(p) for p in self.points]}, start_direction={self.directions[0]}, "
                f"end_direction={self.directions[1]})")


__all__ = ["Spline"]
