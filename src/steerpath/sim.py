"""Fixed-period closed-loop simulation: follower -> kinematic plant -> next pose."""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .follower import Gains, Mode, PathFollower
from .geometry import Pose2d, wrap_angle
from .heading import HeadingProfile
from .paths import Path
from .plant import KinematicPlant, PlantState
from .robot import Robot

#: grid spacing [m] of the lower bound T* reported with every run
LOWER_BOUND_DS = 1e-3

#: log.csv columns before the per-wheel ones
BASE_COLUMNS = ("t", "x", "y", "theta", "s", "v", "omega", "xe", "ye", "theta_e", "psi_e")


def log_columns(n_wheels: int) -> list[str]:
    """The log.csv header for ``n_wheels`` wheels (INTERFACE.md)."""
    cols = list(BASE_COLUMNS)
    for name in ("phi", "speed", "steer_rate"):
        cols += [f"{name}_{i + 1}" for i in range(n_wheels)]
    return cols


@dataclass
class SimulationResult:
    """A finished run. ``data`` has one row per control period, columns as :func:`log_columns`;
    the row at time t holds the pose at t and the commands in force from t to t + dt. The
    last row is the final pose with the stopped command. ``modes`` is each row's
    :class:`~steerpath.follower.Mode`."""

    robot: Robot
    path: Path
    heading: HeadingProfile
    dt: float
    data: np.ndarray
    modes: list[str]
    reached_end: bool
    name: str = "scenario"
    wall_time: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def columns(self) -> list[str]:
        return log_columns(self.robot.n_wheels)

    def column(self, name: str) -> np.ndarray:
        """One log column by name (e.g. ``"v"``, ``"phi_2"``)."""
        return self.data[:, self.columns.index(name)]

    def wheel_columns(self, name: str) -> np.ndarray:
        """The per-wheel columns ``phi``, ``speed`` or ``steer_rate``, shape (rows, n)."""
        n = self.robot.n_wheels
        start = len(BASE_COLUMNS) + ("phi", "speed", "steer_rate").index(name) * n
        return self.data[:, start:start + n]

    @functools.cached_property
    def lower_bound(self):
        """The zero-error minimum time T* for this path (:mod:`steerpath.lower_bound`,
        grid spacing LOWER_BOUND_DS)."""
        from .lower_bound import lower_bound

        return lower_bound(self.robot, self.path, self.heading, LOWER_BOUND_DS)

    @property
    def traversal_time(self) -> float:
        return float(self.data[-1, 0])

    @property
    def steps(self) -> int:
        """Control periods run (rows less the final one)."""
        return len(self.data) - 1

    def summary(self) -> dict:
        """The summary.json content (INTERFACE.md), plus pose-measured bound ratios."""
        from .analysis import measured_bound_ratios

        r = self.robot
        speeds = np.abs(self.wheel_columns("speed"))
        rates = np.abs(self.wheel_columns("steer_rate"))
        x, y, theta = self.data[-1, 1:4]
        end = self.path.frame(self.path.length)
        theta_d = self.heading.evaluate(self.path.length, end).theta
        measured = measured_bound_ratios(self)
        out = {
            "name": self.name,
            "reached_end": bool(self.reached_end),
            "traversal_time": self.traversal_time,
            "steps": self.steps,
            "dt": self.dt,
            "path_length": float(self.path.length),
            "max_drive_ratio": float(speeds.max() / r.max_drive_speed),
            "max_steer_ratio": float(rates.max() / r.max_steer_rate),
            "measured_max_drive_ratio": measured["drive"],
            "measured_max_steer_ratio": measured["steer"],
            "final_position_error": float(math.hypot(x - end.x, y - end.y)),
            "final_heading_error": float(abs(wrap_angle(theta_d - theta))),
            "final_s": float(self.data[-1, 4]),
            "lower_bound_time": self.lower_bound.time,
            "lower_bound_ds": LOWER_BOUND_DS,
            "wheel_reversal": r.wheel_reversal,
            "reorientation_time": float(self.dt * sum(m == Mode.REORIENT for m in self.modes)),
            "spot_turn_time": float(self.dt * sum(m == Mode.SPOT_TURN for m in self.modes)),
            "wall_time": self.wall_time,
        }
        out.update(self.extra)
        return out

    def plot(self, out_dir) -> list:
        """Write the four figures into ``out_dir``; returns their paths."""
        from .plots import write_figures

        return write_figures(self, out_dir)


def simulate(robot: Robot, path: Path, heading: HeadingProfile, gains: Gains | None = None,
             start: Pose2d | None = None, dt: float = 0.01, t_max: float = 600.0,
             name: str = "scenario",
             progress: Callable[[float, float], None] | None = None,
             controller: PathFollower | None = None) -> SimulationResult:
    """Run the closed loop from ``start`` (default: on the path start with theta_d(0))
    until the virtual target reaches the path end or ``t_max`` [s] runs out.

    ``progress(s, length)`` is called about every 1000 steps. ``controller`` replaces the
    default ``PathFollower(robot, path, heading, gains)``: any object with
    ``update(pose, dt) -> WheelCommands``, ``finished`` and ``path_parameter``.
    """
    wall0 = time.perf_counter()
    follower = controller if controller is not None else PathFollower(robot, path, heading, gains)
    plant = KinematicPlant(robot)
    if start is None:
        f0 = path.frame(0.0)
        start = Pose2d(f0.x, f0.y, heading.evaluate(0.0, f0).theta)
    n = robot.n_wheels
    rows: list[list[float]] = []
    modes: list[str] = []
    state = None
    t = 0.0
    k = 0
    max_steps = int(math.floor(t_max / dt + 1e-9))
    pose = Pose2d(*start)
    while True:
        cmd = follower.update(pose, dt)
        if state is None:
            state = PlantState(pose, cmd.angles)  # wheels start aligned with the first command
        e = cmd.errors
        rows.append([t, pose.x, pose.y, pose.theta, cmd.path_parameter, cmd.base_speed, cmd.yaw_rate,
                     e.along_track_error, e.cross_track_error, e.heading_error, e.velocity_direction_error,
                     *cmd.angles, *cmd.speeds, *cmd.steer_rates])
        modes.append(cmd.mode)
        if cmd.mode == Mode.DONE or k >= max_steps:
            break
        state = plant.step(state, cmd, dt)
        pose = state.pose
        k += 1
        t = k * dt
        if progress is not None and k % 1000 == 0:
            progress(follower.path_parameter, path.length)
    data = np.array(rows, dtype=float).reshape(len(rows), len(BASE_COLUMNS) + 3 * n)
    return SimulationResult(robot, path, heading, dt, data, modes, follower.finished, name,
                            time.perf_counter() - wall0)
