"""Actuator and chassis limits: one object per limit, gathered in one :class:`ConstraintSet`.

Along the closed-loop path every actuator quantity is a rate per unit base speed v times v
(MATH of docs/controller.md): wheel i's signed drive speed is v q_i(d), its steering rate
v r_i(d) (q_i = |w_i| signed along the wheel's axis, r_i = N_i / D_i [rad/m]), the yaw rate
v kb(d), where d is the distance [m] the reference point Q travels. With x = v^2 and
u = dv/dt, the time derivative of a quantity v c(d) is c u + c' x (c' = dc/dd). So every
limit takes one of two canonical forms, as in TOPP-RA:

* first order (a velocity bound): |c(d)| sqrt(x) <= h, i.e. v <= h / |c(d)|;
* second order (an acceleration bound): |a(d) u + b(d) x| <= g with a = c, b = c'.

Each constraint names the ``quantity`` it limits (``"drive"``: each wheel's ground speed,
``"steer"``: each wheel's steering angle, ``"base"``: v itself, ``"yaw"``: the body heading),
its ``order`` (1: the quantity's rate, 2: the rate's time derivative) and its ``limits``
(per wheel, or one value for a chassis quantity; a scalar applies to every wheel). The
per-period speed choice, the planner, the manoeuvres, the plant, the minimum times T* and
the baselines read these and nothing else, so a new limit is a new object here.

Any other object with a ``max_base_speed(rates) -> float`` method (v [m/s] admitted at the
state whose rates per unit v are ``rates``, :class:`UnitRates`) is a first-order constraint
too; the planner samples it along the path.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol, Sequence

import numpy as np

from .errors import InvalidParameter, check_array, check_number, describe


class UnitRates(NamedTuple):
    """Actuator rates per unit base speed at one state.

    drive: |v_i| / v = sqrt(D_i) for each wheel [-] (a sign, when present, is ignored by
        the bounds).
    steer: phi_dot_i / v = N_i / D_i for each wheel [rad/m].
    yaw: omega / v = kb [rad/m].
    """

    drive: Sequence[float]
    steer: Sequence[float]
    yaw: float = 0.0


class ActuatorBound(Protocol):
    """A first-order constraint: ``max_base_speed(rates)`` -> the largest admissible v [m/s]
    (``math.inf`` when it sets no limit). ``rates`` is a :class:`UnitRates`."""

    def max_base_speed(self, rates: UnitRates) -> float:
        """The largest base speed v [m/s] admitted at the state whose actuator rates per
        unit v are ``rates`` (``math.inf``: no limit)."""
        ...


#: the quantities a built-in constraint can limit, and whether each has one value per wheel
QUANTITIES = {"drive": True, "steer": True, "base": False, "yaw": False}
#: units of each quantity's rate (order 1) and of its time derivative (order 2)
UNITS = {("drive", 1): "m/s", ("drive", 2): "m/s^2", ("steer", 1): "rad/s", ("steer", 2): "rad/s^2",
         ("base", 1): "m/s", ("base", 2): "m/s^2", ("yaw", 1): "rad/s", ("yaw", 2): "rad/s^2"}


class Constraint:
    """|rate of ``quantity``| <= limit (``order`` 1) or |its time derivative| <= limit
    (``order`` 2), per wheel for a wheel quantity. ``limit``: one number > 0 for every wheel
    (or for the chassis), or a sequence with one per wheel; ``math.inf`` sets no limit."""

    quantity: str = ""
    order: int = 1
    #: for a first-order bound on every wheel alike: "drive", "steer" or "base" (the
    #: follower then takes its candidate from the peak rates; see :func:`uniform_limits`)
    uniform: str | None = None

    def __init__(self, limit: float | Sequence[float]):
        name = type(self).__name__
        if isinstance(limit, (int, float)) and not isinstance(limit, bool):
            self.limit = _limit(limit, name)
            self.limits: tuple[float, ...] | None = None
        else:
            items = check_array(limit, name, "a number > 0 or one per wheel")
            if not items or not QUANTITIES[self.quantity]:
                raise InvalidParameter(name, "a number > 0" + (" or one per wheel" if QUANTITIES[self.quantity]
                                                                else ""), describe(limit))
            self.limits = tuple(_limit(v, f"{name}[{i}]") for i, v in enumerate(items))
            self.limit = min(self.limits)

    def per_element(self, n: int) -> tuple[float, ...]:
        """The limit for each of ``n`` wheels (a chassis quantity: a 1-tuple)."""
        if not QUANTITIES[self.quantity]:
            return (self.limit,)
        if self.limits is None:
            return (self.limit,) * n
        if len(self.limits) != n:
            raise InvalidParameter(type(self).__name__, f"one limit per wheel ({n})", describe(list(self.limits)))
        return self.limits

    def max_base_speed(self, rates: UnitRates) -> float:
        """First order: min over the elements of limit / |rate per unit v| [m/s] at the
        :class:`UnitRates` ``rates`` (inf where none moves); second order sets no velocity
        limit (inf)."""
        if self.order != 1:
            return math.inf
        values = _values(self.quantity, rates)
        if self.limits is None:
            worst = max(map(abs, values))
            return self.limit / worst if worst > 0.0 else math.inf
        return min((lim / abs(c) for lim, c in zip(self.limits, values) if c != 0.0), default=math.inf)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.limit if self.limits is None else list(self.limits)})"


def _limit(value: object, key: str) -> float:
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value == math.inf:
        return math.inf
    return check_number(value, key, "> 0")


def _values(quantity: str, rates: UnitRates) -> Sequence[float]:
    if quantity == "drive":
        return rates.drive
    if quantity == "steer":
        return rates.steer
    if quantity == "yaw":
        return (rates.yaw,)
    return (1.0,)


class DriveSpeed(Constraint):
    """|v_i| <= limit [m/s] for each wheel (v = limit / sqrt(D_i))."""

    quantity, order, uniform = "drive", 1, "drive"


class SteerRate(Constraint):
    """|phi_dot_i| <= limit [rad/s] for each wheel (v = limit D_i / |N_i|)."""

    quantity, order, uniform = "steer", 1, "steer"


class BaseSpeed(Constraint):
    """v <= limit [m/s]: a cap on the speed of the reference point Q itself."""

    quantity, order, uniform = "base", 1, "base"

    def max_base_speed(self, rates: UnitRates) -> float:
        """The limit [m/s], whatever the ``rates``."""
        return self.limit


class YawRate(Constraint):
    """|omega| <= limit [rad/s]: a cap on the body's yaw rate (v <= limit / |kb|)."""

    quantity, order = "yaw", 1


