"""Closed-loop simulation: follower -> kinematic plant -> next pose, recorded row by row."""

from __future__ import annotations

import functools
import math
import struct
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .faults import FaultInjector, Faults
from .commands import HEADING_TOLERANCE, POSITION_TOLERANCE, Gains, Mode, WheelCommands
from . import ranges
from .errors import InvalidParameter, check_filter, check_number
from .follower import PathFollower
from .geometry import Pose2d, wrap_angle
from .heading import HeadingProfile
from .loop import ControlLoop, check_command
from .paths import EndTurn, Path, path_end_turn
from .plant import KinematicPlant, Plant, PlantState
from .robot import OPTIONAL_LIMITS, Robot

#: grid spacing [m] of the lower bound T* reported with every run (on paths up to 200 m)
LOWER_BOUND_DS = 1e-3
#: most samples of that T*: on a longer path its grid is length / MAX_LOWER_BOUND_SAMPLES
MAX_LOWER_BOUND_SAMPLES = 200_000


def lower_bound_ds(length: float) -> float:
    """Grid spacing [m] of the T* reported with a run on a path of ``length`` [m]."""
    return max(LOWER_BOUND_DS, length / MAX_LOWER_BOUND_SAMPLES)

#: log.csv columns before the per-wheel ones
BASE_COLUMNS = ("t", "x", "y", "theta", "s", "v", "omega", "xe", "ye", "theta_e", "psi_e")


#: log.csv columns after the per-wheel ones: the row's Mode, and the desired pose at the
#: virtual target (:func:`desired_poses`)
TRAILING_COLUMNS = ("mode", "x_d", "y_d", "theta_d")


def log_columns(n_wheels: int) -> list[str]:
    """The numeric log columns for ``n_wheels`` wheels, as a result's ``data`` holds them:
    log.csv's header up to the per-wheel ones (:func:`log_header` is all of it)."""
    cols = list(BASE_COLUMNS)
    for name in ("phi", "speed", "steer_rate"):
        cols += [f"{name}_{i + 1}" for i in range(n_wheels)]
    return cols


def log_header(n_wheels: int) -> list[str]:
    """The log.csv header for ``n_wheels`` wheels (docs/cli.md): :func:`log_columns`, then
    TRAILING_COLUMNS."""
    return log_columns(n_wheels) + list(TRAILING_COLUMNS)


def desired_poses(path: Path, heading: HeadingProfile, s) -> np.ndarray:
    """The desired pose (x_d, y_d [m], theta_d [rad], world frame) at each path parameter
    of the 1-D array ``s`` [m]: the path point P(s) and the heading profile's theta_d(s)
    (unwrapped, as the profile gives it; at a junction the next segment's), shape (len(s), 3)."""
    s = np.asarray(s, dtype=float).reshape(-1)
    out = np.empty((len(s), 3))
    if not len(s):
        return out
    starts = np.array([path.segment_start(i) for i in range(len(path.segments))])
    index = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(starts) - 1)
    for i in np.unique(index).tolist():
        rows = np.flatnonzero(index == i)
        frames = path.segment_frames(i, s[rows])
        out[rows, :2] = frames[:, :2]
        out[rows, 2] = heading.evaluate_array(s[rows], frames)[:, 0]
    return out


def log_text(block: np.ndarray, modes, path: Path, heading: HeadingProfile) -> str:
    """log.csv lines of the numeric rows ``block`` (columns as :func:`log_columns`) with
    their ``modes``: each row's numbers, its mode and its desired pose (:func:`desired_poses`
    at its s on ``path`` with ``heading``), floats as ``repr`` (exact)."""
    from .record import format_rows

    if len(modes) != len(block):
        raise ValueError(f"modes: expected one per row ({len(block)}), found {len(modes)}")
    desired = format_rows(desired_poses(path, heading, block[:, 4])).splitlines()
    return format_rows(block, [f"{m},{d}" for m, d in zip(modes, desired)])


