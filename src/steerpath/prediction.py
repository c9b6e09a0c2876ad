"""The closed loop predicted along the distance travelled, independent of the speed.

Every state rate of the closed loop is the base speed v times a term of the feedback law
(docs/controller.md, "Control laws"): per metre d that Q travels, the pose moves by
(cos psi_v, sin psi_v, kb) and the target by ks. So the closed-loop path as a function of d
does not depend on v, and integrating it at unit speed (:class:`Predictor`) gives the rates
per unit v of every wheel ahead (drive speed signed along the wheel's axis, steering rate),
from which the speed planner takes the canonical form of every constraint. The integration
is Heun's (second order, a step of ``step`` metres), landing exactly on the next stop.
"""

from __future__ import annotations

import math
import operator
from typing import NamedTuple, Sequence

import numpy as np

from .commands import Gains
from .constraints import RateProfile
from .feedback import control_terms
from .geometry import Pose2d
from .heading import HeadingProfile
from .paths import Path
from .cusps import held_at, within_windows
from .wheels import facing, held_wheels, wheel_pass


#: a prediction step over which the speed bound changes by more than this fraction is taken
#: again, halved (see Predictor.run)
REFINE = 0.1
#: a target this close to a stop (relative: times max(1, s) [m]) is on it: the rest is the
#: rounding of s + ks v dt (the follower lands there, the prediction too)
LANDING_ROUNDING = 1e-12
#: before a stop where the robot halts (the path end), a step is at most the target's distance
#: to it over this many (down to step / 64): the braking there is resolved even when the
#: horizon is far longer than the rest of the path (slow acceleration bounds, fast drives)
HALT_NODES = 16


class Prediction(NamedTuple):
    """The closed loop ahead at unit speed, on nodes of the distance d [m] (from the state
    it started in): ``profile`` the rates per unit v there (:class:`RateProfile`, slopes by
    differences within each stretch between stops), ``errors`` (K, 3) the predicted xe, ye
    [m] and theta_e [rad], ``stops`` the node indices where the target stands on a stop it
    passes (a jump of the rates: the speed is capped there), ``end`` the stop index the
    prediction ended on (None: it ended at its horizon), ``s`` (K,) the target's arc length
    [m] at each node."""

    profile: RateProfile
    errors: np.ndarray
    stops: list[tuple[int, int]]
    end: int | None
    s: np.ndarray