class DriveAccel(Constraint):
    """|d v_i / dt| <= limit [m/s^2] for each wheel: |q_i u + q_i' x| <= limit."""

    quantity, order = "drive", 2


class SteerAccel(Constraint):
    """|d phi_dot_i / dt| <= limit [rad/s^2] for each wheel: |r_i u + r_i' x| <= limit."""

    quantity, order = "steer", 2


class BaseAccel(Constraint):
    """|dv / dt| <= limit [m/s^2]: a cap on the acceleration of Q along its path."""

    quantity, order = "base", 2


class YawAccel(Constraint):
    """|d omega / dt| <= limit [rad/s^2]: a cap on the body's yaw acceleration,
    |kb u + kb' x| <= limit."""

    quantity, order = "yaw", 2


class ZoneSpeed:
    """v <= ``limit`` [m/s] while the virtual target is on [``start``, ``end``] (arc length s
    [m] of the path; e.g. a PathPlanner constraint zone). A first-order bound that depends on
    where the target is, so it is not one of the position-free ones (``max_base_speed`` sets
    no limit); consumers ask the set's :meth:`ConstraintSet.zone_speed` (a period),
    :meth:`ConstraintSet.zone_times` (T*), :meth:`ConstraintSet.node_caps` (a planning grid)
    and :meth:`ConstraintSet.zone_cap` (a stretch)."""

    quantity, order = "base", 1

    def __init__(self, limit: float, start: float, end: float):
        self.limit = check_number(limit, "limit", "> 0")
        self.start = check_number(start, "start")
        self.end = check_number(end, "end")
        if not self.end > self.start:
            raise InvalidParameter("end", f"an arc length > start ({self.start!r})", describe(end))

    def max_base_speed(self, rates: UnitRates) -> float:
        """inf: where the target is is not known from the rates (see the class docstring)."""
        return math.inf

    def __repr__(self) -> str:
        return f"ZoneSpeed({self.limit}, start={self.start}, end={self.end})"


