"""Exact cusps of the wheel tracks: where, at zero error, a wheel's instantaneous centre of
rotation crosses the wheel inside a segment, so that its direction of travel reverses.

With wheel reversal the wheel drives backwards through such a point. Without it the wheel
must stop and steer half a turn there: under acceleration bounds a stop, rest to rest, which
T*_acc counts (:func:`steerpath.lower_bound.lower_bound_accel` cuts the path there; the
follower's speed plan does not foresee it yet, docs/controller.md). A junction's own cusps are
found by :func:`steerpath.lower_bound.configuration_jumps`; this module finds the ones
inside a segment, from the zero-error directions dr_i/ds sampled along it and narrowed by
bisection.
"""

from __future__ import annotations

import math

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


def _angles(robot: Robot, path: Path, heading: HeadingProfile, index: int, s: np.ndarray) -> np.ndarray:
    from .lower_bound import _node_angles, _samples, _wheel_geometry

    frames, head = _samples(path, heading, index, s)
    _, d, _, th = _wheel_geometry(robot, frames, head, second=False)
    return _node_angles(d, th)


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
        if m in (a, b) and b - a <= 4.0 * math.ulp(b):
            break
    ends = _angles(robot, path, heading, index, np.array([a, b]))[:, wheel]
    return 0.5 * (a + b) if _turn(ends[0], ends[1]) > 0.5 * math.pi else None


def segment_cusps(robot: Robot, path: Path, heading: HeadingProfile, index: int,
                  spacing: float = SEARCH_SPACING) -> list[float]:
    """The path parameters [m] inside segment ``index`` (more than CUSP_GAP from its ends)
    where some wheel's zero-error direction reverses (``robot`` on ``path`` at the
    ``heading``; the directions sampled every ``spacing`` [m]), sorted: empty for a robot
    with wheel reversal, which needs no stop there."""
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
                    found.append(cusp)
    found.sort()
    return [c for k, c in enumerate(found) if k == 0 or c - found[k - 1] > CUSP_GAP]

