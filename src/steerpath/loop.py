"""One period of the controller on a robot: the measured pose through a pose filter, the
follower, and its commands through a command filter, as one call.

``command = loop.update(pose, dt)`` is what a robot's control loop (or
:func:`steerpath.sim.simulate`, or the ROS node) calls once per period; the loop keeps the
command it returned last, which the pose filter predicts the robot's motion from.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

from .commands import WheelCommands
from .errors import InvalidParameter, check_filter
from .geometry import Pose2d


class ControlLoop:
    """A follower between its filters.

    follower: any controller with ``update(pose, dt) -> WheelCommands`` (a
        :class:`~steerpath.follower.PathFollower` also takes ``wheels=``).
    pose_filter: None, or an object with ``update(measured, last command, its dt) -> Pose2d``
        that the measured pose (world frame) passes first, e.g. a
        :class:`~steerpath.filters.PoseFilter` or :class:`~steerpath.filters.LatencyCompensation`.
    command_filter: None, or an object with ``update(command, dt) -> WheelCommands`` that each
        command passes before it goes to the robot, e.g. a
        :class:`~steerpath.filters.SteeringDelay`; where it has ``undelayed(wheels)``, the
        measured wheels are taken through it before the follower sees them (a robot that
        follows filtered commands measures filtered angles).

    A new loop resets the filters it is given (their ``reset()``, where they have one), so a
    filter reused from an earlier run starts afresh.
    """

    def __init__(self, follower, pose_filter=None, command_filter=None):
        check_filter(follower, "follower", "a controller object: update(pose, dt) -> WheelCommands")
        if pose_filter is not None:
            check_filter(pose_filter, "pose_filter", "a pose filter object: update(measured, command, dt) -> Pose2d")
        if command_filter is not None:
            check_filter(command_filter, "command_filter", "an object with update(command, dt) -> WheelCommands")
        self.follower = follower
        self.pose_filter = pose_filter
        self.command_filter = command_filter
        self.reset()

    def reset(self) -> None:
        """Forget the last command (as at the start: the robot at rest) and reset the filters
        that can be (their ``reset()``); the follower is left as it is."""
        self.last: WheelCommands | None = None  # the command returned last
        self.last_dt: float | None = None  # ... and its period [s]
        for part in (self.pose_filter, self.command_filter):
            if part is not None and callable(getattr(part, "reset", None)):
                part.reset()

    def update(self, pose: Pose2d, dt: float, wheels: Sequence | None = None) -> WheelCommands:
        """The commands for the next ``dt`` [s] from the measured ``pose`` and, optionally, the
        wheels' measured state ``wheels`` (as :meth:`steerpath.follower.PathFollower.update`)."""
        if self.pose_filter is not None:
            pose = self.pose_filter.update(pose, self.last, dt if self.last_dt is None else self.last_dt)
        undelayed = getattr(self.command_filter, "undelayed", None)
        if wheels is not None and callable(undelayed):
            wheels = undelayed(wheels)
        command = self.follower.update(pose, dt) if wheels is None else self.follower.update(pose, dt, wheels=wheels)
        check_command(command, "follower", "update(pose, dt)")
        if self.command_filter is not None:
            command = self.command_filter.update(command, dt)
            check_command(command, "command_filter", "update(command, dt)")
        self.last = command
        if isinstance(dt, numbers.Real) and math.isfinite(dt) and dt > 0.0:  # (an unusable dt, which the
            self.last_dt = dt  # follower answers with a fault command, is not the next one's period)
        return command


def check_command(command, key: str, call: str) -> None:
    """Refuse ``command`` unless it is a WheelCommands (``key``, ``call``: who returned it, for the error)."""
    if not isinstance(command, WheelCommands):
        raise InvalidParameter(key, f"{call} returning a WheelCommands", type(command).__name__)


__all__ = ["ControlLoop"]
