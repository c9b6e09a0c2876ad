"""Kinematic plant: a rigid body moved by the forward kinematics of its wheels.

Steering actuators are rate-limited and drives saturated at the robot's bounds,
so a command that breaks a bound shows up as a deviation of the motion rather
than being executed.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .commands import WheelCommands
from .constraints import ConstraintSet
from .geometry import TWO_PI, Pose2d, _new
from .kinematics import ForwardKinematics
from .robot import Robot

_PI = math.pi


class PlantState(NamedTuple):
    """The true state of the robot.

    pose: pose of Q in the world frame.
    wheel_angles: each wheel's actual steering angle [rad] (body frame, unwrapped).
    wheel_speeds: for a plant with actuator lag, each wheel's actual signed ground speed
        [m/s]; None (default) when unknown or unused.
    """

    pose: Pose2d
    wheel_angles: tuple[float, ...]
    wheel_speeds: tuple[float, ...] | None = None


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
    """

    def __init__(self, robot: Robot, substeps: int = 1, lag: float = 0.0, constraints=None):
        self.robot = robot
        self.substeps = int(substeps)
        self.lag = float(lag)
        self.constraints = ConstraintSet(robot.constraints if constraints is None else constraints,
                                         robot.n_wheels)
        self._steer_caps = self.constraints.limits("steer")
        self._drive_caps = self.constraints.limits("drive")
        self._fk = ForwardKinematics(robot.wheels)
        # the pseudo-inverse as plain floats, per wheel: the (ux, uy) coefficients of vx, vy, omega
        r0, r1, r2 = self._fk.rows
        self._coef = tuple((r0[2 * i], r0[2 * i + 1], r1[2 * i], r1[2 * i + 1], r2[2 * i], r2[2 * i + 1])
                           for i in range(robot.n_wheels))

    def step(self, state: PlantState, command: WheelCommands, dt: float) -> PlantState:
        """The state after ``dt`` seconds of ``command``."""
        lag = self.lag
        follow = 1.0 - math.exp(-dt / lag) if lag > 0.0 else 1.0
        held = state.wheel_speeds if follow < 1.0 else None
        angles0 = state.wheel_angles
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
            rates.append(r)
            angles1.append(actual + r * dt)
            # drive: saturated at vmax
            if not speed < vmax:
                speed = vmax
            if not speed > -vmax:
                speed = -vmax
            if held is not None:
                start = held[i]
                end = start + follow * (speed - start)
                ends.append(end)
                speed = 0.5 * (start + end)  # mean over the period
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
        return _new(PlantState, (pose, tuple(angles1), tuple(ends)))
