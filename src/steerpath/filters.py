"""Optional filters of the measured pose (against pose noise, against latency) and of the
commands (steering timed to drives that ramp).

The follower's gains are per metre, so pose noise of a few millimetres moves the desired
wheel directions by its full size every period: the steering set-points chase the noise at
their rate bound (docs/controller.md, "Pose noise"). :class:`PoseFilter` is a complementary
(alpha) filter: each period it predicts the pose from the last estimate and the last
command's body twist (the motion the robot was told to make, i.e. odometry), then moves the
prediction by a fixed fraction of its difference from the measurement. With an exact
prediction and white measurement noise of standard deviation sigma, the estimate's error has
standard deviation sigma sqrt(g / (2 - g)) for a gain g, at the price of a lag of about
(1 - g) / g periods in following whatever the prediction misses (slip, actuator lag).

:class:`LatencyCompensation` takes the pose forward along the last command's body twist over
a fixed time: the follower then acts on where the robot will be once it has done what it was
told, for a pose measured late or drives that lag their commands.

:class:`SteeringDelay` delays the steering set-points of the commands by a fixed time, the
drive speeds left as they are: with drives that ramp over the period to each command (an
acceleration-limited motor, half a period behind) and steering servos that follow their
set-points at once, each wheel would point where its speed is to be half a period later and
push sideways; delayed by the drives' lag, each wheel's direction and speed are those of the
same instant again (then, with :class:`LatencyCompensation` over the same lag, the robot is
the follower's model delayed as a whole).
"""

from __future__ import annotations

import bisect
import math
import numbers
from collections.abc import Sequence

from .commands import Mode, WheelCommands
from .errors import InvalidParameter, check_filter, check_number
from .geometry import Pose2d, Twist2d, wrap_angle
from .kinematics import ForwardKinematics
from .ranges import LATENCY, STEERING_DELAY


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


class LatencyCompensation:
    """The measured pose taken forward by ``latency`` [s] along the last command's body twist
    (world frame, REP-103): p exp(latency twist), the twist held constant (a pose
    prediction, as dead-time compensation does).

    The follower models its command as done from the moment it is given: over a period the
    robot moves by the command's twist times dt. A robot that does the same later by a time
    tau is tau v behind that model, and at a stop it runs on by tau v where the follower had
    it at rest (an overshoot the arrival then drives back). Predicting the pose forward by tau
    puts it where the model has it again, exactly for a constant command. What lags so:
    - a pose measured tau late (localisation, the bus);
    - drives that ramp their speed linearly over the period to the command, as an
      acceleration-limited motor does: half a period (for the first-order-hold ramp the model
      counts as a step at the period's start);
    - a first-order speed loop: its time constant.
    The lags add up; :meth:`steerpath.physics.MujocoPlant.lag` gives the physics plant's.

    ``inner``: a pose filter applied first (e.g. :class:`PoseFilter`, wheel odometry), None:
    the measurement as it is. The twist is the command's base speed, direction and yaw rate
    (:meth:`~steerpath.commands.WheelCommands.body_twist`); given the ``robot`` (its wheel
    layout), a command whose base speed and yaw rate read 0 while its wheels still roll (a
    controller that reports no twist for a braking stop; the follower's holds report the
    twist of their wheels) is taken at the twist its wheels make (the least-squares fit to
    their velocities at the angles the period ends at,
    :class:`~steerpath.kinematics.ForwardKinematics`). Same use as :class:`PoseFilter`:
    :meth:`update` once per period, before the follower's update;
    :func:`steerpath.sim.simulate`'s ``pose_filter``.
    """

    def __init__(self, latency: float, inner=None, robot=None):
        LATENCY.check(latency, "latency")  # (a longer one is not a lag a period can make up)
        self.latency = check_number(latency, "latency", ">= 0")
        if inner is not None:
            check_filter(inner, "inner", "a pose filter object: update(measured, command, dt) -> Pose2d")
        self.inner = inner
        self._fk = None if robot is None else ForwardKinematics(robot.wheels)

    def update(self, measured: Pose2d, command: WheelCommands | None, dt: float) -> Pose2d:
        """The pose ``latency`` seconds after ``measured`` (first passed through ``inner``
        with the period ``dt`` [s] since the last) under ``command``, the last one given
        (None: none yet, the pose as it is). A non-finite pose (a dropout) is returned as it
        is."""
        pose = measured if self.inner is None else self.inner.update(measured, command, dt)
        if not isinstance(pose, Pose2d):
            raise InvalidParameter("measured", "a Pose2d (x, y, theta)", pose)
        if command is None or self.latency == 0.0 or not pose.is_finite():
            return pose
        if not isinstance(command, WheelCommands):
            raise InvalidParameter("command", "the last WheelCommands (or None)", type(command).__name__)
        return pose.exp(self._twist(command, pose.theta, dt), self.latency)

    def _twist(self, command: WheelCommands, theta: float, dt: float) -> Twist2d:
        """The body twist ``command`` asks for at heading ``theta`` (see the class)."""
        if self._fk is None or command.base_speed != 0.0 or command.yaw_rate != 0.0 or not any(command.speeds):
            return command.body_twist(theta)
        n = len(self._fk.rows[0]) // 2
        if len(command.speeds) != n:
            raise InvalidParameter("command", f"{n} wheel speeds (the robot's wheels)", len(command.speeds))
        return self._fk.twist(command.wheels_at(dt if math.isfinite(dt) and dt > 0.0 else 0.0))

    def reset(self) -> None:
        """Reset ``inner`` (the compensation itself keeps nothing)."""
        if self.inner is not None and callable(getattr(self.inner, "reset", None)):
            self.inner.reset()

    def summary(self) -> dict:
        """summary.json: ``latency`` [s], and ``inner``'s figures if it has any."""
        out = {"latency": self.latency}
        if self.inner is not None and callable(getattr(self.inner, "summary", None)):
            out.update(self.inner.summary())
        return out


