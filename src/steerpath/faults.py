"""Faults a simulated run can be subjected to: what localisation and actuators do to a
controller on a real robot. All default to off.

- ``position_noise`` [m], ``heading_noise`` [rad]: standard deviations of Gaussian noise
  added to the pose the controller measures (the plant itself is not disturbed).
- ``actuator_lag`` [s]: first-order time constant of every actuator. Each drive speed and
  steering angle follows its command through exp(-dt / tau), and the steering actuator is
  still rate-limited at max_steer_rate.
- ``dt_min``, ``dt_max`` [s]: control-period jitter; each period is drawn uniformly from
  [dt_min, dt_max] (both given, or neither).
- ``pose_jumps``: ``(t, dx, dy, dtheta)`` [s, m, m, rad] each; at the first period at or
  after t the robot is displaced by (dx, dy) in the world frame and turned by dtheta (a
  relocalisation or kidnap: the controller sees the jump and must re-converge).
- ``invalid_poses``: ``(t_start, t_end)`` [s] each; the measured pose is NaN during
  [t_start, t_end) (a localisation drop-out).
- ``seed``: seed of the noise and jitter generator, for repeatable runs.
"""

from __future__ import annotations

import bisect
import math
import random
from dataclasses import dataclass
from typing import NamedTuple

from .errors import InvalidParameter, check_array, check_integer, check_number, check_numbers
from .geometry import Pose2d


_JUMP = "[t, dx, dy, dtheta] (four finite numbers)"
_SPAN = "[t_start, t_end] (two finite numbers)"


class PoseJump(NamedTuple):
    """At time ``t`` [s] the robot is displaced by (dx, dy) [m] and turned by dtheta [rad]."""

    t: float
    dx: float
    dy: float
    dtheta: float


@dataclass(frozen=True)
class Faults:
    """Faults injected into a simulated run (see the module docstring); all default to off.

    position_noise: standard deviation [m] of the Gaussian noise on the measured x and y.
    heading_noise: standard deviation [rad] of the noise on the measured heading.
    actuator_lag: first-order time constant tau [s] of every actuator (0: none).
    dt_min, dt_max: bounds [s] of the uniformly drawn control period (both or neither;
        None: the run's fixed dt).
    pose_jumps: :class:`PoseJump` ``(t, dx, dy, dtheta)`` [s, m, m, rad] displacements of
        the true pose in the world frame (a relocalisation or kidnap).
    invalid_poses: ``(t_start, t_end)`` [s] spans during which the measured pose is NaN.
    seed: integer seed of the noise and jitter generator (repeatable runs).
    """

    position_noise: float = 0.0
    heading_noise: float = 0.0
    actuator_lag: float = 0.0
    dt_min: float | None = None
    dt_max: float | None = None
    pose_jumps: tuple[PoseJump, ...] = ()
    invalid_poses: tuple[tuple[float, float], ...] = ()
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_noise", "heading_noise", "actuator_lag"):
            object.__setattr__(self, name, check_number(getattr(self, name), name, ">= 0"))
        if (self.dt_min is None) != (self.dt_max is None):
            raise InvalidParameter("dt_min" if self.dt_min is None else "dt_max",
                                   "dt_min and dt_max given together", "only one of them")
        if self.dt_min is not None:
            lo, hi = check_number(self.dt_min, "dt_min", "> 0"), check_number(self.dt_max, "dt_max", "> 0")
            if hi < lo:
                raise InvalidParameter("dt_max", f"a number >= dt_min = {lo}", hi)
            object.__setattr__(self, "dt_min", lo)
            object.__setattr__(self, "dt_max", hi)
        jumps = []
        for i, j in enumerate(check_array(self.pose_jumps, "pose_jumps", f"an array of {_JUMP}")):
            t, dx, dy, dth = check_numbers(j, f"pose_jumps[{i}]", 4, _JUMP)
            if t < 0.0:
                raise InvalidParameter(f"pose_jumps[{i}]", "a time t >= 0", t)
            jumps.append(PoseJump(t, dx, dy, dth))
        object.__setattr__(self, "pose_jumps", tuple(sorted(jumps)))
        spans = []
        for i, span in enumerate(check_array(self.invalid_poses, "invalid_poses", f"an array of {_SPAN}")):
            a, b = check_numbers(span, f"invalid_poses[{i}]", 2, _SPAN)
            if not 0.0 <= a <= b:
                raise InvalidParameter(f"invalid_poses[{i}]", "0 <= t_start <= t_end", [a, b])
            spans.append((a, b))
        object.__setattr__(self, "invalid_poses", tuple(spans))
        object.__setattr__(self, "seed", check_integer(self.seed, "seed"))


class FaultInjector:
    """Applies :class:`Faults` during one run: measured poses, periods, displacements.

    faults: what to inject.  dt: the nominal control period [s], used when there is no jitter.
    """

    def __init__(self, faults: Faults, dt: float):
        self.faults = faults
        self.dt = dt
        self._rng = random.Random(faults.seed)
        self._next_jump = 0
        self._dropouts = _union(faults.invalid_poses)
        self._dropout_starts = [a for a, _ in self._dropouts]

    def period(self) -> float:
        """The next control period [s]: dt, or drawn uniformly from [dt_min, dt_max]."""
        f = self.faults
        return self.dt if f.dt_min is None else self._rng.uniform(f.dt_min, f.dt_max)

    def displace(self, pose: Pose2d, t: float) -> Pose2d:
        """The true pose after any jump due at time ``t``."""
        jumps = self.faults.pose_jumps
        while self._next_jump < len(jumps) and jumps[self._next_jump].t <= t + 1e-12:
            j = jumps[self._next_jump]
            pose = Pose2d(pose.x + j.dx, pose.y + j.dy, pose.theta + j.dtheta)
            self._next_jump += 1
        return pose

    def measure(self, pose: Pose2d, t: float) -> Pose2d:
        """The pose the controller sees at time ``t``."""
        f = self.faults
        k = bisect.bisect_right(self._dropout_starts, t) - 1  # the last span starting at or before t
        if k >= 0 and t < self._dropouts[k][1]:
            return Pose2d(math.nan, math.nan, math.nan)
        if f.position_noise == 0.0 and f.heading_noise == 0.0:
            return pose
        g = self._rng.gauss
        return Pose2d(pose.x + g(0.0, f.position_noise), pose.y + g(0.0, f.position_noise),
                      pose.theta + g(0.0, f.heading_noise))


def _union(spans) -> list[tuple[float, float]]:
    """The half-open spans [a, b) merged into disjoint ones, in time order (empty ones
    dropped): a time lies in one of ``spans`` exactly when it lies in one of these."""
    merged: list[list[float]] = []
    for a, b in sorted(s for s in spans if s[0] < s[1]):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return [(a, b) for a, b in merged]