class Predictor:
    """Integrates the closed loop at unit speed for one follower: its ``path``, ``heading``,
    ``gains``, wheel positions ``wheels`` (l_i [m], body frame), wheel ``reversal``, and its
    ``stops`` ((s [m], next segment) in order, the path end last, as
    :func:`steerpath.manoeuvres.plan_stops`) with ``halts``: for each stop, whether the robot
    must come to rest there (its wheel configuration jumps; the path end), and the wheels'
    steering-angle limits ``angle_limits`` (None: none) and the ``holds`` (from, to [m],
    wheels) where a wheel next to an exact cusp of its track is held
    (:func:`steerpath.cusps.hold_windows`), and the ``passes`` (from, to [m], wheels) where
    the path itself passes a wheel next to its ICR (:func:`steerpath.cusps.near_passes`)."""

    def __init__(self, path: Path, heading: HeadingProfile, gains: Gains, wheels: Sequence[tuple[float, float]],
                 reversal: bool, stops: Sequence[tuple[float, int | None]], halts: Sequence[bool],
                 angle_limits: Sequence[tuple[float, float]] | None = None, holds: Sequence = (),
                 passes: Sequence = ()):
        self.path, self.heading, self.gains = path, heading, gains
        self.angle_limits = angle_limits
        self.holds, self.passes = list(holds), list(passes)
        self.wheels, self.reversal = tuple(wheels), reversal
        self.stops, self.halts = list(stops), list(halts)
        self._segment_end = [path.segment_start(k) + seg.length for k, seg in enumerate(path.segments)]
        self._points: dict[int, tuple[float, float]] = {}  # (see halt_distance)

    def halt_distance(self, x: float, y: float, s: float, stop_index: int) -> float:
        """About how far [m] Q at (``x``, ``y``) (world frame) travels before its target,
        at ``s`` [m] before stop ``stop_index``, lands on the next stop where the robot halts
        (the path end at the latest), where a prediction ends: at least the target's arc
        length to it, or the straight line from Q to it where that is longer (Q far behind)."""
        last = len(self.stops) - 1
        k = stop_index if self.halts[stop_index] else next(
            (j for j in range(min(stop_index, last), last) if self.halts[j]), last)
        point = self._points.get(k)
        if point is None:
            f = self.path.frame(self.stops[k][0])
            point = self._points[k] = (f[0], f[1])
        return max(self.stops[k][0] - s, math.hypot(point[0] - x, point[1] - y))

    def _rates(self, pose: tuple[float, float, float], s: float, segment: int, floor: float):
        """(dx, dy, dtheta, ds) per metre, and the control terms, at a state: ``pose`` (x, y
        [m], theta [rad]; a plain tuple, which control_terms reads by index), the target at ``s``
        [m] on ``segment``, not below ``floor`` [m]."""
        frame = self.path.frame(s, segment)
        at = math.nextafter(s, math.inf) if s == floor else s
        terms = control_terms(pose, frame, self.heading.evaluate(at, frame), self.gains)
        psi = terms.velocity_direction
        return (math.cos(psi), math.sin(psi), terms.yaw, max(terms.progress, 0.0)), terms

    def _node(self, pose: tuple[float, float, float], s: float, segment: int, floor: float,
              prev: Sequence[float]):
        """The rates per metre and control terms at a state (as :meth:`_rates`) and its wheel
        pass, each wheel's angle taken nearest its set-point ``prev`` [rad] (held wheels and
        designed near passes as the follower takes them)."""
        rates, terms = self._rates(pose, s, segment, floor)
        alpha = terms.velocity_direction - pose[2]
        ca, sa = math.cos(alpha), math.sin(alpha)
        dk = terms.velocity_turn - terms.yaw
        held = held_at(self.holds, s, len(self.wheels), terms.errors) if self.holds else None
        given = prev if held is None else facing(self.wheels, ca, sa, terms.yaw, prev, held, self.angle_limits)
        wp = wheel_pass(self.wheels, ca, sa, terms.yaw, dk * ca, dk * sa, terms.yaw_change, given,
                        self.reversal, angle_limits=self.angle_limits,
                        designed=within_windows(self.passes, s, len(self.wheels)) if self.passes else None)
        return rates, terms, (wp if held is None else held_wheels(wp, held, prev))

    def run(self, pose: Pose2d, s: float, floor: float, segment: int, stop_index: int,
            angles: Sequence[float], length: float, step: float, speed=None) -> Prediction:
        """Predict from ``pose`` (world frame) with the target at ``s`` [m] (not below
        ``floor``) on ``segment``, the next stop ``stop_index``, the wheels' set-points
        ``angles`` [rad], over ``length`` [m] of travel in steps of at most ``step`` [m]; it
        ends early on a stop where the robot halts. With ``speed(drive, steer, peak_drive,
        peak_steer)`` (the speed bound [m/s] at a node's rates per unit v, given with their
        largest magnitudes, as :meth:`~steerpath.constraints.ConstraintSet.speed_from_peaks`)
        a step over which that bound changes by more than REFINE is taken again at half its
        length, down to step / 64 (a wheel nearing its ICR: its steering rate per unit v spikes
        between nodes; a dip of the bound narrower than a step was once stepped over), but
        not one that lands on a stop where the rates jump; the next step is half as long after
        such a change, and grows back by half after one without. Before a stop where the robot
        halts, a step is at most Q's distance to it over HALT_NODES (not below step / 64;
        the distance: the target's arc length to it, or the straight line from Q to it where
        that is longer, Q far behind)."""
        x, y, th = pose
        prev = list(angles)
        d = 0.0
        h_next, h_last, v_last = step, 0.0, None
        shortest = step / 64.0
        nodes, drive, steer, yaw, errors, stops, targets = [], [], [], [], [], [], []
        end = None
        back = retry = None  # the last node's state, and a step from it to take again shorter
        while True:
            if retry is None:
                rates, terms, wp = self._node((x, y, th), s, segment, floor, prev)
                if speed is not None:
                    v_node = speed(wp.drive, wp.steer, wp.peak_drive, wp.peak_steer)
                    if v_last is not None and abs(v_node - v_last) > REFINE * max(v_node, v_last):
                        if h_last > shortest and not (stops and stops[-1][0] == len(nodes)):
                            # the bound changed fast over the step (not by a jump of the rates
                            # at a stop it landed on): take it again, halved
                            retry = max(0.5 * h_last, shortest)
                            x, y, th, s, d, segment, floor, stop_index, length, end, rates, cut = back
                            del stops[cut:]
                            continue
                        h_next = max(0.5 * h_next, shortest)
                    else:
                        h_next = min(1.5 * h_next, step)
                    v_last = v_node
                prev = wp.angles
                nodes.append(d)
                targets.append(s)
                drive.append(list(map(operator.mul, wp.signs, wp.drive)))  # signed along each wheel's axis
                steer.append(wp.steer)
                yaw.append(terms.yaw)
                errors.append(terms.errors[:3])  # xe, ye, theta_e
                if d >= length:
                    break
            stop_s, next_segment = self.stops[stop_index]
            if retry is not None:
                h, retry, h_next = retry, None, retry
            else:
                h = min(h_next, length - d)
                if self.halts[stop_index] or next_segment is None:
                    h = min(h, max(self.halt_distance(x, y, s, stop_index) / HALT_NODES, shortest))
            ks = rates[3]
            if ks > 0.0 and s + ks * h >= stop_s:  # land on the stop exactly
                h = max((stop_s - s) / ks, 1e-12)
            back = (x, y, th, s, d, segment, floor, stop_index, length, end, rates, len(stops))
            h_last = h
            x, y, th, s2 = _heun(self, (x, y, th, s), rates, h, segment, floor)
            d += h
            if ks > 0.0 and s2 >= stop_s - LANDING_ROUNDING * max(1.0, stop_s):
                s = stop_s
                if self.halts[stop_index] or next_segment is None:
                    end = stop_index
                    length = d  # the node on the stop is the last (its left side: arriving)
                    continue
                floor = stop_s
                stops.append((len(nodes), stop_index))
                segment = next_segment
                stop_index += 1
            else:
                s = max(s2, floor)
                if s >= self._segment_end[segment]:
                    segment = self.path.segment_index(s)
        d_arr = np.array(nodes)
        drive_arr, steer_arr, yaw_arr = np.array(drive), np.array(steer), np.array(yaw)
        cuts = [k for k, _ in stops]
        profile = RateProfile(d_arr, drive_arr, steer_arr, yaw_arr, _slopes(d_arr, drive_arr, cuts),
                              _slopes(d_arr, steer_arr, cuts), _slopes(d_arr, yaw_arr, cuts))
        return Prediction(profile, np.array(errors), stops, end, np.array(targets))


