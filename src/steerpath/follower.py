"""The bounded-velocity path follower (MATH.md sections 1-9 and 12).

Use in a robot loop::

    follower = PathFollower(robot, path, heading)
    while not follower.finished:
        command = follower.update(pose, dt)   # pose: Pose2d in the world frame
        send(command.wheels)                  # steering angle + signed ground speed per wheel

The follower owns the virtual target s, whose progress s_dot = ks v is itself a
control signal. Every control gain is per metre travelled, independent of the
base speed v, and v is chosen at each call as the largest value that keeps every
actuator bound (so at least one actuator works at its limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

from .bounds import ActuatorBound, UnitRates, admissible_speed, robot_bounds, uniform_limits
from .errors import InvalidParameter, check_number
from .geometry import TWO_PI, Pose2d, Twist2d, WheelState, _new
from .heading import HeadingProfile, HeadingSample
from . import kernels
from .kernels import SINGULAR_D, setpoint_pass, wheel_pass
from .kinematics import nearest_wheel_direction
from .paths import Path, PathFrame
from .robot import Robot

#: when the look-ahead lowers v by more than this fraction, the end state is checked too
FAST_CHANGE = 0.05
#: when the look-ahead lowers v by more than this fraction, the mean drive speeds are taken
#: again over the shorter distance the period then travels
RESCALE = 0.005
#: where v would rise by more than this fraction in a period, the end state is checked too ...
FAST_RISE = 0.1
#: ... and v grows by at most this factor in that period, or to a period this long in units of
#: the robot's size (max_wheel_distance), whichever is more (a stop of v near 0 is left at once)
RISE = 2.0
RISE_FLOOR = 1e-3
#: after a period whose end state was probed, the next one probes it again while the linear
#: extrapolation from the last period would differ from the means interpolated towards it by
#: more than this many steering steps (max_steer_rate * dt): drive speeds relative to the
#: largest, steering rates times v relative to the bound (see PathFollower._disagrees)
DISAGREE = 0.01
#: a steering set-point lagging its desired angle by up to this many steering steps
#: (max_steer_rate * dt) is caught up by slowing down; beyond, it is steered out while driving
CATCH_UP = 1.5

#: see :data:`steerpath.kernels.SLOW_WHEEL` (the jump check of the wheel pass, while tracking)
SLOW_WHEEL = kernels.SLOW_WHEEL


def _signed_drive(drive: list[float], signs: list[float], now: list[float]) -> list[float]:
    """The drive speeds per unit v of another state (``drive``, drive signs ``signs``) in the
    sign convention of the state now (``now``): negated for a wheel whose drive sign differs,
    i.e. whose w_i turned by about pi in between (it passed the ICR, with wheel reversal). The
    signed drive speed along the wheel's axis is smooth there while |w_i| has a corner, so only
    the signed one may be extrapolated."""
    return [d if a == b else -d for d, a, b in zip(drive, signs, now)]


def _mean_weights(h: float, xa: float, xb: float | None) -> tuple[float, float]:
    """The weights (wa, wb) of the mean over [0, h] of the quadratic through the rates f now
    (at 0), fa at the distance ``xa`` and fb at ``xb`` [m] (either side, distinct, nonzero):
    f + wa (f - fa) + wb (f - fb). ``xb`` None: of the line through the first two (wb = 0)."""
    if xb is None:
        return -0.5 * h / xa, 0.0
    t = h * h / 3.0
    return (0.5 * xb * h - t) / (xa * (xa - xb)), (0.5 * xa * h - t) / (xb * (xb - xa))


@dataclass(frozen=True)
class Gains:
    """Controller gains, all independent of the base speed.

    along_track: k1 [1/m] > 0, along-track error decay per metre travelled.
    approach_sine: k2 in (0, 1], sine of the largest approach angle to the path.
    heading: k3 [1/m] > 0, heading error decay per metre travelled.
    boundary_layer: epsilon [m] > 0, cross-track distance below which the approach
        angle shrinks linearly (ye decays like exp(-k2/epsilon d) inside it).
    """

    along_track: float = 1.0
    approach_sine: float = 0.5
    heading: float = 1.0
    boundary_layer: float = 0.05

    def __post_init__(self) -> None:
        for name, symbol, rule in (("along_track", "k1", "> 0"), ("approach_sine", "k2", "in (0, 1]"),
                                   ("heading", "k3", "> 0"), ("boundary_layer", "epsilon", "> 0")):
            object.__setattr__(self, name, check_number(getattr(self, name), symbol, rule))


class TrackingErrors(NamedTuple):
    """Error signals in the path's Serret-Frenet frame at the virtual target.

    along_track_error: xe [m], along the path tangent.
    cross_track_error: ye [m], along the left normal (> 0: robot left of the path).
    heading_error: theta_e = theta_d - theta [rad], wrapped to [-pi, pi).
    velocity_direction_error: psi_e = psi_t - psi_v [rad].
    """

    along_track_error: float
    cross_track_error: float
    heading_error: float
    velocity_direction_error: float


class Mode:
    """What a command is doing (a plain string in :attr:`WheelCommands.mode`)."""

    TRACK = "track"          #: following the path at the bounded speed
    REORIENT = "reorient"    #: stopped, steering the wheels to a new configuration
    SPOT_TURN = "spot_turn"  #: turning in place about Q at a heading jump
    DONE = "done"            #: the virtual target has reached the path end; stopped
    FAULT = "fault"          #: invalid input (non-finite pose or dt); stopped, wheels held


class WheelCommands(NamedTuple):
    """The command for one control period, in force from now to the next update.

    angles: per wheel, steering angle [rad] (body frame, unwrapped).
    speeds: per wheel, signed ground speed [m/s] (< 0: driving backwards).
    steer_rates: per wheel, steering rate [rad/s] over the period.
    base_speed: v [m/s] >= 0, speed of Q.  velocity_direction: psi_v [rad], world frame.
    yaw_rate: omega_b [rad/s].
    path_parameter: s [m], the virtual target at the start of the period.
    errors: the tracking errors at the start of the period.
    mode: one of the :class:`Mode` strings.
    """

    angles: tuple[float, ...]
    speeds: tuple[float, ...]
    steer_rates: tuple[float, ...]
    base_speed: float
    velocity_direction: float
    yaw_rate: float
    path_parameter: float
    errors: TrackingErrors
    mode: str

    @property
    def wheels(self) -> tuple[WheelState, ...]:
        """Per wheel, the (angle, signed speed) set-point."""
        return tuple(map(WheelState, self.angles, self.speeds))

    def body_twist(self, theta: float) -> Twist2d:
        """The commanded body twist when the body heading is ``theta`` [rad]."""
        a = self.velocity_direction - theta
        return Twist2d(self.base_speed * math.cos(a), self.base_speed * math.sin(a), self.yaw_rate)


class ControlTerms(NamedTuple):
    """The speed-independent terms of the control law at one state (MATH.md 4-8).

    progress: ks = s_dot / v.  yaw: kb = omega_b / v [rad/m].
    velocity_turn: kv = psi_v_dot / v [rad/m].  yaw_change: kb' = kb_dot / v [rad/m^2].
    velocity_direction: psi_v [rad].  approach_angle: sigma [rad].
    errors: the :class:`TrackingErrors` at that state.
    """

    progress: float
    yaw: float
    velocity_turn: float
    yaw_change: float
    velocity_direction: float
    approach_angle: float
    errors: TrackingErrors


def control_terms(pose: Pose2d, frame: PathFrame, heading: HeadingSample, gains: Gains) -> ControlTerms:
    """Errors and the per-metre control terms at ``pose`` (world frame) against the target
    ``frame``, with the desired ``heading`` sample there and the control ``gains``."""
    k1, k2, k3, eps = gains.along_track, gains.approach_sine, gains.heading, gains.boundary_layer
    fx, fy, psi_t, cc, _ = frame
    theta_d, rate, acceleration = heading
    c, sn = math.cos(psi_t), math.sin(psi_t)
    dx, dy = pose[0] - fx, pose[1] - fy
    xe = c * dx + sn * dy
    ye = -sn * dx + c * dy
    th_e = (theta_d - pose[2] + math.pi) % TWO_PI - math.pi  # wrap_angle, inline
    a = (ye if ye > 0.0 else -ye) + eps
    kye = k2 * ye
    u = kye / a
    # sqrt((1 - k2^2) ye^2 + 2 eps |ye| + eps^2) = sqrt(a^2 - (k2 ye)^2), a - |k2 ye| >= eps
    r = math.sqrt((a - kye) * (a + kye))
    sin_sig, cos_sig = -u, r / a
    sigma = -math.asin(u)
    dsig = -k2 * eps / (a * r)
    ks = k1 * xe + cos_sig
    kb = k3 * th_e + rate * ks
    kx = ks * (cc * ye - 1.0) + cos_sig
    ky = -ks * cc * xe + sin_sig
    kth = -k3 * th_e
    kv = cc * ks + dsig * ky
    kbp = k3 * kth + acceleration * ks * ks + rate * (k1 * kx - dsig * ky * sin_sig)
    errors = _new(TrackingErrors, (xe, ye, th_e, -sigma))
    return _new(ControlTerms, (ks, kb, kv, kbp, psi_t + sigma, sigma, errors))


class WheelRates(NamedTuple):
    """Per wheel at one state: ``directions``, the body-frame velocity direction per unit v
    (w_i = (wx, wy)), ``drive``, the drive speed per unit v (sqrt D_i) and ``steer``, the
    steering rate per unit v (N_i / D_i [rad/m])."""

    directions: Sequence[tuple[float, float]]
    drive: Sequence[float]
    steer: Sequence[float]


def wheel_rates(wheels: Sequence[tuple[float, float]], terms: ControlTerms, theta: float) -> WheelRates:
    """Wheel velocity directions and rates per unit base speed (MATH.md 8, stable form).

    w_i = v_hat + kb J l_i, D_i = |w_i|^2, N_i = w_i . ((kv - kb) v_hat + kb' l_i).
    A wheel with D_i below SINGULAR_D sets no steering limit (rate 0).

    ``wheels``: steering-axis positions l_i = (x, y) [m] in the body frame; ``terms``: the
    :class:`ControlTerms` at the state; ``theta``: the body heading [rad] (world frame).
    """
    alpha = terms.velocity_direction - theta
    ca, sa = math.cos(alpha), math.sin(alpha)
    kb, dk, kbp = terms.yaw, terms.velocity_turn - terms.yaw, terms.yaw_change
    dirs, drive, steer = [], [], []
    for lx, ly in wheels:
        wx = ca - kb * ly
        wy = sa + kb * lx
        d = wx * wx + wy * wy
        dirs.append((wx, wy))
        drive.append(math.sqrt(d))
        if d > SINGULAR_D:
            steer.append((wx * (dk * ca + kbp * lx) + wy * (dk * sa + kbp * ly)) / d)
        else:
            steer.append(0.0)
    return WheelRates(dirs, drive, steer)


class PathFollower:
    """Closed-loop path and heading follower for a robot with steered wheels.

    robot: the wheel layout and bounds.  path: the desired path P(s).
    heading: the desired heading profile theta_d(s).  gains: the control gains.
    bounds: actuator bounds (default: the robot's drive-speed and steering-rate bounds).
    jump_factor, angle_tolerance [rad]: at a junction the robot stops and steers to the next
        segment's wheel configuration whenever a wheel must turn by more than
        jump_factor * max_steer_rate * dt. Elsewhere it stops and steers first when a desired
        wheel angle is more than angle_tolerance from the wheel's set-point (a jump of the
        pose), or half a turn away (an exact singular pass without wheel reversal); smaller
        differences (pose noise), and those of a wheel rolling at under SLOW_WHEEL * v (whose
        direction is ill-conditioned near the ICR), are steered out at up to max_steer_rate
        while driving.
    look_ahead: bound the actuator rates averaged over the coming period (extrapolated
        from the last periods) rather than only at its start, which keeps the realised
        motion within the bounds to O(dt^2) instead of O(dt) under a zero-order hold.
    catch_up: slow down for a period when a steering set-point lags its desired angle by a
        few steering steps (after a step in the steering demand), so that it catches up and
        the wheel velocities stay those of one rigid motion.
    stop_at_junctions: land on corners and jumps of theta_d' to re-orient and spot-turn
        there (the junction state machine); False drives through them (for baselines).

    Call :meth:`update` once per control period with the measured pose.
    """

    def __init__(self, robot: Robot, path: Path, heading: HeadingProfile,
                 gains: Gains | None = None, bounds: Sequence[ActuatorBound] | None = None,
                 jump_factor: float = 1.5, angle_tolerance: float = 0.5, look_ahead: bool = True,
                 catch_up: bool = True, stop_at_junctions: bool = True):
        self.robot = robot
        self.path = path
        self.heading = heading
        self.gains = gains or Gains()
        self.bounds = tuple(bounds) if bounds is not None else robot_bounds(robot)
        self.jump_factor = float(jump_factor)
        self.angle_tolerance = float(angle_tolerance)
        self.look_ahead = bool(look_ahead)
        self.catch_up = bool(catch_up)
        self.stop_at_junctions = bool(stop_at_junctions)
        self._wheels = tuple((float(lx), float(ly)) for lx, ly in robot.wheels)
        self._wheel_pass = wheel_pass(robot.n_wheels)
        self._setpoint_pass = setpoint_pass(robot.n_wheels)
        self._no_lags = (0.0,) * robot.n_wheels
        self._rise_floor = RISE_FLOOR * robot.max_wheel_distance  # [m]
        self._jump_step = self.jump_factor * robot.max_steer_rate  # [rad/s]
        (self._drive_limit, self._steer_limit, self._base_limit,
         self._other_bounds) = uniform_limits(self.bounds)
        self._uniform = (self._base_limit, self._drive_limit, self._steer_limit)
        self._stops = self._plan_stops()
        self._stop_index = 0
        self._next_segment = 0
        self._segment_end = [path.segment_start(k + 1) for k in range(len(path.segments) - 1)] + [math.inf]
        self._s = 0.0
        self._floor = 0.0
        self._segment = 0
        self._angles: list[float] | None = None
        self._phases: list = []       # pending manoeuvre: ("steer", targets) / ("turn", remaining, omega)
        self._at_junction = False
        self._align = False
        self._finished = False
        # last period's drive and steering rates per unit v, distance [m], period [s] and drive signs
        self._last_unit: tuple[list, list, float, float, list] | None = None
        self._recheck = False  # probe the end state again: the extrapolation disagreed with it
        self._before: tuple[list, list, float, float, list] | None = None  # the period before it
        # _track bounds the extrapolated mean and writes the set-points itself when every
        # bound is uniform, _setpoints is not overridden (and look_ahead and catch_up are on)
        self._fusable = not self._other_bounds and type(self)._setpoints is PathFollower._setpoints

    def _plan_stops(self) -> list[tuple[float, int | None]]:
        """The places the target must land on exactly, in order, each with the segment that
        follows it: every segment boundary and every breakpoint or kink of the heading
        profile, then the path end (segment None). No period straddles a place where the
        wheel configuration (a corner, a jump of theta_d') or its rates (a jump of the
        curvature or of theta_d'') can jump; where only the rates jump, the robot does not
        stop, the period that reaches it is just shorter."""
        path, stops = self.path, []
        if self.stop_at_junctions:
            stops = [(path.segment_start(j), j) for j in range(1, len(path.segments))]
            for s in (*getattr(self.heading, "breakpoints", ()), *getattr(self.heading, "kinks", ())):
                if 0.0 < s < path.length and all(abs(s - t) > 1e-12 for t, _ in stops):
                    stops.append((s, path.segment_index(s)))
        return sorted(stops) + [(path.length, None)]

    # -- state ----------------------------------------------------------
    @property
    def path_parameter(self) -> float:
        """The virtual target's s [m]."""
        return self._s

    @property
    def finished(self) -> bool:
        """True once the virtual target has reached the end of the path."""
        return self._finished

    @property
    def wheel_angles(self) -> tuple[float, ...] | None:
        """The steering angles [rad] the wheels are commanded to at the end of the last period."""
        return None if self._angles is None else tuple(self._angles)

    def reset(self, s: float = 0.0, wheel_angles: Sequence[float] | None = None) -> None:
        """Restart the virtual target at ``s`` [m], optionally with known ``wheel_angles``
        [rad] (body frame; None: taken from the first command)."""
        if not (math.isfinite(s) and 0.0 <= s <= self.path.length):
            raise InvalidParameter("s", f"a number in [0, {self.path.length}]", s)
        self._s = self._floor = float(s)
        self._segment = self.path.segment_index(s)
        self._stop_index = next(i for i, (t, _) in enumerate(self._stops) if t > s or t == self.path.length)
        self._angles = None if wheel_angles is None else [float(a) for a in wheel_angles]
        self._phases = []
        self._last_unit = self._before = None
        self._recheck = False
        self._at_junction = self._align = False
        self._finished = s >= self.path.length

    # -- the control step -------------------------------------------------
    def target(self, pose: Pose2d, segment: int | None = None) -> tuple[PathFrame, HeadingSample, ControlTerms]:
        """Path frame, desired heading and control terms at the current target for ``pose``;
        ``segment``: the index of the path segment to evaluate it on (default: the current
        one, which matters at a junction)."""
        seg = self._segment if segment is None else segment
        frame = self.path.frame(self._s, seg)
        heading = self.heading.evaluate(self._heading_s(), frame)
        return frame, heading, control_terms(pose, frame, heading, self.gains)

    def _heading_s(self) -> float:
        """Where to evaluate the heading profile: at s, or just past it while the target
        stands on a stop (a heading breakpoint answers with its right-hand side there)."""
        return math.nextafter(self._s, math.inf) if self._s == self._floor else self._s

    def update(self, pose: Pose2d, dt: float) -> WheelCommands:
        """The wheel commands for the next ``dt`` seconds, given the measured ``pose``."""
        if type(pose) is not Pose2d:
            if not (isinstance(pose, tuple) and len(pose) == 3):
                raise InvalidParameter("pose", "a Pose2d (x, y, theta)", pose)
            pose = Pose2d(*pose)
        if not (math.isfinite(pose[0]) and math.isfinite(pose[1]) and math.isfinite(pose[2])
                and math.isfinite(dt) and dt > 0.0):
            return self._hold(pose, Mode.FAULT)
        if self._finished:
            return self._hold(pose, Mode.DONE)
        if self._at_junction:
            self._enter_junction(pose)
        if self._phases:
            return self._manoeuvre(pose, dt)
        return self._track(pose, dt)

    def _track(self, pose: Pose2d, dt: float) -> WheelCommands:
        # Plain scalar math, as this runs every period: the errors and control terms, then one
        # pass over the wheels (steerpath.kernels.wheel_pass: w_i, D_i, N_i as wheel_rates, the
        # angle and drive sign nearest the set-point, the lag, the period's mean rates and the
        # peaks the uniform bounds need), the speed, and one pass for the set-points.
        s = self._s
        frame = self.path.frame(s, self._segment)
        terms = control_terms(pose, frame, self.heading.evaluate(
            math.nextafter(s, math.inf) if s == self._floor else s, frame), self.gains)
        ks, kb, kv, kbp, psi_v, _, errors = terms
        theta = pose[2]
        alpha = psi_v - theta
        ca, sa = math.cos(alpha), math.sin(alpha)
        dk = kv - kb
        gx, gy = dk * ca, dk * sa
        prev = self._angles
        slow = SLOW_WHEEL
        if prev is None:  # the first command: every wheel points the way it is to go
            prev = self._first_angles(terms, theta)
            limit = math.inf
        elif self._align:  # just past a junction: steer to the new configuration first, every
            # wheel that rolls (a slow one too: its angle jumps by the geometry, not by noise)
            limit, self._align, slow = self._jump_step * dt, False, 0.0
        else:
            limit, step = self.angle_tolerance, self._jump_step * dt
            if step > limit:
                limit = step
        # the period's mean rates per unit v, extrapolated from the last period on the guess
        # that v stays what it was (half = 0.5 v dt / distance); _look_ahead takes over when
        # v changes (or there is no last period, or the follower is configured otherwise)
        last = self._last_unit
        if last is not None and self._fusable and self.look_ahead and self.catch_up:
            last_drive, last_steer, distance, last_dt, last_signs = last
            before = self._before
            if before is None:  # linear in the last two states
                half, half2 = 0.5 * dt / last_dt, 0.0
                before_drive, before_steer = last_drive, last_steer
            else:  # the mean of the quadratic through the three (_mean_weights and _behind,
                # written out for this hot path)
                before_drive, before_steer, d2, _, before_signs = before
                if before_signs != last_signs:
                    before_drive = _signed_drive(before_drive, before_signs, last_signs)
                h = distance * dt / last_dt
                t = h * h / 3.0
                d12 = distance + d2
                half = (t + 0.5 * d12 * h) / (distance * d2)
                half2 = -(t + 0.5 * distance * h) / (d12 * d2)
        else:
            last_drive = last_steer = before_drive = before_steer = self._no_lags
            last_signs = before = None
            half = half2 = distance = 0.0
        step = self.robot.max_steer_rate * dt
        near = CATCH_UP * step
        drive, steer, angles, signs, mean_drive, mean_steer, v, v_mean, v_catch, jumped = self._wheel_pass(
            self._wheels, ca, sa, kb, gx, gy, kbp, prev, last_drive, last_steer, half,
            before_drive, before_steer, half2, limit, slow, self.robot.wheel_reversal, step, near, dt,
            self._uniform)
        if jumped:
            self._phases = [("steer", angles)]
            return self._manoeuvre(pose, dt)

        # v, v_mean: the uniform bounds' speeds at the start state and at the mean (as
        # _speed_from_peaks); any other bound is asked here
        if self._other_bounds:
            v = min(v, admissible_speed(self._other_bounds, UnitRates(drive, steer)))
        if v == math.inf:
            v = 0.0  # no actuator moves at all
        fused = False
        if v > 0.0 and distance > 0.0:  # (then every bound is uniform)
            v_out = v_mean if v_mean < v else v
            # the guess held (the period runs within RESCALE of the last one's distance), no
            # check of the end state is due and no wheel reversed its drive since the last
            # period (its drive speeds then extrapolate signed): the extrapolated mean stands
            gap = v_out * dt - distance
            fused = (v * dt <= (1.0 + FAST_RISE) * distance and v_mean >= (1.0 - FAST_CHANGE) * v
                     and v_out >= (1.0 - RESCALE) * v and -RESCALE * distance <= gap <= RESCALE * distance
                     and not self._recheck and signs == last_signs)
        stop, stop_segment = self._stops[self._stop_index]
        v_land = (stop - s) / (ks * dt) if ks > 0.0 else math.inf  # lands exactly on the stop
        if fused:
            v = v_out if v_catch >= v_out else v_catch
        elif v > 0.0 and (self.look_ahead or self.catch_up):
            lags = [a - p for a, p in zip(angles, prev)] if self.catch_up and self._angles is not None else None
            unit, v = self._look_ahead(pose, terms, drive, steer, lags, v, dt, signs, v_land)
        else:
            unit = _new(UnitRates, (drive, steer))
        s_new = s + ks * v * dt
        landed = False
        if ks > 0.0 and (v >= v_land or s_new >= stop):
            if fused and v_land < (1.0 - RESCALE) * v:
                # landing shortens the period: its mean drive speeds are taken again over the
                # distance it travels (as RESCALE in _look_ahead), kept where still admissible
                third = None if before is None else (before_drive, before_steer, -(distance + before[2]))
                landing = self._period_rates(drive, steer, last_drive, last_steer, _mean_weights(
                    v_land * dt, -distance, third and third[2]), third, None, dt)
                if v_land * landing[2] <= self._drive_limit:
                    mean_drive = landing[0]
            v = v_land
            s_new, landed = stop, True
        elif s_new < self._floor:
            s_new = self._floor  # the target waits at the last stop, never runs back past it
        if fused:
            angles, speeds, steer_rates, ends = self._setpoint_pass(
                signs, mean_drive, angles, prev, mean_steer, v, self.robot.max_steer_rate, dt)
        else:
            angles, speeds, steer_rates = self._setpoints(terms, pose, angles, signs, unit, v, dt)
            ends = [a + r * dt for a, r in zip(angles, steer_rates)]  # where the set-points end
        command = _new(WheelCommands, (angles, speeds, steer_rates, v, psi_v, v * kb, s, errors, Mode.TRACK))
        self._s = s_new
        self._angles = ends
        self._before = self._last_unit
        self._last_unit = (drive, steer, v * dt, dt, signs) if v > 0.0 else None
        if landed:
            self._floor = stop
            self._stop_index += 1
            self._next_segment = stop_segment
            if stop_segment is None:
                self._finished = True
            else:
                self._at_junction = True
        elif s_new >= self._segment_end[self._segment]:
            self._segment = self.path.segment_index(s_new)
        return command

    def _first_angles(self, terms: ControlTerms, theta: float) -> list[float]:
        """Steering angles [rad] for the first command (no previous ones): each wheel's
        direction of w_i, or exactly at the ICR (the run starts in the singular configuration)
        the direction it will leave in, dw_i/dd = J g_i, g_i = (kv - kb) v_hat + kb' l_i, so
        the robot leaves deterministically (0 when that vanishes too). ``terms``: the control
        terms now; ``theta``: the body heading [rad]."""
        rates = wheel_rates(self._wheels, terms, theta)
        a = terms.velocity_direction - theta
        dk = terms.velocity_turn - terms.yaw
        out = []
        for (lx, ly), (wx, wy) in zip(self._wheels, rates.directions):
            if wx * wx + wy * wy > SINGULAR_D:
                out.append(math.atan2(wy, wx))
                continue
            gx = dk * math.cos(a) + terms.yaw_change * lx
            gy = dk * math.sin(a) + terms.yaw_change * ly
            out.append(math.atan2(gx, -gy) if gx * gx + gy * gy > SINGULAR_D else 0.0)
        return out

    def _setpoints(self, terms: ControlTerms, pose: Pose2d, angles: list[float], signs: list[float],
                   unit: UnitRates, v: float, dt: float):
        """The wheel set-points for the period: angles, signed speeds, steering rates (tuples).

        Each steering set-point continues from where the last period left it and moves at
        v * phi_dot_i / v towards the desired angle at the end of the period, never faster
        than max_steer_rate: the commanded angle trajectory is continuous and within the
        bound even when the desired angles jitter (pose noise) or lag. Baselines
        (:mod:`steerpath.baselines`) override this to command the way other methods do."""
        prev = self._angles
        if prev is None:
            return (tuple(angles), tuple([sg * v * d for sg, d in zip(signs, unit.drive)]),
                    tuple([v * r for r in unit.steer]))
        cap, inv_dt = self.robot.max_steer_rate, 1.0 / dt
        low = -cap
        speeds, rates = [], []
        for sg, d, a, p, r in zip(signs, unit.drive, angles, prev, unit.steer):
            speeds.append(sg * v * d)
            w = (a - p) * inv_dt + v * r
            rates.append(cap if w > cap else low if w < low else w)
        return tuple(prev), tuple(speeds), tuple(rates)

    def _look_ahead(self, pose: Pose2d, terms: ControlTerms, drive: list[float], steer: list[float],
                    lags: list[float] | None, v: float, dt: float,
                    signs: list[float] | None = None, cap: float = math.inf) -> tuple[UnitRates, float]:
        """Bound the actuator rates over the coming period, not only at its start, and let
        lagging steering set-points catch up.

        The rates per unit v change along the way; their mean over the period is
        extrapolated from the last two periods' start states. The state the period
        ends in is evaluated instead (and bounded too) in the first period after a stop or a
        kink, where the extrapolation lowers v by more than FAST_CHANGE (the ICR nearing a
        wheel), and where v would rise by more than FAST_RISE (the extrapolation would reach
        far past the last period, e.g. across a sharp curvature peak; v is then at most RISE
        times the last period's). Without ``look_ahead`` the rates now are the period's.

        A linear extrapolation's error is of second order, 5/12 f'' h^2 against -1/12 f'' h^2
        for the interpolation towards the probed end state, so where the rates bend sharply (a
        run starting in a tight curve, a curvature peak passed at the drive bound, a swing of
        the steering demand) the switch from one to the other jumped the means, and the wheel
        velocities of consecutive periods were off one rigid motion by different amounts
        (pose-measured steering rates up to 4 % past the bound). Both means are therefore
        those of a quadratic (:func:`_mean_weights`): through the last three states, or the
        last, now and the probed end state (errors of third order; after a stop, linear in
        the two there are). After a probed period the next one still probes again (a
        correction of the means: the end state itself is not bounded) while the extrapolation
        would differ from the interpolation by more than DISAGREE steering steps; not where
        the interpolation lowers v by more than FAST_CHANGE below the extrapolation (the probe
        reached into a spike of a wheel's steering rate near the ICR, whose mean over a period
        at v would stall v). With wheel reversal a drive speed is extrapolated signed along the
        wheel's axis (the mean may change sign: the wheel passes the ICR, reversing).

        The mean is taken over a period at the speed ``v``; where the period then runs
        slower, the mean drive speeds are taken again over the distance it travels: the
        plant moves the body by the least-squares fit of the wheel velocities, and drive
        speeds of another state than the steering angles are not one rigid motion, the fit
        then turns the slowest wheels' tracks faster than they steer (pose-measured steering
        rates up to 8 % past the bound, where v stops rising or drops fast).
        ``pose``, ``terms``, ``drive``, ``steer``: the state now and its rates per unit v;
        ``lags``: the steering set-points' lags to catch up (None: none); ``v`` [m/s]: the
        speed the state's own bounds admit; ``dt``: the period [s]; ``signs``: the drive signs
        now (+-1 per wheel; None: as the last period's); ``cap`` [m/s]: the speed that lands the
        target on the next stop (the period is then that much shorter, and its drive means are
        taken over it). Returns the period's rates per unit v and its speed."""
        look_ahead = self.look_ahead
        last = self._last_unit
        probed = last is None
        if look_ahead and last is not None:
            last_drive, last_steer, distance, before = self._behind(signs)
        corrector = None  # the extrapolated means, when the end state is probed to correct them
        for _ in range(2):
            if not look_ahead:
                other_drive, other_steer, xa, third = drive, steer, math.inf, None  # no extrapolation
            elif probed:
                other = self._probe(pose, terms, v, dt)
                other_drive, other_steer, xa = other.drive, other.steer, v * dt     # ahead
                if self.robot.wheel_reversal:
                    other_drive = self._signed_probe(pose, terms, other)
                third = None if last is None else (last_drive, last_steer, -distance)
            else:
                other_drive, other_steer, xa, third = last_drive, last_steer, -distance, before
            weights = _mean_weights(v * dt, xa, third and third[2])
            mean_drive, mean_steer, peak_drive, peak_steer, v_catch = self._period_rates(
                drive, steer, other_drive, other_steer, weights, third, lags, dt)
            v_mean = self._speed_from_peaks(mean_drive, mean_steer, peak_drive, peak_steer)
            if probed or not look_ahead:
                break
            if v * dt > (1.0 + FAST_RISE) * distance:  # v rises fast: probe a period at most
                v = min(v, max(RISE * distance, self._rise_floor) / dt)  # RISE times the last one
            elif v_mean >= (1.0 - FAST_CHANGE) * v:
                if not self._recheck:
                    break
                # the extrapolation disagreed with the probed end state last period: correct it
                corrector = (mean_drive, mean_steer, v_mean, v_catch, other_drive, other_steer, xa, third)
            probed = True
        if corrector is not None and v_mean < (1.0 - FAST_CHANGE) * corrector[2]:
            # the end state is too far off for a correction (a rate spike: a wheel passing near
            # the ICR; its mean over a period at v would stall v): the extrapolation stands
            mean_drive, mean_steer, v_mean, v_catch, other_drive, other_steer, xa, third = corrector
            probed = self._recheck = False
        v_out = v_mean if v_mean < v else v  # min(v, v_mean), as a comparison (faster)
        if probed and look_ahead:
            if corrector is None:  # (a correction is of the means only)
                v_out = min(v_out, self._admissible(other))
            self._recheck = self._disagrees(drive, steer, mean_drive, mean_steer, signs, v, dt)
        if cap < v_out:
            v_out = cap
        if v_out < (1.0 - RESCALE) * v:
            # the drive speeds of the period actually travelled; the quadratic's mean over the
            # shorter distance need not lie between those at the start and the mean at v (a
            # sharp bend, pose noise), so it is bounded again
            mean_drive, _, peak_drive = self._period_rates(drive, steer, other_drive, other_steer,
                _mean_weights(v_out * dt, xa, third and third[2]), third, None, dt)[:3]
            if self._drive_limit < v_out * peak_drive:
                v_out = self._drive_limit / peak_drive
            if self._other_bounds:
                v_out = min(v_out, self._speed_from_peaks(mean_drive, mean_steer, peak_drive,
                                                          max(map(abs, mean_steer))))
        return _new(UnitRates, (mean_drive, mean_steer)), v_catch if v_catch < v_out else v_out

    def _disagrees(self, drive: list[float], steer: list[float], mean_drive: list[float],
                   mean_steer: list[float], signs: list[float] | None, v: float, dt: float) -> bool:
        """In a period whose mean rates per unit v (``mean_drive``, ``mean_steer``) were
        interpolated towards the probed end state: whether the linear extrapolation from the
        last period (and the state now: ``drive``, ``steer``, drive ``signs``; ``v`` [m/s],
        ``dt`` [s]) would differ from them by more than DISAGREE (so the next period probes
        again). True after a stop (no last period)."""
        if self._last_unit is None:
            return True
        other_drive, other_steer, distance, before = self._behind(signs)
        ext_drive, ext_steer = self._period_rates(drive, steer, other_drive, other_steer, _mean_weights(
            v * dt, -distance, before and before[2]), before, None, dt)[:2]
        step = self.robot.max_steer_rate * dt  # [rad]
        peak = max(map(abs, mean_drive))
        # a relative mismatch of the drive speeds turns the tracks by about as many rad, a
        # steering rate mismatch turns the wheels by v dt times it over the period
        dd = max(abs(a - b) for a, b in zip(ext_drive, mean_drive)) / peak if peak > 0.0 else 0.0
        ds = v * dt * max(abs(a - b) for a, b in zip(ext_steer, mean_steer))
        return dd > DISAGREE * step or ds > DISAGREE * step

    def _behind(self, signs: list[float] | None):
        """The last period's drive speeds and steering rates per unit v (drive speeds in the
        sign convention of ``signs``, the drive signs now; None: the last period's), its
        distance [m], and (drive, steer, -distance to it [m]) of the period before it (None
        if there was none since the last stop)."""
        last_drive, last_steer, distance, _, last_signs = self._last_unit
        if signs is None:
            signs = last_signs
        elif last_signs != signs:
            last_drive = _signed_drive(last_drive, last_signs, signs)
        before = self._before
        if before is not None:
            before_drive, before_steer, d2, _, before_signs = before
            if before_signs != signs:
                before_drive = _signed_drive(before_drive, before_signs, signs)
            before = (before_drive, before_steer, -(distance + d2))
        return last_drive, last_steer, distance, before

    def _period_rates(self, drive, steer, other_drive, other_steer, weights: tuple[float, float],
                      third: tuple | None, lags: list[float] | None, dt: float):
        """The rates per unit v over the period, from the state now (``drive``, ``steer``), another
        (``other_drive``, ``other_steer``) and optionally a third (``third``: (drive, steer,
        ...)): f + wa (f - f_other) + wb (f - f_third), ``weights`` = (wa, wb) (see
        :func:`_mean_weights`); their peak magnitudes, and the catch-up speed:
        the largest v at which every steering set-point lagging its desired angle by a few
        steering steps (``lags`` [rad], a step in the steering demand) catches up within the
        period ``dt`` [s], |lag_i + v phi_dot_i/v dt| <= max_steer_rate dt. Larger lags (pose
        noise, a wheel near the ICR) are steered out without slowing down.
        Returns (drive, steer, peak drive, peak steer, catch-up speed [m/s])."""
        step = self.robot.max_steer_rate * dt
        near = CATCH_UP * step
        mean_drive, mean_steer = [], []
        peak_drive = peak_steer = 0.0
        v_catch = math.inf
        wa, wb = weights
        third_drive, third_steer = (drive, steer) if third is None else third[:2]
        for d, p, p2, r, q, q2, lag in zip(drive, other_drive, third_drive, steer, other_steer,
                                           third_steer, lags or self._no_lags):
            d += wa * (d - p) + wb * (d - p2)
            r += wa * (r - q) + wb * (r - q2)
            if d < 0.0:  # the wheel's drive changes sign within the period (it passes the ICR)
                if not self.robot.wheel_reversal:
                    d = 0.0
                elif -d > peak_drive:
                    peak_drive = -d
            elif d > peak_drive:
                peak_drive = d
            if r > peak_steer:
                peak_steer = r
            elif -r > peak_steer:
                peak_steer = -r
            if lag * r > 0.0:  # lag and r nonzero, of one sign
                gap = lag if lag > 0.0 else -lag
                if gap <= near:
                    c = (step - gap) / ((r if r > 0.0 else -r) * dt)
                    if c < v_catch:
                        v_catch = c
            mean_drive.append(d)
            mean_steer.append(r)
        return mean_drive, mean_steer, peak_drive, peak_steer, 0.0 if v_catch < 0.0 else v_catch

    def _probe(self, pose: Pose2d, terms: ControlTerms, v: float, dt: float) -> WheelRates:
        """The wheel rates per unit v at the state one period at speed v ahead."""
        a = terms.velocity_direction - pose.theta
        ahead = pose.exp(Twist2d(v * math.cos(a), v * math.sin(a), v * terms.yaw), dt)
        stop = self._stops[self._stop_index][0]
        s = min(max(self._s + terms.progress * v * dt, self._floor), stop)
        # the segment the period ends on; at a stop, still the current one (its left limit)
        seg = self._segment if s >= stop or s <= self._s else self.path.segment_index(s)
        frame = self.path.frame(s, seg)
        later = control_terms(ahead, frame, self.heading.evaluate(s, frame), self.gains)
        return wheel_rates(self.robot.wheels, later, ahead.theta)

    def _signed_probe(self, pose: Pose2d, terms: ControlTerms, other: WheelRates) -> list[float]:
        """The probed drive speeds per unit v ``other.drive``, negated for a wheel whose w_i
        points against the one now (at ``pose``, ``terms``): it passes the ICR within the
        period, reversing, as :func:`_signed_drive`."""
        alpha = terms.velocity_direction - pose[2]
        ca, sa, kb = math.cos(alpha), math.sin(alpha), terms.yaw
        return [-d if (ca - kb * ly) * ux + (sa + kb * lx) * uy < 0.0 else d
                for (lx, ly), (ux, uy), d in zip(self._wheels, other.directions, other.drive)]

    def _speed_from_peaks(self, drive: list[float], steer: list[float],
                          peak_drive: float, peak_steer: float) -> float:
        """The largest v all bounds admit at per-unit-v rates ``drive``, ``steer`` whose
        largest magnitudes are ``peak_drive``, ``peak_steer``: the uniform bounds from the
        peaks, any other bound from the rates; 0 when no actuator moves at all."""
        v = self._base_limit
        if peak_drive > 0.0 and self._drive_limit < v * peak_drive:
            v = self._drive_limit / peak_drive
        if peak_steer > 0.0 and self._steer_limit < v * peak_steer:
            v = self._steer_limit / peak_steer
        if self._other_bounds:  # (a drive mean < 0: the wheel reverses within the period)
            v = min(v, admissible_speed(self._other_bounds, UnitRates([abs(d) for d in drive], steer)))
        return v if v < math.inf else 0.0

    def _admissible(self, unit: UnitRates) -> float:
        """The largest v all bounds admit at per-unit-v rates ``unit``; 0 when none moves."""
        return self._speed_from_peaks(unit.drive, unit.steer, max(unit.drive), max(map(abs, unit.steer)))

    # -- junctions and manoeuvres ---------------------------------------
    def _enter_junction(self, pose: Pose2d) -> None:
        """At a stop: switch to the segment that follows, and plan a spot turn if the desired
        heading jumps there. Re-orientation to the new wheel configuration follows from the
        jump check in :meth:`_track`."""
        self._at_junction = False
        self._align = True
        self._last_unit = None
        left = self.path.frame(self._s, self._segment)
        self._segment = self._next_segment
        right = self.path.frame(self._s, self._segment)
        jump = (self.heading.evaluate(self._heading_s(), right).theta
                - self.heading.evaluate(self._s, left).theta)
        if abs(jump) > 1e-9:
            sign = 1.0 if jump > 0 else -1.0
            current = self._angles or [0.0] * self.robot.n_wheels
            setup = [math.atan2(sign * lx, -sign * ly) if lx or ly else c  # direction of sign J l_i
                     for (lx, ly), c in zip(self.robot.wheels, current)]
            self._phases = [("steer", self._nearest(setup)),
                            ("turn", jump, sign * self.robot.max_drive_speed / self.robot.max_wheel_distance)]

    def _nearest(self, targets: Sequence[float]) -> list[float]:
        prev = self._angles or [0.0] * len(targets)
        return [nearest_wheel_direction(t, p, self.robot.wheel_reversal)[0] for t, p in zip(targets, prev)]

    def _manoeuvre(self, pose: Pose2d, dt: float) -> WheelCommands:
        self._last_unit = None
        kind = self._phases[0][0]
        current = self._angles or [0.0] * self.robot.n_wheels
        _, _, terms = self.target(pose)
        if kind == "steer":
            targets = self._phases[0][1]
            cap = self.robot.max_steer_rate
            rates = [max(-cap, min(cap, (t - c) / dt)) for t, c in zip(targets, current)]
            done = all(abs(t - c) <= cap * dt for t, c in zip(targets, current))
            new = list(targets) if done else [c + r * dt for c, r in zip(current, rates)]
            if done:
                self._phases.pop(0)
            self._angles = new
            return WheelCommands(tuple(current), (0.0,) * len(current), tuple(rates), 0.0,
                                 terms.velocity_direction, 0.0, self._s, terms.errors, Mode.REORIENT)
        # spot turn about Q: remaining angle [rad], yaw rate [rad/s]
        _, remaining, omega = self._phases[0]
        step = omega * dt
        if abs(step) >= abs(remaining):
            omega = remaining / dt
            self._phases.pop(0)
        else:
            self._phases[0] = ("turn", remaining - step, omega)
        speeds = []
        for (lx, ly), a in zip(self.robot.wheels, current):
            ux, uy = -omega * ly, omega * lx
            speeds.append(ux * math.cos(a) + uy * math.sin(a))  # signed along the wheel direction
        return WheelCommands(tuple(current), tuple(speeds), (0.0,) * len(current), 0.0,
                             terms.velocity_direction, omega, self._s, terms.errors, Mode.SPOT_TURN)

    def _hold(self, pose: Pose2d, mode: str) -> WheelCommands:
        n = self.robot.n_wheels
        angles = self._angles or [0.0] * n
        if pose.is_finite():
            _, _, terms = self.target(pose)
            errors, direction = terms.errors, terms.velocity_direction
        else:
            nan = math.nan
            errors, direction = TrackingErrors(nan, nan, nan, nan), 0.0
        return WheelCommands(tuple(angles), (0.0,) * n, (0.0,) * n, 0.0,
                             direction, 0.0, self._s, errors, mode)
