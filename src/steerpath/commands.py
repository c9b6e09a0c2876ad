"""The controller's value types: gains, tracking errors, modes and wheel commands.

They sit below everything that passes them around (the follower, the plant, the lower
bound, the recorder and the plots), so none of those imports the controller to use them.
Units are SI, frames REP-103 (x forward, y left, angles counter-clockwise).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

from .errors import check_number
from .geometry import Twist2d, WheelState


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


#: the default tolerances of the arrival at the path end (and at a stop where the robot
#: halts): position [m] and heading [rad]; the scenario's [sim] position_tolerance and
#: heading_tolerance
POSITION_TOLERANCE = 0.01
HEADING_TOLERANCE = 0.02


class Mode(enum.StrEnum):
    """What a command is doing; a string enum, so ``Mode.TRACK == "track"``."""

    TRACK = "track"          #: following the path at the bounded speed
    REORIENT = "reorient"    #: stopped, steering the wheels to a new configuration
    SPOT_TURN = "spot_turn"  #: turning in place about Q at a heading jump
    DONE = "done"            #: the virtual target has reached the path end; stopped
    STOPPED = "stopped"      #: at rest on request (:meth:`~steerpath.follower.PathFollower.stop`)
    FAULT = "fault"          #: unusable input (a pose or dt non-finite or out of range); stopped, wheels held


class WheelCommands(NamedTuple):
    """The command for one control period, in force from now to the next update.

    Timing: over the period, each wheel's steering set-point moves at its constant rate from
    ``angles`` (at the period's start) to ``angles + steer_rates * dt`` (at its end, where
    the next command's ``angles`` start), and its speed is constant. A steering servo that
    takes a position should get the end of the period (:meth:`wheels_at` with t = dt), or
    the start with the rate as velocity feed-forward; ``wheels`` (the start) is a period late.

    angles: per wheel, steering angle set-point [rad] at the period's start (body frame,
        unwrapped).
    speeds: per wheel, signed ground speed [m/s] (< 0: driving backwards).
    steer_rates: per wheel, steering rate [rad/s] over the period.
    base_speed: v [m/s] >= 0, speed of Q.  velocity_direction: psi_v [rad], world frame.
    yaw_rate: omega_b [rad/s].
    path_parameter: s [m], the virtual target at the start of the period.
    errors: the tracking errors at the start of the period.
    mode: the :class:`Mode`.
    """

    angles: tuple[float, ...]
    speeds: tuple[float, ...]
    steer_rates: tuple[float, ...]
    base_speed: float
    velocity_direction: float
    yaw_rate: float
    path_parameter: float
    errors: TrackingErrors
    mode: Mode

    @property
    def wheels(self) -> tuple[WheelState, ...]:
        """Per wheel, the (angle, signed speed) set-point at the period's start."""
        return tuple(map(WheelState, self.angles, self.speeds))

    def wheels_at(self, t: float) -> tuple[WheelState, ...]:
        """Per wheel, the (angle, signed speed) set-point ``t`` [s] into the period: the angle
        ``angle + steer_rate * t`` (t = dt: where the wheel is to be at the next update)."""
        return tuple(WheelState(a + r * t, v) for a, r, v in zip(self.angles, self.steer_rates, self.speeds))

    def body_twist(self, theta: float) -> Twist2d:
        """The commanded body twist when the body heading is ``theta`` [rad]."""
        a = self.velocity_direction - theta
        return Twist2d(self.base_speed * math.cos(a), self.base_speed * math.sin(a), self.yaw_rate)


__all__ = ["HEADING_TOLERANCE", "POSITION_TOLERANCE", "Gains", "Mode", "TrackingErrors", "WheelCommands"]
