"""Exact cusps of the wheel tracks: where, at zero error, a wheel's instantaneous centre of
rotation crosses the wheel inside a segment, so that its direction of travel reverses.

With wheel reversal the wheel drives backwards through such a point. Without it the wheel
must stop and steer half a turn there: under acceleration bounds a stop, rest to rest, which
T*_acc counts (:func:`steerpath.lower_bound.lower_bound_accel` cuts the path there) and the
follower plans for, that wheel held about it (:func:`hold_windows`, docs/controller.md,
"Steering set-points"). A junction's own cusps are
found by :func:`steerpath.lower_bound.configuration_jumps`; this module finds the ones
inside a segment, from the zero-error directions dr_i/ds sampled along it and narrowed by
bisection.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .heading import HeadingProfile
from .paths import Path
from .robot import Robot

#: spacing [m] of the samples in which a wheel's direction is searched for a reversal
SEARCH_SPACING = 1e-3
#: a reversal is narrowed to a bracket this wide [m]; one still turning the wheel by more
#: than a quarter turn across it is an exact cusp (a wheel turning that fast would need to
#: stand still: a fast turn near, not through, the ICR spreads over the bracket)
CUSP_WIDTH = 1e-10
#: most samples evaluated at once
CHUNK = 20_000
#: how far [m] either side of a cusp its two directions are taken (a node exactly on it has
#: none: dr_i/ds = 0)
CUSP_GAP = 1e-9
#: how far [m] from a cusp the zero-error rates of the nodes next to it are evaluated: the
#: rounding of dr_i/ds (about 1e-16), divided by |dr_i/ds|^2 in the steering rate, would make
#: it hundreds of rad/m at CUSP_GAP; here it stays below 1e-4 rad/m (the rates are smooth
#: through the cusp)
CUSP_EVAL = 1e-6


def _angles(robot: Robot, path: Path, heading: HeadingProfile, index: int, s: np.ndarray) -> np.ndarray:
    from .lower_bound import segment_angles  # (lower_bound imports this module)

    return segment_angles(robot, path, heading, index, s)


def _turn(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|b - a| modulo 2 pi, in [0, pi] (NaN where either is)."""
    return np.abs((b - a + math.pi) % (2.0 * math.pi) - math.pi)


def _narrowed(robot: Robot, path: Path, heading: HeadingProfile, index: int, wheel: int, a: float,
              b: float) -> float | None:
    """The cusp of ``wheel`` between a and b [m] (its direction at a and at b more than a
    quarter turn apart), or None where the turn is a fast rotation rather than a reversal."""
    phi_a = _angles(robot, path, heading, index, np.array([a]))[0, wheel]
    while b - a > CUSP_WIDTH:
        m = 0.5 * (a + b)
        phi_m = _angles(robot, path, heading, index, np.array([m]))[0, wheel]
        if math.isnan(phi_m):  # exactly on it
            return m
        if _turn(phi_a, phi_m) <= 0.5 * math.pi:
            a = m
        else:
            b = m
        if b - a <= 4.0 * math.ulp(b):  # (as fine as the floats go: far from the origin)
            break
    ends = _angles(robot, path, heading, index, np.array([a, b]))[:, wheel]
    return 0.5 * (a + b) if _turn(ends[0], ends[1]) > 0.5 * math.pi else None


def segment_cusps(robot: Robot, path: Path, heading: HeadingProfile, index: int,
                  spacing: float = SEARCH_SPACING) -> list[float]:
    """The path parameters [m] inside segment ``index`` (more than CUSP_GAP from its ends)
    where some wheel's zero-error direction reverses (``robot`` on ``path`` at the
    ``heading``; the directions sampled every ``spacing`` [m]), sorted: empty for a robot
    with wheel reversal, which needs no stop there."""
    return [c for c, _ in _merged(_wheel_cusps(robot, path, heading, index, spacing))]


def cusp_stops(robot: Robot, path: Path, heading: HeadingProfile) -> list[tuple[float, int, tuple[int, ...]]]:
    """Every segment's cusps (:func:`segment_cusps`, ``robot`` on ``path`` at the ``heading``)
    as (s [m], segment index, the indices of the wheels whose tracks reverse there)."""
    return [(c, k, wheels) for k in range(len(path.segments))
            for c, wheels in _merged(_wheel_cusps(robot, path, heading, k, SEARCH_SPACING))]


