"""An optional filter of the measured pose, against pose noise.

The follower's gains are per metre, so pose noise of a few millimetres moves the desired
wheel directions by its full size every period: the steering set-points chase the noise at
their rate bound (docs/controller.md, "Pose noise"). :class:`PoseFilter` is a complementary
(alpha) filter: each period it predicts the pose from the last estimate and the last
command's body twist (the motion the robot was told to make, i.e. odometry), then moves the
prediction by a fixed fraction of its difference from the measurement. With an exact
prediction and white measurement noise of standard deviation sigma, the estimate's error has
standard deviation sigma sqrt(g / (2 - g)) for a gain g, at the price of a lag of about
(1 - g) / g periods in following whatever the prediction misses (slip, actuator lag).
"""

from __future__ import annotations

import math

from .commands import WheelCommands
from .errors import InvalidParameter, check_number
from .geometry import Pose2d, wrap_angle


class PoseFilter:
    """Complementary filter of measured poses (world frame, REP-103).

    position_gain, heading_gain: the fraction g in (0, 1] of the measurement's difference
        from the prediction taken each period, for x, y and for theta (1: no filtering).
    Use :meth:`update` once per period before the follower's update; :meth:`reset` after a
    jump of the true pose (relocalisation).
    """

    def __init__(self, position_gain: float = 0.02, heading_gain: float = 0.02):
        self.position_gain = check_number(position_gain, "position_gain", "in (0, 1]")
        self.heading_gain = check_number(heading_gain, "heading_gain", "in (0, 1]")
        self.reset()

    def reset(self) -> None:
        """Forget the estimate: the next measurement is taken as it is."""
        self.estimate: Pose2d | None = None

    def update(self, measured: Pose2d, command: WheelCommands | None, dt: float) -> Pose2d:
        """The filtered pose for this period, from the ``measured`` pose, the ``command`` in
        force over the last period (None: none, the robot at rest) and its length ``dt``
        [s]. A non-finite measurement (a dropout) is returned as it is, the estimate kept."""
        if not isinstance(measured, Pose2d):
            raise InvalidParameter("measured", "a Pose2d (x, y, theta)", measured)
        if not measured.is_finite():
            return measured
        last = self.estimate
        if last is None:
            self.estimate = measured
            return measured
        if not (math.isfinite(dt) and dt > 0.0):
            raise InvalidParameter("dt", "a finite number > 0", dt)
        predicted = last if command is None else last.exp(command.body_twist(last.theta), dt)
        g, h = self.position_gain, self.heading_gain
        self.estimate = Pose2d(predicted.x + g * (measured.x - predicted.x),
                               predicted.y + g * (measured.y - predicted.y),
                               predicted.theta + h * wrap_angle(measured.theta - predicted.theta))
        return self.estimate


__all__ = ["PoseFilter"]
