"""Per-wheel math, one implementation: each wheel's velocity direction, drive speed and
steering rate per unit base speed, the steering angle nearest its set-point, a period's mean
rates, and the period's wheel set-points.

With v_hat = (cos alpha, sin alpha) the body-frame direction of Q's velocity, wheel i at l_i
(body frame, m) moves along w_i = v_hat + kb J l_i per unit v, D_i = |w_i|^2 and
N_i = w_i . g_i with g_i = (kv - kb) v_hat + kb' l_i; its drive speed is v sqrt(D_i) and its
steering rate v N_i / D_i (docs/controller.md, "Wheels"). All functions here are plain
scalar Python on sequences of floats: they run every control period.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple, Sequence

from .feedback import ControlTerms
from .geometry import _new
from .kinematics import nearest_wheel_direction
from .planner import ramp_rate

#: below this |w_i|^2 a wheel is treated as exactly singular (ICR on its axis): it keeps its
#: angle and sets no steering limit
SINGULAR_D = 1e-24
#: with wheel reversal, a tracking wheel rolling slower than ICR_ZONE times v (|w_i| <
#: ICR_ZONE) whose direction turns faster than ICR_RATE [rad/m] per metre of Q is passing
#: next to its ICR, missed by a tracking error e: w_i runs along the line of dw_i/dd past
#: the origin at about e, and its direction turns half a turn within about e of travel, which
#: at the steering bound cost a stop of pi / max_steer_rate (singular_pass: 15.27 s -> 21.7 s
#: after a 1e-5 rad heading jump; 22.2 s on the MuJoCo plant). Such a wheel is steered along
#: that line instead (the direction of dw_i/dd, where w_i comes from and goes to; the
#: equivalent nearest its set-point, as any other), at steering rate 0 (so it sets no
#: steering limit), its drive the sign of w_i's component there; it is misaligned only while
#: it rolls at under ICR_ZONE v. An exact pass (zero error) turns at a finite rate, below
#: ICR_RATE, and is followed as before; so is a near pass the path itself makes (its
#: zero-error direction turning through the dip of |dr_i/ds|: :func:`steerpath.cusps.near_passes`),
#: which T* counts.
ICR_ZONE = 0.01
ICR_RATE = 3.0

Wheels = Sequence[tuple[float, float]]

_QUARTER = 0.5 * math.pi
_PI, _TWO_PI = math.pi, 2.0 * math.pi
#: the values of an input not given (no set-points, no other state, no catch-up)
_ZEROS = itertools.repeat(0.0)
#: how far [rad] a wheel's direction may turn past its steering-angle limit while the wheel
#: is held at the limit (misaligned by as much) before it flips to its other branch: without
#: it, a direction jittering about a limit (tracking errors, limits exactly a flip wide) flips
#: the wheel to and fro
LIMIT_TOLERANCE = 0.02
#: no steering-angle limits
_NO_LIMITS = itertools.repeat(None)
#: no wheel passing next to its ICR by the path's design
_NO_DESIGN = itertools.repeat(False)


def within_limits(angle: float, sign: float, lo: float, hi: float, reversal: bool) -> tuple[float, float]:
    """The equivalent of the wheel direction ``angle`` [rad] (drive ``sign``) inside [lo, hi]
    nearest it: by half turns with ``reversal`` (each flipping the sign), else full turns.
    The range holds one when hi - lo is at least that step (:class:`~steerpath.robot.Robot`)."""
    step = _PI if reversal else _TWO_PI
    while angle > hi:
        angle -= step
        sign = -sign if reversal else sign
    while angle < lo:
        angle += step
        sign = -sign if reversal else sign
    return angle, sign


class WheelRates(NamedTuple):
    """Per wheel at one state: ``directions``, the body-frame velocity direction per unit v
    (w_i = (wx, wy)), ``drive``, the drive speed per unit v (sqrt D_i) and ``steer``, the
    steering rate per unit v (N_i / D_i [rad/m]; 0 at the ICR)."""

    directions: Sequence[tuple[float, float]]
    drive: Sequence[float]
    steer: Sequence[float]


class WheelPass(NamedTuple):
    """One pass over the wheels (:func:`wheel_pass`): :class:`WheelRates` (``directions``,
    ``drive``, ``steer``; the directions only without set-points, else empty: a tracking pass
    does not need them, and building them cost it about 0.4 us of 18) with their largest magnitudes
    ``peak_drive``, ``peak_steer``; given
    the set-points, each wheel's desired ``angles`` [rad] (the direction of w_i nearest its
    set-point: modulo pi with reversal, else 2 pi; the set-point itself at the ICR), its drive
    ``signs`` (-1 when reversed) and ``jumped``: some wheel must stop to steer. Given another
    state, the period's mean rates per unit v ``mean_drive`` (signed along each wheel's drive
    direction now) and ``mean_steer`` [rad/m], their largest magnitudes ``peak_mean_drive``,
    ``peak_mean_steer``, and ``catch_up``, the largest v [m/s] at which every lagging
    steering set-point catches up within the period (inf: none to catch up). Without another
    state the means are the rates now."""

    directions: list[tuple[float, float]]
    drive: list[float]
    steer: list[float]
    angles: list[float]
    signs: list[float]
    jumped: bool
    peak_drive: float
    peak_steer: float
    mean_drive: list[float]
    mean_steer: list[float]
    peak_mean_drive: float
    peak_mean_steer: float
    catch_up: float


#: a state's rates and weights for a period's mean: (drive, steer) per unit v of another
#: state, (drive, steer) of a third (or the other again), and the weights (wa, wb)
Ahead = tuple[Sequence[float], Sequence[float], Sequence[float], Sequence[float], float, float]


def wheel_pass(wheels: Wheels, ca: float, sa: float, kb: float, gx: float, gy: float, kbp: float,
               prev: Sequence[float] | None = None, reversal: bool = True, limit: float = math.inf,
               slow: float = 0.0, ahead: Ahead | None = None, steps: Sequence[float] | None = None,
               near: float = 0.0, dt: float = 1.0,
               angle_limits: Sequence[tuple[float, float]] | None = None,
               designed: Sequence[bool] | None = None) -> WheelPass:
    """The rates per unit v of every wheel at ``wheels`` (l_i [m], body frame), for the body
    velocity direction (``ca``, ``sa``) = v_hat, ``kb`` [rad/m], g = (``gx``, ``gy``) =
    (kv - kb) v_hat [rad/m] and ``kbp`` = kb' [rad/m^2].

    With the set-points ``prev`` [rad] (None: no angles are chosen, the signs are +1), each
    wheel's desired angle is the direction of w_i nearest its set-point (modulo pi with
    wheel ``reversal``, else 2 pi); a wheel whose angle is more than ``limit`` [rad] from its
    set-point has ``jumped`` (must stop to steer), unless it rolls slower than ``slow``
    (|w_i| < slow, a wheel near the ICR whose direction pose noise swings) and needs less
    than a quarter turn.

    With ``ahead`` = (other drive, other steer, third drive, third steer, wa, wb), the
    period's mean of each rate f is f + wa (f - f_other) + wb (f - f_third) (the mean of the
    quadratic through the three states, :func:`steerpath.speed.mean_weights`); a mean drive
    speed below 0 means the wheel passes the ICR within the period: kept (signed) with
    ``reversal``, else clipped at 0. With ``steps`` (per wheel, the steering step
    max_steer_rate_i * dt [rad]) and the period ``dt`` [s], every set-point lagging its
    desired angle by up to ``near`` steps in the direction of its mean rate r_i (a step in the
    steering demand) catches up at ``catch_up``, the largest v with |lag_i + v r_i dt| <=
    step_i; larger lags (pose noise, a wheel near the ICR) are steered out without slowing
    down. With ``angle_limits`` (per wheel (min, max) [rad]) the desired angle is the
    equivalent nearest the set-point inside them (then a wheel may have to stop and steer
    round: ``jumped``); a direction up to LIMIT_TOLERANCE past a limit is held at the limit.
    With set-points and ``reversal``, a wheel with |w_i| < ICR_ZONE turning faster than
    ICR_RATE is steered along dw_i/dd (at steering rate 0), its drive sign that of w_i along
    it, unless ``designed`` (per wheel) says the path itself passes it that close to its ICR
    (:func:`steerpath.cusps.near_passes`); every wheel at |w_i|^2 <= SINGULAR_D keeps its
    set-point."""
    dirs, drive, steer, angles, signs, mean_drive, mean_steer = [], [], [], [], [], [], []
    jumped = False
    choose = prev is not None
    peak_drive = peak_steer = peak_mean_drive = peak_mean_steer = 0.0
    v_catch = math.inf
    if ahead is None:
        other_drive = other_steer = third_drive = third_steer = _ZEROS
        wa = wb = 0.0
    else:
        other_drive, other_steer, third_drive, third_steer, wa, wb = ahead
    sqrt, atan2, pi, two_pi, quarter = math.sqrt, math.atan2, _PI, _TWO_PI, _QUARTER
    zone = ICR_ZONE * ICR_ZONE if reversal and choose else 0.0  # (see ICR_ZONE)
    # (each wheel's limits as one item, looked at only when the robot has them)
    for (lx, ly), p, po, ro, pt, rt, step, lim, by_design in zip(
            wheels, prev if choose else _ZEROS, other_drive, other_steer, third_drive, third_steer,
            steps or _ZEROS, angle_limits or _NO_LIMITS, designed or _NO_DESIGN):
        wx = ca - kb * ly
        wy = sa + kb * lx
        d = wx * wx + wy * wy
        q = sqrt(d)
        drive.append(q)
        if q > peak_drive:
            peak_drive = q
        sign = 1.0
        lag = 0.0
        n = wx * (gx + kbp * lx) + wy * (gy + kbp * ly)
        if d > SINGULAR_D and (d >= zone or abs(n) <= ICR_RATE * d or by_design):  # (else at, next to the ICR)
            r = n / d
            if r > peak_steer:
                peak_steer = r
            elif -r > peak_steer:
                peak_steer = -r
            if choose:  # kinematics.nearest_wheel_direction, written out (a call per wheel
                # cost 0.5 us of 4 per pass; tests/test_wheels.py checks it by brute force)
                a = p + ((atan2(wy, wx) - p + pi) % two_pi - pi)
                lag = a - p  # (taken again only where a changes)
                if reversal:
                    if lag > quarter:
                        a, sign = a - pi, -1.0
                        lag = a - p
                    elif lag < -quarter:
                        a, sign = a + pi, -1.0
                        lag = a - p
                if lim is not None and (a > lim[1] or a < lim[0]):
                    if lim[0] - LIMIT_TOLERANCE <= a <= lim[1] + LIMIT_TOLERANCE:
                        a = lim[0] if a < lim[0] else lim[1]  # held at the limit, on its branch
                    else:
                        a, sign = within_limits(a, sign, lim[0], lim[1], reversal)
                    lag = a - p
                if (lag > limit or -lag > limit) and (q >= slow or lag > quarter or -lag > quarter):
                    jumped = True
                angles.append(a)
            else:
                dirs.append((wx, wy))
        else:
            r = 0.0
            if choose:
                if d > SINGULAR_D:  # passing next to the ICR (see ICR_ZONE): along dw_i/dd = J g_i
                    ux, uy = -(gy + kbp * ly), gx + kbp * lx
                    if ux * ux + uy * uy > SINGULAR_D:
                        a = nearest_wheel_direction(atan2(uy, ux), p, True)[0]
                        if lim is not None and not lim[0] <= a <= lim[1]:
                            a = within_limits(a, 1.0, lim[0], lim[1], True)[0]
                        p = a
                    if wx * math.cos(p) + wy * math.sin(p) < 0.0:  # w_i points back along it
                        sign = -1.0
                angles.append(p)
            else:
                dirs.append((wx, wy))
        steer.append(r)
        signs.append(sign)
        if ahead is not None:  # (without, the means are the rates now: see below)
            q += wa * (q - po) + wb * (q - pt)
            r += wa * (r - ro) + wb * (r - rt)
            if q < 0.0 and not reversal:  # (with reversal the wheel passes the ICR, reversing)
                q = 0.0
            mean_drive.append(q)
            mean_steer.append(r)
            if q > peak_mean_drive:
                peak_mean_drive = q
            elif -q > peak_mean_drive:
                peak_mean_drive = -q
            if r > peak_mean_steer:
                peak_mean_steer = r
            elif -r > peak_mean_steer:
                peak_mean_steer = -r
        if lag * r > 0.0 and step > 0.0:  # a set-point lagging in the direction of its rate
            gap = lag if lag > 0.0 else -lag
            if gap <= near * step:
                c = (step - gap) / ((r if r > 0.0 else -r) * dt)
                if c < v_catch:
                    v_catch = c
    if ahead is None:  # the same lists and peaks (a wheel at the ICR has r = 0, no peak)
        mean_drive, mean_steer, peak_mean_drive, peak_mean_steer = drive, steer, peak_drive, peak_steer
    return _new(WheelPass, (dirs, drive, steer, angles, signs, jumped, peak_drive, peak_steer, mean_drive,
                            mean_steer, peak_mean_drive, peak_mean_steer, 0.0 if v_catch < 0.0 else v_catch))


def facing(wheels: Wheels, ca: float, sa: float, kb: float, prev: Sequence[float], held: Sequence[bool],
           angle_limits: Sequence[tuple[float, float]] | None = None) -> list[float]:
    """The set-points ``prev`` [rad] with each wheel ``held`` (True) replaced by its direction
    now (w_i of the wheel at ``wheels``, as :func:`wheel_pass` takes it from ``ca``, ``sa``,
    ``kb``), the equivalent (mod 2 pi) nearest its set-point, inside its ``angle_limits``
    when given: a pass over these finds no jump for it (its angle is taken back by
    :func:`held_wheels`)."""
    out = []
    for i, ((lx, ly), p, h) in enumerate(zip(wheels, prev, held)):
        if h:
            p += (math.atan2(sa + kb * lx, ca - kb * ly) - p + _PI) % _TWO_PI - _PI
            if angle_limits is not None:
                p = within_limits(p, 1.0, *angle_limits[i], False)[0]
        out.append(p)
    return out


def without_held(values: Sequence[float], held: Sequence[bool]) -> list[float]:
    """Per-wheel ``values`` with those of the wheels ``held`` (True) set to 0."""
    return [0.0 if h else x for x, h in zip(values, held)]


def held_wheels(wp: WheelPass, held: Sequence[bool], prev: Sequence[float] | None) -> WheelPass:
    """The wheel pass ``wp`` with each wheel ``held`` (True) kept at its set-point ``prev``
    [rad] (None: its angle as found) and steering at no rate: its steering rate per unit v
    and the period's mean are 0, and the peaks are taken again without it. A wheel next to an
    exact cusp of its track (its ICR on it) is held so: its direction there follows the
    tracking errors, not the path (docs/controller.md, "Steering set-points")."""
    steer = without_held(wp.steer, held)
    mean_steer = steer if wp.mean_steer is wp.steer else without_held(wp.mean_steer, held)
    angles = wp.angles if prev is None or not wp.angles else [p if h else a for a, p, h in zip(wp.angles, prev, held)]
    return wp._replace(angles=angles, steer=steer, mean_steer=mean_steer,
                       peak_steer=max(map(abs, steer), default=0.0),
                       peak_mean_steer=max(map(abs, mean_steer), default=0.0))


def wheel_rates(wheels: Wheels, terms: ControlTerms, theta: float) -> WheelRates:
    """Wheel velocity directions and rates per unit base speed at the state whose control
    terms are ``terms`` (:func:`~steerpath.feedback.control_terms`), body heading ``theta``
    [rad] (world frame); ``wheels``: steering-axis positions l_i = (x, y) [m], body frame."""
    alpha = terms.velocity_direction - theta
    ca, sa = math.cos(alpha), math.sin(alpha)
    dk = terms.velocity_turn - terms.yaw
    out = wheel_pass(wheels, ca, sa, terms.yaw, dk * ca, dk * sa, terms.yaw_change)
    return WheelRates(out.directions, out.drive, out.steer)


def first_angles(wheels: Wheels, terms: ControlTerms, theta: float,
                 angle_limits: Sequence[tuple[float, float]] | None = None, reversal: bool = True) -> list[float]:
    """Steering angles [rad] for a first command (no set-points yet): each wheel's direction
    of w_i, or exactly at the ICR (a start in the singular configuration) the direction it
    will leave in, dw_i/dd = J g_i, so the robot leaves deterministically (0 when that
    vanishes too); inside ``angle_limits`` (per wheel (min, max) [rad]; by half turns with
    ``reversal``) when given. ``wheels``, ``terms``, ``theta``: as :func:`wheel_rates`."""
    rates = wheel_rates(wheels, terms, theta)
    a = terms.velocity_direction - theta
    dk = terms.velocity_turn - terms.yaw
    out = []
    for (lx, ly), (wx, wy) in zip(wheels, rates.directions):
        if wx * wx + wy * wy > SINGULAR_D:
            out.append(math.atan2(wy, wx))
            continue
        gx = dk * math.cos(a) + terms.yaw_change * lx
        gy = dk * math.sin(a) + terms.yaw_change * ly
        out.append(math.atan2(gx, -gy) if gx * gx + gy * gy > SINGULAR_D else 0.0)
    if angle_limits is not None:
        out = [within_limits(a, 1.0, lo, hi, reversal)[0] for a, (lo, hi) in zip(out, angle_limits)]
    return out


def signed_drive(drive: Sequence[float], signs: Sequence[float], now: Sequence[float]) -> list[float]:
    """The drive speeds per unit v of another state (``drive``, drive signs ``signs``) in the
    sign convention of the state now (``now``): negated for a wheel whose drive sign differs,
    i.e. whose w_i turned by about pi in between (it passed the ICR, with wheel reversal). The
    signed drive speed along the wheel's axis is smooth there while |w_i| has a corner, so only
    the signed one may be extrapolated."""
    return [d if a == b else -d for d, a, b in zip(drive, signs, now)]


def setpoints(signs: Sequence[float], mean_drive: Sequence[float], angles: Sequence[float],
              prev: Sequence[float] | None, mean_steer: Sequence[float], v: float,
              caps: Sequence[float], dt: float, window=None):
    """The wheel set-points of a period: angles at its start, signed drive speeds [m/s] and
    steering rates [rad/s], as tuples.

    Each steering set-point continues from where the last period left it (``prev``) and moves
    at v times its mean rate ``mean_steer`` towards its desired angle ``angles`` [rad] at the
    end of the period, never faster than its cap (``caps``, max_steer_rate per wheel [rad/s]):
    the commanded angle trajectory is continuous and within the bound even when the desired
    angles jitter (pose noise) or lag. Without set-points (``prev`` None) the angles start
    where they are desired. Drive speeds are v times the mean drive speeds ``mean_drive``
    with the drive ``signs``; ``dt``: the period [s].

    ``window`` (acceleration bounds): (last speeds [m/s], drive accelerations [m/s^2], last
    steering rates [rad/s], steering accelerations [rad/s^2]), per wheel: every speed and
    steering rate is then kept within one period's change of the last one (the speed choice
    keeps the speeds there already, so this clamps only where no v could). A set-point's lag
    behind its desired angle is then closed by a correction added to v times its mean rate,
    itself ramped at the steering acceleration (:func:`~steerpath.planner.ramp_rate`, from the
    last period's correction), not in one period: a one-period catch-up would ask for more
    than the bound allows, and its clamping would let the lag grow."""
    # one loop over the wheels per case, not one per quantity (4 wheels: 1.4 -> 1.3 us
    # without a window, 4.9 -> 3.9 us with one)
    speeds, rates = [], []
    if window is None:  # the loop without the window's four inputs (1.4 -> 1.0 us)
        if prev is None:
            for sg, d, r in zip(signs, mean_drive, mean_steer):
                speeds.append(sg * v * d)
                rates.append(v * r)
            return tuple(angles), tuple(speeds), tuple(rates)
        inv_dt = 1.0 / dt
        for sg, d, a, p, r, cap in zip(signs, mean_drive, angles, prev, mean_steer, caps):
            w = (a - p) * inv_dt + v * r
            speeds.append(sg * v * d)
            rates.append(cap if w > cap else -cap if w < -cap else w)
        return tuple(prev), tuple(speeds), tuple(rates)
    first = prev is None
    start = angles if first else prev
    for sg, d, a, p, r, cap, last_speed, drive_accel, last, acc in zip(
            signs, mean_drive, angles, start, mean_steer, caps, *window):
        speed = sg * v * d
        w = v * r
        if not first:
            sign = 1.0 if a >= p else -1.0  # the lag's correction, ramped from the last one (last - v r)
            w += sign * ramp_rate(sign * (a - p), sign * (last - w), cap, acc, dt)
            w = cap if w > cap else -cap if w < -cap else w
        # each within one period's change of the last (within_step, written out: 5.3 -> 4.9 us)
        room = drive_accel * dt
        speed = (last_speed + room if speed > last_speed + room else
                 last_speed - room if speed < last_speed - room else speed)
        room = acc * dt
        w = last + room if w > last + room else last - room if w < last - room else w
        speeds.append(speed)
        rates.append(w)
    return tuple(start), tuple(speeds), tuple(rates)


__all__ = ["ICR_RATE", "ICR_ZONE", "SINGULAR_D", "WheelPass", "WheelRates", "facing", "first_angles", "held_wheels",
           "setpoints", "signed_drive", "wheel_pass", "wheel_rates", "within_limits", "without_held", "LIMIT_TOLERANCE"]