class SteeringDelay:
    """Commands whose steering set-points are the planned ones ``delay`` [s] later.

    Each command's steering trajectory (from ``angles`` at the period's start at the constant
    ``steer_rates``) is the planned trajectory shifted by ``delay``: over the period
    [t, t + dt] the set-point goes from where the plan was at t - delay to where it is at
    t + dt - delay, at the constant rate that takes (the plan before the first command: at
    rest on its angles). A jump of the planned set-points between two commands (a wheel
    flipped, a manoeuvre's start) is passed on at once, not delayed. Speeds, base speed and
    the rest are the command's own. The commands so stay continuous, and their rates are
    means of the plan's over a period (with equal periods no delay changes a rate faster
    than the plan does). A command that stops the robot at once (mode STOPPED or FAULT: an
    e-stop, an unusable pose) is passed on as it is, every steering rate 0, and the plan so
    far is forgotten (the next command starts at rest on its own angles). A non-finite
    steering rate counts as 0 in the plan.

    :meth:`update` once per period, on the follower's command, with the period ``dt`` [s] it
    is in force for; :func:`steerpath.sim.simulate`'s ``command_filter``;
    :meth:`steerpath.physics.MujocoPlant.steering_delay` gives the physics plant's. Each
    update costs O(log n) in the n periods of the last ``delay``.
    """

    #: periods past the delay kept before they are dropped in one go
    PRUNE = 64

    def __init__(self, delay: float):
        STEERING_DELAY.check(delay, "delay")
        self.delay = check_number(delay, "delay", ">= 0")
        self.reset()

    def reset(self) -> None:
        """Forget the plan so far: the next command starts at rest on its own angles."""
        self._starts: list[float] = []  # each planned period's start [s] (0: the first's)
        self._turned: list[list[float]] = []  # how far each set-point had turned by then [rad]
        self._rates: list[tuple[float, ...]] = []  # the planned rates over it [rad/s]
        self._now = 0.0  # the end of the last period [s]

    def update(self, command: WheelCommands, dt: float) -> WheelCommands:
        """``command`` (in force for the next ``dt`` [s]) with its steering set-points
        delayed (see the class)."""
        if not isinstance(command, WheelCommands):
            raise InvalidParameter("command", "a WheelCommands", type(command).__name__)
        dt = check_number(dt, "dt", "> 0")
        if self.delay == 0.0:
            return command
        if command.mode in (Mode.STOPPED, Mode.FAULT):
            self.reset()
            return command
        rates = command.steer_rates
        if self._rates and len(rates) != len(self._rates[-1]):
            raise InvalidParameter("command", f"{len(self._rates[-1])} wheels (as the last command)", len(rates))
        now = self._now
        self._turned.append(self._turned_at(now, len(rates)))
        self._starts.append(now)
        self._rates.append(tuple(r if math.isfinite(r) else 0.0 for r in rates))
        start = self._turned_at(now - self.delay, len(rates))
        behind = [a - b for a, b in zip(self._turned[-1], start)]  # the plan's steering over [t - delay, t]
        end = self._turned_at(now + dt - self.delay, len(rates))
        self._now = now + dt
        self._forget()
        return command._replace(angles=tuple(a - b for a, b in zip(command.angles, behind)),
                                steer_rates=tuple((e - b) / dt for e, b in zip(end, start)))

    def undelayed(self, wheels: Sequence) -> tuple:
        """The measured ``wheels`` (per wheel a steering angle [rad], or (angle, speed)) of a
        robot that follows the delayed commands, taken forward to the plan: each angle plus
        how far its planned set-point turned over the last ``delay`` (what a follower given
        measured wheels continues from)."""
        if isinstance(wheels, (str, bytes)) or not hasattr(wheels, "__len__") or not all(map(_wheel_like, wheels)):
            raise InvalidParameter("wheels", "per wheel a steering angle [rad] or (angle, speed)", wheels)
        n = len(wheels)
        if self._rates and n != len(self._rates[-1]):
            raise InvalidParameter("wheels", f"{len(self._rates[-1])} wheels (as the commands)", n)
        now = self._turned_at(self._now, n)
        ahead = [a - b for a, b in zip(now, self._turned_at(self._now - self.delay, n))]
        out = []
        for w, a in zip(wheels, ahead):
            if isinstance(w, numbers.Real):
                out.append(w + a)
            elif hasattr(w, "_fields"):  # (a WheelState stays one)
                out.append(type(w)(w[0] + a, *w[1:]))
            else:
                out.append((w[0] + a, *tuple(w)[1:]))
        return tuple(out)

    def _turned_at(self, t: float, n: int) -> list[float]:
        """How far [rad] each of the ``n`` planned set-points had turned by time ``t`` [s]
        (at its rates only; 0 before the first command)."""
        k = bisect.bisect_right(self._starts, t) - 1
        if k < 0:
            return [0.0] * n
        tau = t - self._starts[k]
        return [b + r * tau for b, r in zip(self._turned[k], self._rates[k])]

    def _forget(self) -> None:
        """Drop the periods that end before the next update can look back to, PRUNE at a
        time, their turns taken off the rest (so the sums stay small)."""
        k = bisect.bisect_right(self._starts, self._now - self.delay) - 1
        if k > self.PRUNE:
            base, t0 = self._turned[k], self._starts[k]
            del self._starts[:k], self._turned[:k], self._rates[:k]
            self._turned = [[a - b for a, b in zip(row, base)] for row in self._turned]
            self._starts = [t - t0 for t in self._starts]
            self._now -= t0

    def summary(self) -> dict:
        """summary.json: ``steering_delay`` [s]."""
        return {"steering_delay": self.delay}


def _wheel_like(w) -> bool:
    """Whether ``w`` is one wheel's measured state: an angle, or a sequence (angle, ...)."""
    if isinstance(w, numbers.Real):
        return True
    return (not isinstance(w, (str, bytes)) and hasattr(w, "__len__") and len(w) >= 1
            and isinstance(w[0], numbers.Real))


__all__ = ["LatencyCompensation", "PoseFilter", "SteeringDelay"]
