"""The fastest speed profile along a path under velocity and acceleration constraints.

Along the distance d [m] of a grid d_0 < ... < d_K, with x = v^2 and u = dv/dt held over each
interval (so x_k+1 = x_k + 2 (d_k+1 - d_k) u_k, x linear in d), the constraints in canonical
form (:class:`~steerpath.constraints.Canonical`) hold at every node k:

    x_k <= x_max_k                      (first-order bounds)
    |a_kj u_k + b_kj x_k| <= g_j        (second-order bounds, rows j)

This is TOPP-RA's problem (Pham & Pham, "A new approach to time-optimal path
parameterization based on reachability analysis", 2018) and its solution: a backward pass
computes each node's controllable set (the x from which the end condition can still be met),
a forward pass then takes the largest u that stays inside them, so the profile is exactly
feasible at the nodes. With these constraint shapes (one u per row, a >= 0 after a sign
flip) each controllable set is an interval [0, hi_k] whose end is a closed form of
hi_k+1 (:func:`controllable_ends`), so no linear program is solved:

    the u-interval at x is [max_j L_j(x), min_j U_j(x)], L_j = (-g_j - b_j x) / a_j and
    U_j = (g_j - b_j x) / a_j; x is controllable when that interval meets
    [-x / (2 D), (hi_k+1 - x) / (2 D)] (D = d_k+1 - d_k): every lower end below every upper
    end, each pair a condition x <= const.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from .constraints import Canonical


class SpeedProfile(NamedTuple):
    """A speed profile on a grid: ``d`` (K,) [m], ``x`` = v^2 at the nodes [m^2/s^2] and ``u``
    (K - 1,) the acceleration over each interval [m/s^2]; ``ends``, the controllable sets'
    upper ends hi_k (the largest x at node k from which the end condition can be met)."""

    d: np.ndarray
    x: np.ndarray
    u: np.ndarray
    ends: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        """v at the nodes [m/s]."""
        return np.sqrt(self.x)

    @property
    def time(self) -> float:
        """The traversal time [s]: sum over intervals of 2 D / (v_k + v_k+1) (exact for u
        held over each interval); inf where two consecutive nodes are at rest."""
        return interval_time(self.d, self.x)

    def speed_at(self, d: float) -> float:
        """v [m/s] at distance ``d`` [m] (x linear in d between nodes; 0 outside the grid's
        end, the first node's speed before it)."""
        dd = self.d
        if d >= dd[-1]:
            return math.sqrt(max(self.x[-1], 0.0))
        k = max(int(np.searchsorted(dd, d, side="right")) - 1, 0)
        x = self.x[k] + (d - dd[k]) * (self.x[k + 1] - self.x[k]) / (dd[k + 1] - dd[k])
        return math.sqrt(max(x, 0.0))


def interval_time(d: np.ndarray, x: np.ndarray) -> float:
    """Traversal time [s] of the profile x = v^2 on the grid ``d`` [m], x linear in d."""
    v = np.sqrt(np.maximum(x, 0.0))
    den = v[1:] + v[:-1]
    step = np.diff(d)
    if np.any((den == 0.0) & (step > 0.0)):
        return math.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.sum(np.where(step > 0.0, 2.0 * step / den, 0.0)))


#: a row's |a| below this is 0 (the rounding of a rate that is 0, e.g. a yaw rate kb of
#: 1e-320 where the heading stops turning: g / a and b / a would overflow)
FLAT_ROW = 1e-150


def _normalised(c: Canonical) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rows with a >= 0 (a row and its negation are one constraint; a = 0 below
    FLAT_ROW), and x_max tightened by the rows with a = 0 (|b x| <= g: a velocity-like limit,
    e.g. a wheel at the ICR)."""
    sign = np.where(c.a < 0.0, -1.0, 1.0)
    a, b = c.a * sign, c.b * sign
    a = np.where(a < FLAT_ROW, 0.0, a)
    g = np.broadcast_to(c.g, a.shape)
    flat = a <= 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        limit = np.where(flat & (b != 0.0), g / np.abs(b), math.inf)
    x_max = np.minimum(c.x_max, limit.min(axis=1) if a.shape[1] else math.inf)
    return x_max, a, b, g


@functools.lru_cache(maxsize=None)
def _pairs(m: int) -> tuple[np.ndarray, np.ndarray]:
    """The index pairs (j, i), j < i, of m rows."""
    return np.triu_indices(m, 1)


def _stage_caps(a: np.ndarray, b: np.ndarray, g: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Per node, the largest x at which the u-interval is not empty (every L_j <= U_m) and
    u >= -x / (2 D) is possible (every U_m >= -x / (2 D)); both independent of the next
    node's set. ``steps``: D per node (the last node's is its own: it has no transition)."""
    k, m = a.shape
    caps = np.full(k, math.inf)
    if m == 0:
        return caps
    live = a > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(live, b / a, 0.0)
        f = np.where(live, g / a, math.inf)
        # pairs: x (e_m - e_j) <= f_m + f_j, each pair once, as x |e_m - e_j| <= f_m + f_j
        # (half the work of both orders: controllable_ends of a horizon 1.7 -> 1.4 ms)
        j, i = _pairs(m)
        gap = np.abs(e[:, j] - e[:, i])
        with np.errstate(over="ignore"):  # (a cap past the float range is none: inf)
            lim = np.where((gap > 0.0) & live[:, j] & live[:, i], (f[:, j] + f[:, i]) / gap, math.inf)
        caps = np.minimum(caps, lim.min(axis=1, initial=math.inf))
        # x (2 D b_m - a_m) <= 2 D g_m
        two = 2.0 * steps[:, None]
        den = two * b - a
        lim2 = np.where(live & (den > 0.0), two * g / den, math.inf)
        caps = np.minimum(caps, lim2.min(axis=1))
    return caps