def _heun(p: Predictor, state, rates, h: float, segment: int, floor: float):
    """One step of Heun's method over h [m] of travel."""
    x, y, th, s = state
    x1, y1, th1, s1 = x + h * rates[0], y + h * rates[1], th + h * rates[2], max(s + h * rates[3], floor)
    r2, _ = p._rates((x1, y1, th1), s1, segment, floor)
    return (x + 0.5 * h * (rates[0] + r2[0]), y + 0.5 * h * (rates[1] + r2[1]),
            th + 0.5 * h * (rates[2] + r2[2]), s + 0.5 * h * (rates[3] + r2[3]))


def _slopes(d: np.ndarray, values: np.ndarray, cuts: list[int]) -> np.ndarray:
    """d values / dd by differences within each stretch between the node indices ``cuts``
    (where the rates jump: a stretch starts at its cut node)."""
    out = np.zeros_like(values, dtype=float)
    bounds = [0, *cuts, len(d)]
    for a, b in zip(bounds, bounds[1:]):
        if b - a >= 3:
            out[a:b] = np.gradient(values[a:b], d[a:b], axis=0)
        elif b - a == 2:
            out[a:b] = (values[a + 1] - values[a]) / (d[a + 1] - d[a])
    return out


__all__ = ["Prediction", "Predictor"]