def _wheel_cusps(robot: Robot, path: Path, heading: HeadingProfile, index: int,
                 spacing: float) -> list[tuple[float, int]]:
    """(s [m], wheel) of each wheel's cusps inside segment ``index``, sorted."""
    if robot.wheel_reversal:
        return []
    start = path.segment_start(index)
    end = start + path.segments[index].length
    if end - start <= 2.0 * CUSP_GAP:
        return []
    n = max(2, int(math.ceil((end - start) / spacing))) + 1
    found = []
    for lo in range(0, n - 1, CHUNK):  # (chunks sharing their end node: memory flat in the length)
        k = np.arange(lo, min(lo + CHUNK, n - 1) + 1)
        s = start + (end - start) * k / (n - 1)
        s[k == 0], s[k == n - 1] = start + CUSP_GAP, end - CUSP_GAP
        phi = _angles(robot, path, heading, index, s)
        for wheel in range(robot.n_wheels):
            good = np.flatnonzero(~np.isnan(phi[:, wheel]))  # (a node exactly on a cusp is bridged)
            turns = _turn(phi[good[:-1], wheel], phi[good[1:], wheel])
            for j in np.flatnonzero(turns > 0.5 * math.pi):
                cusp = _narrowed(robot, path, heading, index, wheel, float(s[good[j]]), float(s[good[j + 1]]))
                if cusp is not None:
                    found.append((cusp, wheel))
    return sorted(found)


def _merged(found: list[tuple[float, int]]) -> list[tuple[float, tuple[int, ...]]]:
    """Cusps within CUSP_GAP of the one before as one, with all their wheels."""
    out: list[tuple[float, tuple[int, ...]]] = []
    for c, wheel in found:
        if out and c - out[-1][0] <= CUSP_GAP:
            out[-1] = (out[-1][0], tuple(sorted({*out[-1][1], wheel})))
        else:
            out.append((c, (wheel,)))
    return out


#: how far [m] before and after a cusp its wheel is held (:func:`steerpath.wheels.held_wheels`):
#: within it the wheel's direction follows the tracking errors rather than the path, and the
#: wheel rolls at most |dr_i/ds| <= about CUSP_WINDOW |d2r_i/ds2| per unit v
CUSP_WINDOW = 1e-3


def hold_windows(stops: list[tuple[float, int, tuple[int, ...]]]) -> list[tuple[float, float, tuple[int, ...]]]:
    """(from, to [m], wheels) of each cusp in ``stops`` (:func:`cusp_stops`): CUSP_WINDOW
    either side of it."""
    return [(c - CUSP_WINDOW, c + CUSP_WINDOW, wheels) for c, _, wheels in stops]


#: the largest tracking errors xe, ye [m] and theta_e [rad] at which a cusp is taken as exact
#: (its wheel held, and turned half a turn at the stop): with larger ones the ICR misses the
#: wheel by as much, and the wheel's own direction tells whether it must turn
CUSP_ERROR = 1e-4


def held_at(windows: list[tuple[float, float, tuple[int, ...]]], s: float, n: int,
            errors: Sequence[float]) -> tuple[bool, ...] | None:
    """Per wheel of ``n``, whether it is held at the path parameter ``s`` [m] (inside one of
    the ``windows`` of its cusps, with the tracking ``errors`` (xe, ye, theta_e, ...) within
    CUSP_ERROR: :func:`exact`); None where none is."""
    return within_windows(windows, s, n) if exact(errors) else None


#: most samples per segment in which :func:`near_passes` looks for the dips of |dr_i/ds| (a
#: longer segment is sampled more coarsely than SEARCH_SPACING: cost and memory stay bounded)
PASS_SEARCH_NODES = 200_000
#: a dip whose least |dr_i/ds| is below this is an exact pass (the ICR through the wheel, to
#: rounding): its direction there is not defined
PASS_EXACT = 1e-9