class Recorder:
    """Collects a run's log rows as they come, for ``robot`` (its wheel count and bounds
    set the columns and the bound ratios).

    Every row goes to ``sink(row)`` when one is given (e.g. a streaming CSV writer), and
    into the run statistics at full resolution: the largest commanded and pose-measured
    bound ratios, and the time spent re-orienting and spot-turning. ``block_sink``, when
    given, receives the same rows in blocks instead: a float array of up to :attr:`CHUNK`
    rows (columns as :func:`log_columns`), every row exactly once and in order, the last
    block at :meth:`close` (e.g. :meth:`steerpath.record.StreamingLog.write_block`). In
    memory it keeps every row, or, with ``max_rows``, about that many (halving the
    resolution whenever the store fills: every ``stride``-th row is kept), so a long run's
    memory stays flat while its log on disk is complete. The statistics include the largest
    change per second of every wheel's speed and steering-rate commands from row to row, the
    first row's from rest one period ``dt`` [s] before it (default: the first row's period),
    and the largest steering rate the angle set-points ask for
    (:func:`~steerpath.analysis.setpoint_steer_rates`). ``log_sink``, when given, receives
    the blocks with their rows' modes, ``log_sink(block, modes)`` (e.g. to write log.csv
    with :func:`log_text`).
    """

    CHUNK = 2048

    def __init__(self, robot: Robot, sink: Callable[[list[float]], None] | None = None,
                 max_rows: int | None = None,
                 block_sink: Callable[[np.ndarray], None] | None = None, dt: float | None = None,
                 log_sink: Callable[[np.ndarray, list[str]], None] | None = None):
        self.robot = robot
        self.sink = sink
        self.block_sink = block_sink
        self.log_sink = log_sink
        self.max_rows = max_rows
        self.modes: list[str] = []
        self.count = 0
        self.stride = 1
        self.last: list[float] | None = None
        self.dt = dt
        self.stats = {"max_speed": 0.0, "max_steer_rate": 0.0, "measured_drive": 0.0,
                      "measured_steer": 0.0, "reorientation_time": 0.0, "spot_turn_time": 0.0,
                      "drive_accel": 0.0, "steer_accel": 0.0, "steer_demand": 0.0}
        self._width = len(BASE_COLUMNS) + 3 * robot.n_wheels
        self._pack = struct.Struct(f"{self._width}d").pack  # a row as raw float64s
        self._pending: list[bytes] = []       # rows not yet flushed, packed
        self._pending_modes: list[str] = []
        self._kept: list[np.ndarray] = []     # blocks of the rows kept in memory
        self._kept_rows = 0
        self._tail = np.empty((0, self._width))
        self._open_step = False               # the last row's command step waits for the next row
        self._last_mode: str | None = None
        self._closed_at = -1                  # count when close() last appended the final row

    def add(self, row: list[float], mode: str) -> None:
        """Record one log ``row`` (values in :func:`log_columns` order) and the row's
        ``mode`` (a :class:`~steerpath.follower.Mode` string)."""
        if self.sink is not None:
            self.sink(row)
        last_mode = self._last_mode
        if last_mode == Mode.REORIENT:
            self.stats["reorientation_time"] += row[0] - self.last[0]
        elif last_mode == Mode.SPOT_TURN:
            self.stats["spot_turn_time"] += row[0] - self.last[0]
        self.last = row
        self._last_mode = mode
        self.count += 1
        try:
            self._pending.append(self._pack(*row))
        except struct.error:
            raise ValueError(f"row: expected {self._width} numbers (log_columns), found {row!r}") from None
        modes = self._pending_modes
        modes.append(mode)
        if len(modes) >= self.CHUNK:
            self._flush()

    @property
    def data(self) -> np.ndarray:
        """The rows kept in memory, shape (rows, columns)."""
        if not self._kept:
            return np.empty((0, self._width))
        if len(self._kept) > 1:
            self._kept = [np.concatenate(self._kept)]
        return self._kept[0]

    @property
    def rows(self) -> list[list[float]]:
        """The rows kept in memory, as lists (see :attr:`data`)."""
        return self.data.tolist()

    def _flush(self, final: bool = False) -> None:
        modes = self._pending_modes
        n_new = len(modes)
        if not n_new:
            if final and self._open_step:
                self._command_steps(np.empty((0, self._width)), True)
            return
        block = np.frombuffer(bytearray(b"".join(self._pending)), dtype=float).reshape(n_new, self._width)
        self._pending, self._pending_modes = [], []
        if self.block_sink is not None:
            self.block_sink(block)
        if self.log_sink is not None:
            self.log_sink(block, modes)

        from .analysis import peak_ratios, setpoint_steer_rates

        n = self.robot.n_wheels
        base = len(BASE_COLUMNS)
        st = self.stats
        st["max_speed"] = max(st["max_speed"], float(np.max(np.abs(block[:, base + n:base + 2 * n]))))
        st["max_steer_rate"] = max(st["max_steer_rate"], float(np.max(np.abs(block[:, base + 2 * n:]))))
        self._command_steps(block, final)
        both = np.concatenate([self._tail, block]) if len(self._tail) else block
        demand = setpoint_steer_rates(both[:, 0], both[:, base:base + n], both[:, base + 2 * n:],
                                      first=self.count - n_new - len(self._tail) == 0)
        if demand.size:
            st["steer_demand"] = max(st["steer_demand"], float(np.max(demand)))
        peaks = peak_ratios(self.robot, both)
        st["measured_drive"] = max(st["measured_drive"], peaks["drive"])
        st["measured_steer"] = max(st["measured_steer"], peaks["steer"])
        self._tail = both[-2:].copy()

        # keep the rows whose index is a multiple of the stride
        first = (-(self.count - n_new)) % self.stride
        kept = block if self.stride == 1 else block[first::self.stride].copy()
        self._kept.append(kept)
        self.modes += modes[first::self.stride]
        self._kept_rows += len(kept)
        while self.max_rows is not None and self._kept_rows > self.max_rows:
            data = self.data[::2].copy()
            self._kept, self.modes = [data], self.modes[::2]
            self._kept_rows = len(data)
            self.stride *= 2

    def _command_steps(self, block: np.ndarray, final: bool) -> None:
        """Fold the command steps of the rows ``block`` into the statistics: each row's change
        from the one before (the first row of the run from rest) over its own period, which
        ends at the next row (:func:`~steerpath.analysis.command_steps`). So the last row's
        step waits for the next block, the previous block's last is taken now; ``final``: the
        last row is the run's (its period: the one before it, or dt for a single row)."""
        from .analysis import command_steps

        tail = self._tail
        if self._open_step:  # the last row so far: its step now, from the row before it (or rest)
            rows, before = np.concatenate([tail[-1:], block]), (tail[-2] if len(tail) >= 2 else None)
        else:
            rows, before = block, (tail[-1] if len(tail) else None)
        if not len(rows):
            return
        last = None  # (several rows: the last row's period is the one before it)
        if len(rows) == 1:
            last = self.dt if before is None else rows[0, 0] - before[0]
        n, base = self.robot.n_wheels, len(BASE_COLUMNS)
        for key, cols in (("drive_accel", slice(base + n, base + 2 * n)), ("steer_accel", slice(base + 2 * n, None))):
            steps = command_steps(rows[:, 0], rows[:, cols], None if before is None else before[cols], last)
            if not final:
                steps = steps[:-1]
            self.stats[key] = max(self.stats[key], float(np.max(steps)) if steps.size else 0.0)
        self._open_step = not final

    def close(self) -> None:
        """Fold the rows still pending into the statistics; keep the final row in memory."""
        self._flush(final=True)
        if self.last is not None and (self.count - 1) % self.stride != 0 and self._closed_at != self.count:
            self._kept.append(np.array([self.last], dtype=float).reshape(1, self._width))
            self.modes.append(self._last_mode)
            self._kept_rows += 1
            self._closed_at = self.count


