"""The bounded-velocity path follower: orchestration of the controller's parts.

Use in a robot loop::

    follower = PathFollower(robot, path, heading)
    while not follower.finished:
        command = follower.update(pose, dt)   # pose: Pose2d in the world frame
        send(command.wheels)                  # steering angle + signed ground speed per wheel

The follower owns the virtual target s, whose progress s_dot = ks v is itself a control
signal. Every control gain is per metre travelled, independent of the base speed v, and v is
chosen at each call as the largest value that keeps every constraint (so at least one
actuator works at its limit). Its parts, each in a module of its own:

* the feedback law (:mod:`steerpath.feedback`): errors and per-metre control terms;
* the per-wheel math (:mod:`steerpath.wheels`): rates per unit v, angles, set-points;
* the speed policy (:mod:`steerpath.speed`): the look-ahead over the constraint set
  (:mod:`steerpath.constraints`);
* the junctions and manoeuvres (:mod:`steerpath.manoeuvres`): stops, re-orientation, spot turns;

over an explicit :class:`FollowerState`.
"""

from __future__ import annotations

import itertools
import math
import operator

import numpy as np
from dataclasses import dataclass, field
from typing import Sequence

from . import ranges
from .commands import HEADING_TOLERANCE, POSITION_TOLERANCE, Gains, Mode, TrackingErrors, WheelCommands
from .constraints import ConstraintSet, UnitRates, spot_turn_accel, spot_turn_rate
from .errors import InvalidParameter, check_number
from .feedback import ControlTerms, control_terms
from .geometry import Pose2d, Twist2d, _new, wrap_angle
from .heading import HeadingProfile, HeadingSample, SmoothstepHeading
from .kinematics import ForwardKinematics, nearest_wheel_direction, spot_turn_setup
from .horizon import HorizonConfig, HorizonPlan, step_interval
from .lower_bound import configuration_jumps, rate_jump, rates_continuous
from .manoeuvres import Reorient, SpotTurn, plan_stops
from .prediction import LANDING_ROUNDING, Predictor
from .paths import Line, Path, PathFrame
from .robot import Robot
from .branches import choose_branches, unwinding_stops, zero_error_angles
from .cusps import CUSP_GAP, cusp_stops, exact, held_at, hold_windows, near_passes, within_windows
from .speed import LookAhead, SpeedConfig
from .wheels import (WheelPass, WheelRates, facing, first_angles, held_wheels, setpoints, wheel_pass, wheel_rates,
                     within_limits)

#: a wheel rolling slower than this fraction of v (|w_i| < SLOW_WHEEL) is not stopped for
#: while tracking: its direction is ill-conditioned near the ICR
SLOW_WHEEL = 0.3


@dataclass
class FollowerState:
    """What the follower remembers between periods.

    s: the virtual target [m].  floor: the last stop it landed on [m] (it never runs back
    past it).  segment: the path segment that answers for s; next_segment: the one after
    the stop just landed on.  stop_index: the next stop in the follower's list.
    angles: the steering set-points [rad] at the end of the last period (None before the
    first command).  manoeuvres: the pending ones (:mod:`steerpath.manoeuvres`).
    at_junction: the target stands on a stop, to be entered next period; align: just past a
    junction, every rolling wheel is steered to the new configuration first.
    at_end: the target stands on the path end.  approach: the follower of the straight
    approach the robot is on to the stop the target stands on (None: none).
    finished: the target reached the path end and the robot is within the tolerances of
    the end pose.  stop_requested: :meth:`PathFollower.stop` was called (and no resume
    since); stopped: the robot is held at rest on that request.
    last_speeds, last_rates: the wheels' commanded speeds [m/s] and steering rates [rad/s] of
    the last period (None: at rest), which acceleration bounds are kept against;
    last_feedforward: the part v phi_dot_i / v of those steering rates (a lag's correction
    apart).
    """

    s: float = 0.0
    floor: float = 0.0
    segment: int = 0
    next_segment: int | None = 0
    stop_index: int = 0
    angles: list[float] | None = None
    manoeuvres: list = field(default_factory=list)
    at_junction: bool = False
    align: bool = False
    at_end: bool = False
    approach: "PathFollower | None" = None
    finished: bool = False
    stop_requested: bool = False
    stopped: bool = False
    last_speeds: tuple[float, ...] | None = None
    last_rates: tuple[float, ...] | None = None
    last_feedforward: list[float] | None = None


#: the poses and periods update() acts on (others: a FAULT hold): |x|, |y| <= 1e9 m and
#: |theta| <= 1e9 rad (a thousand times the scenario's ranges, so that a robot started at
#: their edge can still move; floats there still resolve 0.1 um), dt in [1e-6, 10] s (the
#: scenario's range of periods)
_POSITION_LIMIT, _ANGLE_LIMIT, _PERIODS = 1e9, 1e9, ranges.PERIOD
_DT_LO, _DT_HI = _PERIODS.lo, _PERIODS.hi

#: the jitter of the drive rates is smoothed over about this many periods (see _track_jitter)
JITTER_PERIODS = 50
#: the braking speed to a stop is taken as above v without the pass over the wheels only where
#: a lower bound of it exceeds v by this fraction (the bound's and the speed's rounding are
#: some 1e-15 of it; see PathFollower._brakes_above)
BRAKING_MARGIN = 1e-9
#: fed measured steering angles, one within this [rad] of its set-point is taken as at it
#: (PathFollower's measured_angle_band, 0.57 degree: for encoders whose noise is a third of it
#: or less)
MEASURED_ANGLE_BAND = 0.01
#: with acceleration bounds, the path end is done (and a halt's manoeuvre starts) only with
#: every wheel's last commanded speed and steering rate within one period's change of rest,
#: times 1 + this (the planned landing's, up to rounding)
_ROLLING_SLACK = 1e-6


def _angle(value: object, key: str) -> float:
    """``value`` as a wheel angle [rad]: a finite number within the scenario's range of
    angles, else InvalidParameter naming ``key``."""
    angle = check_number(value, key)
    ranges.ANGLE.check(angle, key)
    return angle


def nearest_point(path: Path, x: float, y: float, samples: int = 2000) -> float:
    """The s [m] of the point of ``path`` nearest (x, y) [m]: the nearest of ``samples``
    equally spaced points, refined by golden-section search between its neighbours."""
    grid = np.linspace(0.0, path.length, samples + 1)
    xy = path.frames(grid)[:, :2]
    k = int(np.argmin(np.hypot(xy[:, 0] - x, xy[:, 1] - y)))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, samples)]

    def dist(s: float) -> float:
        f = path.frame(s)
        return math.hypot(f.x - x, f.y - y)

    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(60):
        a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        if dist(a) <= dist(b):
            hi = b
        else:
            lo = a
    return 0.5 * (lo + hi)


def _signed(signs: list[float], values: list[float]) -> list[float]:
    """Per wheel ``values`` times the drive ``signs`` (+-1): the list ``values`` itself when no
    sign is -1 (1.0 x is x, to the bit; no wheel reversed, the usual case), else a new list."""
    return values if -1.0 not in signs else list(map(operator.mul, signs, values))  # (map: 0.1 us
    # less than a comprehension)


def _narrowed(lo: float, hi: float, interval: tuple[float, float], nearest: bool = False) -> tuple[float, float]:
    """[``lo``, ``hi``] narrowed to its overlap with ``interval`` (low, high; low > high: empty);
    where they do not overlap, kept, or with ``nearest`` narrowed to its end nearest
    ``interval`` (whose bound is then broken by as little as [lo, hi] allows); kept where
    ``interval`` is empty (max and min as comparisons: twice per period)."""
    low, high = interval
    low, high = (low if low > lo else lo), (high if high < hi else hi)
    if low <= high:
        return low, high
    if not nearest or interval[0] > interval[1]:
        return lo, hi
    return (lo, lo) if interval[1] < lo else (hi, hi)


