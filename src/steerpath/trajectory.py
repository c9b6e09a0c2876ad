"""The trajectory a run executed, for robot code to replay, and WPILib-style module states.

``trajectory.csv`` (written by ``steerpath run ... --trajectory``, :func:`write_trajectory`)
has a header and one row per control period, numbers written with ``repr``:

    t, x, y, theta, vx, vy, omega, speed_1, angle_1, ..., speed_n, angle_n

* ``t`` [s]: the time of the row; ``x, y`` [m], ``theta`` [rad]: the pose of the reference
  point Q then (world frame, theta unwrapped, as in log.csv);
* ``vx, vy`` [m/s], ``omega`` [rad/s]: the body twist that carries this row's pose to the
  next one's (the motion executed over the period, constant over it), in the body frame: a
  WPILib robot-relative ``ChassisSpeeds``; zero on the last row;
* ``speed_i`` [m/s], ``angle_i`` [rad]: wheel i's commanded module state over the period, a
  WPILib ``SwerveModuleState``: signed ground speed (< 0 driving backwards) and steering angle
  in the body frame wrapped to (-pi, pi] (``Rotation2d`` radians).

Frames REP-103 (x forward, y left, CCW), as WPILib's.
"""

from __future__ import annotations

import math
from pathlib import Path as FilePath
from typing import NamedTuple

import numpy as np

from .geometry import TWO_PI
from .record import write_text
from .sim import BASE_COLUMNS


class ModuleState(NamedTuple):
    """One wheel as WPILib's ``SwerveModuleState``: ``speed`` [m/s] (signed ground speed) and
    ``angle`` [rad] (body frame, wrapped to (-pi, pi])."""

    speed: float
    angle: float


def wrap_pi(angle):
    """``angle`` [rad] (a float or an array) wrapped to (-pi, pi]."""
    return angle - TWO_PI * np.ceil((np.asarray(angle) - math.pi) / TWO_PI)


def module_states(command) -> tuple[ModuleState, ...]:
    """The module states of a ``command`` (a :class:`~steerpath.follower.WheelCommands`,
    or any object with per-wheel ``angles`` [rad] and ``speeds`` [m/s]): what a WPILib
    swerve drive sends to its modules for the coming period."""
    return tuple(ModuleState(float(v), float(wrap_pi(a))) for a, v in zip(command.angles, command.speeds))


def trajectory_columns(n_wheels: int) -> list[str]:
    """The header of trajectory.csv for ``n_wheels`` wheels."""
    cols = ["t", "x", "y", "theta", "vx", "vy", "omega"]
    for i in range(n_wheels):
        cols += [f"speed_{i + 1}", f"angle_{i + 1}"]
    return cols


def body_twists(t: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Per row, the constant body twist (vx, vy, omega) that moves ``pose[k]`` (x, y, theta)
    to ``pose[k + 1]`` over ``t[k + 1] - t[k]`` (the inverse of
    :meth:`~steerpath.geometry.Pose2d.exp`); zeros on the last row."""
    out = np.zeros((len(t), 3))
    if len(t) < 2:
        return out
    dt = np.diff(t)
    d_theta = np.diff(pose[:, 2])
    c0, s0 = np.cos(pose[:-1, 2]), np.sin(pose[:-1, 2])
    dx, dy = np.diff(pose[:, 0]), np.diff(pose[:, 1])
    bx, by = c0 * dx + s0 * dy, -s0 * dx + c0 * dy  # the displacement in the start's body frame
    small = np.abs(d_theta) < 1e-9
    safe = np.where(small, 1.0, d_theta)
    a = np.where(small, 1.0 - d_theta**2 / 6.0, np.sin(safe) / safe)        # sin(d) / d
    b = np.where(small, 0.5 * d_theta, (1.0 - np.cos(safe)) / safe)          # (1 - cos d) / d
    det = a * a + b * b
    out[:-1, 0] = (a * bx + b * by) / det / dt
    out[:-1, 1] = (-b * bx + a * by) / det / dt
    out[:-1, 2] = d_theta / dt
    return out


def trajectory_rows(data: np.ndarray, n_wheels: int) -> np.ndarray:
    """The trajectory.csv rows of the log rows ``data`` (columns as
    :func:`steerpath.sim.log_columns` for ``n_wheels``), every period of the run."""
    base = len(BASE_COLUMNS)
    phi = data[:, base:base + n_wheels]
    speed = data[:, base + n_wheels:base + 2 * n_wheels]
    wheels = np.empty((len(data), 2 * n_wheels))
    wheels[:, 0::2] = speed
    wheels[:, 1::2] = wrap_pi(phi)
    return np.hstack([data[:, 0:4], body_twists(data[:, 0], data[:, 1:4]), wheels])


def write_trajectory(result, path, log=None) -> FilePath:
    """Write the trajectory of ``result`` (a :class:`~steerpath.sim.SimulationResult`) to
    ``path`` (atomically). A result that kept only every ``stride``-th row in memory takes
    every row from its ``log`` file (log.csv, required then). Returns the path written."""
    data = result.data
    if result.stride != 1:
        if log is None:
            raise ValueError("log: the result holds every "
                             f"{result.stride}th row only; the trajectory needs the log.csv with every row")
        data = np.loadtxt(log, delimiter=",", skiprows=1, ndmin=2)
    rows = trajectory_rows(data, result.robot.n_wheels)
    lines = [",".join(trajectory_columns(result.robot.n_wheels))]
    lines += [",".join(map(repr, row)) for row in rows.tolist()]
    return write_text("\n".join(lines) + "\n", FilePath(path))


__all__ = ["ModuleState", "body_twists", "module_states", "trajectory_columns", "trajectory_rows", "wrap_pi",
           "write_trajectory"]
