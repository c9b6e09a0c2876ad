"""Baselines: the same scenarios, commanded the way other methods do it.

Each baseline is a :class:`~steerpath.follower.PathFollower` variant, so it runs in the
same simulator with the same plant, bounds and logs, and uses the same path-following
feedback (errors, approach angle, heading law); only the choice of speed and wheel
set-points differs.

- :func:`constant_speed`: the steerpath law at the largest *constant* base speed that never
  breaks a bound on the zero-error path, min_s v*(s). What a user without a
  bounded-velocity solution does.
- :class:`DesaturateFollower`: WPILib style. The path's chassis motion is commanded at the
  nominal top speed, converted to wheel states by inverse kinematics, the wheel speeds are
  scaled down together when one exceeds the drive bound (``desaturateWheelSpeeds``), and
  each module takes the nearer of angle and angle + pi (``SwerveModuleState.optimize``).
  Steering rates are ignored: the module servos chase the angle set-points at their rate
  limit, and lag. With ``robotpy-wpimath`` installed, a 4-wheel robot uses WPILib's own
  ``SwerveDrive4Kinematics`` for this; otherwise (and for other n) steerpath's kinematics.
- :class:`SlewLimitedFollower`: greedy steering slew limit (PathPlanner's setpoint
  generator): as the desaturate baseline, but each wheel's angle set-point moves by at most
  max_steer_rate * dt per period, and the commanded speeds are kept.
- :class:`TrapezoidFollower`: what trajectory generators do today (WPILib's
  TrajectoryGenerator with a TrajectoryConfig of a maximum velocity and acceleration): the
  chassis speed along the path is a rest-to-rest trapezoid in s at the robot's drive-speed
  and drive-acceleration limits, converted to module states and desaturated as above.
"""

from __future__ import annotations

import math
from typing import Sequence

from .commands import Gains
from .constraints import BaseSpeed, ConstraintSet, DriveSpeed
from .feedback import ControlTerms
from .follower import PathFollower
from .geometry import Pose2d, Twist2d, WheelState
from .heading import HeadingProfile
from .kinematics import inverse_kinematics, nearest_wheel_direction
from .lower_bound import lower_bound
from .paths import Path
from .robot import Robot


def desaturate_wheel_speeds(states: Sequence[WheelState], max_speed: float) -> tuple[WheelState, ...]:
    """Scale every wheel speed by max_speed / max|speed_i| when that is below 1 (WPILib's
    ``desaturateWheelSpeeds``); returns new states, the input is untouched.

    ``states``: per wheel, the (angle [rad], signed speed [m/s]) set-points; ``max_speed``:
    the drive bound [m/s].
    """
    top = max(abs(st.speed) for st in states)
    if top <= max_speed:
        return tuple(states)
    k = max_speed / top
    return tuple(WheelState(st.angle, st.speed * k) for st in states)


def optimize_state(state: WheelState, current_angle: float) -> WheelState:
    """WPILib's ``SwerveModuleState.optimize``: when the set-point ``state`` (angle [rad],
    signed speed [m/s], body frame) is more than pi/2 from the wheel's ``current_angle``
    [rad], drive backwards at angle + pi instead. The angle returned is the
    equivalent nearest ``current_angle`` (WPILib wraps it to (-pi, pi]; steerpath keeps its
    angles continuous)."""
    angle, sign = nearest_wheel_direction(state.angle, current_angle, True)
    return WheelState(angle, sign * state.speed)


class _OwnSwerve:
    """Inverse kinematics, desaturation and optimisation in steerpath's own code (any n)."""

    name = "steerpath"

    def __init__(self, wheels):
        self.wheels = wheels

    def module_states(self, twist: Twist2d, max_speed: float, current: Sequence[float] | None):
        states = desaturate_wheel_speeds(inverse_kinematics(self.wheels, twist), max_speed)
        if current is None:
            return states
        return tuple(optimize_state(st, c) for st, c in zip(states, current))