@dataclass
class SimulationResult:
    """A run. ``data`` has one row per control period, columns as :func:`log_columns`; the
    row at time t holds the pose at t and the commands in force from t to the next row. The
    last row is the final pose with the stopped command. ``modes`` is each row's
    :class:`~steerpath.follower.Mode`. For a long run recorded with ``max_rows``, ``data``
    holds every ``stride``-th row (the log file has them all); ``stats`` and the summary are
    always computed from every row. ``complete`` is False for an interrupted run.

    robot, path, heading: what was run.  dt: the nominal control period [s].
    reached_end: whether the controller finished with the robot within the tolerances of
    the end pose (:func:`simulate`).  name: the run's name
    (summary, figure titles).  wall_time: the run's computing time [s].  rows: the number
    of rows recorded (all of them, also those ``data`` skips).  extra: further summary.json
    entries, added after the standard ones.  position_tolerance [m], heading_tolerance [rad]:
    the arrival tolerances the run used.  gains: the controller's gains, when known.
    """

    robot: Robot
    path: Path
    heading: HeadingProfile
    dt: float
    data: np.ndarray
    modes: list[str]
    reached_end: bool
    name: str = "scenario"
    wall_time: float = 0.0
    stats: dict = field(default_factory=dict)
    rows: int = 0
    stride: int = 1
    complete: bool = True
    extra: dict = field(default_factory=dict)
    position_tolerance: float = POSITION_TOLERANCE
    heading_tolerance: float = HEADING_TOLERANCE
    gains: Gains | None = None

    @property
    def columns(self) -> list[str]:
        """The log.csv header, :func:`log_columns` of the robot's wheel count."""
        return log_columns(self.robot.n_wheels)

    def column(self, name: str) -> np.ndarray:
        """One numeric log column by name (e.g. ``"v"``, ``"phi_2"``, ``"x_d"``)."""
        if name in TRAILING_COLUMNS[1:]:
            return self.desired_poses[:, TRAILING_COLUMNS.index(name) - 1]
        return self.data[:, self.columns.index(name)]

    @functools.cached_property
    def desired_poses(self) -> np.ndarray:
        """Per row kept, the desired pose (x_d, y_d, theta_d) at its target s
        (:func:`desired_poses`), shape (rows, 3)."""
        return desired_poses(self.path, self.heading, self.data[:, 4])

    def wheel_columns(self, name: str) -> np.ndarray:
        """The per-wheel columns of ``name`` ``"phi"`` [rad], ``"speed"`` [m/s] or
        ``"steer_rate"`` [rad/s], shape (rows, n)."""
        n = self.robot.n_wheels
        start = len(BASE_COLUMNS) + ("phi", "speed", "steer_rate").index(name) * n
        return self.data[:, start:start + n]

    @functools.cached_property
    def lower_bound(self):
        """The zero-error minimum time T* for this path (:mod:`steerpath.lower_bound`,
        grid spacing :func:`lower_bound_ds`)."""
        from .lower_bound import lower_bound

        return lower_bound(self.robot, self.path, self.heading, lower_bound_ds(self.path.length))

    @functools.cached_property
    def lower_bound_accel(self):
        """The zero-error, rest-to-rest minimum time T*_acc under every constraint of the
        robot (:func:`steerpath.lower_bound.lower_bound_accel`, grid spacing :func:`lower_bound_ds`)."""
        from .lower_bound import lower_bound_accel

        return lower_bound_accel(self.robot, self.path, self.heading, lower_bound_ds(self.path.length))

    @property
    def traversal_time(self) -> float:
        """Time [s] of the last row: when the run stopped (at the path end if reached_end)."""
        return float(self.data[-1, 0])

    @property
    def steps(self) -> int:
        """Control periods run (rows less the final one)."""
        return self.rows - 1

    def summary(self) -> dict:
        """The summary.json content (docs/cli.md), with the pose-measured bound ratios; with
        acceleration bounds also the commands' largest acceleration ratios and T*_acc."""
        r, st = self.robot, self.stats
        position_error, heading_error = end_errors(self.path, self.heading, *self.data[-1, 1:4])
        out = {
            "name": self.name,
            "complete": self.complete,
            "reached_end": bool(self.reached_end),
            "traversal_time": self.traversal_time,
            "steps": self.steps,
            "dt": self.dt,
            "path_length": float(self.path.length),
            "limits": robot_limits(r),
            "max_drive_ratio": st["max_speed"] / r.max_drive_speed,
            "max_steer_ratio": max(st["max_steer_rate"], st["steer_demand"]) / r.max_steer_rate,
            "measured_max_drive_ratio": st["measured_drive"],
            "measured_max_steer_ratio": st["measured_steer"],
            "final_position_error": float(position_error),
            "final_heading_error": float(heading_error),
            "final_s": float(self.data[-1, 4]),
            "lower_bound_time": self.lower_bound.time,
            "lower_bound_ds": lower_bound_ds(self.path.length),
            "wheel_reversal": r.wheel_reversal,
            "reorientation_time": st["reorientation_time"],
            "spot_turn_time": st["spot_turn_time"],
            "wall_time": self.wall_time,
        }
        if r.has_acceleration_bounds:
            if r.max_drive_accel is not None:
                out["max_drive_accel_ratio"] = st["drive_accel"] / r.max_drive_accel
            if r.max_steer_accel is not None:
                out["max_steer_accel_ratio"] = st["steer_accel"] / r.max_steer_accel
            out["lower_bound_time_accel"] = self.lower_bound_accel.time
        out.update(self._chassis_ratios())
        hook = path_end_turn(self.path)
        if hook.hook:
            out["end_hook"] = self._end_hook(hook)
        out.update(self.extra)
        return out

    def _chassis_ratios(self) -> dict:
        """summary.json's ratios of the chassis limits the robot has: the commands' largest v
        (``max_base_speed_ratio``), |omega| (``max_yaw_rate_ratio``), |dv/dt| and |d omega/dt|
        between rows (``max_base_accel_ratio``, ``max_yaw_accel_ratio``; each change over its
        row's own period, the first row's from rest: :func:`~steerpath.analysis.command_steps`),
        over them."""
        r, out = self.robot, {}
        t, v, omega = self.data[:, 0], self.data[:, 5], self.data[:, 6]
        peak = lambda values: float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 0.0  # noqa: E731
        from .analysis import command_steps

        last = self.dt if len(t) == 1 else None
        step = lambda values: command_steps(t, values[:, None], last_period=last)[:, 0]  # noqa: E731
        if r.max_base_speed is not None:
            out["max_base_speed_ratio"] = peak(v) / r.max_base_speed
        if r.max_yaw_rate is not None:
            out["max_yaw_rate_ratio"] = peak(omega) / r.max_yaw_rate
        if r.max_base_accel is not None:
            out["max_base_accel_ratio"] = peak(step(v)) / r.max_base_accel
        if r.max_yaw_accel is not None:
            out["max_yaw_accel_ratio"] = peak(step(omega)) / r.max_yaw_accel
        return out

    def _end_hook(self, hook: EndTurn) -> dict:
        """summary.json's ``end_hook`` for a path ending in a hook (:func:`steerpath.paths.end_turn`):
        its ``turn`` [rad] and ``length`` [m], the largest |ye| [m] while the target was on
        it (``max_cross_track_error``), and whether the robot followed it (``followed``: that
        within the position tolerance); both None when the target never got onto it."""
        s, ye = self.data[:, 4], self.data[:, self.columns.index("ye")]
        on = (s >= self.path.length - hook.length) & np.isfinite(ye)
        worst = float(np.max(np.abs(ye[on]))) if on.any() else None
        return {"turn": hook.turn, "length": hook.length, "max_cross_track_error": worst,
                "followed": None if worst is None else bool(worst <= self.position_tolerance)}

    def plot(self, out_dir) -> list:
        """Write the standard figures (:func:`steerpath.plots.write_figures`) into ``out_dir``; returns their paths."""
        from .plots import write_figures

        return write_figures(self, out_dir)