def near_passes(robot: Robot, path: Path, heading: HeadingProfile) -> list[tuple[float, float, tuple[int, ...]]]:
    """(from, to [m], (wheel,)) of each stretch where, at zero error, a wheel of ``robot``
    (with wheel reversal; none without) on ``path`` at the ``heading`` passes next to its
    ICR by the path's own design: its |dr_i/ds| dips below twice wheels.ICR_ZONE (sampled
    every SEARCH_SPACING, or at PASS_SEARCH_NODES per segment, whichever is coarser), not
    to 0 (PASS_EXACT), and its direction at the dip's least |dr_i/ds| is more than an eighth
    of a turn, modulo pi, from the one where the dip starts or ends (it turns half a turn
    through the dip, a quarter of it by the middle); a dip cut by a junction or by the end of
    a CHUNK of samples, whose turn is not seen whole, is taken as one unless exact. There the follower steers it through as T* does, at
    the steering bound. An exact pass only flips the direction; one that the tracking errors
    make near is taken along dw_i/dd (wheels.ICR_ZONE)."""
    from .lower_bound import segment_directions  # (lower_bound imports this module)
    from .wheels import ICR_ZONE

    if not robot.wheel_reversal:
        return []
    found = []
    for index, segment in enumerate(path.segments):
        start = path.segment_start(index)
        n = min(max(2, int(math.ceil(segment.length / SEARCH_SPACING))), PASS_SEARCH_NODES) + 1
        for lo in range(0, n - 1, CHUNK):  # (chunks sharing their end node)
            s = start + segment.length * np.arange(lo, min(lo + CHUNK, n - 1) + 1) / (n - 1)
            d, _ = segment_directions(robot, path, heading, index, s)
            low = np.hypot(d[..., 0], d[..., 1]) < 2.0 * ICR_ZONE
            for wheel in range(robot.n_wheels):
                for a, b in _runs(low[:, wheel]):
                    s0, s1 = float(s[max(a - 1, 0)]), float(s[min(b + 1, len(s) - 1)])
                    # a dip cut by a junction or a chunk's end continues beyond: its turn is not
                    # seen whole, so it counts as designed unless exact (at the path's ends what
                    # is seen is all there is)
                    first, last = a == 0 and lo == 0, b == len(s) - 1 and lo + len(s) == n
                    cut = ((a == 0 and not (first and index == 0))
                           or (b == len(s) - 1 and not (last and index == len(path.segments) - 1)))
                    if _designed(lambda x: segment_directions(robot, path, heading, index, np.array([x]))[0][0, wheel],
                                 s0, s1, cut):
                        found.append((s0, s1, (wheel,)))
    return sorted(found)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def _designed(direction, s0: float, s1: float, cut: bool = False) -> bool:
    """Whether the dip of |``direction(s)``| (a 2-vector) on [s0, s1] is a near pass by
    design (see :func:`near_passes`): its least magnitude found by golden-section search;
    a dip ``cut`` by a segment's end is, unless exact."""
    norm = lambda x: float(np.hypot(*direction(x)))  # noqa: E731
    a, b = s0, s1
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    c, e = b - g * (b - a), a + g * (b - a)
    fc, fe = norm(c), norm(e)
    while b - a > 4.0 * math.ulp(max(abs(a), abs(b), 1.0)):
        if fc < fe:
            b, e, fe = e, c, fc
            c = b - g * (b - a)
            fc = norm(c)
        else:
            a, c, fc = c, e, fe
            e = a + g * (b - a)
            fe = norm(e)
    middle = 0.5 * (a + b)
    if norm(middle) < PASS_EXACT:
        return False
    if cut:
        return True
    xm, ym = direction(middle)
    for x0, y0 in (direction(s0), direction(s1)):  # (either side: a dip the path's end cuts)
        turn = (math.atan2(ym, xm) - math.atan2(y0, x0) + 0.5 * math.pi) % math.pi - 0.5 * math.pi
        if abs(turn) > 0.25 * math.pi:
            return True
    return False


def within_windows(windows: list[tuple[float, float, tuple[int, ...]]], s: float, n: int) -> tuple[bool, ...] | None:
    """Per wheel of ``n``, whether ``s`` [m] lies in one of its ``windows`` ((from, to,
    wheels)); None where it lies in none."""
    hit = {w for lo, hi, wheels in windows if lo <= s <= hi for w in wheels}
    return tuple(i in hit for i in range(n)) if hit else None


def exact(errors: Sequence[float]) -> bool:
    """Whether the tracking ``errors`` (xe, ye [m], theta_e [rad], ...) are within CUSP_ERROR,
    so that a cusp at zero error is one for the robot too."""
    return abs(errors[0]) <= CUSP_ERROR and abs(errors[1]) <= CUSP_ERROR and abs(errors[2]) <= CUSP_ERROR
