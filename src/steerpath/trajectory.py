"""The trajectory a run executed, for robot code to replay, and WPILib-style module states.

``trajectory.csv`` (written by ``steerpath run ... --trajectory``, :func:`write_trajectory`)
has a header and one row per control period, numbers written with ``repr``:

    t, x, y, theta, vx, vy, omega, speed_1, angle_1, ..., speed_n, angle_n

* ``t`` [s]: the time of the row; ``x, y`` [m], ``theta`` [rad]: the pose of the reference
  point Q then (world frame, theta unwrapped, as in log.csv);
* ``vx, vy`` [m/s], ``omega`` [rad/s]: the body twist commanded for the period from t (the
  controller's v along its velocity direction, and its yaw rate), in the body frame: a WPILib
  robot-relative ``ChassisSpeeds``; zero on the last row (stopped);
* ``speed_i`` [m/s], ``angle_i`` [rad]: wheel i's commanded module state for the period, a
  WPILib ``SwerveModuleState``: signed ground speed (< 0 driving backwards) and steering angle
  in the body frame wrapped to (-pi, pi] (``Rotation2d`` radians). The angles are the
  steering set-points, which follow the desired ones at the steering bound, so where a wheel
  is still turning the states are the rigid motion of the twist only up to that lag.

Frames REP-103 (x forward, y left, CCW), as WPILib's.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path as FilePath
from typing import Callable, Iterator, NamedTuple

import numpy as np

from .geometry import TWO_PI
from .record import atomic_open, format_rows
from .sim import BASE_COLUMNS, TRAILING_COLUMNS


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


def chassis_speeds(data: np.ndarray, path) -> np.ndarray:
    """Per log row of ``data`` (columns as :func:`steerpath.sim.log_columns`), the commanded
    body twist (vx, vy [m/s], omega [rad/s]): v along the velocity direction psi_v = psi_t(s)
    - psi_e of the ``path`` at the row's target s, in the body frame at the row's theta, and
    the commanded yaw rate (zero where the command is v = 0, e.g. without a valid pose)."""
    col = {name: k for k, name in enumerate(BASE_COLUMNS)}
    v, omega = data[:, col["v"]], data[:, col["omega"]]
    psi_t = np.array([path.frame(float(s)).tangent_angle for s in data[:, col["s"]]])
    psi_e = np.nan_to_num(data[:, col["psi_e"]])
    alpha = psi_t - psi_e - data[:, col["theta"]]
    moving = v != 0.0
    return np.stack([np.where(moving, v * np.cos(alpha), 0.0), np.where(moving, v * np.sin(alpha), 0.0),
                     omega], axis=1)


def trajectory_rows(data: np.ndarray, n_wheels: int, path) -> np.ndarray:
    """The trajectory.csv rows of the log rows ``data`` (columns as
    :func:`steerpath.sim.log_columns` for ``n_wheels``) of a run on ``path``."""
    base = len(BASE_COLUMNS)
    phi = data[:, base:base + n_wheels]
    speed = data[:, base + n_wheels:base + 2 * n_wheels]
    wheels = np.empty((len(data), 2 * n_wheels))
    wheels[:, 0::2] = speed
    wheels[:, 1::2] = wrap_pi(phi)
    return np.hstack([data[:, 0:4], chassis_speeds(data, path), wheels])


#: log rows converted and written at once (the memory of write_trajectory stays flat)
BLOCK = 4096


class _Stopped(Exception):
    """write_trajectory's ``should_stop()`` said stop."""


def write_trajectory(result, path, log=None, should_stop: Callable[[], bool] | None = None) -> FilePath | None:
    """Write the trajectory of ``result`` (a :class:`~steerpath.sim.SimulationResult`) to
    ``path`` (atomically), BLOCK rows at a time. A result that kept only every ``stride``-th
    row in memory takes every row from its ``log`` file (log.csv, required then), streamed,
    so the memory stays flat however long the run. ``should_stop()``, asked before each
    block, abandons the file (nothing is left under ``path``). Returns the path written, or
    None when stopped."""
    n = result.robot.n_wheels
    if result.stride != 1:
        if log is None:
            raise ValueError("log: the result holds every "
                             f"{result.stride}th row only; the trajectory needs the log.csv with every row")
        blocks = log_blocks(log, len(BASE_COLUMNS) + 3 * n)
    else:
        blocks = (result.data[k:k + BLOCK] for k in range(0, len(result.data), BLOCK))
    try:
        with atomic_open(path) as fh:
            fh.write(",".join(trajectory_columns(n)) + "\n")
            for block in blocks:
                if should_stop is not None and should_stop():
                    raise _Stopped
                fh.write(format_rows(trajectory_rows(block, n, result.path)))
    except _Stopped:
        return None
    return FilePath(path)


def log_rows(log, width: int) -> Iterator[tuple[np.ndarray, list[str], np.ndarray]]:
    """The rows of the log.csv file ``log`` (header skipped) in blocks of up to BLOCK rows:
    the first ``width`` columns as floats, the rows' modes, and their desired poses
    (x_d, y_d, theta_d) as floats, read as they are needed."""
    with open(log, encoding="ascii") as fh:
        fh.readline()
        while True:
            lines = list(itertools.islice(fh, BLOCK))
            if not lines:
                return
            cells = [line.rstrip("\n").split(",") for line in lines]
            if any(len(c) != width + len(TRAILING_COLUMNS) for c in cells):
                raise ValueError(f"log: expected rows of {width + len(TRAILING_COLUMNS)} values "
                                 "(log.csv with mode and desired pose)")
            yield (np.array([c[:width] for c in cells], dtype=float), [c[width] for c in cells],
                   np.array([c[width + 1:] for c in cells], dtype=float))


def log_blocks(log, width: int) -> Iterator[np.ndarray]:
    """The numeric columns of :func:`log_rows`: blocks of up to BLOCK rows and ``width``
    columns of the log.csv file ``log``, read as they are needed."""
    return (block for block, _, _ in log_rows(log, width))


__all__ = ["BLOCK", "ModuleState", "chassis_speeds", "log_blocks", "module_states", "trajectory_columns",
           "trajectory_rows", "wrap_pi", "write_trajectory"]