def robot_limits(robot: Robot) -> dict:
    """The robot's limits that the summary's ratios refer to, by their scenario keys
    (max_drive_speed [m/s], max_steer_rate [rad/s], and when given max_drive_accel [m/s^2],
    max_steer_accel [rad/s^2], max_base_speed [m/s], max_yaw_rate [rad/s], max_base_accel
    [m/s^2], max_yaw_accel [rad/s^2], steer_angle_limits [rad] per wheel)."""
    out = {"max_drive_speed": robot.max_drive_speed, "max_steer_rate": robot.max_steer_rate}
    for key in OPTIONAL_LIMITS:
        if getattr(robot, key) is not None:
            out[key] = getattr(robot, key)
    if robot.steer_angle_limits is not None:
        out["steer_angle_limits"] = [list(pair) for pair in robot.steer_angle_limits]
    return out


def end_errors(path: Path, heading: HeadingProfile, x: float, y: float, theta: float) -> tuple[float, float]:
    """The distance [m] of the pose (x, y, theta) (world frame) from the path end P(L), and
    its heading's difference from theta_d(L) [rad], wrapped, as magnitudes."""
    end = path.frame(path.length)
    return math.hypot(x - end.x, y - end.y), abs(wrap_angle(heading.evaluate(path.length, end).theta - theta))


