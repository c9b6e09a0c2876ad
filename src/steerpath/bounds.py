"""First-order actuator bounds, by the names of earlier releases.

The constraint objects themselves live in :mod:`steerpath.constraints` (one canonical form
for velocity and acceleration limits); this module keeps the names ``DriveSpeedBound``,
``SteerRateBound``, ``BaseSpeedBound`` and the helpers the follower's speed choice used.
"""

from __future__ import annotations

from .constraints import (ActuatorBound, BaseSpeedBound, DriveSpeedBound, SteerRateBound, UnitRates,
                          admissible_speed, uniform_limits)


def robot_bounds(robot) -> tuple[ActuatorBound, ...]:
    """The drive-speed and steering-rate bounds of a :class:`~steerpath.robot.Robot`."""
    return (DriveSpeedBound(robot.max_drive_speed), SteerRateBound(robot.max_steer_rate))


__all__ = ["ActuatorBound", "BaseSpeedBound", "DriveSpeedBound", "SteerRateBound", "UnitRates",
           "admissible_speed", "robot_bounds", "uniform_limits"]