class _WpilibSwerve:
    """The same through robotpy-wpimath's SwerveDrive4Kinematics (4 wheels)."""

    name = "wpimath"

    def __init__(self, wheels):
        from wpimath.geometry import Rotation2d, Translation2d
        from wpimath.kinematics import ChassisSpeeds, SwerveDrive4Kinematics

        self._rot, self._speeds = Rotation2d, ChassisSpeeds
        self._kin = SwerveDrive4Kinematics(*(Translation2d(x, y) for x, y in wheels))
        self._desat = SwerveDrive4Kinematics.desaturateWheelSpeeds

    def module_states(self, twist: Twist2d, max_speed: float, current: Sequence[float] | None):
        states = self._kin.toSwerveModuleStates(self._speeds(twist.vx, twist.vy, twist.omega))
        states = self._desat(states, max_speed)
        out = []
        for i, st in enumerate(states):
            if current is not None:
                st.optimize(self._rot(current[i]))
                angle = current[i] + math.remainder(st.angle.radians() - current[i], 2 * math.pi)
            else:
                angle = st.angle.radians()
            out.append(WheelState(angle, st.speed))
        return tuple(out)


def swerve_backend(wheels, prefer_wpimath: bool = True):
    """WPILib's kinematics for 4 wheels when robotpy-wpimath is importable, else steerpath's.

    ``wheels``: the steering-axis positions (x, y) [m] in the body frame; ``prefer_wpimath``:
    False always uses steerpath's own code.
    """
    if prefer_wpimath and len(wheels) == 4:
        try:
            return _WpilibSwerve(wheels)
        except ImportError:
            pass
    return _OwnSwerve(wheels)


def constant_speed(robot: Robot, path: Path, heading: HeadingProfile, gains: Gains | None = None,
                   ds: float = 1e-3) -> PathFollower:
    """The steerpath follower at the largest constant base speed that keeps every bound on
    the zero-error path (the minimum of the lower-bound profile v*(s)); everything else (the
    steering set-points' caps, the manoeuvres) reads the robot's constraint set.

    ``robot``, ``path``, ``heading``, ``gains``: as :class:`~steerpath.follower.PathFollower`.
    ``ds``: the arc-length step [m] of the lower-bound profile the speed is taken from.
    """
    v = lower_bound(robot, path, heading, ds).min_speed
    return ConstantSpeedFollower(robot, path, heading, gains, speed=v)


class ConstantSpeedFollower(PathFollower):
    """The steerpath follower commanding one base ``speed`` [m/s] throughout (the junction
    landings apart), without look-ahead or catch-up; robot, path, heading, gains: as
    :class:`~steerpath.follower.PathFollower`."""

    def __init__(self, robot: Robot, path: Path, heading: HeadingProfile, gains: Gains | None = None,
                 speed: float = 0.0):
        super().__init__(robot, path, heading, gains, look_ahead=False, catch_up=False, arrival=False)
        self.base_speed = float(speed)

    def _admissible_speed(self, wheels, yaw: float) -> float:
        return self.base_speed


class DesaturateFollower(PathFollower):
    """WPILib-style drive-only desaturation (see the module docstring).

    robot, path, heading, gains: as :class:`~steerpath.follower.PathFollower` (the same
    feedback: errors, approach angle, heading law).
    nominal_speed: the chassis speed [m/s] asked for before desaturation (default the
        robot's drive-speed limit, or its max_base_speed when lower).

    The drive-speed limit it desaturates to, and the steering-rate limits of the slew-limited
    variant, are those of the robot's constraint set (:attr:`Robot.constraints`).
    prefer_wpimath: use WPILib's ``SwerveDrive4Kinematics`` for a 4-wheel robot when
        robotpy-wpimath is installed (default); False always uses steerpath's kinematics.
    """

    def __init__(self, robot: Robot, path: Path, heading: HeadingProfile, gains: Gains | None = None,
                 nominal_speed: float | None = None, prefer_wpimath: bool = True):
        self.limits = ConstraintSet(robot.constraints, robot.n_wheels)
        self.max_speed = self.limits.limit("drive")
        # a trajectory generator's max velocity: the drive limit, or the chassis's when lower
        self.nominal_speed = (min(self.max_speed, self.limits.limit("base")) if nominal_speed is None
                              else float(nominal_speed))
        super().__init__(robot, path, heading, gains,
                         bounds=[BaseSpeed(self.nominal_speed), DriveSpeed(self.limits.limits("drive"))],
                         jump_factor=math.inf, look_ahead=False, catch_up=False, stop_at_junctions=False,
                         arrival=False)
        self.backend = swerve_backend(robot.wheels, prefer_wpimath)

    def _module_states(self, terms: ControlTerms, pose: Pose2d):
        a = terms.velocity_direction - pose.theta
        u = self.nominal_speed
        twist = Twist2d(u * math.cos(a), u * math.sin(a), u * terms.yaw)
        return self.backend.module_states(twist, self.max_speed, self.state.angles)

    def _setpoints(self, terms, pose, angles, signs, unit, v, dt):
        states = self._module_states(terms, pose)
        # no steering feed-forward: the module servo chases the angle set-point
        return (tuple(st.angle for st in states), tuple(st.speed for st in states),
                (0.0,) * len(states))