def interpolated(canonical: Canonical, d: np.ndarray) -> Canonical:
    """``canonical`` on the grid ``d`` [m] in TOPP-RA's first-order interpolation scheme:
    every node also keeps the next node's rows, at the interval's u and the next node's x = x_k + 2 D u, i.e. |(a_k+1 + 2 D
    b_k+1) u + b_k+1 x_k| <= g (the last node keeps its own twice). Where the rates change
    fast within an interval (the end of a path that turns), a profile held only at the
    nodes' own rows (collocation) would meet the next node too fast."""
    a, b = canonical.a, canonical.b
    if a.shape[1] == 0:
        return canonical
    steps = np.append(np.diff(np.asarray(d, dtype=float)), 0.0)[:, None]
    a_next, b_next = np.vstack([a[1:], a[-1:]]), np.vstack([b[1:], b[-1:]])
    return Canonical(canonical.x_max, np.hstack([a, a_next + 2.0 * steps * b_next]),
                     np.hstack([b, b_next]), np.concatenate([canonical.g, canonical.g]))


def controllable_ends(canonical: Canonical, d: np.ndarray, x_end: float = 0.0) -> np.ndarray:
    """The upper ends hi_k [m^2/s^2] of the controllable sets [0, hi_k] on the grid ``d`` [m]
    under ``canonical``, for the end condition x_K <= ``x_end`` (the backward pass)."""
    x_max, a, b, g = _normalised(canonical)
    n = len(d)
    steps = np.append(np.diff(d), 0.0)
    cap = np.minimum(x_max, _stage_caps(a, b, g, steps))
    live = a > 0.0
    two = 2.0 * steps
    # x (a_j - 2 D b_j) <= a_j hi + 2 D g_j: x <= alpha_j hi + beta_j where a_j - 2 D b_j > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        c = a - two[:, None] * b
        use = live & (c > 0.0)
        alpha = np.where(use, a / c, 0.0)
        beta = np.where(use, two[:, None] * g / c, math.inf)
    # The recursion runs on Python lists: numpy calls per node cost more than its 16 rows
    # (controllable_ends of a horizon 1.4 -> 1.0 ms). Rows not used are 0 hi + inf; from
    # hi = inf no row binds (numpy's nan from 0 inf left top as it was too).
    caps, alphas, betas, has_rows = cap.tolist(), alpha.tolist(), beta.tolist(), use.any(axis=1).tolist()
    ends = [0.0] * n
    hi = ends[-1] = min(caps[-1], x_end)
    for k in range(n - 2, -1, -1):
        top = caps[k]
        if has_rows[k] and hi < math.inf:  # (without such rows any x can brake to the next set at once)
            top = min(top, min([p * hi + q for p, q in zip(alphas[k], betas[k])]))
        hi = ends[k] = max(top, 0.0)
    return np.array(ends)


def plan(canonical: Canonical, d: np.ndarray, x_start: float = 0.0, x_end: float = 0.0) -> SpeedProfile:
    """The fastest profile on the grid ``d`` [m] from x_0 <= ``x_start`` to x_K <= ``x_end``
    (x = v^2 [m^2/s^2]) under ``canonical``: the controllable sets (backward), then the
    largest admissible u at every node that stays inside them (forward). Where ``x_start``
    lies outside the first set (too fast to stop in time) the profile starts at its end."""
    d = np.asarray(d, dtype=float)
    ends = controllable_ends(canonical, d, x_end)
    _, a, b, g = _normalised(canonical)
    live = a > 0.0
    n = len(d)
    x = np.empty(n)
    u = np.empty(max(n - 1, 0))
    x[0] = min(x_start, ends[0])
    with np.errstate(divide="ignore", invalid="ignore"):
        upper = np.where(live, 1.0 / a, 0.0)
    for k in range(n - 1):
        step = d[k + 1] - d[k]
        xk = x[k]
        top = (ends[k + 1] - xk) / (2.0 * step)
        if live[k].any():
            top = min(top, float(np.min(np.where(live[k], (g[k] - b[k] * xk) * upper[k], math.inf))))
        u[k] = top
        x[k + 1] = max(xk + 2.0 * step * top, 0.0)
    return SpeedProfile(d, x, u, ends)


def ramp_rate(remaining: float, previous: float, limit: float, accel: float, dt: float) -> float:
    """The rate [unit/s] for the coming period ``dt`` [s] of a motion that must still cover
    ``remaining`` >= 0 [unit] and stop there, time-optimally in discrete time: the largest w
    with w <= ``limit``, w <= ``previous`` + accel dt and w^2 <= (accel dt)^2 + 2 accel
    (remaining - w dt), i.e. from where the period ends it can still brake at ``accel`` to a
    last period of at most accel dt; w = remaining / dt when that lands (then w <= accel dt,
    and the step to rest keeps the bound too). Never below previous - accel dt. ``accel``
    inf: min(limit, remaining / dt)."""
    land = remaining / dt
    if accel == math.inf:
        return land if land < limit else limit
    step = accel * dt
    # min(limit, previous + step, braking, land) and max(w, previous - step) as comparisons, in
    # the same order: this runs per wheel every period under acceleration bounds (0.36 -> 0.16 us)
    w = limit
    rise = previous + step
    if rise < w:
        w = rise
    braking = math.sqrt(2.0 * step * step + 2.0 * accel * remaining) - step
    if braking < w:
        w = braking
    if land < w:
        w = land
    fall = previous - step
    return fall if fall > w else w


__all__ = ["SpeedProfile", "controllable_ends", "interpolated", "interval_time", "plan", "ramp_rate"]
