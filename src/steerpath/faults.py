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

import math
import random
from dataclasses import dataclass
from typing import NamedTuple

from .errors import InvalidParameter
from .geometry import Pose2d


class PoseJump(NamedTuple):
    """At time ``t`` [s] the robot is displaced by (dx, dy) [m] and turned by dtheta [rad]."""

    t: float
    dx: float
    dy: float
    dtheta: float


def _check(name: str, value, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidParameter(name, "a finite number", value)
    if value < 0 or (positive and value == 0):
        raise InvalidParameter(name, "a number > 0" if positive else "a number >= 0", value)
    return float(value)


@dataclass(frozen=True)
class Faults:
    """Faults injected into a simulated run (see the module docstring)."""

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
            object.__setattr__(self, name, _check(name, getattr(self, name)))
        if (self.dt_min is None) != (self.dt_max is None):
            raise InvalidParameter("dt_min" if self.dt_min is None else "dt_max",
                                   "dt_min and dt_max given together", "only one of them")
        if self.dt_min is not None:
            lo, hi = _check("dt_min", self.dt_min, True), _check("dt_max", self.dt_max, True)
            if hi < lo:
                raise InvalidParameter("dt_max", f"a number >= dt_min = {lo}", hi)
            object.__setattr__(self, "dt_min", lo)
            object.__setattr__(self, "dt_max", hi)
        jumps = []
        for i, j in enumerate(self.pose_jumps):
            try:
                vals = [_check(f"pose_jumps[{i}]", v) if k == 0 else _signed(f"pose_jumps[{i}]", v)
                        for k, v in enumerate(j)]
            except TypeError:
                raise InvalidParameter(f"pose_jumps[{i}]", "[t, dx, dy, dtheta]", j) from None
            if len(vals) != 4:
                raise InvalidParameter(f"pose_jumps[{i}]", "[t, dx, dy, dtheta]", list(j))
            jumps.append(PoseJump(*vals))
        object.__setattr__(self, "pose_jumps", tuple(sorted(jumps)))
        spans = []
        for i, span in enumerate(self.invalid_poses):
            try:
                a, b = (_check(f"invalid_poses[{i}]", v) for v in span)
            except (TypeError, ValueError):
                raise InvalidParameter(f"invalid_poses[{i}]", "[t_start, t_end] with 0 <= t_start <= t_end",
                                       span) from None
            if b < a:
                raise InvalidParameter(f"invalid_poses[{i}]", "t_end >= t_start", list(span))
            spans.append((a, b))
        object.__setattr__(self, "invalid_poses", tuple(spans))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise InvalidParameter("seed", "an integer", self.seed)


def _signed(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidParameter(name, "finite numbers", value)
    return float(value)


class FaultInjector:
    """Applies :class:`Faults` during one run: measured poses, periods, displacements."""

    def __init__(self, faults: Faults, dt: float):
        self.faults = faults
        self.dt = dt
        self._rng = random.Random(faults.seed)
        self._next_jump = 0

    def period(self) -> float:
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
        for a, b in f.invalid_poses:
            if a <= t < b:
                return Pose2d(math.nan, math.nan, math.nan)
        if f.position_noise == 0.0 and f.heading_noise == 0.0:
            return pose
        g = self._rng.gauss
        return Pose2d(pose.x + g(0.0, f.position_noise), pose.y + g(0.0, f.position_noise),
                      pose.theta + g(0.0, f.heading_noise))