#: the names of earlier releases
DriveSpeedBound, SteerRateBound, BaseSpeedBound = DriveSpeed, SteerRate, BaseSpeed


class RateProfile(NamedTuple):
    """Rates per unit v along a grid of the distance d [m] that Q travels (K nodes):
    ``drive`` (K, n) signed drive speeds q_i, ``steer`` (K, n) steering rates r_i [rad/m],
    ``yaw`` (K,) kb [rad/m]; and their derivatives d/dd (same shapes, per metre):
    ``drive_slope``, ``steer_slope``, ``yaw_slope``."""

    d: np.ndarray
    drive: np.ndarray
    steer: np.ndarray
    yaw: np.ndarray
    drive_slope: np.ndarray
    steer_slope: np.ndarray
    yaw_slope: np.ndarray

    def values(self, quantity: str) -> tuple[np.ndarray, np.ndarray]:
        """(c, c') of ``quantity`` along the grid, shape (K, elements)."""
        if quantity == "drive":
            return self.drive, self.drive_slope
        if quantity == "steer":
            return self.steer, self.steer_slope
        if quantity == "yaw":
            return self.yaw[:, None], self.yaw_slope[:, None]
        ones = np.ones((len(self.d), 1))
        return ones, 0.0 * ones

    def rates(self, k: int) -> UnitRates:
        """The :class:`UnitRates` at node ``k``."""
        return UnitRates(np.abs(self.drive[k]).tolist(), self.steer[k].tolist(), float(self.yaw[k]))


class Canonical(NamedTuple):
    """The canonical form of a constraint set on a grid of K nodes: ``x_max`` (K,), the
    largest x = v^2 [m^2/s^2] the first-order bounds admit; and the second-order rows
    |a u + b x| <= g, ``a``, ``b`` (K, m) and ``g`` (m,) (m = 0 without such bounds)."""

    x_max: np.ndarray
    a: np.ndarray
    b: np.ndarray
    g: np.ndarray


