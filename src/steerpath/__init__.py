"""steerpath: drive robots with independently steered wheels along a path and
heading profile as fast as their wheel actuators allow.

Units are SI (m, rad, s); frames follow REP-103 (x forward, y left, angles
counter-clockwise).
"""

from .commands import Gains, Mode, TrackingErrors, WheelCommands
from .constraints import (ActuatorBound, BaseAccel, BaseSpeed, ConstraintSet, DriveAccel, DriveSpeed,
                          DriveSpeedBound, SteerAccel, SteerRate, SteerRateBound, UnitRates, YawRate)
from .errors import InvalidParameter
from .faults import Faults
from .follower import PathFollower
from .geometry import Pose2d, Twist2d, WheelState
from .heading import ConstantHeading, KeyframesHeading, LinearHeading, SmoothstepHeading, TangentHeading
from .kinematics import ForwardKinematics, inverse_kinematics
from .paths import Arc, Bezier, Line, Path, Spline
from .plant import KinematicPlant, PlantState
from .robot import Robot
from .sim import SimulationResult, simulate
from .trajectory import ModuleState, module_states

__version__ = "0.1.0"

__all__ = [
    "ActuatorBound", "Arc", "BaseAccel", "BaseSpeed", "Bezier", "ConstantHeading", "ConstraintSet", "DriveAccel",
    "DriveSpeed", "DriveSpeedBound", "Faults", "ForwardKinematics", "Gains", "InvalidParameter",
    "KeyframesHeading", "KinematicPlant", "Line", "LinearHeading", "Mode", "ModuleState", "Path",
    "PathFollower", "PlantState", "Pose2d", "Robot", "SimulationResult", "SmoothstepHeading", "Spline",
    "SteerAccel", "SteerRate", "SteerRateBound", "TangentHeading", "TrackingErrors", "Twist2d", "UnitRates",
    "WheelCommands", "WheelState", "YawRate", "inverse_kinematics", "module_states", "simulate",
]