def _stoppable(rate: float, angle: float, limits: tuple[float, float], accel: float, dt: float) -> float:
    """``rate`` [rad/s] of a wheel at ``angle`` [rad], capped at the most from which it stops
    inside ``limits`` (min, max) [rad] at ``accel`` [rad/s^2] in periods of ``dt`` [s]: the
    periods' rates r - a dt, r - 2 a dt, ... (the positive ones, n of them) turn it by
    dt (n r - a dt n (n + 1) / 2), at most the room to the limit (a rate up to a dt turns
    it no further: no cap, and no step)."""
    if accel == math.inf or rate == 0.0 or dt <= 0.0:
        return rate
    room = max(limits[1] - angle if rate > 0.0 else angle - limits[0], 0.0)
    step = accel * dt
    n = max(math.ceil(math.sqrt(2.0 * room / (accel * dt * dt)) + 1.0), 1)  # more terms than can fit
    while n > 0:  # the largest r with n positive terms that turns it by at most the room
        r = (room / dt + step * n * (n + 1) / 2.0) / n
        if n * step < r <= (n + 1) * step:
            break
        n -= 1
    else:
        r = step
    return math.copysign(min(abs(rate), r), rate)


def _slowed(speeds: Sequence[float], drive_accels: Sequence[float], rates: Sequence[float],
            steer_accels: Sequence[float], dt: float) -> float:
    """The factor k in [0, 1] by which the wheels' ``speeds`` [m/s] and steering ``rates``
    [rad/s] can all be scaled in a period of ``dt`` [s], each change (1 - k) |x| within its
    acceleration bound times dt (``drive_accels``, ``steer_accels``): 0 where every one can
    stop."""
    k = 0.0
    for values, accels in ((speeds, drive_accels), (rates, steer_accels)):
        for x, a in zip(values, accels):
            if x != 0.0 and abs(x) > a * dt:
                k = max(k, 1.0 - a * dt / abs(x))
    return k


def _braked(rate: float, angle: float, limits: tuple[float, float], accel: float, dt: float) -> float:
    """A period's steering ``rate`` [rad/s] from ``angle`` [rad], capped so that the wheel can
    still stop inside ``limits`` after it (the rates r - a dt, r - 2 a dt, ... of the periods
    that follow): :func:`_stoppable`'s cap for the period after, less one step a dt. Applied
    every period, the cap falls by at most a dt from one to the next, so a set-point nearing
    its limit ramps down at the steering acceleration instead of stopping there at once."""
    step = accel * dt
    if accel == math.inf or rate == 0.0:
        return rate
    capped = abs(_stoppable(rate + math.copysign(step, rate), angle, limits, accel, dt)) - step
    return math.copysign(max(capped, 0.0), rate)


