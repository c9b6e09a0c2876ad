"""The speed policy for acceleration bounds: a receding-horizon plan and a one-period limiter.

With second-order constraints (drive and steering accelerations) the speed must be chosen
ahead: :class:`HorizonPlan` predicts the closed loop at unit speed over a horizon
(:class:`~steerpath.prediction.Predictor`), puts every constraint into canonical form along it
(planned at ``1 - margin`` of every second-order limit, so feedback has room) and computes
the controllable sets of TOPP-RA (:func:`steerpath.planner.controllable_ends`): at each node
the largest v^2 from which the robot can still keep every bound and meet the horizon's end
(at rest on a stop where it must halt; at most ``accel dt`` so the step to rest keeps the
bound; at rest at the horizon's end otherwise). Each period the speed is the largest v whose
period ends inside them, v^2 <= hi(d + v dt) (:meth:`HorizonPlan.cap`), and
:func:`step_interval` keeps every wheel's commanded speed and steering rate within one period's
change of the last command. It replans every ``replan_period`` seconds, when the robot has
used up the horizon's margin, after every stop, and when the errors jump away from the
prediction (a pose jump, a relocalisation).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .constraints import Canonical, ConstraintSet
from .errors import InvalidParameter, check_number
from .planner import controllable_ends, interpolated, plan
from .prediction import Predictor


@dataclass(frozen=True)
class HorizonConfig:
    """The settings of the acceleration-bounded speed plan.

    margin: the plan keeps (1 - margin) of every second-order limit (the commands keep the
        full limit).
    replan_period: [s] the longest time between two plans.
    braking_distances: the horizon is the distance of one replan period at the speed bound
        plus this many braking distances from it.
    error_jump: [m, rad] replan when xe, ye or theta_e differ from the prediction (linear
        between its nodes) by more (a 1 cm pose jump does; 2 mm of pose noise mostly does not).
    nodes: the planning nodes over a horizon, or over the distance to the next stop where the
        robot halts where that is shorter (their spacing is at least one period at the speed
        bound; refined where the speed bound changes fast and before that stop).
    align_periods: a stop the robot passes (where the rates jump) is approached at its
        capped speed from this many periods out (the follower passes it within a period).
    speed_lag: [s] fed the wheels' measured speeds (``update(..., wheels=...)``), a wheel
        whose speed is within its drive acceleration limit times this of its last command is
        taken as following it (a speed loop's lag): the next command ramps from the command;
        farther off (a stall, an e-stop, a push), from the nearest speed that close to the
        measured one.
    """

    margin: float = 0.02
    replan_period: float = 1.0
    braking_distances: float = 4.0
    error_jump: float = 0.008
    nodes: int = 240
    align_periods: int = 8
    speed_lag: float = 0.25

    def __post_init__(self) -> None:
        for name in ("replan_period", "braking_distances", "error_jump", "speed_lag"):
            object.__setattr__(self, name, check_number(getattr(self, name), name, "> 0"))
        if check_number(self.margin, "margin", ">= 0") >= 0.5:
            raise InvalidParameter("margin", "a number in [0, 0.5)", self.margin)
        for name in ("nodes", "align_periods"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < (8 if name == "nodes" else 1):
                raise InvalidParameter(name, f"an integer >= {8 if name == 'nodes' else 1}", value)


def step_interval(coefficients: Sequence[float], previous: Sequence[float],
                  rooms: Sequence[float]) -> tuple[float, float]:
    """The v [m/s] for which every quantity c_i v (``coefficients``) stays within room_i of
    its value ``previous`` in the last period (``rooms``: its limit times the period; inf
    where unbounded, for a finite previous value): (lowest, highest) v >= 0, lowest >
    highest when none does."""
    inf = math.inf
    lo, hi = 0.0, inf
    for c, p, room in zip(coefficients, previous, rooms):
        a, b = p - room, p + room  # c v in [a, b]
        if c > 0.0:
            low, high = a / c, b / c
        elif c < 0.0:
            low, high = b / c, a / c
        elif a <= 0.0 <= b:
            continue
        else:
            return inf, 0.0
        if low > lo:  # (comparisons, not max and min: this runs twice per wheel every period)
            lo = low
        if high < hi:
            hi = high
    return lo, hi


class HorizonPlan:
    """The receding-horizon plan of one follower: its constraint set ``constraints`` (the
    second-order ones planned at 1 - margin), its ``predictor``, the rate jump per unit v
    over the limit [s/m] at every stop ``jumps`` (the speed there is at most dt / jump), the
    robot's ``size`` max |l_i| [m] and the settings ``config``."""

    def __init__(self, constraints: ConstraintSet, predictor: Predictor, jumps: Sequence[float],
                 size: float, config: HorizonConfig | None = None):
        self.config = config or HorizonConfig()
        self.constraints = constraints
        self.predictor = predictor
        self.jumps = list(jumps)
        self.size = size
        self.plans = 0  # plans made (a count for tests and studies)
        #: the share of a second-order limit that the rates' change from one period to the next
        #: uses up at constant speed (pose noise: the wheels' rates per unit v jitter), set by the
        #: follower; the plan leaves it free (see :attr:`room`)
        self.jitter = 0.0
        self.reset()

    def reset(self) -> None:
        """Forget the plan (after a stop, a manoeuvre or a restart)."""
        self.grid: list[float] = []
        self.ends: list[float] = []
        self.errors: list | None = None  # the prediction's (xe, ye, theta_e) per node
        self.error_grid: list[float] = []  # ... and its nodes (the plan's grid may have more)
        self.distance = 0.0   # [m] travelled since the plan's start
        self.age = 0.0        # [s] since the plan was made
        self.usable = 0.0     # [m] of the plan that can be followed before a new one is due
        self.profile = None   # the planned speed profile (forward pass), for figures

    def advance(self, distance: float, dt: float) -> None:
        """Account for a period of ``dt`` [s] in which Q travelled ``distance`` [m]."""
        self.distance += distance
        self.age += dt

    def _due(self, errors) -> bool:
        cfg = self.config
        if not self.grid or self.age >= cfg.replan_period or self.distance >= self.usable:
            return True
        xe, ye, theta_e = self._predicted_errors(self.distance)
        jump = cfg.error_jump
        return abs(errors[0] - xe) > jump or abs(errors[1] - ye) > jump or abs(errors[2] - theta_e) > jump

    def _predicted_errors(self, d: float) -> tuple[float, float, float]:
        """The prediction's (xe, ye, theta_e) where Q has travelled ``d`` [m] since the plan:
        linear between its nodes (constant past the last)."""
        grid, errors = self.error_grid, self.errors
        k = bisect.bisect_right(grid, d)
        if k >= len(grid):
            return errors[-1]
        span = grid[k] - grid[k - 1] if k > 0 else 0.0
        if span <= 0.0:  # (before the first node, or nodes a rounding apart)
            return errors[k]
        t = (d - grid[k - 1]) / span
        a, b = errors[k - 1], errors[k]
        return a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])

    def cap(self, state, errors, v_bound: float, drive: Sequence[float], steer: Sequence[float],
            dt: float, yaw: float = 0.0) -> float:
        """The largest v [m/s] whose period of ``dt`` [s] ends inside the controllable sets,
        v^2 <= hi(d + v dt), replanning first when due. ``state``: (pose, s, floor, segment,
        stop index, set-point angles) of the follower; ``errors``: its tracking errors now;
        ``v_bound``: the first-order constraints' speed now [m/s]; ``drive``, ``steer``,
        ``yaw``: the rates per unit v now (for the horizon's length)."""
        if self._due(errors):
            self._replan(state, v_bound, drive, steer, yaw, dt)
        v = self._largest(self.distance, dt)
        return v if v < v_bound else v_bound

    def _largest(self, d: float, dt: float) -> float:
        """The largest v with v^2 <= hi(d + v dt / 2), hi the controllable sets' ends linear
        between the nodes (constant past the last). Evaluated half a period ahead, this is
        exact in discrete time where a constant deceleration a bounds hi = 2 a (D - d): a
        period at v and then steps of a dt down to rest cover v^2 / (2 a) + v dt / 2, and the
        last step lands on D at most a dt fast. On the interval [d_k, d_k+1] that holds the
        point, v^2 = h_k + m (d + v dt / 2 - d_k) (m its slope) is a quadratic."""
        grid, ends = self.grid, self.ends
        k = max(bisect.bisect_right(grid, d) - 1, 0)
        half = 0.5 * dt
        while k < len(grid) - 1:
            m = (ends[k + 1] - ends[k]) / (grid[k + 1] - grid[k])
            c = ends[k] + m * (d - grid[k])  # hi at d, extended along the interval
            b = m * half
            v = 0.5 * (b + math.sqrt(max(b * b + 4.0 * c, 0.0)))
            if d + v * half <= grid[k + 1]:
                return v
            k += 1
        return math.sqrt(ends[-1])

    def _replan(self, state, v_bound: float, drive: Sequence[float], steer: Sequence[float], yaw: float,
                dt: float) -> None:
        pose, s, floor, segment, stop_index, angles = state
        cfg = self.config
        v_ref = v_bound if 0.0 < v_bound < math.inf else self.size / max(dt, 1e-9)
        accel = self._reference_accel(drive, steer, yaw)
        braking = v_ref * v_ref / (2.0 * accel) if accel > 0.0 else 0.0
        length = v_ref * cfg.replan_period + cfg.braking_distances * braking + 2.0 * v_ref * dt
        length = max(length, 1e-3 * self.size)
        # the nodes spread over what is predicted: to the next stop where the robot halts, not
        # over a horizon that reaches far past it (slow second-order limits: a yaw-acceleration
        # bound of 0.05 rad/s^2 makes it hundreds of metres), nor over a few millimetres of
        # target travel when Q is far behind
        ahead = min(length, self.predictor.halt_distance(pose[0], pose[1], s, stop_index) + self.size)
        step = max(ahead / cfg.nodes, v_ref * dt, 1e-9)
        pred = self.predictor.run(pose, s, floor, segment, stop_index, angles, length, step,
                                  self.constraints.speed_from_peaks)
        canonical = self._planned(self.constraints.canonical(pred.profile, pred.s, widen=True))
        d = pred.profile.d
        for k, index in reversed(pred.stops):  # a jump of the rates: at most dt / jump through
            jump = self.jumps[index]  # it, from align_periods periods before it
            if jump > 0.0:
                cap = self.room * dt / jump
                d, canonical = _capped_before(d, canonical, k, cfg.align_periods * cap * dt, cap * cap)
        canonical = interpolated(canonical, d)
        ends = controllable_ends(canonical, d, 0.0)  # at rest on a stop or the horizon's end
        x_period = period_minimum(d, canonical.x_max, np.minimum(ends, canonical.x_max), dt)
        if (x_period < canonical.x_max).any():  # a period would reach a lower bound: planned for
            canonical = canonical._replace(x_max=x_period)
            ends = controllable_ends(canonical, d, 0.0)
        self.grid, self.ends = d.tolist(), ends.tolist()
        self.errors = pred.errors.tolist()  # (read every period: floats, not numpy scalars)
        self.error_grid = pred.profile.d.tolist()
        self.distance = self.age = 0.0
        # the plan is followed until the distance of one replan period at the speed bound is
        # used up, unless it reaches a stop (then to the end)
        self.usable = d[-1] if pred.end is not None else max(d[-1] - cfg.braking_distances * braking, 0.5 * d[-1])
        self.profile = (d, canonical)
        self.plans += 1

    def _planned(self, c: Canonical) -> Canonical:
        """The canonical form with every second-order limit reduced by the margin and the
        share of it the commands' jitter uses up (:attr:`jitter`)."""
        return c._replace(g=self.room * c.g)

    @property
    def room(self) -> float:
        """The share of every second-order limit the plan uses: 1 - margin - jitter (at least
        half of it)."""
        return max(1.0 - self.config.margin - self.jitter, 0.5)

    def _reference_accel(self, drive: Sequence[float], steer: Sequence[float], yaw: float = 0.0) -> float:
        """An estimate of the base acceleration [m/s^2] the second-order limits allow at a
        state (min over wheels and the yaw of limit / |rate per unit v|, with the margin); inf
        without."""
        cs = self.constraints
        out = math.inf
        for limits, values in ((cs.limits("drive", 2), drive), (cs.limits("steer", 2), steer),
                               (cs.limits("yaw", 2), (yaw,))):
            for lim, c in zip(limits, values):
                if lim < math.inf and c != 0.0:
                    out = min(out, lim / abs(c))
        base = cs.limit("base", 2)
        out = min(out, base)
        return self.room * out

    def planned_profile(self):
        """The forward pass of the current plan (:class:`~steerpath.planner.SpeedProfile`),
        or None before the first plan."""
        if self.profile is None:
            return None
        d, canonical = self.profile
        return plan(canonical, d, math.inf, self.ends[-1])