class SlewLimitedFollower(DesaturateFollower):
    """Greedy steering slew limit: the desaturated module states, with each angle set-point
    moved by at most max_steer_rate * dt per period towards its target; speeds kept.

    Arguments as :class:`DesaturateFollower`.
    """

    def _setpoints(self, terms, pose, angles, signs, unit, v, dt):
        states = self._module_states(terms, pose)
        current = self.state.angles or [st.angle for st in states]
        rates = tuple(max(-cap, min(cap, (st.angle - c) / dt))
                      for st, c, cap in zip(states, current, self.limits.limits("steer")))
        return tuple(current), tuple(st.speed for st in states), rates


class TrapezoidFollower(DesaturateFollower):
    """A trapezoidal chassis-speed profile with WPILib-style desaturation (see the module
    docstring): the chassis speed of the period starting t seconds into the run, with the
    target at s, is min(v_max, a (t + dt), sqrt(2 a (L - s))) (accelerating in time as a
    sampled trajectory does, braking to rest at the path end), with ``max_speed`` [m/s]
    (default as :class:`DesaturateFollower`'s nominal speed) and ``max_accel`` [m/s^2]
    (default the lower of its drive and base acceleration limits, or unbounded); the wheels' speeds are then desaturated to the
    drive limit, their steering left to the module servos.
    robot, path, heading, gains, prefer_wpimath: as :class:`DesaturateFollower`."""

    def __init__(self, robot: Robot, path: Path, heading: HeadingProfile, gains: Gains | None = None,
                 max_speed: float | None = None, max_accel: float | None = None, prefer_wpimath: bool = True):
        super().__init__(robot, path, heading, gains, max_speed, prefer_wpimath)
        accels = [a for a in (robot.max_drive_accel, robot.max_base_accel) if a is not None]
        self.max_accel = min(accels, default=math.inf) if max_accel is None else float(max_accel)
        self.clock = 0.0  # [s] since the first update
        self._speed = 0.0

    def update(self, pose, dt: float):
        """As :meth:`PathFollower.update` (measured ``pose``, period ``dt`` [s]), with the
        trapezoid's speed for the period."""
        if isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0:
            remaining = max(self.path.length - self.state.s, 0.0)
            self._speed = min(self.nominal_speed, self.max_accel * (self.clock + dt),
                              math.sqrt(2.0 * self.max_accel * remaining))
            self.clock += dt
        return super().update(pose, dt)

    def _admissible_speed(self, wheels, yaw: float) -> float:
        return min(super()._admissible_speed(wheels, yaw), self._speed)

    def _module_states(self, terms: ControlTerms, pose: Pose2d):
        a = terms.velocity_direction - pose.theta
        u = self._speed
        twist = Twist2d(u * math.cos(a), u * math.sin(a), u * terms.yaw)
        return self.backend.module_states(twist, self.max_speed, self.state.angles)


BASELINES = {
    "constant_speed": constant_speed,
    "desaturate": DesaturateFollower,
    "slew_limit": SlewLimitedFollower,
    "trapezoid": TrapezoidFollower,
}
