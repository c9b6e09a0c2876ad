"""Kinematic plant: a rigid body moved by the forward kinematics of its wheels.

Steering actuators are rate-limited and drives saturated at the robot's bounds,
so a command that breaks a bound shows up as a deviation of the motion rather
than being executed.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

from .commands import WheelCommands
from .constraints import ConstraintSet, within_step
from .geometry import TWO_PI, Pose2d, _new
from .kinematics import ForwardKinematics
from .robot import Robot

_PI = math.pi


class PlantState(NamedTuple):
    """The true state of the robot.

    pose: pose of Q in the world frame.
    wheel_angles: each wheel's actual steering angle [rad] (body frame, unwrapped).
    wheel_speeds: for a plant with actuator lag or acceleration limits, each wheel's actual
        signed ground speed [m/s] at the end of the last period; None (default) when unknown
        or unused.
    wheel_rates: for a plant with steering-acceleration limits, each wheel's actual
        steering rate [rad/s] over the last period; None (default): at rest.
    """

    pose: Pose2d
    wheel_angles: tuple[float, ...]
    wheel_speeds: tuple[float, ...] | None = None
    wheel_rates: tuple[float, ...] | None = None


class Plant(Protocol):
    """What :func:`steerpath.sim.simulate` drives (``plant=``): ``step(state, command, dt)``
    returns the :class:`PlantState` ``dt`` [s] after ``state`` under ``command`` (a
    :class:`~steerpath.commands.WheelCommands`, in force over the whole period). The run
    starts from ``PlantState(start pose, first command's angles, zero wheel speeds)``; the
    log records ``state.pose`` (world frame, REP-103) at every period start.
    :class:`KinematicPlant` is the default."""

    def step(self, state: PlantState, command, dt: float) -> PlantState:
        """The state ``dt`` [s] after ``state`` under ``command`` (held over the period)."""
        ...


class KinematicPlant:
    """Integrates one control period under a zero-order hold of ``WheelCommands`` for
    ``robot`` (its wheel layout), whose actuators obey ``constraints`` (default the robot's
    own, :attr:`Robot.constraints`; each wheel's drive-speed and steering-rate limits).

    Each steering actuator servos to the commanded angle at the end of the period
    (angle + rate * dt), at most its steering-rate limit; each drive holds the commanded
    speed, saturated at its drive-speed limit. The body twist is the least-squares fit
    to the wheel velocities (:class:`~steerpath.kinematics.ForwardKinematics`),
    integrated exactly over ``substeps`` sub-intervals (each a constant twist, the wheel
    angles taken at its midpoint).

    ``lag`` [s] > 0 makes every actuator a first-order lag with that time constant: over a
    period each drive speed and steering angle moves the fraction 1 - exp(-dt / lag) of the
    way to its command (the steering still at most max_steer_rate), linearly in time.

    With drive- or steering-acceleration limits in ``constraints``, each drive's speed and
    each steering rate moves at most limit * dt from the last period's (a command that asks
    for more is not executed; the speed changes at the start of the period).
    """

    def __init__(self, robot: Robot, substeps: int = 1, lag: float = 0.0, constraints=None):
        self.robot = robot
        self.substeps = int(substeps)
        self.lag = float(lag)
        self.constraints = ConstraintSet(robot.constraints if constraints is None else constraints,
                                         robot.n_wheels)
        self._steer_caps = self.constraints.limits("steer")
        self._drive_caps = self.constraints.limits("drive")
        self._accels = tuple(zip(self.constraints.limits("drive", 2), self.constraints.limits("steer", 2)))
        self._has_accel = self.constraints.has_acceleration
        self._fk = ForwardKinematics(robot.wheels)
        # the pseudo-inverse as plain floats, per wheel: the (ux, uy) coefficients of vx, vy, omega
        r0, r1, r2 = self._fk.rows
        self._coef = tuple((r0[2 * i], r0[2 * i + 1], r1[2 * i], r1[2 * i + 1], r2[2 * i], r2[2 * i + 1])
                           for i in range(robot.n_wheels))

    def step(self, state: PlantState, command: WheelCommands, dt: float) -> PlantState:
        """The state after ``dt`` seconds of ``command``."""
        lag = self.lag
        follow = 1.0 - math.exp(-dt / lag) if lag > 0.0 else 1.0
        accel = self._has_accel
        held = state.wheel_speeds if follow < 1.0 or accel else None
        angles0 = state.wheel_angles
        n = len(angles0)
        if accel:
            held = held or (0.0,) * n
            last_rates = state.wheel_rates or (0.0,) * n
        n_sub = self.substeps
        cos, sin = math.cos, math.sin
        rates, speeds, angles1 = [], [], []
        ends = speeds if held is None else []
        i = 0
        for actual, angle, speed, rate, w, vmax in zip(angles0, command.angles, command.speeds,
                                                       command.steer_rates, self._steer_caps, self._drive_caps):
            # steering: the wrapped error to the end-of-period set-point, at most cap
            cap = w * dt
            d = follow * ((angle + rate * dt - actual + _PI) % TWO_PI - _PI)
            if not d < cap:
                d = cap
            if not d > -cap:
                d = -cap
            r = d / dt
            # drive: saturated at vmax
            if not speed < vmax:
                speed = vmax
            if not speed > -vmax:
                speed = -vmax
            if accel:  # at most one period's change of the actual rate and speed
                drive_room, steer_room = self._accels[i]
                r = within_step(r, last_rates[i], steer_room * dt)
                if follow == 1.0:
                    speed = within_step(speed, held[i], drive_room * dt)
            rates.append(r)
            angles1.append(actual + r * dt)
            if held is not None and (follow < 1.0 or not accel):
                start = held[i]
                end = start + follow * (speed - start)
                if accel:
                    end = within_step(end, start, self._accels[i][0] * dt)
                ends.append(end)
                speed = 0.5 * (start + end)  # mean over the period
            elif accel:
                ends.append(speed)
            i += 1
            speeds.append(speed)
        h = dt / n_sub if n_sub > 0 else dt
        x, y, theta = state.pose
        for m in range(n_sub):
            # the least-squares twist of the wheel velocities at the sub-interval's midpoint
            tau = (m + 0.5) * h
            vx = vy = om = 0.0
            for a0, r, sp, (ax, ay, bx, by, cx, cy) in zip(angles0, rates, speeds, self._coef):
                a = a0 + r * tau
                ux = sp * cos(a)
                uy = sp * sin(a)
                vx += ax * ux + ay * uy
                vy += bx * ux + by * uy
                om += cx * ux + cy * uy
            # exact integration of the constant body twist over h (Pose2d.exp written out)
            dtheta = om * h
            dx = vx * h
            dy = vy * h
            if abs(dtheta) < 1e-9:
                s = 1.0 - dtheta * dtheta / 6.0
                c = 0.5 * dtheta
            else:
                s = sin(dtheta) / dtheta
                c = (1.0 - cos(dtheta)) / dtheta
            px = s * dx - c * dy
            py = c * dx + s * dy
            ct = cos(theta)
            st = sin(theta)
            x, y, theta = x + ct * px - st * py, y + st * px + ct * py, theta + dtheta
        pose = _new(Pose2d, (x, y, theta)) if n_sub > 0 else state.pose
        return _new(PlantState, (pose, tuple(angles1), tuple(ends), tuple(rates) if accel else None))


