"""Kinematic plant: a rigid body moved by the forward kinematics of its wheels.

Steering actuators are rate-limited and drives saturated at the robot's bounds,
so a command that breaks a bound shows up as a deviation of the motion rather
than being executed.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .follower import WheelCommands
from .geometry import Pose2d, wrap_angle
from .kinematics import ForwardKinematics
from .robot import Robot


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
    ``robot`` (its wheel layout and actuator bounds).

    Each steering actuator servos to the commanded angle at the end of the period
    (angle + rate * dt), at most ``max_steer_rate``; each drive holds the commanded
    speed, saturated at ``max_drive_speed``. The body twist is the least-squares fit
    to the wheel velocities, integrated exactly over ``substeps`` sub-intervals.

    ``lag`` [s] > 0 makes every actuator a first-order lag with that time constant: over a
    period each drive speed and steering angle moves the fraction 1 - exp(-dt / lag) of the
    way to its command (the steering still at most max_steer_rate), linearly in time.
    """

    def __init__(self, robot: Robot, substeps: int = 1, lag: float = 0.0):
        self.robot = robot
        self.substeps = int(substeps)
        self.lag = float(lag)
        self._fk = ForwardKinematics(robot.wheels)

    def step(self, state: PlantState, command: WheelCommands, dt: float) -> PlantState:
        """The state after ``dt`` seconds of ``command``."""
        cap_rate = self.robot.max_steer_rate * dt
        vmax = self.robot.max_drive_speed
        angles0 = state.wheel_angles
        follow = 1.0 - math.exp(-dt / self.lag) if self.lag > 0.0 else 1.0
        rates, speeds, speeds_end = [], [], []
        for i, (actual, angle, speed, rate) in enumerate(
                zip(angles0, command.angles, command.speeds, command.steer_rates)):
            delta = follow * wrap_angle(angle + rate * dt - actual)
            rates.append(max(-cap_rate, min(cap_rate, delta)) / dt)
            target = max(-vmax, min(vmax, speed))
            if follow < 1.0 and state.wheel_speeds is not None:
                start = state.wheel_speeds[i]
                end = start + follow * (target - start)
                speeds.append(0.5 * (start + end))  # mean over the period
                speeds_end.append(end)
            else:
                speeds.append(target)
                speeds_end.append(target)
        h = dt / self.substeps
        pose = state.pose
        cos, sin = math.cos, math.sin
        for m in range(self.substeps):
            tau = (m + 0.5) * h
            vel = [(sp * cos(a0 + r * tau), sp * sin(a0 + r * tau))
                   for a0, r, sp in zip(angles0, rates, speeds)]
            pose = pose.exp(self._fk.twist_from_velocities(vel), h)
        return PlantState(pose, tuple([a0 + r * dt for a0, r in zip(angles0, rates)]), tuple(speeds_end))
