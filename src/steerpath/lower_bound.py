"""The exact minimum traversal times at zero tracking error, from geometry alone.

At zero error the whole robot configuration is a function of s (docs/controller.md,
"Minimum time"). Wheel i's contact point is r_i(s) = P(s) + R(theta_d(s)) l_i and its
steering angle is phi_i(s) = atan2(dr_i/ds) - theta_d(s). For any motion s(t) the wheel's
ground speed is |dr_i/ds| |s_dot| and its steering rate |dphi_i/ds| |s_dot|.

T* (:func:`lower_bound`): the first-order constraints only. Their discrete form needs none
of the controller's closed forms: on a grid of spacing ``ds`` each interval costs the
largest increment of a limited quantity over its limit, |delta r_i| / Vmax_i (the chord of
the contact point), |delta phi_i| / phidot_max_i (the change of the wheel direction between
the grid nodes, modulo pi when wheels may reverse, modulo 2 pi otherwise, so that an exact
cusp of a wheel path costs the half turn), delta s / v_max, |delta theta_d| / omega_max.
Junctions add the stop-and-steer time, and spot turns, of the follower's state machine.

T*_acc (:func:`lower_bound_accel`): every constraint, first and second order, rest to rest:
the path is cut wherever a second-order constraint's quantity per unit v jumps (a corner, a
jump of theta_d', of the curvature or of theta_d''; an acceleration bound then needs a stop
there) and, without wheel reversal, at every exact cusp of a wheel track inside a segment
(:mod:`steerpath.cusps`: that wheel stops and steers half a turn), and each piece is planned
by :func:`steerpath.planner.plan` from the rates per unit v along it (drive speed |dr_i/ds|
signed along the wheel's axis, steering rate dphi_i/ds, yaw rate theta_d'; their
s-derivatives by central differences). The re-orientations and
spot turns between pieces are rest-to-rest trapezoids at the rate and acceleration limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .analysis import contact_points
from .cusps import CUSP_EVAL, CUSP_GAP, segment_cusps
from .constraints import Constraint, ConstraintSet, RateProfile, UnitRates, spot_turn_accel, spot_turn_rate
from .errors import check_number
from .heading import HeadingProfile
from .kinematics import spot_turn_setup
from .paths import Path
from .planner import plan
from .robot import Robot

#: most grid nodes evaluated at once (memory stays flat in the path length)
CHUNK = 20_000
#: most profile points a bound keeps for its figures (each the slowest of its bin)
MAX_PROFILE = 100_000


@dataclass(frozen=True)
class LowerBound:
    """A minimum time and its speed profile.

    time: T* [s], junction stops included.  length: L [m].  ds: grid spacing [m].
    s, speed: interval midpoints [m] and v*(s) there [m/s] (for a long path, the slowest of
    each of at most MAX_PROFILE bins).
    junction_time: stop, re-orientation and spot-turn time at junctions [s].
    """

    time: float
    length: float
    ds: float
    s: np.ndarray
    speed: np.ndarray
    junction_time: float

    @property
    def min_speed(self) -> float:
        """Smallest v*(s) [m/s] over the path (junction stops not included)."""
        return float(self.speed.min())

    def to_dict(self) -> dict:
        """The scalar results as JSON-ready numbers (lower_bound_time, length, ds, min_speed,
        junction_time); the profile arrays are left out."""
        return {"lower_bound_time": self.time, "length": self.length, "ds": self.ds,
                "min_speed": self.min_speed, "junction_time": self.junction_time}


def _constraints(robot: Robot, constraints) -> ConstraintSet:
    return ConstraintSet(robot.constraints if constraints is None else constraints, robot.n_wheels)


def _intervals(path: Path, index: int, ds: float) -> int:
    """The number n >= 2 of equal intervals of at most ``ds`` [m] on segment ``index``."""
    return max(2, int(math.ceil(path.segments[index].length / ds)))


def _chunks(path: Path, index: int, n: int):
    """The nodes of segment ``index``'s grid of ``n`` intervals [m], CHUNK intervals at a
    time, each chunk starting on the node the previous one ended on."""
    start, length = path.segment_start(index), path.segments[index].length
    for k0 in range(0, n, CHUNK):
        k = np.arange(k0, min(k0 + CHUNK, n) + 1, dtype=float)
        yield start + length * (k / n)


def _congruent(path: Path, heading: HeadingProfile, index: int, cs: ConstraintSet) -> bool:
    """Whether all intervals of segment ``index``'s grid are congruent: a piece of constant
    curvature Cc (a line, an arc) under a heading affine in s at the rate 0 or Cc, so that the
    robot translates along it or turns with it rigidly, and every wheel's chord and steering
    change are the same on each interval; and no speed zone of ``cs`` touches it."""
    seg = path.segments[index]
    start = path.segment_start(index)
    if cs.zone_cap(start, start + seg.length) < math.inf:
        return False
    rate = heading.affine_rate(start, start + seg.length, seg) if seg.curvature is not None else None
    return rate is not None and rate in (0.0, seg.curvature)


def _congruent_nodes(path: Path, index: int, n: int):
    """The grid of ``n`` > 3 intervals of a congruent segment ``index`` (:func:`_congruent`)
    as one chunk of its first two and its last two nodes [m]: the first interval is evaluated
    for all but the last one, which is evaluated itself (it ends on the segment's own end)."""
    start, length = path.segment_start(index), path.segments[index].length
    yield start + length * (np.array([0.0, 1.0, n - 1.0, float(n)]) / n)


def _repeated(s: np.ndarray, cost: np.ndarray, n: int, points: int) -> tuple[np.ndarray, np.ndarray]:
    """The profile (interval midpoints [m], v* [m/s]) of a congruent segment's ``n`` intervals
    from its :func:`_congruent_nodes` ``s`` and their interval ``cost`` [s]: ``points`` evenly
    spread midpoints of the first n - 1 intervals, and the last one's."""
    step = s[1] - s[0]
    mid = np.append(s[0] + step * (np.linspace(0.0, n - 2.0, points) + 0.5), 0.5 * (s[2] + s[3]))
    return mid, np.append(np.full(points, step / cost[0]), (s[3] - s[2]) / cost[2])


def _samples(path: Path, heading: HeadingProfile, index: int, s: np.ndarray):
    """Frames (m, 5) and heading samples (m, 3) at the path parameters ``s`` of segment
    ``index`` (by the segment's and the heading's array forms)."""
    frames = path.segment_frames(index, s)
    return frames, heading.evaluate_array(s, frames)


def _wheel_geometry(robot: Robot, frames: np.ndarray, head: np.ndarray, second: bool = True):
    """Contact points (m, n, 2), wheel directions dr_i/ds (m, n, 2) and (with ``second``,
    else None) their s-derivatives (m, n, 2) at the grid nodes: dr_i/ds = t_hat + theta_d'
    R(theta_d) J l_i and d2r_i/ds2 = Cc n_hat + theta_d'' R J l_i - theta_d'^2 R l_i."""
    th, dth, ddth = head[:, 0], head[:, 1:2], head[:, 2:3]
    r = contact_points(robot, frames[:, 0], frames[:, 1], th)       # P + R(theta_d) l_i
    bx, by = r[..., 0] - frames[:, 0:1], r[..., 1] - frames[:, 1:2]  # R(theta_d) l_i
    psi, cc = frames[:, 2:3], frames[:, 3:4]
    c, sn = np.cos(psi), np.sin(psi)
    d = np.stack([c - dth * by, sn + dth * bx], axis=-1)
    if not second:
        return r, d, None, th
    dd = np.stack([-cc * sn - ddth * by - dth * dth * bx, cc * c + ddth * bx - dth * dth * by], axis=-1)
    return r, d, dd, th


def _node_angles(d: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Body-frame wheel angles at the nodes; NaN where the wheel is exactly singular."""
    norm = np.hypot(d[..., 0], d[..., 1])
    phi = np.arctan2(d[..., 1], d[..., 0]) - theta[:, None]
    return np.where(norm > 1e-12, phi, np.nan)


def segment_directions(robot: Robot, path: Path, heading: HeadingProfile, index: int,
                       s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each wheel's zero-error direction dr_i/ds (world frame, m/m; (m, n, 2)) and the
    heading theta_d [rad] (m,) of ``robot`` on ``path`` at the ``heading``, at the path
    parameters ``s`` [m] of segment ``index``."""
    frames, head = _samples(path, heading, index, s)
    _, d, _, th = _wheel_geometry(robot, frames, head, second=False)
    return d, th


def segment_angles(robot: Robot, path: Path, heading: HeadingProfile, index: int, s: np.ndarray) -> np.ndarray:
    """Each wheel's body-frame angle [rad] of its zero-error direction dr_i/ds (``robot`` on
    ``path`` at the ``heading``) at the path parameters ``s`` [m] of segment ``index`` (m, n);
    NaN where the wheel is exactly singular."""
    return _node_angles(*segment_directions(robot, path, heading, index, s))


def _angle_steps(phi: np.ndarray, period: float, carry: np.ndarray) -> np.ndarray:
    """|change| of each wheel angle over each interval (m - 1, n), modulo ``period``. A
    singular node (NaN) is bridged: its neighbours' difference is put on the interval after
    it. ``carry`` (n,): each wheel's last regular angle before this chunk (NaN: none), updated
    in place; the chunk's first node repeats the previous chunk's last."""
    m, n = phi.shape
    steps = np.zeros((m - 1, n))
    for i in range(n):
        col = phi[:, i]
        ok = np.flatnonzero(~np.isnan(col[1:])) + 1  # the regular nodes after the first, in order
        prev = col[0] if not np.isnan(col[0]) else carry[i]
        if not len(ok):
            continue
        base = np.concatenate([[prev], col[ok[:-1]]])
        diff = (col[ok] - base + 0.5 * period) % period - 0.5 * period
        steps[ok - 1, i] = np.where(np.isnan(base), 0.0, np.abs(diff))
        carry[i] = col[ok[-1]]
    return steps


def _interval_times(cs: ConstraintSet, s: np.ndarray, r: np.ndarray, phi_steps: np.ndarray,
                    th: np.ndarray) -> np.ndarray:
    """Each interval's least time [s] under the first-order constraints of ``cs``."""
    chord = np.hypot(*np.moveaxis(np.diff(r, axis=0), -1, 0))   # (m - 1, n)
    step = np.diff(s)
    turn = np.abs(np.diff(th))
    increments = {"drive": chord, "steer": phi_steps, "base": step[:, None], "yaw": turn[:, None]}
    cost = np.zeros(len(step))
    for c in cs.first:
        if isinstance(c, Constraint):
            limits = np.array(c.per_element(cs.n_wheels))
            cost = np.maximum(cost, np.max(increments[c.quantity] / limits, axis=1))
        else:  # any other bound: asked at the rates of each interval
            for k in range(len(step)):
                rates = UnitRates((chord[k] / step[k]).tolist(), (phi_steps[k] / step[k]).tolist(),
                                  float(turn[k] / step[k]))
                cost[k] = max(cost[k], step[k] / c.max_base_speed(rates))
    return cs.zone_times(s, cost) if cs.zones else cost  # (a zone's limit on the part inside it)


def _coarse(s: np.ndarray, speed: np.ndarray, limit: int) -> tuple[np.ndarray, np.ndarray]:
    """At most about ``limit`` profile points: the slowest point of each bin."""
    if len(s) <= limit:
        return s, speed
    bins = int(math.ceil(len(s) / limit))
    n = len(s) // bins * bins
    idx = np.argmin(speed[:n].reshape(-1, bins), axis=1) + np.arange(0, n, bins)
    tail = np.arange(n, len(s))
    keep = np.concatenate([idx, tail[np.argmin(speed[tail]):][:1]]) if len(tail) else idx
    return s[keep], speed[keep]


def lower_bound(robot: Robot, path: Path, heading: HeadingProfile, ds: float = 1e-4,
                constraints=None) -> LowerBound:
    """T* for ``robot`` on ``path`` with ``heading`` (grid spacing ``ds`` [m]) under the
    first-order ``constraints`` (default the robot's own, :attr:`Robot.constraints`)."""
    ds = check_number(ds, "ds", "> 0")
    cs = _constraints(robot, constraints)
    period = math.pi if robot.wheel_reversal else 2.0 * math.pi
    total = 0.0
    junction_time = 0.0
    mids, speeds = [], []
    prev_end = None  # (angles, theta_d) at the end of the previous segment
    counts = [_intervals(path, index, ds) for index in range(len(path.segments))]
    share = MAX_PROFILE / sum(counts)  # profile points kept per interval
    for index, n in enumerate(counts):
        carry = np.full(robot.n_wheels, np.nan)
        start = None
        congruent = n > 3 and _congruent(path, heading, index, cs)
        for s in _congruent_nodes(path, index, n) if congruent else _chunks(path, index, n):
            frames, head = _samples(path, heading, index, s)
            r, d, _, th = _wheel_geometry(robot, frames, head, second=False)
            phi = _node_angles(d, th)
            cost = _interval_times(cs, s, r, _angle_steps(phi, period, carry), th)
            if congruent:
                mid, speed = _repeated(s, cost, n, max(int(share * n), 2))
                cost = np.array([cost[0] * (n - 1), cost[2]])
            else:
                mid, speed = _coarse(0.5 * (s[1:] + s[:-1]), np.diff(s) / cost, max(int(share * len(s)), 2))
            total += float(cost.sum())
            mids.append(mid)
            speeds.append(speed)
            if start is None:
                start = (phi[0], float(th[0]))
            end = (phi[-1], float(th[-1]))
        if prev_end is not None:
            junction_time += _junction_time(robot, cs, prev_end, start, period, math.inf)
        prev_end = end
    total += junction_time
    s_all, v_all = _coarse(np.concatenate(mids), np.concatenate(speeds), MAX_PROFILE)
    return LowerBound(total, path.length, ds, s_all, v_all, junction_time)


def rest_to_rest_time(distance: float, rate: float, accel: float) -> float:
    """The least time [s] to move by ``distance`` from rest to rest at most ``rate`` and
    ``accel`` (a trapezoid; a triangle when the rate is not reached; ``accel`` inf: a
    rectangle)."""
    distance = abs(distance)
    if distance == 0.0:
        return 0.0
    if accel == math.inf:
        return distance / rate
    if distance >= rate * rate / accel:
        return distance / rate + rate / accel
    return 2.0 * math.sqrt(distance / accel)


def _reorientation(a: np.ndarray, b: np.ndarray, period: float, rates, accels) -> float:
    ok = ~(np.isnan(a) | np.isnan(b))
    diff = np.abs((b - a + 0.5 * period) % period - 0.5 * period)
    return max((rest_to_rest_time(float(x), w, acc) for x, w, acc, keep in zip(diff, rates, accels, ok) if keep),
               default=0.0)


def _junction_time(robot: Robot, cs: ConstraintSet, left, right, period: float, yaw_accel: float) -> float:
    """Stop-and-steer (and spot-turn) time between two wheel configurations (angles, theta_d),
    at the steering-rate and steering-acceleration limits of ``cs``; a spot turn at the
    spot-turn rate and ``yaw_accel`` [rad/s^2]."""
    (phi_l, th_l), (phi_r, th_r) = left, right
    rates, accels = cs.limits("steer"), cs.limits("steer", 2)
    jump = th_r - th_l
    if abs(jump) <= 1e-9:
        return _reorientation(phi_l, phi_r, period, rates, accels)
    setup = np.array(spot_turn_setup(robot.wheels, jump, [math.nan] * robot.n_wheels))
    turn = rest_to_rest_time(jump, spot_turn_rate(robot.wheels, cs), yaw_accel)
    return (_reorientation(phi_l, setup, period, rates, accels) + turn
            + _reorientation(setup, phi_r, period, rates, accels))


def zero_error_profile(robot: Robot, path: Path, heading: HeadingProfile, index: int,
                       s: np.ndarray) -> tuple[RateProfile, np.ndarray]:
    """The rates per unit v of ``robot`` along the zero-error trajectory of ``path`` and
    ``heading`` at the nodes ``s`` [m] of segment ``index`` (d = s at zero error): drive speeds |dr_i/ds| (signed along each wheel's axis
    with wheel reversal, so a wheel passing its ICR reverses smoothly), steering rates
    dphi_i/ds = (dr_i/ds x d2r_i/ds2) / |dr_i/ds|^2 - theta_d', yaw rate theta_d', and their
    s-derivatives by central differences; and the wheel angles (m, n) [rad] (NaN where
    singular)."""
    frames, head = _samples(path, heading, index, s)
    _, d, dd, th = _wheel_geometry(robot, frames, head)
    norm2 = d[..., 0] ** 2 + d[..., 1] ** 2
    drive = np.sqrt(norm2)
    if robot.wheel_reversal:  # the sign flips where the direction turns by more than a quarter
        flip = np.sum(d[1:] * d[:-1], axis=-1) < 0.0
        drive = drive * np.concatenate([np.ones((1, robot.n_wheels)), np.cumprod(np.where(flip, -1.0, 1.0), axis=0)])
    with np.errstate(divide="ignore", invalid="ignore"):
        steer = (d[..., 0] * dd[..., 1] - d[..., 1] * dd[..., 0]) / norm2 - head[:, 1:2]
    steer = _fill(steer)
    yaw = head[:, 1]
    grad = (lambda f: np.gradient(f, s, axis=0)) if len(s) > 2 else (lambda f: np.diff(f, axis=0).repeat(2, 0) / np.diff(s)[0])
    profile = RateProfile(s - s[0], drive, steer, yaw, grad(drive), grad(steer), grad(yaw))
    return profile, _node_angles(d, th)


def _fill(values: np.ndarray) -> np.ndarray:
    """Non-finite entries (a node exactly on a wheel's ICR) replaced by the column's
    interpolation between its finite neighbours."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return values
    out = values.copy()
    idx = np.arange(len(values))
    for i in np.flatnonzero(bad.any(axis=0)):
        good = ~bad[:, i]
        out[:, i] = np.interp(idx, idx[good], values[good, i]) if good.any() else 0.0
    return out


def _cuts(robot: Robot, path: Path, heading: HeadingProfile, cs: ConstraintSet, index: int) -> list[float]:
    """The s [m] inside segment ``index`` where the profile must stop: heading breakpoints and
    kinks at which a second-order quantity or the wheel configuration jumps."""
    start, end = path.segment_start(index), path.segment_start(index) + path.segments[index].length
    inside = sorted({s for s in (*getattr(heading, "breakpoints", ()), *getattr(heading, "kinks", ()))
                     if start + 1e-12 < s < end - 1e-12})
    inside = [s for k, s in enumerate(inside) if k == 0 or s - inside[k - 1] > 1e-12]  # (a breakpoint is a kink too)
    return [s for s in inside if _jumps(robot, path, heading, cs, index, index, s)
            or configuration_jumps(robot, path, heading, index, index, s, reversals=True)]


def _jumps(robot: Robot, path: Path, heading: HeadingProfile, cs: ConstraintSet, left: int, right: int,
           s: float) -> bool:
    """Whether a second-order constraint's quantity per unit v differs across s [m] between
    segment ``left``'s left limit and segment ``right``'s right one."""
    return rate_jump(robot, path, heading, cs, left, right, s) > 1e-9


def _sides(robot: Robot, path: Path, heading: HeadingProfile, left: int, right: int, s: float):
    """The zero-error rate profiles just before s [m] on segment ``left`` and just after it
    on segment ``right`` (three nodes each, the outer ones an ulp from s: a heading may answer
    either side at s itself, a keyframe its right one)."""
    eps = 1e-9 * max(1.0, abs(s))
    before, after = math.nextafter(s, -math.inf), math.nextafter(s, math.inf)
    a, _ = zero_error_profile(robot, path, heading, left, np.array([s - 2 * eps, s - eps, before]))
    b, _ = zero_error_profile(robot, path, heading, right, np.array([after, s + eps, s + 2 * eps]))
    return a, b


def rates_continuous(robot: Robot, path: Path, heading: HeadingProfile, left: int, right: int, s: float) -> bool:
    """Whether every wheel's drive speed and steering rate per unit v of ``robot`` at zero
    error on ``path`` with ``heading`` are continuous across s [m] (segment ``left``'s left
    limit to segment ``right``'s right one), to 1e-9 relative: nothing the wheels see jumps."""
    a, b = _sides(robot, path, heading, left, right, s)
    for va, vb in ((np.abs(a.drive[-1]), np.abs(b.drive[0])), (a.steer[-1], b.steer[0])):
        if np.max(np.abs(vb - va)) > 1e-9 * max(1.0, float(np.max(np.abs(va)))):
            return False
    return True


def rate_jump(robot: Robot, path: Path, heading: HeadingProfile, cs: ConstraintSet, left: int, right: int,
              s: float) -> float:
    """The largest jump across s [m] (segment ``left``'s left limit to segment ``right``'s
    right one, at zero error of ``robot`` on ``path`` with ``heading``) of a second-order
    constraint's quantity per unit v (constraints ``cs``), over its limit [s/m]: max_j |c_j+ - c_j-| / g_j (drive speeds by magnitude). Passing s at speed v
    changes the quantity by v |c_j+ - c_j-| at once, so one control period ``dt`` [s] keeps
    the limit when v <= dt / rate_jump. 0 where nothing jumps."""
    a, b = _sides(robot, path, heading, left, right, s)
    worst = 0.0
    for c in cs.second:
        va, vb = a.values(c.quantity)[0][-1], b.values(c.quantity)[0][0]
        if c.quantity == "drive":
            va, vb = np.abs(va), np.abs(vb)
        limits = np.array(c.per_element(cs.n_wheels))
        scale = max(1.0, float(np.max(np.abs(va))))
        jump = np.where(np.abs(vb - va) > 1e-9 * scale, np.abs(vb - va), 0.0) / limits
        worst = max(worst, float(np.max(jump)))
    return worst


def lower_bound_accel(robot: Robot, path: Path, heading: HeadingProfile, ds: float = 1e-3,
                      constraints=None) -> LowerBound:
    """T*_acc for ``robot`` on ``path`` with ``heading`` (grid spacing ``ds`` [m]) under every
    one of ``constraints`` (default the robot's own, :attr:`Robot.constraints`): rest to rest, with a stop wherever a second-order
    quantity or the wheel configuration jumps, and the junction manoeuvres as rest-to-rest
    trapezoids."""
    ds = check_number(ds, "ds", "> 0")
    cs = _constraints(robot, constraints)
    period = math.pi if robot.wheel_reversal else 2.0 * math.pi
    yaw_accel = spot_turn_accel(robot.wheels, cs)
    total = junction_time = 0.0
    mids, speeds = [], []
    for (profile, s), after in _pieces(robot, path, heading, cs, ds):
        if after is not None:
            junction_time += _junction_time(robot, cs, *after, period, yaw_accel)
        sp = plan(cs.canonical(profile, s), profile.d)
        total += sp.time
        mids.append(0.5 * (s[1:] + s[:-1]))
        speeds.append(0.5 * (sp.speed[1:] + sp.speed[:-1]))
    total += junction_time
    s_all, v_all = _coarse(np.concatenate(mids), np.concatenate(speeds), MAX_PROFILE)
    return LowerBound(total, path.length, ds, s_all, v_all, junction_time)


def _pieces(robot: Robot, path: Path, heading: HeadingProfile, cs: ConstraintSet, ds: float):
    """The stretches of the path between stops, each with the manoeuvre after it: pairs of
    ((rate profile, s nodes), (configuration before, configuration after) or None). A stop
    falls where the configuration (wheel angles, theta_d) or a second-order quantity jumps;
    smooth segment junctions are crossed inside one stretch."""
    spans = []  # (segment, a, b, stop before it)
    cusps = set()  # (exact cusps of a wheel track without reversal: a stop, taken CUSP_GAP either side)
    for index in range(len(path.segments)):
        start = path.segment_start(index)
        inside = segment_cusps(robot, path, heading, index)
        cusps.update(inside)
        cuts = sorted({*_cuts(robot, path, heading, cs, index), *inside})
        bounds = [start, *cuts, start + path.segments[index].length]
        for k, (a, b) in enumerate(zip(bounds, bounds[1:])):
            stop = k > 0 or (index > 0 and _jumps(robot, path, heading, cs, index - 1, index, a))
            spans.append((index, a, b, stop, k > 0))
    parts, before = [], None
    for index, a, b, stop, cut in spans:
        s = np.linspace(a, b, max(2, int(math.ceil((b - a) / ds))) + 1)
        edges = [x for z in cs.zones for x in (z.start, z.end) if a < x < b]
        if edges:  # a node on each speed zone's ends, where the cap starts and stops
            s = np.union1d(s, edges)
        if cut or index > 0:  # a heading breakpoint answers its left side at s: start just past it
            s[0] = math.nextafter(a, math.inf)
        at = s.copy()  # (where the rates are evaluated: next to a cusp, CUSP_EVAL from it)
        if a in cusps:
            s[0], at[0] = a + CUSP_GAP, a + CUSP_EVAL
        if b in cusps:
            s[-1], at[-1] = b - CUSP_GAP, b - CUSP_EVAL
        profile, phi = zero_error_profile(robot, path, heading, index, at)
        profile = profile._replace(d=s - s[0])
        first = a if a in cusps else s[0]  # (the heading at the cusp itself: it is continuous there)
        left = (phi[0], float(heading.evaluate(first, path.frame(first, index)).theta))
        right = (phi[-1], float(heading.evaluate(b, path.frame(b, index)).theta))
        jumps = before is not None and _config_jumps(before, left, 2.0 * math.pi)  # (a wheel reversing: a stop)
        if before is not None and (stop or jumps):
            yield _joined(parts), (before, left) if jumps else None
            parts = []
        parts.append((profile, s))
        before = right
    yield _joined(parts), None


def _joined(parts: list) -> tuple[RateProfile, np.ndarray]:
    """One rate profile (and its s nodes) of consecutive spans, the shared node taken once."""
    if len(parts) == 1:
        return parts[0]
    fields = []
    for j in range(1, 7):
        fields.append(np.concatenate([p[j][1:] if k else p[j] for k, (p, _) in enumerate(parts)]))
    s = np.concatenate([s[1:] if k else s for k, (_, s) in enumerate(parts)])
    return RateProfile(s - s[0], *fields), s


def configuration_jumps(robot: Robot, path: Path, heading: HeadingProfile, left: int, right: int,
                        s: float, reversals: bool = False) -> bool:
    """Whether the wheel configuration (wheel angles, theta_d) of ``robot`` at zero error on
    ``path`` with ``heading`` differs across s [m] between segment ``left``'s left limit and segment ``right``'s right one (a corner,
    a jump of theta_d or theta_d'): the robot must stop there to steer. With wheel reversal
    a wheel turning by pi is no jump, unless ``reversals`` (under acceleration bounds, where
    its drive speed must pass through 0: an exact cusp of the path, say)."""
    period = math.pi if robot.wheel_reversal and not reversals else 2.0 * math.pi
    sides = []
    for index, at in ((left, s), (right, math.nextafter(s, math.inf))):
        _, phi = zero_error_profile(robot, path, heading, index, np.array([at, at + 1e-9]))
        sides.append((phi[0], float(heading.evaluate(at, path.frame(at, index)).theta)))
    return _config_jumps(*sides, period)


def _config_jumps(left, right, period: float) -> bool:
    (phi_l, th_l), (phi_r, th_r) = left, right
    ok = ~(np.isnan(phi_l) | np.isnan(phi_r))
    diff = np.abs((phi_r - phi_l + 0.5 * period) % period - 0.5 * period)
    return abs(th_r - th_l) > 1e-9 or bool(np.any(diff[ok] > 1e-9))


def closed_form_time(robot: Robot, path: Path, heading: HeadingProfile, ds: float = 1e-4) -> float:
    """The controller's speed selection (eqs. 12a, 12b, 13) integrated along the zero-error
    path, T = integral ds / v(s) by the midpoint rule, junction stops excluded. A second,
    independent derivation of T* on smooth paths (see :func:`lower_bound`).

    ``robot``: wheel layout and bounds; ``heading``: the desired heading profile; ``ds``: the
    largest midpoint step [m]. Returns T [s].
    """
    from .bounds import UnitRates, admissible_speed, robot_bounds
    from .commands import Gains
    from .feedback import control_terms
    from .geometry import Pose2d
    from .wheels import wheel_rates

    bounds = robot_bounds(robot)
    gains = Gains()
    total = 0.0
    for index, seg in enumerate(path.segments):
        start = path.segment_start(index)
        n = max(2, int(math.ceil(seg.length / ds)))
        h = seg.length / n
        for k in range(n):
            s = start + (k + 0.5) * h
            f = path.frame(s, index)
            hd = heading.evaluate(s, f)
            pose = Pose2d(f.x, f.y, hd.theta)
            terms = control_terms(pose, f, hd, gains)
            rates = wheel_rates(robot.wheels, terms, pose.theta)
            v = admissible_speed(bounds, UnitRates(rates.drive, rates.steer))
            total += h / v
    return total


__all__ = ["LowerBound", "closed_form_time", "configuration_jumps", "lower_bound", "lower_bound_accel",
           "rate_jump", "rates_continuous", "rest_to_rest_time", "zero_error_profile"]
