"""steerpath: drive robots with independently steered wheels along a path and
heading profile as fast as their wheel actuators allow.

Units are SI (m, rad, s); frames follow REP-103 (x forward, y left, angles
counter-clockwise).

The names below are imported on first use (``from steerpath import Robot`` imports
:mod:`steerpath.robot`, and numpy with it), so ``import steerpath`` alone, and the command
line's ``--help`` and ``--version``, stay light.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: public name -> the module that defines it
_EXPORTS = {
    "Gains": "commands", "Mode": "commands", "TrackingErrors": "commands", "WheelCommands": "commands",
    "ActuatorBound": "constraints", "BaseAccel": "constraints", "BaseSpeed": "constraints",
    "ConstraintSet": "constraints", "DriveAccel": "constraints", "DriveSpeed": "constraints",
    "DriveSpeedBound": "constraints", "SteerAccel": "constraints", "SteerRate": "constraints",
    "SteerRateBound": "constraints", "UnitRates": "constraints", "YawAccel": "constraints", "YawRate": "constraints",
    "InvalidParameter": "errors", "Faults": "faults", "LatencyCompensation": "filters", "PoseFilter": "filters",
    "SteeringDelay": "filters", "PathFollower": "follower",
    "Pose2d": "geometry", "Twist2d": "geometry", "WheelState": "geometry",
    "ConstantHeading": "heading", "KeyframesHeading": "heading", "LinearHeading": "heading",
    "SmoothstepHeading": "heading", "TangentHeading": "heading",
    "ForwardKinematics": "kinematics", "inverse_kinematics": "kinematics", "ControlLoop": "loop",
    "Arc": "paths", "Bezier": "paths", "Line": "paths", "Path": "paths", "Spline": "paths",
    "KinematicPlant": "plant", "Plant": "plant", "PlantState": "plant", "Robot": "robot",
    "SimulationResult": "sim", "simulate": "sim",
    "ModuleState": "trajectory", "module_states": "trajectory",
}

__all__ = sorted(_EXPORTS, key=str.lower)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
