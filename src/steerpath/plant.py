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
    """Pose of Q in the world frame and each wheel's actual steering angle [rad] (body frame)."""

    pose: Pose2d
    wheel_angles: tuple[float, ...]


class KinematicPlant:
    """Integrates one control period under a zero-order hold of ``WheelCommands``.

    Each steering actuator servos to the commanded angle at the end of the period
    (angle + rate * dt), at most ``max_steer_rate``; each drive holds the commanded
    speed, saturated at ``max_drive_speed``. The body twist is the least-squares fit
    to the wheel velocities, integrated exactly over ``substeps`` sub-intervals.
    """

    def __init__(self, robot: Robot, substeps: int = 1):
        self.robot = robot
        self.substeps = int(substeps)
        self._fk = ForwardKinematics(robot.wheels)

    def step(self, state: PlantState, command: WheelCommands, dt: float) -> PlantState:
        """The state after ``dt`` seconds of ``command``."""
        cap_rate = self.robot.max_steer_rate * dt
        vmax = self.robot.max_drive_speed
        angles0 = state.wheel_angles
        rates, speeds = [], []
        for actual, angle, speed, rate in zip(angles0, command.angles, command.speeds, command.steer_rates):
            delta = wrap_angle(angle + rate * dt - actual)
            rates.append(max(-cap_rate, min(cap_rate, delta)) / dt)
            speeds.append(max(-vmax, min(vmax, speed)))
        h = dt / self.substeps
        pose = state.pose
        cos, sin = math.cos, math.sin
        for m in range(self.substeps):
            tau = (m + 0.5) * h
            vel = [(sp * cos(a0 + r * tau), sp * sin(a0 + r * tau))
                   for a0, r, sp in zip(angles0, rates, speeds)]
            pose = pose.exp(self._fk.twist_from_velocities(vel), h)
        return PlantState(pose, tuple([a0 + r * dt for a0, r in zip(angles0, rates)]))
