"""steerpath: drive robots with independently steered wheels along a path and
heading profile as fast as their wheel actuators allow.

Units are SI (m, rad, s); frames follow REP-103 (x forward, y left, angles
counter-clockwise).
"""

from .bounds import ActuatorBound, DriveSpeedBound, SteerRateBound, UnitRates
from .errors import InvalidParameter
from .faults import Faults
from .follower import Gains, Mode, PathFollower, TrackingErrors, WheelCommands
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
    "ActuatorBound", "Arc", "Bezier", "ConstantHeading", "DriveSpeedBound", "Faults", "ForwardKinematics",
    "Gains", "InvalidParameter", "KeyframesHeading", "KinematicPlant", "Line", "LinearHeading", "Mode",
    "ModuleState", "Path", "PathFollower", "PlantState", "Pose2d", "Robot", "SimulationResult",
    "SmoothstepHeading", "Spline", "SteerRateBound", "TangentHeading", "TrackingErrors", "Twist2d", "UnitRates",
    "WheelCommands", "WheelState", "inverse_kinematics", "module_states", "simulate",
]
