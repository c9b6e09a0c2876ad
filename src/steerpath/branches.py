"""Choosing each wheel's branch ahead of time under steering-angle limits.

A wheel's direction is the same at φ + k·P (P = π with wheel reversal, the drive sign
flipping with each half turn; else 2π). Inside [min, max] there are one or more such
equivalents, and which one the wheel takes decides how far it can follow the path before its
angle runs into a limit and the robot must stop to unwind it. At a stop (the first command, a
junction, an unwinding) the follower therefore takes, for each wheel, the equivalent whose
zero-error angle trajectory φ_i(s) stays inside the limits the longest, up to the next stop
where the robot halts anyway (ties: the one nearest the wheel's current set-point, the least
steering). Taken at every stop, this furthest-reach rule stops to unwind as rarely as the path
allows (within how far a wheel may steer at a stop; tests/test_angle_limits.py counts the
fewest stops independently).

Pure functions over numpy arrays; the follower calls :func:`choose_branches`.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .heading import HeadingProfile
from .paths import Path
from .robot import ACCEL_LIMIT_ROOM, Robot

#: spacing of the zero-error samples [m] (at most MAX_NODES of them over a stretch: a choice
#: at a stop costs a few ms)
NODE_SPACING = 1e-3
MAX_NODES = 4_000
#: where the next unwinding stop falls within the first sample (a wheel sweeping past its
#: limit near its ICR, hundreds of rad/m), the plan looks again over FINE_WINDOW samples ahead
#: in FINE_NODES, down to samples FINE_SPACING [m] apart
FINE_WINDOW = 4
FINE_NODES = 1_000
FINE_SPACING = 1e-7
#: with acceleration bounds, the robot stops to unwind before a wheel's zero-error angle
#: reaches its limit, where it is still this far [rad] inside (room for the tracking errors;
#: the limits have this much on either side of a flip, robot.ACCEL_LIMIT_ROOM)
UNWIND_MARGIN = 0.5 * ACCEL_LIMIT_ROOM
#: how much further [rad] than one flip (or than the farthest wheel) a wheel may steer at a
#: stop: its set-point's tracking lag behind its direction
BUDGET_SLACK = 0.01
#: how far [rad] a predicted angle may stand past a limit before it counts as outside (the
#: rounding of the samples; the tracking itself clamps each set-point inside)
LIMIT_SLACK = 1e-9


def _flip(robot: Robot) -> float:
    """P [rad]: the turn between two equivalents of a wheel's direction (pi with wheel
    reversal, else 2 pi)."""
    return math.pi if robot.wheel_reversal else 2.0 * math.pi


def zero_error_angles(robot: Robot, path: Path, heading: HeadingProfile, s: np.ndarray) -> np.ndarray:
    """Each wheel's body-frame angle [rad] of its zero-error direction dr_i/ds (``robot`` on
    ``path`` at the ``heading``) at the increasing path parameters ``s`` (m, n), unwrapped
    along s (by P: π with wheel reversal, else 2π) so that it changes continuously where the
    wheel does; a sample exactly at a wheel's singularity repeats the one before it."""
    from .lower_bound import segment_angles

    s = np.asarray(s, dtype=float)
    index = np.array([path.segment_index(float(x)) for x in s[[0, -1]]])
    parts = []
    for k in range(int(index[0]), int(index[1]) + 1):
        lo, hi = path.segment_start(k), path.segment_start(k + 1) if k + 1 < len(path.segments) else math.inf
        on = s[(s >= lo) & (s < hi)] if k < index[1] else s[s >= lo]
        if len(on):
            parts.append(segment_angles(robot, path, heading, k, on))
    phi = np.concatenate(parts)
    for i in range(phi.shape[1]):  # a singular sample repeats the one before (the first: after)
        col = phi[:, i]
        bad = np.isnan(col)
        if bad.all():
            col[:] = 0.0
        elif bad.any():
            good = np.flatnonzero(~bad)
            col[bad] = col[good[np.clip(np.searchsorted(good, np.flatnonzero(bad)) - 1, 0, None)]]
    return np.unwrap(phi, axis=0, period=_flip(robot))


def reach(start: float, relative: np.ndarray, s: np.ndarray, lo: float, hi: float) -> float:
    """How far [m of s] a wheel starting at ``start`` [rad] and turning by ``relative`` (its
    angle minus the first sample's, at ``s``) stays inside [``lo``, ``hi``]: the last sample
    before it first leaves, or s[-1] (and inf) when it never does."""
    path = start + relative
    out = np.flatnonzero((path < lo - LIMIT_SLACK) | (path > hi + LIMIT_SLACK))
    if not len(out):
        return math.inf
    return float(s[max(out[0] - 1, 0)])


def _samples(s0: float, s_end: float, n: int | None = None) -> np.ndarray:
    """The sample parameters [m] of the stretch [s0, s_end) (``n`` of them; default every
    NODE_SPACING, at most MAX_NODES): its last one just left of s_end."""
    if n is None:
        n = int(min(MAX_NODES, max(2, math.ceil((s_end - s0) / NODE_SPACING) + 1)))
    s = np.linspace(s0, s_end, n)
    s[-1] = math.nextafter(s_end, -math.inf)  # the left side of the stop
    return s