class ConstraintSet:
    """The limits of one robot (or one controller): the ``constraints`` objects, and what
    each consumer reads of them. ``n_wheels``: the robot's wheel count (per-wheel limits must
    have one entry per wheel)."""

    def __init__(self, constraints: Sequence[object], n_wheels: int):
        self.constraints = tuple(constraints)
        self.n_wheels = int(n_wheels)
        for i, c in enumerate(self.constraints):
            if not callable(getattr(c, "max_base_speed", None)):
                raise InvalidParameter(f"constraints[{i}]", "a constraint (an object with max_base_speed)",
                                       describe(c))
            if isinstance(c, Constraint):
                c.per_element(self.n_wheels)  # checks a per-wheel limit's length
        self.zones = tuple(c for c in self.constraints if isinstance(c, ZoneSpeed))
        self.first = tuple(c for c in self.constraints if getattr(c, "order", 1) == 1 and not isinstance(c, ZoneSpeed))
        self.second = tuple(c for c in self.constraints if getattr(c, "order", 1) == 2)
        (self.drive_limit, self.steer_limit, self.base_limit,
         self.others) = uniform_limits(self.first)

    # -- limits of one actuator quantity ------------------------------------------------
    def limits(self, quantity: str, order: int = 1) -> tuple[float, ...]:
        """The tightest built-in limit of ``quantity`` of ``order`` per element (per wheel for
        a wheel quantity, else a 1-tuple); inf where no constraint limits it."""
        n = self.n_wheels if QUANTITIES[quantity] else 1
        out = [math.inf] * n
        for c in self.constraints:
            if isinstance(c, Constraint) and c.quantity == quantity and c.order == order:
                out = [min(a, b) for a, b in zip(out, c.per_element(self.n_wheels))]
        return tuple(out)

    def limit(self, quantity: str, order: int = 1) -> float:
        """The tightest limit of ``quantity`` of ``order`` over all its elements (inf: none)."""
        return min(self.limits(quantity, order))

    @property
    def has_acceleration(self) -> bool:
        """True when some second-order constraint is finite."""
        return any(c.limit < math.inf for c in self.second)

    # -- the per-period speed choice -------------------------------------------------
    def max_base_speed(self, rates: UnitRates) -> float:
        """The largest v [m/s] every first-order constraint admits at ``rates`` (inf: none)."""
        return min((c.max_base_speed(rates) for c in self.first), default=math.inf)

    def speed_from_peaks(self, drive: Sequence[float], steer: Sequence[float], peak_drive: float,
                         peak_steer: float, yaw: float = 0.0) -> float:
        """As :meth:`max_base_speed` at the rates ``drive``, ``steer``, ``yaw`` whose largest
        magnitudes are ``peak_drive``, ``peak_steer`` (the uniform bounds are taken from the
        peaks, any other from the rates); 0 when no actuator moves at all."""
        v = self.base_limit
        if peak_drive > 0.0 and self.drive_limit < v * peak_drive:
            v = self.drive_limit / peak_drive
        if peak_steer > 0.0 and self.steer_limit < v * peak_steer:
            v = self.steer_limit / peak_steer
        if self.others:  # (a drive mean < 0: the wheel reverses within the period)
            rates = UnitRates([abs(d) for d in drive], steer, yaw)
            for c in self.others:
                v = min(v, c.max_base_speed(rates))
        return v if v < math.inf else 0.0

    # -- speed zones: limits by where the target is ----------------------------------
    def zone_cap(self, s0: float, s1: float) -> float:
        """The tightest :class:`ZoneSpeed` limit [m/s] of a zone that [``s0``, ``s1``] [m]
        (the target's travel over a period) touches; inf when none does."""
        cap = math.inf
        for z in self.zones:
            if s1 >= z.start and s0 <= z.end and z.limit < cap:
                cap = z.limit
        return cap

    def zone_speed(self, s: float, v: float, rate: float, dt: float) -> float:
        """The largest speed [m/s] up to ``v`` for a period of ``dt`` [s] with the target at
        ``s`` [m] advancing ``rate`` metres per metre of Q: within a zone's limit wherever
        the target is in the zone or gets into it during the period, unless it would stop
        short of it (then as far as the zone's start at most)."""
        for z in self.zones:
            if v > z.limit and s <= z.end and s + rate * v * dt >= z.start:
                short = (z.start - s) / (rate * dt) if s < z.start and rate > 0.0 else 0.0
                v = max(z.limit, short) if short < v else v
        return v

    def zone_times(self, s: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The least times [s] of the intervals between consecutive nodes ``s`` [m] whose
        least ``times`` [s] without the speed zones are given: the part of an interval inside
        a zone taken at no more than its limit (where that is slower), the rest as before."""
        step = np.diff(s)
        with np.errstate(divide="ignore", invalid="ignore"):
            pace = np.where(step > 0.0, times / step, 0.0)  # [s/m] without the zones
        extra = np.zeros(len(step))
        for z in self.zones:
            inside = np.clip(np.minimum(s[1:], z.end) - np.maximum(s[:-1], z.start), 0.0, None)
            extra = np.maximum(extra, inside * np.clip(1.0 / z.limit - pace, 0.0, None))
        return times + extra

    def node_caps(self, s: np.ndarray, widen: bool = False) -> np.ndarray:
        """The zone cap [m/s] at every node ``s`` [m] (inf outside every zone); with
        ``widen`` also at a node whose interval to a neighbour enters a zone, so that a speed
        planned on the nodes keeps the cap through all of it."""
        caps = np.full(len(s), math.inf)
        for z in self.zones:
            hit = (s >= z.start) & (s <= z.end)
            if widen and len(s) > 1:
                enters = (s[1:] > z.start) & (s[:-1] < z.end)
                hit[:-1] |= enters
                hit[1:] |= enters
            caps = np.where(hit, np.minimum(caps, z.limit), caps)
        return caps

    # -- the canonical form along a grid ---------------------------------------------
    def canonical(self, profile: RateProfile, s: np.ndarray | None = None, widen: bool = False) -> Canonical:
        """Every constraint in canonical form on the nodes of ``profile``; the speed zones
        too when the target's arc length ``s`` [m] at each node is given (``widen``: as
        :meth:`node_caps`)."""
        k = len(profile.d)
        x_max = np.full(k, math.inf)
        if self.zones and s is not None:
            x_max = self.node_caps(np.asarray(s, dtype=float), widen) ** 2
        for c in self.first:
            if isinstance(c, Constraint):
                values, _ = profile.values(c.quantity)
                limits = np.array(c.per_element(self.n_wheels))
                with np.errstate(divide="ignore", over="ignore"):  # (past the float range: inf, no cap)
                    x_max = np.minimum(x_max, np.min(np.where(values != 0.0, (limits / np.abs(values)) ** 2,
                                                              math.inf), axis=1))
            else:  # any other first-order bound: sampled at every node
                x_max = np.minimum(x_max, [c.max_base_speed(profile.rates(j)) ** 2 for j in range(k)])
        a, b, g = [], [], []
        for c in self.second:
            values, slopes = profile.values(c.quantity)
            limits = c.per_element(self.n_wheels)
            for j, lim in enumerate(limits):
                if lim < math.inf:
                    a.append(values[:, j])
                    b.append(slopes[:, j])
                    g.append(lim)
        if not a:
            return Canonical(x_max, np.zeros((k, 0)), np.zeros((k, 0)), np.zeros(0))
        return Canonical(x_max, np.stack(a, axis=1), np.stack(b, axis=1), np.array(g))

    def __iter__(self):
        return iter(self.constraints)

    def __len__(self) -> int:
        return len(self.constraints)

    def __repr__(self) -> str:
        return f"ConstraintSet({list(self.constraints)!r})"


def robot_constraints(robot) -> tuple[Constraint, ...]:
    """The constraints of a :class:`~steerpath.robot.Robot`: its drive-speed and steering-rate
    bounds, then each optional limit it has (wheel drive and steering accelerations, chassis
    speed, yaw rate, acceleration and yaw acceleration, a :class:`ZoneSpeed` per speed zone)."""
    out: list[Constraint] = [DriveSpeed(robot.max_drive_speed), SteerRate(robot.max_steer_rate)]
    for key, kind in (("max_drive_accel", DriveAccel), ("max_steer_accel", SteerAccel), ("max_base_speed", BaseSpeed),
                      ("max_yaw_rate", YawRate), ("max_base_accel", BaseAccel), ("max_yaw_accel", YawAccel)):
        if getattr(robot, key, None) is not None:
            out.append(kind(getattr(robot, key)))
    out += [ZoneSpeed(limit, start, end) for start, end, limit in getattr(robot, "speed_zones", None) or ()]
    return tuple(out)


def uniform_limits(bounds: Sequence[object]) -> tuple[float, float, float, tuple[object, ...]]:
    """Split first-order ``bounds`` into the tightest uniform limits and the rest.

    A bound whose class declares ``uniform = "drive"``, ``"steer"`` or ``"base"`` and has one
    ``limit`` for every wheel is that limit on every wheel's drive speed [m/s], every
    steering rate [rad/s] or on v itself: its candidate is that limit over the largest rate
    per unit v, so a loop that tracks the peak rates needs no call per bound. Returns (drive
    limit, steer limit, base limit, other bounds), ``math.inf`` where no such bound is given;
    the other bounds are asked through ``max_base_speed`` as usual (so is a subclass that
    overrides it, or a per-wheel limit)."""
    limits = {"drive": math.inf, "steer": math.inf, "base": math.inf}
    others = []
    for b in bounds:
        kind = _uniform_kind(type(b))
        if kind in limits and getattr(b, "limits", None) is None:
            limits[kind] = min(limits[kind], b.limit)
        else:
            others.append(b)
    return limits["drive"], limits["steer"], limits["base"], tuple(others)


def _uniform_kind(cls: type) -> str | None:
    """The ``uniform`` kind ``cls`` declares, or None: also None for a subclass that
    overrides ``max_base_speed`` (its bound is no longer that uniform limit)."""
    for base in cls.__mro__:
        if "uniform" in base.__dict__:
            declared = base.__dict__["uniform"]
            return declared if declared and cls.max_base_speed is base.max_base_speed else None
    return None


def spot_turn_rate(wheels: Sequence[tuple[float, float]], constraints: ConstraintSet) -> float:
    """The largest yaw rate [rad/s] of a spot turn about Q for wheels at ``wheels`` (l_i [m],
    body frame): every wheel's ground speed |omega| |l_i| within its drive limit in
    ``constraints`` (a :class:`~steerpath.constraints.ConstraintSet`), and its yaw-rate limit."""
    rate = constraints.limit("yaw")
    for (lx, ly), vmax in zip(wheels, constraints.limits("drive")):
        r = math.hypot(lx, ly)
        if r > 0.0:
            rate = min(rate, vmax / r)
    return rate


def spot_turn_accel(wheels: Sequence[tuple[float, float]], constraints: ConstraintSet) -> float:
    """The largest yaw acceleration [rad/s^2] of a spot turn about Q for wheels at ``wheels``
    (l_i [m], body frame): every wheel's ground-speed change |omega_dot| |l_i| within its
    drive-acceleration limit in ``constraints`` (and a second-order yaw limit, if any); inf
    without such limits."""
    accel = constraints.limit("yaw", 2)
    for (lx, ly), limit in zip(wheels, constraints.limits("drive", 2)):
        r = math.hypot(lx, ly)
        if r > 0.0:
            accel = min(accel, limit / r)
    return accel


def within_step(value: float, last: float, room: float) -> float:
    """``value`` clamped to [last - room, last + room]: a quantity whose rate of change is
    bounded moves at most ``room`` (limit x period) from its ``last`` value in a period."""
    return last + room if value > last + room else last - room if value < last - room else value


def admissible_speed(bounds: Sequence[object], rates: UnitRates) -> float:
    """min over ``bounds`` of their candidate speeds [m/s] at ``rates`` (a :class:`UnitRates`)."""
    return min(b.max_base_speed(rates) for b in bounds)


__all__ = ["ActuatorBound", "admissible_speed", "BaseAccel", "BaseSpeed", "BaseSpeedBound", "Canonical",
           "Constraint", "ConstraintSet", "DriveAccel", "DriveSpeed", "DriveSpeedBound", "RateProfile",
           "robot_constraints", "spot_turn_accel", "spot_turn_rate", "SteerAccel", "SteerRate",
           "SteerRateBound", "uniform_limits", "UnitRates", "within_step", "YawAccel", "YawRate",
           "ZoneSpeed"]