class PathFollower:
    """Closed-loop path and heading follower for a robot with steered wheels.

    robot: the wheel layout (and its limits).  path: the desired path P(s).
    heading: the desired heading profile theta_d(s).  gains: the control gains.
    bounds: the constraints the follower keeps (:mod:`steerpath.constraints`; default the
        robot's own, :attr:`Robot.constraints`): the speed choice, the manoeuvres' steering
        rates and the spot-turn rate all read them.
    jump_factor, angle_tolerance [rad]: at a junction the robot stops and steers to the next
        segment's wheel configuration whenever a wheel must turn by more than
        jump_factor * max_steer_rate * dt. Elsewhere it stops and steers first when a desired
        wheel angle is more than angle_tolerance from the wheel's set-point (a jump of the
        pose), or half a turn away (an exact singular pass without wheel reversal); smaller
        differences (pose noise), and those of a wheel rolling at under ``slow_wheel`` * v
        (whose direction is ill-conditioned near the ICR), are steered out at up to
        max_steer_rate while driving.
    look_ahead: bound the actuator rates averaged over the coming period (extrapolated
        from the last periods) rather than only at its start, which keeps the realised
        motion within the bounds to O(dt^2) instead of O(dt) under a zero-order hold.
    catch_up: slow down for a period when a steering set-point lags its desired angle by a
        few steering steps (after a step in the steering demand), so that it catches up and
        the wheel velocities stay those of one rigid motion.
    stop_at_junctions: land on corners and jumps of theta_d' to re-orient and spot-turn
        there (the junction state machine); False drives through them (for baselines).
    speed_config: the look-ahead's thresholds (:class:`~steerpath.speed.SpeedConfig`).
    horizon_config: the settings of the speed plan that keeps acceleration bounds, when the
        constraints have any (:class:`~steerpath.horizon.HorizonConfig`).
    position_tolerance [m], heading_tolerance [rad]: the robot has arrived at a stop where
        it halts (the path end, a junction) when its measured position is this close to the
        stop's point, and at the end also its heading this close to theta_d(L). The target
        waits on such a stop until then; the robot drives there on a straight approach
        (from rest, at the bounds, its heading blended by smoothstep to theta_d there, the
        commands' ``path_parameter`` and errors those of the target on the stop) or, with
        only the heading off at the end, turns on the spot. :attr:`finished` is True only
        once the robot has arrived at the end.
    arrival: False: the end counts as reached once the target is there (the approaches
        themselves are followed so).
    measured_angle_band [rad]: fed the wheels' measured steering angles (``update(...,
        wheels=...)``), a wheel measured within this of its set-point is taken as at it (its
        sensor's noise); farther off (a stall, a push) its set-point goes on from the
        measured angle. Going on from every noisy reading random-walks the wheels (each set-
        point is the last reading plus a step), and a re-orientation, which lands every wheel
        on its target in the same period, then never ended (corner, readings 0.005 rad off
        at random).

    Call :meth:`update` once per control period with the measured pose.
    """

    def __init__(self, robot: Robot, path: Path, heading: HeadingProfile,
                 gains: Gains | None = None, bounds: Sequence[object] | None = None,
                 jump_factor: float = 1.5, angle_tolerance: float = 0.5, look_ahead: bool = True,
                 catch_up: bool = True, stop_at_junctions: bool = True, slow_wheel: float = SLOW_WHEEL,
                 speed_config: SpeedConfig | None = None, horizon_config: HorizonConfig | None = None,
                 position_tolerance: float = POSITION_TOLERANCE, heading_tolerance: float = HEADING_TOLERANCE,
                 arrival: bool = True, measured_angle_band: float = MEASURED_ANGLE_BAND):
        self.robot = robot
        self.gains = gains or Gains()
        self.constraints = ConstraintSet(robot.constraints if bounds is None else bounds, robot.n_wheels)
        self.jump_factor = float(jump_factor)
        self.angle_tolerance = float(angle_tolerance)
        self.look_ahead = bool(look_ahead)
        self.catch_up = bool(catch_up)
        self.stop_at_junctions = bool(stop_at_junctions)
        self.slow_wheel = float(slow_wheel)
        self.position_tolerance = check_number(position_tolerance, "position_tolerance", "> 0")
        self.heading_tolerance = check_number(heading_tolerance, "heading_tolerance", "> 0")
        self.arrival = bool(arrival)
        self.measured_angle_band = check_number(measured_angle_band, "measured_angle_band", ">= 0")
        self._wheels = tuple((float(lx), float(ly)) for lx, ly in robot.wheels)
        self._fk = ForwardKinematics(self._wheels)  # (the twist of a hold's braking wheels)
        self._reversal = robot.wheel_reversal
        self._zeros = (0.0,) * robot.n_wheels
        self._steer_caps = self.constraints.limits("steer")
        self._jump_step = self.jump_factor * min(self._steer_caps)  # [rad/s]
        self._spot_rate = spot_turn_rate(self._wheels, self.constraints)
        self._yaw_limit = self.constraints.limit("yaw")
        self._angle_limits = robot.steer_angle_limits
        self.speed = LookAhead(self.constraints, self._steer_caps, robot.wheel_reversal,
                               robot.max_wheel_distance, self._probe, speed_config, self._angle_limits)
        self._near = self.speed.config.catch_up
        self._drive_accels = self.constraints.limits("drive", 2)
        self._steer_accels = self.constraints.limits("steer", 2)
        self._base_accel = self.constraints.limit("base", 2)
        self._yaw_accel = self.constraints.limit("yaw", 2)
        self._spot_accel = spot_turn_accel(self._wheels, self.constraints)
        self._dt = self._steps = self._track_limit = self._rooms = self._jitter_rooms = None  # see _set_period (all set
        # here: attributes first set later would leave the instance's dict unshared, slower to read)
        self._base_room = self._yaw_room = self._room_span = None
        self._last_v = self._last_yaw = 0.0  # the last command's v [m/s] and yaw rate [rad/s]
        self._coefficients = (None, None)  # the drive rates per unit v of the last two periods
        self._horizon_config = horizon_config
        self._plan(path, heading)
        self._speed_lags = None if self.horizon is None else tuple(  # [m/s] see HorizonConfig.speed_lag
            a * self.horizon.config.speed_lag for a in self._drive_accels)
        self.state = FollowerState()

    def _plan(self, path: Path, heading: HeadingProfile) -> None:
        """What the follower derives from the path and heading: the stops, where the robot
        halts, and with acceleration bounds the speed plan."""
        self.path, self.heading = path, heading
        self._stops = plan_stops(path, heading, self.stop_at_junctions)
        self._segment_end = [path.segment_start(k + 1) for k in range(len(path.segments) - 1)] + [math.inf]
        self.horizon = None
        self._stops = self._real_stops()
        self._halts = [self._halts_at(s, right) for s, right in self._stops]
        self._unwinds = self._cusps = frozenset()
        self._holds = []
        # where the path itself passes a wheel next to its ICR (steered through at the bound,
        # as T* counts; elsewhere a near pass is the tracking errors', see wheels.ICR_ZONE)
        self._passes = near_passes(self.robot, path, heading)
        if self.constraints.has_acceleration and not self.robot.wheel_reversal:
            # an exact cusp of a wheel track (steerpath.cusps): a halt just past it, the speed
            # plan braking for it, that wheel held about it and steered half a turn there
            found = cusp_stops(self.robot, path, heading)
            known = {s for s, _ in self._stops}
            extra = [(c + CUSP_GAP, k) for c, k, _ in found if c + CUSP_GAP not in known]
            self._add_halts(extra)
            self._cusps = frozenset(s for s, _ in extra)
            self._holds = hold_windows(found)
        if self._angle_limits is not None and self.constraints.has_acceleration:
            # the unwinding stops are known ahead (steerpath.branches): the plan brakes for them
            self._unwinds = frozenset(unwinding_stops(self.robot, path, heading,
                                                      [s for (s, _), halt in zip(self._stops, self._halts) if halt]))
            self._add_halts([(s, path.segment_index(s)) for s in self._unwinds])
        if self.constraints.has_acceleration:
            self.horizon = self._horizon(self._horizon_config)

    def _add_halts(self, extra: Sequence[tuple[float, int]]) -> None:
        """The stops ``extra`` ((s [m], segment) each) added where the robot halts, in order."""
        halt_of, added = dict(zip(self._stops, self._halts)), set(extra)
        self._stops = sorted(self._stops + list(extra), key=lambda stop: stop[0])
        self._halts = [stop in added or halt_of[stop] for stop in self._stops]

    def set_path(self, path: Path, heading: HeadingProfile, s: float | None = None,
                 pose: Pose2d | None = None) -> None:
        """Follow ``path`` with ``heading`` from now on (replanning), keeping the wheels'
        state: the steering set-points, and with acceleration bounds the last command's
        speeds and rates, so the next command goes on from them (no jump). The target joins
        the new path at ``s`` [m], or by default at the point of the new path nearest the
        robot's ``pose`` (then required). A stop or an approach under way is dropped."""
        if not isinstance(path, Path):
            raise InvalidParameter("path", "a steerpath Path", type(path).__name__)
        if s is None:
            if not isinstance(pose, Pose2d) or not pose.is_finite():
                raise InvalidParameter("pose", "a finite Pose2d (needed to join the path at its nearest point)", pose)
            s = nearest_point(path, pose.x, pose.y)
        kept = self.state
        self._plan(path, heading)
        self.reset(s, kept.angles)
        st = self.state
        st.last_speeds, st.last_rates, st.last_feedforward = kept.last_speeds, kept.last_rates, kept.last_feedforward

    def _real_stops(self) -> list[tuple[float, int | None]]:
        """The stops where something the wheels see jumps at zero error (their configuration,
        or their drive speeds or steering rates per unit v); the others (a tangent, curvature
        continuous junction of two lines, say) are crossed within a period like any other
        point: landing exactly on a stop that needs none costs a short period (and with
        acceleration bounds a speed that cannot drop that fast)."""
        out = []
        for s, right in self._stops:
            if right is not None:
                left = self._left_of(s, right)
                if (not configuration_jumps(self.robot, self.path, self.heading, left, right, s,
                                            reversals=self.constraints.has_acceleration)
                        and rates_continuous(self.robot, self.path, self.heading, left, right, s)):
                    continue
            out.append((s, right))
        return out

    def _left_of(self, s: float, right: int) -> int:
        """The segment before the stop at ``s`` [m] whose right-hand segment is ``right``
        (the same one at a stop inside a segment, a breakpoint of the heading)."""
        return right - 1 if right > 0 and s == self.path.segment_start(right) else right

    def _halts_at(self, s: float, right: int | None) -> bool:
        """Whether the robot halts on the stop at ``s`` [m] (``right``: the segment after it,
        None at the end), from the zero-error geometry: the path end, or its wheel
        configuration jumps there (a corner, a jump of theta_d)."""
        if right is None:
            return True
        return configuration_jumps(self.robot, self.path, self.heading, self._left_of(s, right), right, s,
                                   reversals=self.constraints.has_acceleration)

    def _horizon(self, config: HorizonConfig | None) -> HorizonPlan:
        """The speed plan for acceleration bounds, with each stop's kind: whether the robot
        halts there (:meth:`_halts_at`), and the jump of the rates per unit v over their
        limits where it passes."""
        jumps = [0.0 if right is None else
                 rate_jump(self.robot, self.path, self.heading, self.constraints, self._left_of(s, right), right, s)
                 for s, right in self._stops]
        predictor = Predictor(self.path, self.heading, self.gains, self._wheels, self.robot.wheel_reversal,
                              self._stops, self._halts, self._angle_limits, self._holds, self._passes)
        return HorizonPlan(self.constraints, predictor, jumps, self.robot.max_wheel_distance, config)

    @property
    def bounds(self) -> tuple[object, ...]:
        """The constraint objects the follower keeps."""
        return self.constraints.constraints

    # -- state ----------------------------------------------------------
    @property
    def path_parameter(self) -> float:
        """The virtual target's s [m]."""
        return self.state.s

    @property
    def finished(self) -> bool:
        """True once the virtual target has reached the end of the path and the robot is
        within the tolerances of the end pose (``arrival`` off: the target alone)."""
        return self.state.finished

    @property
    def wheel_angles(self) -> tuple[float, ...] | None:
        """The steering angles [rad] the wheels are commanded to at the end of the last period."""
        angles = self.state.angles
        return None if angles is None else tuple(angles)

    def reset(self, s: float = 0.0, wheel_angles: Sequence[float] | None = None) -> None:
        """Restart the virtual target at ``s`` [m], optionally with known ``wheel_angles``
        [rad] (body frame; None: taken from the first command)."""
        if not (math.isfinite(s) and 0.0 <= s <= self.path.length):
            raise InvalidParameter("s", f"a number in [0, {self.path.length}]", s)
        st = self.state = FollowerState(s=float(s), floor=float(s), segment=self.path.segment_index(s))
        st.stop_index = next(i for i, (t, _) in enumerate(self._stops) if t > s or t == self.path.length)
        if wheel_angles is not None:
            wheel_angles = [_angle(a, f"wheel_angles[{i}]") for i, a in enumerate(wheel_angles)]
            if len(wheel_angles) != self.robot.n_wheels:
                raise InvalidParameter("wheel_angles", f"{self.robot.n_wheels} angles [rad], one per wheel",
                                       f"{len(wheel_angles)} angles")
        st.angles = wheel_angles
        st.at_end = s >= self.path.length
        self._forget()

    # -- stop, resume, e-stop -----------------------------------------------
    def stop(self, immediate: bool = False) -> None:
        """Stop on the path and hold. The robot brakes along the path at its bounds (with
        acceleration bounds, by the largest speed change each period allows; without, at
        once), then every command holds it at rest (mode ``stopped``) until :meth:`resume`.
        A re-orientation or spot turn under way is finished first. ``immediate`` (an
        e-stop): the next command has every speed and steering rate 0 at once, whatever
        the acceleration bounds; the target stays where it is."""
        st = self.state
        if st.approach is not None:
            st.approach.stop(immediate)
        st.stop_requested = True
        if immediate or self.horizon is None:
            st.stopped = True
            if immediate:
                st.last_speeds = st.last_rates = st.last_feedforward = None

    def resume(self) -> None:
        """Go on after :meth:`stop`, from where the robot is, from rest."""
        st = self.state
        if st.approach is not None:
            st.approach.resume()
        st.stop_requested = st.stopped = False
        self._forget()

    @property
    def stopped(self) -> bool:
        """True while the robot is held at rest after :meth:`stop`."""
        return self.state.stopped

    # -- the control step -------------------------------------------------
    def target(self, pose: Pose2d, segment: int | None = None) -> tuple[PathFrame, HeadingSample, ControlTerms]:
        """Path frame, desired heading and control terms at the current target for ``pose``;
        ``segment``: the index of the path segment to evaluate it on (default: the current
        one, which matters at a junction)."""
        st = self.state
        frame = self.path.frame(st.s, st.segment if segment is None else segment)
        heading = self.heading.evaluate(self._heading_s(), frame)
        return frame, heading, control_terms(pose, frame, heading, self.gains)

    def _heading_s(self) -> float:
        """Where to evaluate the heading profile: at s, or just past it while the target
        stands on a stop (a heading breakpoint answers with its right-hand side there)."""
        s = self.state.s
        return math.nextafter(s, math.inf) if s == self.state.floor else s

    def update(self, pose: Pose2d, dt: float, wheels: Sequence | None = None) -> WheelCommands:
        """The wheel commands for the next ``dt`` seconds, given the measured ``pose``, and
        optionally the wheels' measured state ``wheels``: per wheel its steering angle [rad]
        (body frame; wrapped or not), or (angle, signed speed [m/s]), e.g. a
        :class:`~steerpath.geometry.WheelState`. The steering set-points (and, with
        acceleration bounds, the speeds the next command ramps from) then continue from
        what the wheels really did instead of from the last command."""
        if type(pose) is not Pose2d:
            if not (isinstance(pose, tuple) and len(pose) == 3):
                raise InvalidParameter("pose", "a Pose2d (x, y, theta)", pose)
            pose = Pose2d(*pose)
        try:  # (NaN fails every comparison)
            usable = (-_POSITION_LIMIT <= pose[0] <= _POSITION_LIMIT and -_POSITION_LIMIT <= pose[1] <= _POSITION_LIMIT
                      and -_ANGLE_LIMIT <= pose[2] <= _ANGLE_LIMIT and _DT_LO <= dt <= _DT_HI)
        except TypeError:
            raise InvalidParameter("pose, dt", "numbers (m, m, rad; s)", (pose, dt)) from None
        if not usable:
            return self._hold(pose, Mode.FAULT, dt)
        st = self.state
        if dt != self._dt:  # (every check below reads this period's steps, not the last one's)
            self._set_period(dt)
        if wheels is not None:
            self._measured(wheels)
        if not (st.finished or st.stopped or st.approach is not None or st.manoeuvres or st.at_end
                or st.at_junction):  # tracking (one test of every other case)
            return self._track(pose, dt)
        if st.finished:
            return self._hold(pose, Mode.DONE, dt)
        if st.stopped and st.approach is None:
            return self._hold(pose, Mode.STOPPED, dt)
        if st.approach is not None:
            command = self._approaching(pose, dt)
            if command is not None:
                return command
        if st.manoeuvres:
            return self._manoeuvre(pose, dt)
        if st.at_end:
            if self._must_brake():
                # landed on the end still rolling (not planned: the last period's step to rest
                # keeps the bounds): not done before the wheels are at rest, then back if past it
                return self._hold(pose, Mode.TRACK, dt)
            if not self.arrival or self._arrived(pose, True):
                st.finished = True
                return self._hold(pose, Mode.DONE, dt)
            return self._approach(pose, dt, True)
        if st.at_junction:
            if self._must_brake():
                # landed still rolling or steering (a pose jump, noise or a changed period before
                # the stop: not planned): brake at the bounds first, then come back if past it
                return self._hold(pose, Mode.TRACK, dt)
            # (at a planned unwinding stop nothing changes but the branches: no arrival needed)
            if (self.arrival and self._halted() and st.s not in self._unwinds and st.s not in self._cusps
                    and not self._arrived(pose, False)):
                return self._approach(pose, dt, False)
            self._enter_junction(pose)
            if st.manoeuvres:
                return self._manoeuvre(pose, dt)
        return self._track(pose, dt)

    def _measured(self, wheels: Sequence) -> None:
        """Take the wheels' measured state (see :meth:`update`) as the set-points to go on
        from: each angle as its equivalent (mod 2 pi) nearest the set-point it replaces."""
        n = self.robot.n_wheels
        if isinstance(wheels, (str, bytes)) or not hasattr(wheels, "__len__") or len(wheels) != n:
            raise InvalidParameter("wheels", f"{n} measured wheel states, one per wheel: angle or (angle, speed)",
                                   wheels)
        angles, speeds = [], []
        for i, w in enumerate(wheels):
            angle, speed = (w, None) if not isinstance(w, Sequence) else (tuple(w) + (None,))[:2]
            angles.append(_angle(angle, f"wheels[{i}] angle"))
            speeds.append(None if speed is None else check_number(speed, f"wheels[{i}] speed"))
        st = self.state
        if st.angles is not None:
            band = self.measured_angle_band  # (within it: the set-point itself, see the class docstring)
            angles = [p if abs(a - p) <= band else a
                      for a, p in ((nearest_wheel_direction(m, p, False)[0], p) for m, p in zip(angles, st.angles))]
        st.angles = angles
        if self.horizon is not None and None not in speeds:
            # a wheel following its last command with a lag goes on from the command (ramping
            # from the lagging speed would brake slower than planned, by the lag); one that did
            # not (a stall, an e-stop, a push) from the nearest speed within the lag of its own
            last, lags = st.last_speeds or self._zeros, self._speed_lags
            speeds = [min(max(c, m - lag), m + lag) for c, m, lag in zip(last, speeds, lags)]
            st.last_speeds = tuple(speeds) if any(speeds) else None  # (None: at rest)

    def _track(self, pose: Pose2d, dt: float) -> WheelCommands:
        st = self.state
        s = st.s
        frame = self.path.frame(s, st.segment)
        terms = control_terms(pose, frame, self.heading.evaluate(
            math.nextafter(s, math.inf) if s == st.floor else s, frame), self.gains)
        ks, kb, kv, kbp, psi_v, _, errors = terms
        alpha = psi_v - pose[2]
        ca, sa = math.cos(alpha), math.sin(alpha)
        dk = kv - kb
        tracking = st.angles is not None and not st.align  # (else the first command, or past a halt)
        if tracking:  # _angle_rule's last case, inline
            prev, limit, slow = st.angles, self._track_limit, self.slow_wheel
        else:
            prev, limit, slow = self._angle_rule(terms, pose[2], dt)
        held = self.speed.held = held_at(self._holds, s, len(prev), errors) if self._holds else None
        designed = self.speed.designed = within_windows(self._passes, s, len(prev)) if self._passes else None
        geometry = (self._wheels, ca, sa, kb, dk * ca, dk * sa, kbp,
                    prev if held is None else facing(self._wheels, ca, sa, kb, prev, held, self._angle_limits),
                    self._reversal, limit, slow)
        look_ahead, catch_up = self.look_ahead, self.catch_up
        guess = self.speed.guess(dt) if look_ahead and catch_up else None
        steps = self._steps if catch_up and st.angles is not None else None
        wheels = wheel_pass(*geometry, guess, steps, self._near, dt, self._angle_limits, designed)
        if held is not None:
            wheels = held_wheels(wheels, held, prev)
        if wheels.jumped:
            if tracking and self.horizon is not None and self._rolling():
                # an unplanned stop (pose noise near the end, a disturbance) with the wheels
                # faster than one period's change: come to rest first at the acceleration
                # bounds, the target where it is; the angle rule is asked again from rest (past
                # a halt the commands are at rest already: the wheels' measured speeds may lag)
                self._forget()
                return self._hold(pose, Mode.TRACK, dt)
            st.manoeuvres = [self._reorient(self._branched(wheels.angles))]
            return self._manoeuvre(pose, dt)
        drive, steer = wheels.drive, wheels.steer
        v = self._admissible_speed(wheels, kb)
        if self.constraints.zones:  # a speed zone the target is in or gets into in the period
            v = self.constraints.zone_speed(s, v, ks, dt)
        stop, stop_segment = self._stops[st.stop_index]
        v_land = (stop - s) / (ks * dt) if ks > 0.0 else math.inf  # lands exactly on the stop
        cross = False
        horizon = self.horizon
        if horizon is not None:
            v_bound = v
            halts = self._halts[st.stop_index]
            # a stop the robot passes is passed within a period, as any other point: its rates
            # jump between two periods (at the speed the plan caps for that), and no period is
            # cut short to land on it, which would step v
            cross = ks > 0.0 and not halts
            signed = _signed(wheels.signs, drive)
            self._track_jitter(signed, dt)
            if v > 0.0:  # the plan and the step from the last command
                v = min(v, horizon.cap((pose, s, st.floor, st.segment, st.stop_index, prev), errors, v,
                                       drive, steer, dt, kb),
                        self._step_range(signed, steer, kb)[1])
                if ks > 0.0 and halts:  # and braking to the stop itself (where it can bind)
                    remaining = (stop - s) / ks
                    if not self._brakes_above(remaining, wheels.peak_drive, wheels.peak_steer, kb, v, dt):
                        v = min(v, self._braking_speed(remaining, drive, steer, kb, dt))
        if v > 0.0 and (look_ahead or catch_up):
            unit, v = self.speed.period(pose, terms, geometry, wheels, guess is not None, steps, v, dt,
                                        math.inf if cross else v_land, look_ahead)
        else:
            unit = _new(UnitRates, (drive, steer, kb))
        v_yaw = math.inf  # the yaw rate over the period, not just at its start: v |kb + kb' v dt / 2|,
        if self._yaw_limit < math.inf and v > 0.0:  # the mean of kb along it
            for _ in range(2):
                mean = abs(kb + 0.5 * kbp * min(v, v_yaw) * dt)
                if mean * min(v, v_yaw) > self._yaw_limit:
                    v_yaw = self._yaw_limit / mean
            v = min(v, v_yaw)
        if horizon is not None:
            lo, hi = self._step_range(_signed(wheels.signs, unit.drive), unit.steer, kb)
            # the velocity bounds (at the start and over the period) before the slowest step
            # the last command allows, that before the plan
            if unit.drive is wheels.mean_drive and unit.steer is wheels.mean_steer:  # the pass's means:
                peaks = wheels.peak_mean_drive, wheels.peak_mean_steer  # its peaks of them, max |x| as here
            else:
                peaks = max(map(abs, unit.drive)), max(map(abs, unit.steer))
            v_means = self.constraints.speed_from_peaks(unit.drive, unit.steer, *peaks, kb)
            v = min(max(min(v, hi), lo), v_bound, v_yaw, math.inf if cross else v_land,
                    v_means if v_means > 0.0 else v_bound)
            if not cross and v >= v_land:  # landing where the robot halts: the step to rest keeps the bounds,
                rest = self._rest_speed(unit.drive, unit.steer, kb)  # else it lands a period later
                if v_land > rest and lo <= rest:
                    v = rest
            if st.stop_requested:  # braking on request: the slowest the last command allows
                v = lo if lo < v else v
        s_new = s + ks * v * dt
        landed = ks > 0.0 and not cross and (v >= v_land or s_new >= stop)
        if landed:
            v, s_new = v_land, stop
        elif ks > 0.0 and not cross and s_new >= stop - LANDING_ROUNDING * max(1.0, stop):
            landed, s_new = True, stop  # within rounding of the stop: on it (at the v chosen)
        elif s_new < st.floor:
            s_new = st.floor  # the target waits at the last stop, never runs back past it
        angles, speeds, steer_rates = self._setpoints(terms, pose, wheels.angles, wheels.signs, unit, v, dt)
        command = _new(WheelCommands, (angles, speeds, steer_rates, v, psi_v, v * kb, s, errors, Mode.TRACK))
        st.s = s_new
        # where the set-points end, a + r dt (map: a comprehension costs 0.2 us more)
        st.angles = list(map(operator.add, angles, map(operator.mul, steer_rates, itertools.repeat(dt))))
        st.last_speeds, st.last_rates = speeds, steer_rates
        self._last_v, self._last_yaw = v, v * kb
        self.speed.record(drive, steer, v * dt, dt, wheels.signs)
        if horizon is not None:
            st.last_feedforward = list(map(operator.mul, unit.steer, itertools.repeat(v)))  # v r, as above
            horizon.advance(v * dt, dt)
            if st.stop_requested and v == 0.0:
                st.stopped = True
        if landed:
            st.floor = stop
            st.stop_index += 1
            st.next_segment = stop_segment
            if stop_segment is None:
                st.at_end = True
            else:
                st.at_junction = True
        else:
            if cross and s_new >= stop:
                st.floor = stop
                st.stop_index += 1
            if s_new >= self._segment_end[st.segment]:
                st.segment = self.path.segment_index(s_new)
        return command

    def _admissible_speed(self, wheels: WheelPass, yaw: float) -> float:
        """The largest v [m/s] the first-order constraints admit at the state of the wheel
        pass ``wheels`` (yaw rate per unit v ``yaw`` [rad/m]); 0 when nothing moves.
        Baselines override this to choose their speed otherwise."""
        return self.constraints.speed_from_peaks(wheels.drive, wheels.steer, wheels.peak_drive,
                                                 wheels.peak_steer, yaw)

    def _set_period(self, dt: float) -> None:
        """The constants of a period of ``dt`` [s], kept while dt stays: each wheel's steering
        step [rad] (its steering-rate limit times dt), the angle beyond which a tracking wheel
        must stop to steer [rad] (:meth:`_angle_rule`), each wheel's drive and steering
        accelerations times dt [m/s, rad/s] and the base acceleration's [m/s] (inf: none; and
        twice the drive ones for the jitter)."""
        self._dt = dt
        self._steps = tuple(cap * dt for cap in self._steer_caps)
        step = self._jump_step * dt
        self._track_limit = step if step > self.angle_tolerance else self.angle_tolerance
        self._rooms = (tuple(lim * dt for lim in self._drive_accels), tuple(lim * dt for lim in self._steer_accels))
        self._base_room = self._base_accel * dt
        self._yaw_room = self._yaw_accel * dt
        self._jitter_rooms = tuple(2.0 * lim * dt for lim in self._drive_accels)  # (see _track_jitter)
        drive_rooms, steer_rooms = self._rooms  # (their least and largest: see _brakes_above)
        self._room_span = (min(drive_rooms), max(drive_rooms), min(steer_rooms), max(steer_rooms))

    def _step_range(self, signed, steer, yaw: float) -> tuple[float, float]:
        """The v [m/s] at which every wheel's commanded speed (v x ``signed``, the drive rates
        per unit v with their drive signs) and
        steering rate (its feed-forward v ``steer``; a lag's correction is ramped apart, see
        :func:`~steerpath.wheels.setpoints`) stay within one period's change of the last
        command under the acceleration bounds, v itself and the yaw rate v ``yaw`` within one
        period's change of the last under a base or yaw acceleration bound: (lowest,
        highest). Where the drives' steps leave no v, none of the wheels' steps binds (the
        set-points clamp), those of v and the yaw rate still do; where the steering steps
        leave none with the drives', the drives' bind alone."""
        st = self.state
        zeros = self._zeros
        drive_rooms, steer_rooms = self._rooms  # (update set them for dt)
        lo, hi = step_interval(signed, st.last_speeds or zeros, drive_rooms)
        if lo > hi:  # no v keeps every drive: as close as the bounds allow, the set-points clamp
            lo, hi = 0.0, math.inf  # (v itself and the yaw rate still step within their bounds)
        else:
            lo, hi = _narrowed(lo, hi, step_interval(steer, st.last_feedforward or zeros, steer_rooms))
        if self._base_room < math.inf:  # v itself: its coefficient is 1
            lo, hi = _narrowed(lo, hi, step_interval((1.0,), (self._last_v,), (self._base_room,)), True)
        if self._yaw_room < math.inf:
            lo, hi = _narrowed(lo, hi, step_interval((yaw,), (self._last_yaw,), (self._yaw_room,)), True)
        return lo, hi

    def _track_jitter(self, now: list[float], dt: float) -> None:
        """Update the plan's jitter: the share of a drive-acceleration limit that the noise in
        the wheels' signed drive rates per unit v c_i (``now``) uses from one period to the next at the last
        speed v: max over wheels of v |c_i - 2 c_i,last + c_i,before| / (2 limit_i dt) (a second
        difference: the rates' smooth change along the path cancels, a noise of the pose does
        not), smoothed over about JITTER_PERIODS periods (it rises at once). The plan then
        brakes earlier, by the deceleration the noise leaves (without noise it stays about 0)."""
        plan = self.horizon
        last, before = self._coefficients
        v = self._last_v
        frac = 0.0
        if last is not None and before is not None and v > 0.0:
            for c, c1, c2, room in zip(now, last, before, self._jitter_rooms):  # (2 limit dt, _set_period)
                if room < math.inf:
                    share = v * abs(c - 2.0 * c1 + c2) / room
                    if share > frac:  # (max, as a comparison)
                        frac = share
        self._coefficients = (now, last)
        plan.jitter = frac if frac > plan.jitter else plan.jitter + (frac - plan.jitter) / JITTER_PERIODS

    def _rolling(self, slack: float = 1.0) -> bool:
        """Whether some wheel's last commanded speed or steering rate is more than ``slack``
        times one period's change of its drive or steering acceleration from rest (it cannot
        stop within the next period)."""
        st = self.state
        drive_rooms, steer_rooms = self._rooms
        return any(last is not None and any(abs(c) > slack * room for c, room in zip(last, rooms))
                   for last, rooms in ((st.last_speeds, drive_rooms), (st.last_rates, steer_rooms)))

    def _must_brake(self) -> bool:
        """With acceleration bounds, whether the last command cannot come to rest within this
        period (:meth:`_rolling`, up to the planned landing's rounding): a landing, an approach,
        a manoeuvre or the end then waits for the wheels to brake at the bounds."""
        return self.horizon is not None and self._rolling(1.0 + _ROLLING_SLACK)

    def _braking_speed(self, remaining: float, drive: Sequence[float], steer: Sequence[float], yaw: float,
                       dt: float) -> float:
        """The largest v [m/s] from which braking by the steps the rates per unit v ``drive``,
        ``steer``, ``yaw`` allow (delta = a dt, with the plan's margin) lands exactly on a stop ``remaining``
        [m] ahead, in discrete time: the periods at v, v - delta, ..., down to a last one of
        at most delta cover dt (K + 1) (v - delta K / 2), K = ceil(v / delta) - 1, which must
        not pass ``remaining``. The target's own distance to a stop where the robot halts,
        beside the plan, which predicts it (its condition v^2 <= 2 a (d - v dt / 2) is this one
        at multiples of delta and up to a dt^2 / 8 optimistic between them)."""
        delta = self.horizon.room * self._rest_speed(drive, steer, yaw)
        if delta == math.inf:
            return math.inf
        per = max(remaining, 0.0) / (dt * delta)  # in units of delta dt
        k = max(math.ceil(0.5 * (math.sqrt(1.0 + 8.0 * per) - 3.0)), 0)  # (k+1)(k+2)/2 >= per
        return delta * (per / (k + 1) + 0.5 * k)

    def _brakes_above(self, remaining: float, peak_drive: float, peak_steer: float, yaw: float, v: float,
                      dt: float) -> bool:
        """Whether :meth:`_braking_speed` for a stop ``remaining`` [m] ahead is above ``v``
        [m/s] for certain, at rates per unit v whose largest magnitudes are ``peak_drive``,
        ``peak_steer`` and yaw rate per unit v ``yaw`` (so that the min with it keeps v, and the
        pass over the wheels is not needed: far from the stop). Its delta = room x rest lies in
        [delta_lo, delta_hi]: rest (:meth:`_rest_speed`) is at least min(base room, yaw room /
        |yaw|, the least drive room / peak_drive, the least steering room / peak_steer) and at
        most the same with the largest rooms (up to rounding). For every K >= 0, per / (K + 1)
        + K / 2 >= sqrt(2 per) - 1 / 2 (AM-GM), so the braking speed is at least
        sqrt(2 remaining delta_lo / dt) - delta_hi / 2; above v by BRAKING_MARGIN, more than its
        rounding."""
        if remaining <= 0.0:
            return False
        lo = hi = self._chassis_rest(yaw)
        drive_least, drive_most, steer_least, steer_most = self._room_span
        if peak_drive > 0.0:
            lo, hi = min(lo, drive_least / peak_drive), min(hi, drive_most / peak_drive)
        if peak_steer > 0.0:
            lo, hi = min(lo, steer_least / peak_steer), min(hi, steer_most / peak_steer)
        room = self.horizon.room
        return math.sqrt(2.0 * remaining * (room * lo) / dt) >= (v + 0.5 * room * hi) * (1.0 + BRAKING_MARGIN)

    def _chassis_rest(self, yaw: float) -> float:
        """The largest v [m/s] that v itself and the yaw rate v ``yaw`` can come to rest from
        within one period of the base and yaw accelerations (inf without such bounds)."""
        rest = self._base_room
        if yaw != 0.0 and self._yaw_room < rest * abs(yaw):
            rest = self._yaw_room / abs(yaw)
        return rest

    def _rest_speed(self, drive: Sequence[float], steer: Sequence[float], yaw: float = 0.0) -> float:
        """The largest v [m/s] from which every wheel's speed and steering rate at the rates
        per unit v ``drive``, ``steer`` can stop within one period of its accelerations, v
        within one of the base acceleration's and the yaw rate v ``yaw`` within one of the yaw
        acceleration's (the period's rooms, :meth:`_set_period`)."""
        rest = self._chassis_rest(yaw)
        drive_rooms, steer_rooms = self._rooms  # (update set them for its dt)
        for values, rooms in ((drive, drive_rooms), (steer, steer_rooms)):
            for c, room in zip(values, rooms):
                if c != 0.0 and room < rest * abs(c):
                    rest = room / abs(c)
        return rest

    def _angle_rule(self, terms: ControlTerms, theta: float, dt: float) -> tuple[list[float], float, float]:
        """The set-points the desired angles are taken nearest to, the angle beyond which a
        wheel must stop to steer [rad], and the slow-wheel exemption (see the class
        docstring): no limit at the first command (every wheel points the way it is to go),
        jump_factor steering steps for every rolling wheel just past a junction (with
        acceleration bounds, where the robot halted there, no more than a wheel turns from rest
        in a period, accel dt^2 / 2, so that every re-orientation there is ramped as T*_acc
        counts it)."""
        st = self.state
        if st.angles is None:
            first = first_angles(self._wheels, terms, theta, self._angle_limits, self._reversal)
            return self._branched(first), math.inf, self.slow_wheel
        if st.align:  # a slow wheel too: its angle jumps by the geometry, not by noise
            st.align = False
            step = self._jump_step * dt
            if self.horizon is not None and self._halts[st.stop_index - 1]:
                # at rest on the stop: a wheel turns by accel dt^2 / 2 in a period from rest
                step = min(step, 0.5 * min(self._steer_accels) * dt * dt)
            return st.angles, step, 0.0
        return st.angles, self._track_limit, self.slow_wheel  # (_set_period's, for dt)

    def _setpoints(self, terms: ControlTerms, pose: Pose2d, angles: list[float], signs: list[float],
                   unit: UnitRates, v: float, dt: float):
        """The wheel set-points for the period: angles, signed speeds, steering rates (tuples),
        by :func:`steerpath.wheels.setpoints` (each steering set-point moves at v times its
        mean rate towards its desired angle ``angles``, within its steering-rate limit).
        Baselines (:mod:`steerpath.baselines`) override this to command the way other
        methods do."""
        st = self.state
        window = None
        if self.horizon is not None:
            zeros = self._zeros
            window = (st.last_speeds or zeros, self._drive_accels, st.last_rates or zeros, self._steer_accels)
        start, speeds, rates = setpoints(signs, unit.drive, angles, st.angles, unit.steer, v, self._steer_caps, dt,
                                         window)
        if self._angle_limits is not None:
            rates = self._inside_limits(rates, start, dt)
        return start, speeds, rates

    def _inside_limits(self, rates: Sequence[float], angles: Sequence[float], dt: float) -> tuple[float, ...]:
        """The steering ``rates`` [rad/s] of a period from the set-points ``angles`` [rad]
        with the period's end inside the steering-angle limits, and with acceleration bounds
        no faster towards a limit than the wheel can still stop inside it (:func:`_braked`)."""
        if self.horizon is not None:
            rates = [_braked(r, a, lim, acc, dt) for r, a, lim, acc in zip(rates, angles, self._angle_limits,
                                                                          self._steer_accels)]
        return tuple(min(max(r, (lo - a) / dt), (hi - a) / dt)
                     for r, a, (lo, hi) in zip(rates, angles, self._angle_limits))

    def _probe(self, pose: Pose2d, terms: ControlTerms, v: float, dt: float) -> WheelRates:
        """The wheel rates per unit v at the state one period at speed v ahead."""
        st = self.state
        a = terms.velocity_direction - pose.theta
        ahead = pose.exp(Twist2d(v * math.cos(a), v * math.sin(a), v * terms.yaw), dt)
        stop = self._stops[st.stop_index][0]
        s = min(max(st.s + terms.progress * v * dt, st.floor), stop)
        # the segment the period ends on; at a stop, still the current one (its left limit)
        seg = st.segment if s >= stop or s <= st.s else self.path.segment_index(s)
        frame = self.path.frame(s, seg)
        later = control_terms(ahead, frame, self.heading.evaluate(s, frame), self.gains)
        return wheel_rates(self._wheels, later, ahead.theta)

    # -- arrival at the stops where the robot halts ----------------------
    def _halted(self) -> bool:
        """Whether the robot halts on the stop the target just landed on (:meth:`_halts_at`)."""
        return self._halts[self.state.stop_index - 1]

    def _stop_pose(self) -> tuple[PathFrame, float]:
        """The frame of the stop the target stands on (the current segment's side) and the
        desired heading [rad] there (at the end: theta_d(L))."""
        st = self.state
        frame = self.path.frame(st.s, st.segment)
        return frame, self.heading.evaluate(st.s, frame).theta

    def _arrived(self, pose: Pose2d, end: bool) -> bool:
        """Whether the measured ``pose`` is within the tolerances of the stop's point (and, at
        the ``end``, of its heading)."""
        frame, theta = self._stop_pose()
        if math.hypot(pose[0] - frame.x, pose[1] - frame.y) > self.position_tolerance:
            return False
        return not end or abs(wrap_angle(theta - pose[2])) <= self.heading_tolerance

    def _approach(self, pose: Pose2d, dt: float, end: bool) -> WheelCommands:
        """Start the robot's way to the stop the target stands on: a straight approach from
        the measured ``pose`` (followed by a follower of its own, from rest, at this one's
        constraints and settings), or at the end with only the heading off, a spot turn; with
        acceleration bounds, the wheels first come to rest at their bounds."""
        st = self.state
        if self._must_brake():
            # come to rest first, by one period's change at a time (a landing under pose noise
            # can leave the wheels rolling; measured speeds lagging their commands, too)
            return self._hold(pose, Mode.TRACK, dt)
        frame, theta = self._stop_pose()
        distance = math.hypot(frame.x - pose[0], frame.y - pose[1])
        goal = pose[2] + wrap_angle(theta - pose[2])
        if distance <= self.position_tolerance:  # (at the end: the heading is off)
            self._forget()
            st.manoeuvres = self._spot_turn(goal - pose[2], st.angles)
            return self._manoeuvre(pose, dt)
        line = Path([Line((pose[0], pose[1]), (frame.x, frame.y))])
        approach = PathFollower(
            self.robot, line, SmoothstepHeading(pose[2], goal, distance), self.gains, self.bounds,
            self.jump_factor, self.angle_tolerance, self.look_ahead, self.catch_up, True, self.slow_wheel,
            self.speed.config, None if self.horizon is None else self.horizon.config,
            self.position_tolerance, self.heading_tolerance, arrival=False)
        approach.reset(0.0, st.angles)
        inner = approach.state
        inner.align = True  # every wheel steered to the approach's configuration first, as past a junction
        inner.last_speeds, inner.last_rates = st.last_speeds, st.last_rates
        inner.last_feedforward = st.last_feedforward
        st.approach = approach
        command = self._approaching(pose, dt)
        return command if command is not None else self.update(pose, dt)

    def _approaching(self, pose: Pose2d, dt: float) -> WheelCommands | None:
        """The approach's command for the period (its target and errors this follower's);
        None once the approach has ended (the robot is then checked again)."""
        st = self.state
        approach = st.approach
        inner = approach.state  # (this follower's set-points are the truth: a hold or measured wheels moved them)
        inner.angles = st.angles
        inner.last_speeds, inner.last_rates, inner.last_feedforward = st.last_speeds, st.last_rates, st.last_feedforward
        command = approach.update(pose, dt)
        if approach.finished:  # (its DONE command is not sent: this follower goes on from the last one)
            st.approach = None
            return None
        st.angles = inner.angles
        st.last_speeds, st.last_rates, st.last_feedforward = inner.last_speeds, inner.last_rates, inner.last_feedforward
        _, _, terms = self.target(pose)
        return command._replace(path_parameter=st.s, errors=terms.errors)

    # -- junctions and manoeuvres ---------------------------------------
    def _spot_turn(self, jump: float, angles: Sequence[float] | None) -> list:
        """The manoeuvres of a spot turn by ``jump`` [rad] from the set-points ``angles``:
        steer the wheels to the turn's configuration, then turn about Q at the bounds."""
        current = angles or [0.0] * self.robot.n_wheels
        setup = self._nearest(spot_turn_setup(self._wheels, jump, current))
        return [self._reorient(setup), SpotTurn(self._wheels, jump, math.copysign(self._spot_rate, jump),
                                                self._spot_accel)]

    def _enter_junction(self, pose: Pose2d) -> None:
        """At a stop: switch to the segment that follows, and plan a spot turn if the desired
        heading jumps there. Re-orientation to the new wheel configuration follows from the
        angle rule in :meth:`_track` (at an exact cusp, the measured ``pose`` within
        CUSP_ERROR of it, the wheel whose track reverses is turned here)."""
        st = self.state
        st.at_junction = False
        st.align = True
        self._forget()
        left = self.path.frame(st.s, st.segment)
        st.segment = st.next_segment
        right = self.path.frame(st.s, st.segment)
        jump = self.heading.evaluate(self._heading_s(), right).theta - self.heading.evaluate(st.s, left).theta
        cusp = st.s in self._cusps and exact(self.target(pose)[2].errors)  # (else its wheel's direction tells)
        if abs(jump) > 1e-9:
            st.manoeuvres = self._spot_turn(jump, st.angles)
        elif st.angles is not None and (self._angle_limits is not None or cusp):
            # every halt with limits (a planned unwinding stop too): the branches from here; a
            # wheel to flip is steered round now, the rest follows from the angle rule; at an
            # exact cusp the wheel whose track reverses turns half a turn (it is held there)
            nearest = self._nearest(zero_error_angles(self.robot, self.path, self.heading,
                                                      np.array([math.nextafter(st.s, math.inf)]))[0])
            targets = self._branched(nearest)
            if cusp or any(abs(t - a) > 1e-12 for t, a in zip(targets, nearest)):
                st.manoeuvres = [self._reorient(targets)]

    def _branched(self, targets: Sequence[float]) -> list[float]:
        """With steering-angle limits, each wheel's equivalent of ``targets`` [rad] (the
        directions now) that lasts the longest until the next stop where the robot halts
        (:func:`steerpath.branches.choose_branches`); else ``targets``."""
        if self._angle_limits is None:
            return list(targets)
        st = self.state
        stops, halts, unwinds = self._stops, self._halts, self._unwinds
        ahead = next((j for j in range(st.stop_index, len(stops)) if halts[j] and stops[j][0] not in unwinds),
                     len(stops) - 1)  # (the planned unwinding stops are this rule's own: not a horizon)
        return choose_branches(self.robot, self.path, self.heading, st.s, stops[ahead][0], targets, st.angles)

    def _reorient(self, targets: Sequence[float]) -> Reorient:
        """Steer to ``targets`` [rad] at the steering limits, ramped from the last rates; with
        steering-angle limits, a wheel still steering towards one ramps from no more than it
        can stop from before it (an unplanned stop at a limit: the angle stays inside, the
        steering acceleration steps)."""
        st = self.state
        rates = st.last_rates
        if self._angle_limits is not None and rates is not None and st.angles is not None:
            dt = self._dt or 0.0
            rates = [_stoppable(r, a, lim, accel, dt)
                     for r, a, lim, accel in zip(rates, st.angles, self._angle_limits, self._steer_accels)]
        return Reorient(targets, self._steer_caps, self._steer_accels, rates)

    def _forget(self) -> None:
        """Drop what the speed policies keep of the periods before (at a stop)."""
        self.speed.reset()
        if self.horizon is not None:
            self.horizon.reset()
            self._coefficients = (None, None)

    def _nearest(self, targets: Sequence[float]) -> list[float]:
        """Each of the angles ``targets`` [rad] as the equivalent nearest the set-points (and
        inside the steering-angle limits, when the robot has them)."""
        prev = self.state.angles or [0.0] * len(targets)
        reversal = self.robot.wheel_reversal
        out = [nearest_wheel_direction(t, p, reversal)[0] for t, p in zip(targets, prev)]
        if self._angle_limits is not None:
            out = [within_limits(a, 1.0, lo, hi, reversal)[0] for a, (lo, hi) in zip(out, self._angle_limits)]
        return out

    def _manoeuvre(self, pose: Pose2d, dt: float) -> WheelCommands:
        st = self.state
        self._forget()
        self._last_v = 0.0  # (at rest while steering or turning in place)
        current = st.angles or [0.0] * self.robot.n_wheels
        _, _, terms = self.target(pose)
        manoeuvre = st.manoeuvres[0]
        mode = Mode.SPOT_TURN if manoeuvre.kind == "spot_turn" else Mode.REORIENT
        if not manoeuvre.started and self._must_brake():
            # the last command (a landing, the last manoeuvre's last period) cannot stop within
            # this period, shorter than that one: brake at the bounds before it starts
            return self._hold(pose, mode, dt)
        speeds, rates, omega, st.angles, done = manoeuvre.step(current, dt)
        self._last_yaw = omega
        if done:
            st.manoeuvres.pop(0)
            if st.stop_requested and st.manoeuvres:  # stopped after the one under way (at rest):
                st.stopped = True  # the others after resume()
        st.last_speeds, st.last_rates = tuple(speeds), tuple(rates)
        st.last_feedforward = list(rates)
        return WheelCommands(tuple(current), st.last_speeds, st.last_rates, 0.0, terms.velocity_direction,
                             omega, st.s, terms.errors, mode)

    def _hold(self, pose: Pose2d, mode: Mode, dt: float = 0.0) -> WheelCommands:
        """Stopped (``mode`` DONE, STOPPED or FAULT): every wheel held where it is; with acceleration
        bounds, a wheel still moving or steering comes to rest by one period's change ``dt``
        [s] at a time (its set-point following its rate), and the command's base speed,
        direction and yaw rate are the twist those wheels make (0 at rest)."""
        st = self.state
        n = self.robot.n_wheels
        angles = st.angles or [0.0] * n
        usable = pose.is_finite() and max(abs(pose[0]), abs(pose[1])) <= _POSITION_LIMIT and abs(pose[2]) <= _ANGLE_LIMIT
        if usable:
            _, _, terms = self.target(pose)
            errors, direction = terms.errors, terms.velocity_direction
        else:
            nan = math.nan
            errors, direction = TrackingErrors(nan, nan, nan, nan), 0.0
        speeds = rates = (0.0,) * n
        if self.horizon is not None and st.last_speeds is not None and math.isfinite(dt) and dt > 0.0:
            # every speed and rate scaled by one factor, the most a bound allows: the motion of
            # the last command, slowed down (wheels ramped one by one would pull apart)
            last_rates = st.last_rates or self._zeros  # (None: no rates known, measured speeds only)
            k = _slowed(st.last_speeds, self._drive_accels, last_rates, self._steer_accels, dt)
            speeds = tuple(k * s for s in st.last_speeds)
            rates = tuple(k * r for r in last_rates)
            if self._angle_limits is not None:
                rates = self._inside_limits(rates, angles, dt)
        if any(speeds) or any(rates):
            st.last_speeds, st.last_rates, st.last_feedforward = speeds, rates, list(rates)
            st.angles = [a + r * dt for a, r in zip(angles, rates)]
        else:
            st.last_speeds = st.last_rates = st.last_feedforward = None
        self._interrupted(speeds, rates, dt)
        command = WheelCommands(tuple(angles), speeds, rates, 0.0, direction, 0.0, st.s, errors, mode)
        if any(speeds):  # braking wheels: the twist they make (least squares, at the period's end angles)
            vx, vy, omega = self._fk.twist(command.wheels_at(dt))
            v = math.hypot(vx, vy)
            command = command._replace(base_speed=v, yaw_rate=omega, velocity_direction=(
                pose[2] + math.atan2(vy, vx) if usable and v > 0.0 else direction))
        self._last_v, self._last_yaw = command.base_speed, command.yaw_rate
        return command

    def _interrupted(self, speeds: Sequence[float], rates: Sequence[float], dt: float) -> None:
        """A hold commanded ``speeds``, ``rates`` for ``dt`` [s]: a manoeuvre under way (here
        or in an approach) goes on from them, not from where it left off."""
        st = self.state
        if st.manoeuvres:
            st.manoeuvres[0].resume(speeds, rates, dt if math.isfinite(dt) else 0.0)
        if st.approach is not None:
            st.approach._interrupted(speeds, rates, dt)


__all__ = ["ControlTerms", "FollowerState", "Gains", "Mode", "PathFollower", "TrackingErrors",
           "WheelCommands", "WheelRates", "control_terms", "wheel_rates"]