def period_minimum(d: np.ndarray, x_max: np.ndarray, x: np.ndarray, dt: float) -> np.ndarray:
    """``x_max`` [m^2/s^2] on the grid ``d`` [m] lowered at each node to its least over the
    nodes a period of ``dt`` [s] from there reaches at the speed sqrt(``x``): the
    first-order bounds the follower applies over the whole period (the period's mean
    rates), where they fall within it (a speed bound that dips between two periods' starts;
    the least of the nodes, above those means: on the safe side). A range minimum by a
    sparse table: levels of the minima over 2^l nodes."""
    n = len(d)
    start = np.arange(n)
    stop = np.maximum(np.searchsorted(d, d + np.sqrt(np.maximum(x, 0.0)) * dt, side="left"), start + 1)
    levels = [np.asarray(x_max, dtype=float)]
    while 2 ** len(levels) <= n:
        half = 2 ** (len(levels) - 1)
        last = levels[-1]
        levels.append(np.minimum(last[:len(last) - half], last[half:]))
    level = np.floor(np.log2(stop - start)).astype(int)
    out = np.empty(n)
    for lv in np.unique(level).tolist():
        k = np.flatnonzero(level == lv)
        table = levels[lv]
        out[k] = np.minimum(table[k], table[stop[k] - 2 ** lv])
    return out


def _capped_before(d: np.ndarray, c: Canonical, k: int, stretch: float, x_cap: float):
    """The grid ``d`` and canonical form ``c`` with x <= ``x_cap`` over the ``stretch`` [m]
    before node ``k`` and on it: a node is put at d_k - stretch (its rows interpolated
    linearly) unless one lies there already."""
    start = d[k] - stretch
    j = int(np.searchsorted(d, start, side="right"))  # the first node after the stretch's start
    x_max = c.x_max.copy()
    if 0 < j <= k and d[j - 1] < start:
        t = (start - d[j - 1]) / (d[j] - d[j - 1])
        row = lambda a: (1.0 - t) * a[j - 1] + t * a[j]  # noqa: E731
        d = np.insert(d, j, start)
        x_max = np.insert(x_max, j, row(x_max))
        c = c._replace(a=np.insert(c.a, j, row(c.a), axis=0), b=np.insert(c.b, j, row(c.b), axis=0))
        k += 1
    lo = max(j, 0) if j <= k else k
    x_max[lo:k + 1] = np.minimum(x_max[lo:k + 1], x_cap)
    return d, c._replace(x_max=x_max)


__all__ = ["HorizonConfig", "HorizonPlan", "step_interval"]
