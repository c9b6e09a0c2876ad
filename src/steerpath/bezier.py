"""Bézier curves of any degree, evaluated in the Bernstein basis, tabulated by arc length.

B(t) = sum_i b_{i,n}(t) P_i, t in [0, 1], with b_{i,n}(t) = C(n, i) t^i (1 - t)^(n - i).
The basis values are positive and sum to one, so B(t) is a convex combination of the
control points and its rounding error stays a few ulps of the points' span at any degree
(the power basis with Horner loses about 2^n of it: 7 m at degree 39). They are computed as
exp(log C(n, i) + i log t + (n - i) log(1 - t)) at the lowest degree needed, with
log C(n, i) from the exact integer, and raised one degree at a time by the recurrence
b_{i,k+1} = (1 - t) b_{i,k} + t b_{i-1,k} (convex combinations again). Derivatives are the
Bernstein sums of the hodograph's points: B^(r)(t) = n!/(n - r)! sum_i b_{i,n-r}(t)
Delta^r P_i. Points are taken relative to the first control point, so a curve far from the
origin keeps its relative precision. Units: m.
"""

from __future__ import annotations

import functools
import math
from typing import Sequence

import numpy as np

from .arclength import TabulatedCurve, curve_points
from .errors import check_number

#: rows of the basis evaluated at once (bounds the memory of a high-degree evaluation)
_CHUNK = 1 << 20


@functools.lru_cache(maxsize=64)
def _log_binomials(n: int) -> np.ndarray:
    """log C(n, i) for i = 0..n, each from the exact integer (correctly rounded log)."""
    return np.array([math.log(math.comb(n, i)) for i in range(n + 1)])


def bernstein(n: int, t: np.ndarray) -> np.ndarray:
    """The Bernstein basis of degree ``n`` >= 0 at the parameters ``t`` in [0, 1]: shape
    (len(t), n + 1), rows summing to 1 (see the module docstring)."""
    t = np.asarray(t, dtype=float)
    out = np.zeros((len(t), n + 1))
    if n == 0:
        out[:] = 1.0
        return out
    inner = (t > 0.0) & (t < 1.0)
    out[t <= 0.0, 0] = 1.0
    out[t >= 1.0, n] = 1.0
    ti = t[inner]
    i = np.arange(n + 1, dtype=float)
    exponent = (_log_binomials(n)[None, :] + i[None, :] * np.log(ti)[:, None]
                + (n - i)[None, :] * np.log1p(-ti)[:, None])
    out[inner] = np.exp(exponent)
    return out


def _raise_degree(basis: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The basis one degree higher: b_{i,k+1} = (1 - t) b_{i,k} + t b_{i-1,k}."""
    m, k1 = basis.shape
    out = np.empty((m, k1 + 1))
    u, s = (1.0 - t)[:, None], t[:, None]
    out[:, :k1] = u * basis
    out[:, k1] = 0.0
    out[:, 1:] += s * basis
    return out


class Bezier(TabulatedCurve):
    """Bézier curve of any degree >= 1 through its control ``points`` [m] (world frame),
    reparametrised by arc length (module :mod:`steerpath.arclength`): position and tangent
    angle within ``tolerance`` (default 1e-9 m and rad; at least 16 ulps of the largest
    coordinate) of the exact curve at every table interval's midpoint.

    The curve must be regular (B'(t) != 0) and no sharper than its table can resolve
    (:data:`~steerpath.arclength.MAX_INTERVALS`); ``start`` and ``end`` are the curve's own
    ends B(0) and B(1) (equal to the first and last control points within rounding).
    """

    def __init__(self, points: Sequence[Sequence[float]], tolerance: float = 1e-9):
        pts = curve_points(points, "control points")
        tolerance = check_number(tolerance, "tolerance", "> 0")
        self.points = tuple(pts)
        self.degree = len(pts) - 1
        p = np.array(pts)
        self._origin = pts[0]
        self._rel = p - p[0]
        self._diffs = [self._rel]
        for r in range(1, 4):  # hodograph points Delta^r P, scaled by n!/(n - r)!
            if r <= self.degree:
                prev = self._diffs[-1]
                self._diffs.append((self.degree - r + 1) * np.diff(prev, axis=0))
        self._breaks = np.array([0.0, 1.0])
        self._extent = float(np.abs(p).max())
        self._size = float(np.hypot(*self._rel.T).max())
        self._tabulate(tolerance)

    def _derivatives(self, t: np.ndarray, order: int) -> list[np.ndarray]:
        """[B, B', ..., B^(order)] at the parameters ``t``, each of shape (len(t), 2)."""
        t = np.asarray(t, dtype=float)
        n = self.degree
        if len(t) * (n + 1) > _CHUNK:
            step = max(1, _CHUNK // (n + 1))
            parts = [self._derivatives(t[k:k + step], order) for k in range(0, len(t), step)]
            return [np.concatenate([q[r] for q in parts]) for r in range(order + 1)]
        out: list[np.ndarray | None] = [None] * (order + 1)
        low = max(n - order, 0)
        basis = bernstein(low, t)
        for k in range(low, n + 1):
            r = n - k
            if r <= order:
                out[r] = basis @ self._diffs[r] if r < len(self._diffs) else np.zeros((len(t), 2))
            if k < n:
                basis = _raise_degree(basis, t)
        for r in range(order + 1):
            if out[r] is None:  # beyond the degree: zero
                out[r] = np.zeros((len(t), 2))
        out[0] = out[0] + np.array(self._origin)
        return out

    def point_at_parameter(self, t: float) -> tuple[float, float]:
        """B(t) [m] for the curve parameter ``t`` in [0, 1] (not arc length)."""
        x, y = self._derivatives(np.array([float(t)]), 0)[0][0]
        return float(x), float(y)

    def derivatives_at_parameter(self, t: float) -> tuple[tuple[float, float], ...]:
        """(B(t), B'(t), B''(t), B'''(t)) for the curve parameter ``t`` in [0, 1]: points
        [m] and derivatives in t [m]."""
        return tuple((float(d[0, 0]), float(d[0, 1])) for d in self._derivatives(np.array([float(t)]), 3))

    def __repr__(self) -> str:
        return f"Bezier(points={[list(p) for p in self.points]})"


__all__ = ["Bezier", "bernstein"]