def simulate(robot: Robot, path: Path, heading: HeadingProfile, gains: Gains | None = None,
             start: Pose2d | None = None, dt: float = 0.01, t_max: float = 600.0,
             name: str = "scenario",
             progress: Callable[[float, float], None] | None = None,
             controller: PathFollower | None = None, faults: Faults | None = None,
             recorder: Recorder | None = None,
             should_stop: Callable[[], bool] | None = None,
             position_tolerance: float = POSITION_TOLERANCE,
             heading_tolerance: float = HEADING_TOLERANCE, plant: Plant | None = None,
             pose_filter=None, command_filter=None) -> SimulationResult:
    """Run the closed loop from ``start`` (default: on the path start with theta_d(0))
    until the virtual target reaches the path end or ``t_max`` [s] runs out.

    robot, path, heading, gains: as :class:`~steerpath.follower.PathFollower` (gains
        default to :class:`~steerpath.follower.Gains`).
    dt: the control period [s] (the nominal one under period jitter).
    name: the run's name in the summary and the figure titles.
    progress: ``progress(s, length)`` is called about every 1000 steps.
    controller: replaces the default ``PathFollower(robot, path, heading, gains)``: any
        object with ``update(pose, dt) -> WheelCommands``, ``finished`` and ``path_parameter``.
    faults: pose noise, actuator lag, period jitter, pose jumps, invalid poses
        (:class:`~steerpath.faults.Faults`). The log holds the true pose; the controller
        sees the measured one.
    recorder: where the rows go (default: kept in memory). A run interrupted by an
        exception (e.g. KeyboardInterrupt) leaves every completed row in the recorder, so
        :func:`result_from` can still build the result of the steps done.
    should_stop: polled once per period, after its row is recorded; when it returns True the
        run ends there and the result is marked incomplete (e.g. on a signal).
    pose_filter: filters the measured pose before the controller sees it (e.g. a
        :class:`~steerpath.filters.PoseFilter`: ``update(measured, last command, dt)``).
    command_filter: changes each command before the plant gets it (and the log records it),
        e.g. a :class:`~steerpath.filters.SteeringDelay`: ``update(command, dt) -> command``.
        Both filters are reset at the start (:class:`~steerpath.loop.ControlLoop`).
    plant: what the commands drive (:class:`~steerpath.plant.Plant`: ``step(state, command,
        dt) -> PlantState``); default a :class:`~steerpath.plant.KinematicPlant` of ``robot``
        with the faults' actuator lag (a plant given has its own lag, if any).
    position_tolerance [m], heading_tolerance [rad]: the end is reached (``reached_end``)
        only when the controller has finished and the robot's true final pose is this close
        to the end pose (P(L), theta_d(L)); the default follower waits for that too.
    """
    wall0 = time.perf_counter()
    for value, key, rng in ((dt, "dt", ranges.PERIOD), (t_max, "t_max", ranges.T_MAX)):
        rng.check(check_number(value, key, "> 0"), key)
    if t_max / dt > ranges.MAX_STEPS:
        raise InvalidParameter("t_max", f"at most {ranges.MAX_STEPS:.0e} periods of dt = {dt!r} s", t_max)
    position_tolerance = check_number(position_tolerance, "position_tolerance", "> 0")
    heading_tolerance = check_number(heading_tolerance, "heading_tolerance", "> 0")
    if controller is not None:
        expected = "an object with update(pose, dt) -> WheelCommands, finished and path_parameter"
        check_filter(controller, "controller", expected)
        if not (hasattr(controller, "finished") and hasattr(controller, "path_parameter")):
            raise InvalidParameter("controller", expected, type(controller).__name__)
    follower = controller if controller is not None else PathFollower(
        robot, path, heading, gains, position_tolerance=position_tolerance, heading_tolerance=heading_tolerance)
    faults = faults or Faults()
    if plant is None:
        plant = KinematicPlant(robot, lag=faults.actuator_lag)
    elif not callable(getattr(plant, "step", None)):
        raise InvalidParameter("plant", "an object with step(state, command, dt) -> PlantState", type(plant).__name__)
    loop = ControlLoop(follower, pose_filter, command_filter)
    injector = FaultInjector(faults, dt)
    # without pose faults or jitter the injector is the identity: skip its calls
    clean = (not faults.pose_jumps and not faults.invalid_poses and faults.position_noise == 0.0
             and faults.heading_noise == 0.0 and faults.dt_min is None)
    if start is None:
        f0 = path.frame(0.0)
        start = Pose2d(f0.x, f0.y, heading.evaluate(0.0, f0).theta)
    rec = recorder if recorder is not None else Recorder(robot, dt=dt)
    add, step = rec.add, plant.step
    update = follower.update if pose_filter is None and command_filter is None else loop.update
    done = Mode.DONE
    complete = True
    state = None
    t = 0.0
    k = 0
    jitter = faults.dt_min is not None
    max_steps = int(math.floor(t_max / dt + 1e-9))
    pose = Pose2d(*start)
    while True:
        if clean:
            period = dt
            cmd = update(pose, dt)
        else:
            pose = injector.displace(pose, t)
            if state is not None and pose is not state.pose:
                state = state._replace(pose=pose)
            period = injector.period()
            cmd = update(injector.measure(pose, t), period)
        if type(cmd) is not WheelCommands:  # (the loop checks its own: this is a controller called directly)
            check_command(cmd, "controller", "update(pose, dt)")
        if state is None:
            # the wheels start aligned with the first command, drives at rest
            state = PlantState(pose, cmd.angles, (0.0,) * robot.n_wheels)
        e = cmd.errors
        add([t, pose.x, pose.y, pose.theta, cmd.path_parameter, cmd.base_speed, cmd.yaw_rate,
             e.along_track_error, e.cross_track_error, e.heading_error, e.velocity_direction_error,
             *cmd.angles, *cmd.speeds, *cmd.steer_rates], cmd.mode)
        if cmd.mode == done or (k >= max_steps if not jitter else t >= t_max - 1e-9):
            break
        if should_stop is not None and should_stop():
            complete = False
            break
        state = step(state, cmd, period)
        pose = state.pose
        k += 1
        t = t + period if jitter else k * dt
        if progress is not None and k % 1000 == 0:
            progress(follower.path_parameter, path.length)
    position_error, heading_error = end_errors(path, heading, *pose)
    arrived = position_error <= position_tolerance and heading_error <= heading_tolerance
    result = result_from(rec, robot, path, heading, dt, follower.finished and arrived, name,
                         time.perf_counter() - wall0, complete)
    result.position_tolerance, result.heading_tolerance = position_tolerance, heading_tolerance
    result.gains = getattr(follower, "gains", gains)
    return result


def result_from(rec: Recorder, robot: Robot, path: Path, heading: HeadingProfile, dt: float,
                reached_end: bool, name: str = "scenario", wall_time: float = 0.0,
                complete: bool = True) -> SimulationResult:
    """The :class:`SimulationResult` of what ``rec`` holds (also of an interrupted run).

    robot, path, heading, dt, reached_end, name, wall_time, complete: stored as the
    result's fields of those names (see :class:`SimulationResult`); ``rec`` is closed first.
    """
    rec.close()
    data = rec.data
    return SimulationResult(robot, path, heading, dt, data, list(rec.modes), reached_end, name,
                            wall_time, dict(rec.stats), rec.count, rec.stride, complete)