def _candidates(target: float, lo: float, hi: float, period: float, span: float) -> list[float]:
    """The equivalents target + k P inside [lo, hi], those within span + P of the target
    (a farther one lasts no longer than a nearer one that never reaches a limit)."""
    first = target - period * math.floor((target - lo) / period)  # the lowest equivalent inside
    k_lo = max(0, math.ceil((target - span - period - first) / period))
    k_hi = min(int((hi - first) // period), math.floor((target + span + period - first) / period))
    return [first + k * period for k in range(k_lo, k_hi + 1)] or [target]


def choose_branches(robot: Robot, path: Path, heading: HeadingProfile, s0: float, s_end: float,
                    targets: Sequence[float], current: Sequence[float] | None = None) -> list[float]:
    """Each wheel's equivalent of ``targets`` [rad] (the directions at ``s0`` [m], each the
    equivalent nearest its set-point inside the limits) whose zero-error trajectory (on
    ``path`` at the ``heading``) stays inside ``robot.steer_angle_limits`` the longest over
    [``s0``, ``s_end``] (the next stop where the robot halts), ties to the one nearest the
    target. With the set-points ``current`` [rad], a wheel steers no further than the farthest
    any wheel steers to its target anyway, or one flip (P) further than to its own target
    (only a flip, when that target already is one; BUDGET_SLACK beyond, for a set-point's
    tracking lag): a flip now saves a stop later, where the flip would cost as much and the
    stop more."""
    if robot.steer_angle_limits is None or not s_end > s0:
        return list(targets)
    s = _samples(s0, s_end)
    relative = zero_error_angles(robot, path, heading, s)
    return _choose(robot, s, relative - relative[0], targets, current)


def _choose(robot: Robot, s: np.ndarray, relative: np.ndarray, targets: Sequence[float],
            current: Sequence[float] | None) -> list[float]:
    """:func:`choose_branches` over the samples ``s`` [m] of the stretch and each wheel's
    zero-error turn since the first, ``relative`` (m, n) [rad]."""
    limits = robot.steer_angle_limits
    period = _flip(robot)
    budget = math.inf if current is None else max(abs(t - c) for t, c in zip(targets, current))
    out = []
    for i, (target, (lo, hi)) in enumerate(zip(targets, limits)):
        candidates = _candidates(target, lo, hi, period, float(np.max(np.abs(relative[:, i]))))
        if current is not None:  # within what some wheel steers anyway, or one flip (P) more
            own = abs(target - current[i])  # than its own turn, unless that already is a flip
            most = max(budget, period if own >= 0.5 * period else own + period) + BUDGET_SLACK
            candidates = [c for c in candidates if abs(c - current[i]) <= most] or [target]
        out.append(max(candidates, key=lambda c: (reach(c, relative[:, i], s, lo, hi), -abs(c - target))))
    return out


def unwinding_stops(robot: Robot, path: Path, heading: HeadingProfile, halts: Sequence[float],
                    margin: float = UNWIND_MARGIN) -> list[float]:
    """Where [m] the ``robot``, following ``path`` and ``heading`` at zero error and choosing
    its branches as the follower does (:func:`choose_branches` at the start, at the ``halts``
    (the stops where it halts anyway, the path end last) and at each of these), must stop to
    unwind a wheel: before the first wheel reaches a limit, where its angle is still
    ``margin`` [rad] inside it (less where the limits are narrower than a flip plus the margin:
    the flipped angle must fit; at the limit, when it never is since the last stop). With
    acceleration bounds the follower brakes for them as for any other stop. A stretch where
    no branch gets any further ends the planning of it (the follower then stops where it must,
    in a period)."""
    from .wheels import within_limits

    limits = robot.steer_angle_limits
    if limits is None:
        return []
    period = _flip(robot)
    out: list[float] = []
    a, current = 0.0, None  # (current: the wheels' predicted angles where the last stretch ended)
    for b in halts:
        angles, choose, window = None, True, None
        while a < b and len(out) < MAX_NODES:
            s = _samples(a, b) if window is None else _samples(a, window, FINE_NODES)
            relative = zero_error_angles(robot, path, heading, s)
            if angles is None:  # the directions here, each the equivalent nearest the wheel's angle
                angles = [float(p) if current is None else float(p + period * round((c - p) / period))
                          for p, c in zip(relative[0], current or relative[0])]
                angles = [within_limits(x, 1.0, lo, hi, robot.wheel_reversal)[0] for x, (lo, hi) in zip(angles, limits)]
            relative -= relative[0]
            if choose:  # (at a stop: the branches chosen there, over the whole stretch)
                angles = _choose(robot, s, relative, angles, current)
            ends = [reach(x, relative[:, i], s, lo, hi) for i, (x, (lo, hi)) in enumerate(zip(angles, limits))]
            first = int(np.argmin(ends))
            if ends[first] == math.inf:  # the stretch (or the fine window) fits
                current = [x + float(relative[-1, i]) for i, x in enumerate(angles)]
                if window is None or window >= b:
                    break
                a, angles, choose, window = float(s[-1]), list(current), False, None  # on, the branches kept
                continue
            k = int(np.searchsorted(s, ends[first]))
            wheel = angles[first] + relative[:k + 1, first]
            lo, hi = limits[first]
            # the room kept to the limit: the margin, or less where the flipped angle would
            # not fit the limits yet (a range narrower than P + margin)
            keep = min(margin, hi - lo - period)
            roomy = np.flatnonzero(np.minimum(wheel - lo, hi - wheel)[1:] >= keep)
            k = int(roomy[-1]) + 1 if len(roomy) else k
            if not s[k] > a:  # the limit within the first sample: look again, finer, or give up
                if window is None and s[1] - s[0] > FINE_SPACING:
                    choose, window = False, min(b, a + FINE_WINDOW * (s[1] - s[0]))
                    continue
                break
            current = [x + float(relative[k, i]) for i, x in enumerate(angles)]
            out.append(float(s[k]))
            a, angles, choose, window = float(s[k]), list(current), True, None
        a = b
    return out


__all__ = ["BUDGET_SLACK", "LIMIT_SLACK", "MAX_NODES", "NODE_SPACING", "UNWIND_MARGIN", "choose_branches", "reach", "unwinding_stops",
           "zero_error_angles"]
