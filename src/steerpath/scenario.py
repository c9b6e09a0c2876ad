"""Scenario files: TOML -> validated objects, and back (docs/scenario.md).

A scenario names a robot, a path of one or more segments, a desired heading profile
theta_d(s), an optional start pose, controller gains, simulation settings and optional
faults (the ``[faults]`` table, :class:`~steerpath.faults.Faults`). Units are SI (m, rad,
s), frames REP-103 (x forward, y left, angles counter-clockwise).

Validation is strict: unknown keys (with the nearest valid key suggested), missing keys,
wrong types (a boolean is not a number), NaN/inf and out-of-range values are refused with
a :class:`ScenarioError` whose one-line message names the file and the key path, e.g.
``robot.max_drive_speed``, ``path[2].radius`` (0-based index of the ``[[path]]`` table),
``heading.to``, ``controller.k2``, ``start.pose``, ``sim.dt``, ``faults.pose_jumps[0]``.
This module checks the structure (tables, required and unknown keys); the values are
checked by the core constructors (:class:`~steerpath.robot.Robot`, the segments,
:class:`~steerpath.paths.Path`, the heading profiles, :class:`~steerpath.follower.Gains`,
:class:`~steerpath.faults.Faults`) with the shared checks of :mod:`steerpath.errors`, and
their errors are re-raised under the key path, so a file and the Python API word the same
mistake alike.

Path building: the first segment starts at its ``from`` (default [0, 0]); a first arc also
takes ``direction``, its start tangent angle [rad] (default 0). Every later segment starts
at the previous segment's end (tolerance :data:`CONTINUITY_TOLERANCE`):

* a later ``line`` may repeat ``from``, accepted only when it equals the previous end;
* a later ``bezier``'s first control point, a later ``spline``'s first point and a later
  ``pathplanner`` file's first anchor must equal the previous end; a later spline starts
  along the previous end direction unless it gives ``start_direction``;
* a later ``arc`` continues tangentially from the previous end, along the previous end
  tangent. It may repeat ``from`` (accepted only when equal to the previous end) and
  ``direction`` (accepted only when equal, modulo 2 pi, to the previous end direction);
  anything else is refused rather than silently ignored, since an arc cannot start at a
  corner.

Repeated ``from`` / ``direction`` keys of later segments carry no information, so the
normalised :attr:`Scenario.spec` leaves them out, and later segments are built from the
previous end exactly. The spec holds every default filled in (first segment ``from`` and
``direction``, ``robot.wheel_reversal``, the tangent heading ``offset``, ``controller``,
``sim`` and ``name``) with all numbers as floats (but ``faults.seed``); ``start`` and
``faults`` are absent when not given. A given ``faults`` holds every default filled in
(``dt_min`` / ``dt_max`` only when given) and the pose jumps in time order.

The spec is SI: an angle given in degrees (a key with ``_deg`` appended) is written in
radians under its plain key; keyframes as ``{s, angle}`` (a fraction of the path length
multiplied out); a ``pathplanner`` path as its ``bezier`` segments, its heading as
``keyframes`` and, for a first one without ``[start]``, its starting state as ``start.pose``,
so the spec needs no file. ``shortest`` of a linear or smoothstep heading appears only when
true. What a file asks that is not applied is in :attr:`Scenario.warnings`.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path as FilePath
from typing import Any, Callable

from . import ranges
from .errors import POINT, InvalidParameter, check_number, check_numbers, check_point, check_points, describe
from .faults import Faults
from .files import MAX_FILE_BYTES, FileRefused, read_regular_file  # (MAX_FILE_BYTES: the largest file read)
from .commands import HEADING_TOLERANCE, POSITION_TOLERANCE, Gains
from .geometry import Pose2d, wrap_angle
from .heading import (ConstantHeading, HeadingProfile, KeyframesHeading, LinearHeading, SmoothstepHeading,
                      TangentHeading)
from .arclength import TabulatedCurve
from .paths import Arc, Bezier, Line, Path, Segment, Spline
from .pathplanner import FIELD_SIZE, PathPlannerError, PathPlannerPath, load_pathplanner
from .robot import Robot

#: largest gap [m] (and tangent mismatch [rad]) accepted between consecutive segments
CONTINUITY_TOLERANCE = 1e-9

_MISSING = object()
_MISSING_TEXT = "no value (required key missing)"

_TOP_KEYS = ("name", "robot", "path", "heading", "start", "controller", "sim", "faults", "plant")
#: [plant]'s keys: the physical parameters (type "mujoco" only) and their ranges
_PHYSICS_KEYS = {"mass": ranges.MASS, "inertia": ranges.YAW_INERTIA, "wheel_mass": ranges.MASS,
                 "friction": ranges.FRICTION, "timestep": ranges.PHYSICS_STEP}
_PLANT_TYPES, _FEEDBACKS = ("kinematic", "mujoco"), ("truth", "odometry")
_ROBOT_KEYS = ("wheels", "wheel_radius", "max_drive_speed", "max_steer_rate", "wheel_reversal",
               "max_drive_accel", "max_steer_accel", "steer_angle_limits", "footprint", "max_base_speed",
               "max_yaw_rate", "max_base_accel", "max_yaw_accel", "speed_zones")
#: optional robot keys (in the spec only when given) and their ranges
_ROBOT_OPTIONAL = {"max_drive_accel": ranges.DRIVE_ACCEL, "max_steer_accel": ranges.STEER_ACCEL,
                   "max_base_speed": ranges.DRIVE_SPEED, "max_yaw_rate": ranges.STEER_RATE,
                   "max_base_accel": ranges.DRIVE_ACCEL, "max_yaw_accel": ranges.STEER_ACCEL}
_SEGMENT_KEYS = {
    "line": ("type", "from", "to"),
    "arc": ("type", "from", "direction", "direction_deg", "radius", "angle", "angle_deg"),
    "bezier": ("type", "points"),
    "spline": ("type", "points", "start_direction", "start_direction_deg", "end_direction", "end_direction_deg"),
    "pathplanner": ("type", "file", "alliance", "symmetry", "field_size", "apply_constraints"),
}
_HEADING_KEYS = {
    "constant": ("type", "value", "value_deg"),
    "linear": ("type", "from", "from_deg", "to", "to_deg", "shortest"),
    "smoothstep": ("type", "from", "from_deg", "to", "to_deg", "shortest"),
    "tangent": ("type", "offset", "offset_deg"),
    "keyframes": ("type", "keyframes", "blend", "shortest"),
    "pathplanner": ("type",),
}
_KEYFRAME_KEYS = ("s", "fraction", "angle", "angle_deg")
_CONTROLLER_DEFAULTS = {"k1": 1.0, "k2": 0.5, "k3": 1.0, "epsilon": 0.05}
#: [controller]'s timing keys (absent: the plant's own, see Scenario.run_latency and
#: Scenario.run_steering_delay) and their ranges
_CONTROLLER_TIMING = {"latency": ranges.LATENCY, "steering_delay": ranges.STEERING_DELAY}
_SIM_DEFAULTS = {"dt": 0.01, "t_max": 600.0}
#: [sim]'s arrival tolerances: default and range
_TOLERANCES = {"position_tolerance": (POSITION_TOLERANCE, ranges.POSITION_TOLERANCE),
               "heading_tolerance": (HEADING_TOLERANCE, ranges.HEADING_TOLERANCE)}
_FAULT_KEYS = ("position_noise", "heading_noise", "actuator_lag", "dt_min", "dt_max",
               "pose_jumps", "invalid_poses", "seed")
_POSE = "[x, y, theta] (three finite numbers)"
_POINT_RANGES = (ranges.COORDINATE, ranges.COORDINATE)
_POINT_IN_RANGE = f"a pair of numbers [x, y] in {ranges.COORDINATE.bounds}"


# -- errors -------------------------------------------------------------------

class ScenarioError(InvalidParameter):
    """An invalid scenario. ``source`` is the file name (or ``"<string>"``), ``key`` the
    key path (``""`` for a file-level problem). ``str()`` is one line:
    ``"{source}: {key}: expected {expected}, found {found}"``, or
    ``"{source}: {key}: {message}"`` when a free-form ``message`` is given."""

    def __init__(self, source: str, key: str, expected: str = "", found: object = "",
                 message: str | None = None):
        super().__init__(key, expected, found)
        self.source = source
        self.message = message
        self.args = (str(self),)

    def __str__(self) -> str:
        body = self.message if self.message is not None else self.detail
        return f"{self.source}: {self.key}: {body}" if self.key else f"{self.source}: {body}"

    def __reduce__(self):
        return (type(self), (self.source, self.key, self.expected, self.found, self.message))

    def within(self, prefix: str) -> "ScenarioError":
        """The same error with its key placed under ``prefix``."""
        key = InvalidParameter(self.key, self.expected, self.found).within(prefix).key
        return ScenarioError(self.source, key, self.expected, self.found, self.message)


class _Context:
    """Error factory for one source; ``base_dir`` resolves relative file names (``None``:
    the current directory); ``warnings`` collects what the file asks that is not applied."""

    def __init__(self, source: str, base_dir=None):
        self.source = source
        self.base_dir = FilePath(base_dir) if base_dir is not None else FilePath()
        self.warnings: list[str] = []

    def error(self, key: str, expected: str, found: object) -> ScenarioError:
        """``found`` is the value found in the file, or :data:`_MISSING`."""
        return ScenarioError(self.source, key, expected, _MISSING_TEXT if found is _MISSING else describe(found))

    def wrap(self, err: InvalidParameter, prefix: str | None, rename: dict[str, str] | None = None
             ) -> ScenarioError:
        """``err`` (of a constructor) under the key path ``prefix``; ``rename`` maps the
        constructor's parameter names to the file's keys (e.g. ``end`` -> ``to``)."""
        if isinstance(err, ScenarioError):
            return err
        key = (rename or {}).get(err.key, err.key)
        key = InvalidParameter(key, "", "").within(prefix).key if prefix else key
        return ScenarioError(self.source, key, err.expected, err.found_text)

    def build(self, prefix: str | None, make: Callable[[], Any], rename: dict[str, str] | None = None):
        """``make()``, with an :class:`InvalidParameter` re-raised under ``prefix``."""
        try:
            return make()
        except InvalidParameter as err:
            raise self.wrap(err, prefix, rename) from None

    def table(self, value: object, key: str, allowed: tuple[str, ...], what: str) -> dict:
        """``value`` as a table whose keys are all in ``allowed``."""
        if not isinstance(value, dict):
            raise self.error(key, f"a table {what}", value)
        for k in value:
            if k not in allowed:
                path = f"{key}.{k}" if key else k
                close = difflib.get_close_matches(k, allowed, n=1, cutoff=0.6) or [
                    a for a in allowed if min(len(a), len(k)) >= 3 and (k.startswith(a) or a.startswith(k))][:1]
                hint = f"did you mean {close[0]}?" if close else f"valid keys: {', '.join(allowed)}"
                raise ScenarioError(self.source, path, f"one of {', '.join(allowed)}", k,
                                    message=f"unknown key ({hint})")
        return value

    def limit(self, value: object, key: str, rng: ranges.Range) -> None:
        """Refuse ``value`` (at the key path ``key``) outside ``rng`` (see ranges.Range)."""
        try:
            rng.check(value, key)
        except InvalidParameter as err:
            raise self.wrap(err, None) from None

    def limit_items(self, value: object, key: str, rngs: tuple[ranges.Range, ...], expected: str) -> None:
        """Refuse the array ``value`` with an item outside its range (ranges.check_items)."""
        try:
            ranges.check_items(value, key, rngs, expected)
        except InvalidParameter as err:
            raise self.wrap(err, None) from None

    def limit_point(self, value: object, key: str) -> None:
        """Refuse a point [x, y] with a coordinate outside ranges.COORDINATE."""
        self.limit_items(value, key, _POINT_RANGES, _POINT_IN_RANGE)

    def require(self, table: dict, key: str, path: str, expected: str) -> Any:
        """``table[key]``, refused as missing when absent."""
        if key not in table:
            raise self.error(path, expected, _MISSING)
        return table[key]


# -- parsing ------------------------------------------------------------------

def load_scenario(path) -> Scenario:
    """Read and validate the scenario file at ``path``; ``name`` defaults to the file stem.
    Only a regular file of at most :data:`MAX_FILE_BYTES` is read (a FIFO or a device is
    refused without waiting on it), as UTF-8 (a leading byte order mark is skipped)."""
    source = str(path)
    try:
        raw = read_regular_file(path, "scenario file", MAX_FILE_BYTES)
    except FileRefused as exc:
        raise ScenarioError(source, "", message=str(exc)) from None
    if raw.startswith(b"\xef\xbb\xbf"):  # a UTF-8 byte order mark, as some editors write
        raw = raw[3:]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ScenarioError(source, f"line {line}", message="not UTF-8 text") from None
    return parse_scenario(text, source, default_name=FilePath(path).stem, base_dir=FilePath(path).parent)


def parse_scenario(text: str, source: str = "<string>", *, default_name: str = "scenario",
                   base_dir=None) -> Scenario:
    """Validate the TOML scenario ``text``; ``source`` names it in error messages;
    ``default_name`` is the scenario's name when the text has no ``name`` key; files the
    scenario names (a ``pathplanner`` path's ``file``) are relative to ``base_dir`` (default:
    the current directory)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\s*\(at line (\d+), column (\d+)\)$", msg)
        if m:
            line, detail = int(m.group(1)), f"{msg[:m.start()]} (column {m.group(2)})"
        else:
            line, detail = max(len(text.splitlines()), 1), msg
        raise ScenarioError(source, f"line {line}", message=detail) from None
    except RecursionError:
        raise ScenarioError(source, "", message="arrays or inline tables nested too deeply") from None
    except ValueError:  # the only other error tomllib raises: an integer of over 4300 digits
        raise ScenarioError(source, "", message="an integer too long to read (more than 4300 digits)") from None
    return scenario_from_dict(data, source, default_name=default_name, base_dir=base_dir)


def scenario_from_dict(data: dict, source: str = "<dict>", *, default_name: str = "scenario",
                       base_dir=None) -> Scenario:
    """Validate a scenario given as ``data``, the dict a TOML file loads to; ``source``
    names it in error messages; ``default_name`` is its name when ``data`` has no ``name``;
    ``base_dir``: the directory relative file names are taken from (default: the current
    one)."""
    ctx = _Context(source, base_dir)
    ctx.table(data, "", _TOP_KEYS, "(the scenario)")
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise ctx.error("name", "a string", name)
    if len(name) > ranges.MAX_NAME_LENGTH:
        raise ScenarioError(source, "name", f"a string of at most {ranges.MAX_NAME_LENGTH} characters",
                            f"one of {len(name)} characters")

    robot, robot_spec = _robot(ctx, ctx.require(data, "robot", "robot", "a table [robot]"))
    path, path_spec, imports = _path(ctx, ctx.require(data, "path", "path", "one or more [[path]] tables"))
    heading, heading_spec = _heading(ctx, ctx.require(data, "heading", "heading", "a table [heading]"), path,
                                     imports)
    robot, robot_spec = _imported_limits(ctx, robot, robot_spec, path, data["path"], imports)

    spec: dict[str, Any] = {"name": name, "robot": robot_spec, "path": path_spec, "heading": heading_spec}
    start = None
    if "start" in data:
        t = ctx.table(data["start"], "start", ("pose",), "[start]")
        raw = ctx.require(t, "pose", "start.pose", _POSE)
        ctx.limit_items(raw, "start.pose", (ranges.COORDINATE, ranges.COORDINATE, ranges.ANGLE),
                        f"[x, y, theta] with x, y in {ranges.COORDINATE.bounds} and theta in {ranges.ANGLE.bounds}")
        pose = ctx.build("start", lambda: check_numbers(raw, "pose", 3, _POSE))
        start = Pose2d(*pose)
        spec["start"] = {"pose": pose}
    elif imports and imports[0].first == 0:  # the PathPlanner file's ideal starting state
        start = imports[0].path.start_pose
        spec["start"] = {"pose": [float(v) for v in start]}

    t = ctx.table(data.get("controller", {}), "controller", (*_CONTROLLER_DEFAULTS, *_CONTROLLER_TIMING),
                  "[controller]")
    k = {key: t.get(key, d) for key, d in _CONTROLLER_DEFAULTS.items()}
    for key, rng in (("k1", ranges.GAIN), ("k3", ranges.GAIN), ("epsilon", ranges.BOUNDARY_LAYER)):
        ctx.limit(k[key], f"controller.{key}", rng)
    gains = ctx.build("controller", lambda: Gains(along_track=k["k1"], approach_sine=k["k2"],
                                                  heading=k["k3"], boundary_layer=k["epsilon"]))
    spec["controller"] = {"k1": gains.along_track, "k2": gains.approach_sine, "k3": gains.heading,
                          "epsilon": gains.boundary_layer}
    timing = {}
    for key, rng in _CONTROLLER_TIMING.items():  # (in the spec only when given)
        if key in t:
            ctx.limit(t[key], f"controller.{key}", rng)
            timing[key] = spec["controller"][key] = ctx.build(
                "controller", lambda key=key: check_number(t[key], key, ">= 0"))

    t = ctx.table(data.get("sim", {}), "sim", tuple(_SIM_DEFAULTS) + tuple(_TOLERANCES), "[sim]")
    for key, rng in (("dt", ranges.PERIOD), ("t_max", ranges.T_MAX)):
        ctx.limit(t.get(key, _SIM_DEFAULTS[key]), f"sim.{key}", rng)
    dt, t_max = (ctx.build("sim", lambda key=key, d=d: check_number(t.get(key, d), key, "> 0"))
                 for key, d in _SIM_DEFAULTS.items())
    _limit_steps(ctx, t_max, dt, "sim.dt")
    spec["sim"] = {"dt": dt, "t_max": t_max}
    tolerances = {}
    for key, (default, rng) in _TOLERANCES.items():  # (in the spec only when given)
        if key in t:
            ctx.limit(t[key], f"sim.{key}", rng)
            tolerances[key] = spec["sim"][key] = ctx.build("sim", lambda key=key: check_number(t[key], key, "> 0"))

    faults = None
    if "faults" in data:
        faults, spec["faults"] = _faults(ctx, data["faults"])
        if faults.dt_min is not None:
            _limit_steps(ctx, t_max, faults.dt_min, "faults.dt_min")

    plant = {}
    if "plant" in data:
        plant, spec["plant"] = _plant(ctx, data["plant"], dt)

    return Scenario(name, robot, path, heading, gains, start, dt, t_max, spec, faults, tuple(ctx.warnings),
                    **tolerances, **plant, **timing)


def _plant(ctx: _Context, value: object, dt: float) -> tuple[dict, dict]:
    """The optional [plant] table -> the Scenario's plant fields and its spec."""
    from .physics import PhysicsParameters

    t = ctx.table(value, "plant", ("type", "feedback", *_PHYSICS_KEYS), "[plant]")
    kind, feedback = t.get("type", "kinematic"), t.get("feedback", "truth")
    if kind not in _PLANT_TYPES:
        raise ctx.error("plant.type", 'one of "kinematic", "mujoco"', kind)
    if feedback not in _FEEDBACKS:
        raise ctx.error("plant.feedback", 'one of "truth", "odometry"', feedback)
    given = {key: t[key] for key in _PHYSICS_KEYS if key in t}
    if kind != "mujoco":
        for key in ("feedback", *given):
            if key in t:
                raise ScenarioError(ctx.source, f"plant.{key}", 'type = "mujoco" beside it (the physics plant)',
                                    f"type = {kind!r}")
        return {}, {"type": kind}
    spec: dict[str, Any] = {"type": kind, "feedback": feedback}
    for key, value in given.items():
        ctx.limit(value, f"plant.{key}", _PHYSICS_KEYS[key])
        given[key] = ctx.build("plant", lambda key=key, value=value: check_number(value, key, "> 0"))
    if given.get("timestep", 0.0) > dt:
        raise ScenarioError(ctx.source, "plant.timestep", f"at most sim.dt = {dt!r} s", given["timestep"])
    spec.update(given)
    return {"plant": kind, "feedback": feedback, "physics": PhysicsParameters(**given)}, spec


def _limit_steps(ctx: _Context, t_max: float, dt: float, key: str) -> None:
    """Refuse a run of more than ranges.MAX_STEPS control periods of ``dt`` (``key``)."""
    if t_max / dt > ranges.MAX_STEPS:
        raise ScenarioError(ctx.source, "sim.t_max", f"at most {ranges.MAX_STEPS:.0e} control periods "
                            f"(t_max <= {ranges.MAX_STEPS * dt:g} s at {key} = {dt!r} s)",
                            f"{t_max!r} ({t_max / dt:.3g} periods)")


_WHEEL_IN_RANGE = f"a pair of numbers [x, y] in {ranges.WHEEL_COORDINATE.bounds}"


def _robot(ctx: _Context, value: object) -> tuple[Robot, dict]:
    t = ctx.table(value, "robot", _ROBOT_KEYS, "[robot]")
    args = {"wheels": ctx.require(t, "wheels", "robot.wheels", "an array of [x, y] pairs")}
    if isinstance(args["wheels"], list):
        if len(args["wheels"]) > ranges.MAX_WHEELS:
            raise ScenarioError(ctx.source, "robot.wheels", f"at most {ranges.MAX_WHEELS} wheels",
                                f"{len(args['wheels'])} wheels")
        for i, w in enumerate(args["wheels"]):
            ctx.limit_items(w, f"robot.wheels[{i}]", (ranges.WHEEL_COORDINATE,) * 2, _WHEEL_IN_RANGE)
    limits = {"wheel_radius": ranges.WHEEL_RADIUS, "max_drive_speed": ranges.DRIVE_SPEED,
              "max_steer_rate": ranges.STEER_RATE}
    for key, rng in limits.items():
        args[key] = ctx.require(t, key, f"robot.{key}", "a finite number > 0")
        ctx.limit(args[key], f"robot.{key}", rng)
    for key, rng in _ROBOT_OPTIONAL.items():
        if key in t:
            args[key] = t[key]
            ctx.limit(args[key], f"robot.{key}", rng)
    if "steer_angle_limits" in t:
        limits = t["steer_angle_limits"]
        pairs = limits if isinstance(limits, list) and limits and isinstance(limits[0], list) else [limits]
        for pair in pairs:
            if isinstance(pair, list):
                for v in pair:
                    ctx.limit(v, "robot.steer_angle_limits", ranges.ANGLE)
        args["steer_angle_limits"] = limits
    if "speed_zones" in t:
        zones = args["speed_zones"] = t["speed_zones"]
        if isinstance(zones, list):
            for i, zone in enumerate(zones):
                ctx.limit_items(zone, f"robot.speed_zones[{i}]", (ranges.COORDINATE, ranges.COORDINATE, ranges.DRIVE_SPEED),
                                f"[start, end, max_speed] with start, end in {ranges.COORDINATE.bounds} m and "
                                f"max_speed in {ranges.DRIVE_SPEED.bounds} m/s")
    if "footprint" in t:
        args["footprint"] = t["footprint"]
        if isinstance(t["footprint"], list):
            for i, p in enumerate(t["footprint"]):
                ctx.limit_items(p, f"robot.footprint[{i}]", (ranges.WHEEL_COORDINATE,) * 2, _WHEEL_IN_RANGE)
    robot = ctx.build("robot", lambda: Robot(wheel_reversal=t.get("wheel_reversal", True), **args))
    return robot, _robot_spec(robot, [key for key in _ROBOT_OPTIONAL if key in t])


def _robot_spec(robot: Robot, optional: list[str]) -> dict:
    """The [robot] table as run: every key, the ``optional`` limits among _ROBOT_OPTIONAL
    (those given), in one order."""
    spec = {"wheels": [list(w) for w in robot.wheels], "wheel_radius": robot.wheel_radius,
            "max_drive_speed": robot.max_drive_speed, "max_steer_rate": robot.max_steer_rate,
            "wheel_reversal": robot.wheel_reversal}
    spec.update({key: getattr(robot, key) for key in _ROBOT_OPTIONAL if key in optional})
    if robot.steer_angle_limits is not None:
        spec["steer_angle_limits"] = [list(pair) for pair in robot.steer_angle_limits]
    if robot.footprint is not None:
        spec["footprint"] = [list(p) for p in robot.footprint]
    if robot.speed_zones is not None:
        spec["speed_zones"] = [list(z) for z in robot.speed_zones]
    return spec


def _imported_limits(ctx: _Context, robot: Robot, spec: dict, path: Path, tables: list, imports: list[_Import]
                     ) -> tuple[Robot, dict]:
    """The robot with the global constraints of its PathPlanner files as chassis limits
    (max_base_speed, max_base_accel, max_yaw_rate; each the tightest of the robot's own and
    the files') and their constraint zones as speed zones (at the arc lengths of ``path``),
    but of a file whose [[path]] table says ``apply_constraints = false``; the spec with
    them, so that the scenario as run needs no file."""
    limits: dict[str, Any] = {}
    zones = list(robot.speed_zones or ())
    for imp in imports:
        key = f"path[{imp.table}]"
        apply = tables[imp.table].get("apply_constraints", True)
        if not isinstance(apply, bool):
            raise ctx.error(f"{key}.apply_constraints", "true or false", apply)
        if not apply:
            continue
        for name, value in imp.path.chassis_limits().items():
            ctx.limit(value, f"{key}.file globalConstraints ({name})", _ROBOT_OPTIONAL[name])
            limits[name] = min(value, limits.get(name, math.inf), getattr(robot, name) or math.inf)
        offset = path.segment_start(imp.first)
        for z in imp.path.zones:
            ctx.limit(z.max_velocity, f"{key}.file constraintZones (maxVelocity)", ranges.DRIVE_SPEED)
            zones.append((offset + z.start, offset + z.end, z.max_velocity))
    if len(zones) > len(robot.speed_zones or ()):
        limits["speed_zones"] = tuple(zones)
    if not limits:
        return robot, spec
    robot = ctx.build("robot", lambda: replace(robot, **limits))
    return robot, _robot_spec(robot, [key for key in _ROBOT_OPTIONAL if key in spec or key in limits])


@dataclass(frozen=True)
class _Import:
    """A [[path]] table of type pathplanner: its index, what the file holds, and the index
    of its first segment in the path."""

    table: int
    path: PathPlannerPath
    first: int


def _path(ctx: _Context, value: object) -> tuple[Path, list[dict], list[_Import]]:
    if not isinstance(value, (list, tuple)):
        raise ctx.error("path", "an array of tables [[path]]", value)
    if not value:
        raise ctx.error("path", "at least one [[path]] segment", [])
    segments: list[Segment] = []
    specs: list[dict] = []
    owner: list[int] = []  # the [[path]] table of each segment
    imports: list[_Import] = []
    budget = _PathBudget(ctx.source)
    for i, item in enumerate(value):
        key = f"path[{i}]"
        if not isinstance(item, dict):
            raise ctx.error(key, "a table [[path]]", item)
        kind = item.get("type", _MISSING)
        if not isinstance(kind, str) or kind not in _SEGMENT_KEYS:
            raise ctx.error(f"{key}.type", 'one of "line", "arc", "bezier", "spline", "pathplanner"', kind)
        ctx.table(item, key, _SEGMENT_KEYS[kind], f"[[path]] of type {kind}")
        if kind == "pathplanner":
            imported = _pathplanner(ctx, item, key, budget)
            imports.append(_Import(i, imported, len(segments)))
            new = [(seg, {"type": "bezier", "points": [list(p) for p in seg.points]}) for seg in imported.segments]
        else:
            if kind in ("bezier", "spline") and isinstance(item.get("points"), list):
                budget.spend_points(len(item["points"]), f"{key}.points")  # before the curve is built
            new = [_segment(ctx, kind, item, key, segments[-1] if segments else None)]
        for seg, spec in new:
            budget.spend_table(seg, key)
            segments.append(seg)
            specs.append(spec)
            owner.append(i)

    def rename(err: InvalidParameter) -> InvalidParameter:
        # the only rule Path adds: a later segment starts where the previous one ends; for
        # the segments built here only a later Bezier's, spline's or file's first point can
        # break it
        m = re.fullmatch(r"segments\[(\d+)\]", err.key)
        if not m:
            return err
        i = owner[int(m.group(1))]
        kind = value[i]["type"]
        where = {"bezier": ".points[0]", "spline": ".points[0]", "pathplanner": ".file"}.get(kind, "")
        return InvalidParameter(f"[{i}]{where}", err.expected, err.found)

    try:
        path = Path(segments, CONTINUITY_TOLERANCE)
    except InvalidParameter as err:
        raise ctx.wrap(rename(err), "path") from None
    if path.length > ranges.MAX_PATH_LENGTH:
        raise ScenarioError(ctx.source, "path", f"a path of at most {ranges.MAX_PATH_LENGTH:g} m",
                            f"one of {path.length:.6g} m")
    return path, specs, imports


class _PathBudget:
    """What one path (of the scenario ``source``) has used so far of ranges.MAX_SEGMENTS,
    and what its curves have used of ranges.MAX_CURVE_POINTS and ranges.MAX_TABLE_INTERVALS;
    a segment beyond any of them is refused."""

    def __init__(self, source: str):
        self.source = source
        self.segments = 0
        self.points = 0
        self.intervals = 0

    @property
    def cubics_left(self) -> int:
        """How many more cubic Beziers the path can take."""
        return min((ranges.MAX_CURVE_POINTS - self.points) // 4, ranges.MAX_SEGMENTS - self.segments)

    def spend_points(self, count: int, key: str) -> None:
        """Count the ``count`` points of the curve at ``key``, refused beyond the limit."""
        if count > ranges.MAX_CURVE_POINTS - self.points:
            raise ScenarioError(self.source, key, f"at most {ranges.MAX_CURVE_POINTS} points over all the curves "
                                f"of the path (Bezier, spline, 4 per PathPlanner cubic; {self.points} before this "
                                "one): split the scenario", f"{count} points")
        self.points += count

    def spend_table(self, segment: Segment, key: str) -> None:
        """Count ``segment`` (built for ``key``) and its arc-length table's intervals."""
        self.segments += 1
        if self.segments > ranges.MAX_SEGMENTS:
            raise ScenarioError(self.source, key, f"a path of at most {ranges.MAX_SEGMENTS} segments ([[path]] "
                                "tables and the cubics of PathPlanner files)", f"segment {self.segments}")
        if isinstance(segment, TabulatedCurve):
            self.intervals += len(segment.table_nodes) - 1
        if self.intervals > ranges.MAX_TABLE_INTERVALS:
            raise ScenarioError(self.source, key, f"curves whose arc-length tables hold at most "
                                f"{ranges.MAX_TABLE_INTERVALS} intervals in all (simpler or fewer curves: "
                                "split the scenario)", f"{self.intervals} with this one")


def _pathplanner(ctx: _Context, item: dict, key: str, budget: _PathBudget) -> PathPlannerPath:
    """A [[path]] table of type pathplanner -> the file's contents (at most as many cubics as
    the path's ``budget`` has room for, coordinates in ranges.COORDINATE, at most
    ranges.MAX_KEYFRAMES keyframes); its warnings go to the context, each prefixed with the
    key and the file name."""
    name = ctx.require(item, "file", f"{key}.file", "a PathPlanner .path file name (a string)")
    if not isinstance(name, str):
        raise ctx.error(f"{key}.file", "a PathPlanner .path file name (a string)", name)
    file = ctx.base_dir / name
    options = {"alliance": item.get("alliance", "blue"), "symmetry": item.get("symmetry", "rotational"),
               "field_size": item.get("field_size", list(FIELD_SIZE))}
    ctx.limit_items(options["field_size"], f"{key}.field_size", (ranges.FIELD_SIZE,) * 2,
                    f"[length, width] in {ranges.FIELD_SIZE.bounds}")
    try:
        imported = load_pathplanner(file, **options, max_segments=budget.cubics_left)
        _check_import(imported)
    except PathPlannerError as err:
        raise ScenarioError(ctx.source, f"{key}.file", message=f"{name}: {err}") from None
    except InvalidParameter as err:
        raise ctx.wrap(err, key) from None
    budget.spend_points(4 * len(imported.segments), f"{key}.file")
    ctx.warnings += [f"{key}.file {name}: {w}" for w in imported.warnings]
    return imported


def _check_import(imported: PathPlannerPath) -> None:
    """Refuse (PathPlannerError) a PathPlanner path with a control point outside
    ranges.COORDINATE (once flipped) or more than ranges.MAX_KEYFRAMES keyframes."""
    for i, seg in enumerate(imported.segments):
        for p in seg.points:
            if any(ranges.COORDINATE.refuses(c) for c in p):
                raise PathPlannerError(f"waypoints[{i}..{i + 1}]", f"control points in {ranges.COORDINATE.bounds} "
                                       "(on the alliance's side of the field)", describe(list(p)))
    if len(imported.keyframes) > ranges.MAX_KEYFRAMES:
        raise PathPlannerError("rotationTargets", f"at most {ranges.MAX_KEYFRAMES - 2} rotation targets (a heading "
                               f"has at most {ranges.MAX_KEYFRAMES} keyframes)", f"{len(imported.keyframes) - 2}")


def _angle(ctx: _Context, table: dict, name: str, prefix: str, default: object = _MISSING,
           rng: ranges.Range = ranges.ANGLE) -> tuple[object, str]:
    """The angle [rad] at ``table[name]``, or at ``table[name + "_deg"]`` in degrees
    (converted; not both), or ``default`` when neither is given; and the key it came from.
    A value outside ``rng`` (in degrees: ranges.DEGREES[rng]) is refused."""
    deg = f"{name}_deg"
    if name in table and deg in table:
        raise ScenarioError(ctx.source, f"{prefix}.{deg}", f"either {name} (rad) or {deg} (degrees)", "both")
    if deg in table:
        ctx.limit(table[deg], f"{prefix}.{deg}", ranges.DEGREES[rng])
        return math.radians(ctx.build(prefix, lambda: check_number(table[deg], deg))), deg
    ctx.limit(table.get(name), f"{prefix}.{name}", rng)
    return table.get(name, default), name


def _segment(ctx: _Context, kind: str, item: dict, key: str, prev: Segment | None) -> tuple[Segment, dict]:
    """One [[path]] table -> segment and its spec. The constructors check the values;
    their errors are re-raised under ``key`` with their parameter names as file keys."""
    rename = {"start": "from", "end": "to"}
    if kind == "bezier":
        points = _curve_points(ctx, ctx.require(item, "points", f"{key}.points", "an array of [x, y] pairs"), key,
                               ranges.MAX_BEZIER_POINTS)
        seg = ctx.build(key, lambda: Bezier(points), rename)
        return seg, {"type": "bezier", "points": [list(p) for p in seg.points]}
    if kind == "spline":
        return _spline(ctx, item, key, prev)

    start: object = [0.0, 0.0]
    ctx.limit_point(item.get("from"), f"{key}.from")
    ctx.limit_point(item.get("to"), f"{key}.to")
    if prev is None:
        start = item.get("from", start)
    else:
        start = list(prev.end)
        if "from" in item:  # accepted only when it repeats the previous end
            given = ctx.build(key, lambda: check_point(item["from"], "from"))
            gap = math.hypot(given[0] - start[0], given[1] - start[1])
            if gap > CONTINUITY_TOLERANCE:
                raise ScenarioError(ctx.source, f"{key}.from", f"the previous segment's end {describe(start)}",
                                    f"{describe(list(given))} ({gap:.3g} m away)")

    if kind == "line":
        to = ctx.require(item, "to", f"{key}.to", POINT)
        seg = ctx.build(key, lambda: Line(start, to), rename)
        spec = {"type": "line", "from": list(seg.start), "to": list(seg.end)}
        if prev is not None:
            del spec["from"]
        return seg, spec

    # arc
    radius = ctx.require(item, "radius", f"{key}.radius", "a finite number > 0")
    ctx.limit(radius, f"{key}.radius", ranges.ARC_RADIUS)
    angle, angle_key = _angle(ctx, item, "angle", key, rng=ranges.ARC_ANGLE)
    if angle is _MISSING:
        raise ctx.error(f"{key}.angle", "a finite number != 0", _MISSING)
    given, direction_key = _angle(ctx, item, "direction", key, None)
    if prev is None:
        direction = 0.0 if given is None else given
    else:
        direction = prev.end_direction
        if given is not None:  # accepted only when it repeats the previous end direction
            given = ctx.build(key, lambda: check_number(given, direction_key))
            if abs(wrap_angle(given - direction)) > CONTINUITY_TOLERANCE:
                raise ScenarioError(
                    ctx.source, f"{key}.{direction_key}",
                    f"the previous segment's end direction {wrap_angle(direction)!r} "
                    "(a later arc continues tangentially; leave direction out)", describe(item[direction_key]))
    rename = {**rename, "angle": angle_key, "direction": direction_key}
    seg = ctx.build(key, lambda: Arc(start, direction, radius, angle), rename)
    spec = {"type": "arc", "from": list(seg.start), "direction": seg.direction,
            "radius": seg.radius, "angle": seg.angle}
    if prev is not None:
        del spec["from"], spec["direction"]
    return seg, spec


def _curve_points(ctx: _Context, value: object, key: str, most: int | None = None) -> list[tuple[float, float]]:
    """The points of a Bezier or spline at ``key``, refused beyond the ranges: at most
    ``most`` of them (None: no limit of its own), coordinates in ranges.COORDINATE. Near-cusps
    and curves too sharp for their arc-length table are refused by the constructors, within
    milliseconds."""
    points = ctx.build(key, lambda: check_points(value, "points"))
    if most is not None and len(points) > most:
        raise ScenarioError(ctx.source, f"{key}.points", f"at most {most} control points "
                            f"(degree {most - 1}; split the curve)", f"{len(points)} points")
    for i, p in enumerate(points):
        ctx.limit_point(list(p), f"{key}.points[{i}]")
    return points


def _spline(ctx: _Context, item: dict, key: str, prev: Segment | None) -> tuple[Segment, dict]:
    """A [[path]] table of type spline: a later one starts along the previous end direction
    unless it gives ``start_direction``."""
    points = _curve_points(ctx, ctx.require(item, "points", f"{key}.points", "an array of [x, y] pairs"), key)
    start, start_key = _angle(ctx, item, "start_direction", key, None)
    end, end_key = _angle(ctx, item, "end_direction", key, None)
    if start is None and prev is not None:
        start = prev.end_direction
    seg = ctx.build(key, lambda: Spline(points, start, end),
                    {"start_direction": start_key, "end_direction": end_key})
    spec = {"type": "spline", "points": [list(p) for p in seg.points]}
    for name, given in zip(("start_direction", "end_direction"), seg.directions):
        if given is not None:
            spec[name] = given
    return seg, spec


def _keyframes(ctx: _Context, value: dict, length: float) -> list[tuple[float, object]]:
    """heading.keyframes -> (s [m], angle) pairs; a fraction of the path ``length`` [m]
    becomes s, an angle in degrees radians."""
    items = ctx.require(value, "keyframes", "heading.keyframes", "an array of keyframe tables")
    if not isinstance(items, list):
        raise ctx.error("heading.keyframes", "an array of keyframe tables ({s = ..., angle = ...})", items)
    if len(items) > ranges.MAX_KEYFRAMES:
        raise ScenarioError(ctx.source, "heading.keyframes", f"at most {ranges.MAX_KEYFRAMES} keyframes",
                            f"{len(items)} keyframes")
    pairs = []
    for i, item in enumerate(items):
        key = f"heading.keyframes[{i}]"
        t = ctx.table(item, key, _KEYFRAME_KEYS, "{s or fraction, angle or angle_deg}")
        where = [k for k in ("s", "fraction") if k in t]
        if len(where) != 1:
            raise ScenarioError(ctx.source, f"{key}.s", "exactly one of s [m] and fraction (of the path length)",
                                f"{'both' if where else 'neither'}")
        if where[0] == "s":
            s = ctx.build(key, lambda: check_number(t["s"], "s", ">= 0"))
            if s > length:
                raise ScenarioError(ctx.source, f"{key}.s", f"an arc length in [0, {length!r}] (the path length)",
                                    describe(t["s"]))
        else:
            f = ctx.build(key, lambda: check_number(t["fraction"], "fraction", ">= 0"))
            if f > 1.0:
                raise ScenarioError(ctx.source, f"{key}.fraction", "a fraction in [0, 1] of the path length",
                                    describe(t["fraction"]))
            s = f * length
        given = f"s = {s!r}" + (f" (fraction {t['fraction']!r})" if where[0] == "fraction" else "")
        if pairs and s <= pairs[-1][0]:
            raise ScenarioError(ctx.source, key, f"an arc length s > {pairs[-1][0]!r} (keyframes in increasing s)",
                                given)
        if pairs and s - pairs[-1][0] < ranges.MIN_KEYFRAME_GAP:
            raise ScenarioError(ctx.source, key, f"an arc length s >= {pairs[-1][0] + ranges.MIN_KEYFRAME_GAP!r} "
                                f"(keyframes at least {ranges.MIN_KEYFRAME_GAP:g} m apart)", given)
        angle, angle_key = _angle(ctx, t, "angle", key)
        if angle is _MISSING:
            raise ctx.error(f"{key}.angle", "a finite number (rad), or angle_deg", _MISSING)
        pairs.append((s, ctx.build(key, lambda: check_number(angle, angle_key))))
    return pairs


def _heading(ctx: _Context, value: object, path: Path, imports: list[_Import]) -> tuple[HeadingProfile, dict]:
    if not isinstance(value, dict):
        raise ctx.error("heading", "a table [heading]", value)
    kind = value.get("type", _MISSING)
    if not isinstance(kind, str) or kind not in _HEADING_KEYS:
        raise ctx.error("heading.type", 'one of "constant", "linear", "smoothstep", "tangent", "keyframes", '
                        '"pathplanner"', kind)
    ctx.table(value, "heading", _HEADING_KEYS[kind], f"[heading] of type {kind}")
    if kind == "constant":
        v, key = _angle(ctx, value, "value", "heading")
        if v is _MISSING:
            raise ctx.error("heading.value", "a finite number", _MISSING)
        h = ctx.build("heading", lambda: ConstantHeading(v), {"value": key})
        return h, {"type": kind, "value": h.value}
    if kind == "tangent":
        v, key = _angle(ctx, value, "offset", "heading", 0.0)
        h = ctx.build("heading", lambda: TangentHeading(path, v), {"offset": key})
        return h, {"type": kind, "offset": h.offset}
    if kind in ("keyframes", "pathplanner"):
        if kind == "pathplanner":
            if len(imports) != 1:
                raise ScenarioError(ctx.source, "heading.type", 'exactly one [[path]] of type "pathplanner" '
                                    'for the heading "pathplanner" (its rotations)', f"{len(imports)}")
            h = imports[0].path.heading(path.segment_start(imports[0].first))
        else:
            pairs = _keyframes(ctx, value, path.length)
            h = ctx.build("heading", lambda: KeyframesHeading(pairs, value.get("blend", "cosine"),
                                                              value.get("shortest", False)))
        return h, {"type": "keyframes", "keyframes": [{"s": s, "angle": a} for s, a in h.keyframes],
                   "blend": h.blend, "shortest": h.shortest}
    a, a_key = _angle(ctx, value, "from", "heading")
    b, b_key = _angle(ctx, value, "to", "heading")
    if a is _MISSING:
        raise ctx.error("heading.from", "a finite number", _MISSING)
    if b is _MISSING:
        raise ctx.error("heading.to", "a finite number", _MISSING)
    cls = LinearHeading if kind == "linear" else SmoothstepHeading
    h = ctx.build("heading", lambda: cls(a, b, path.length, value.get("shortest", False)),
                  {"start": a_key, "end": b_key})
    spec = {"type": kind, "from": h.start, "to": h.end}
    if h.shortest:
        spec["shortest"] = True
    return h, spec


def _faults(ctx: _Context, value: object) -> tuple[Faults, dict]:
    """The optional [faults] table -> Faults and its spec (defaults filled in; dt_min and
    dt_max only when given)."""
    t = ctx.table(value, "faults", _FAULT_KEYS, "[faults]")
    _limit_faults(ctx, t)
    faults = ctx.build("faults", lambda: Faults(**t))
    spec: dict[str, Any] = {"position_noise": faults.position_noise, "heading_noise": faults.heading_noise,
                            "actuator_lag": faults.actuator_lag}
    if faults.dt_min is not None:
        spec["dt_min"], spec["dt_max"] = faults.dt_min, faults.dt_max
    spec["pose_jumps"] = [[float(v) for v in j] for j in faults.pose_jumps]
    spec["invalid_poses"] = [[float(v) for v in span] for span in faults.invalid_poses]
    spec["seed"] = faults.seed
    return faults, spec


_FAULT_RANGES = {"position_noise": ranges.POSITION_NOISE, "heading_noise": ranges.HEADING_NOISE,
                 "actuator_lag": ranges.ACTUATOR_LAG, "dt_min": ranges.PERIOD, "dt_max": ranges.PERIOD}
_JUMP_RANGES = (ranges.EVENT_TIME, ranges.COORDINATE, ranges.COORDINATE, ranges.ANGLE)
_JUMP_IN_RANGE = (f"[t, dx, dy, dtheta] with t in {ranges.EVENT_TIME.bounds}, dx, dy in "
                  f"{ranges.COORDINATE.bounds} and dtheta in {ranges.ANGLE.bounds}")
_SPAN_IN_RANGE = f"[t_start, t_end] in {ranges.EVENT_TIME.bounds}"


def _limit_faults(ctx: _Context, t: dict) -> None:
    """Refuse the [faults] values beyond the ranges (the Faults constructor checks the rest)."""
    for key, rng in _FAULT_RANGES.items():
        ctx.limit(t.get(key), f"faults.{key}", rng)
    for key, rngs, expected in (("pose_jumps", _JUMP_RANGES, _JUMP_IN_RANGE),
                                ("invalid_poses", (ranges.EVENT_TIME,) * 2, _SPAN_IN_RANGE)):
        items = t.get(key)
        for i, item in enumerate(items if isinstance(items, list) else ()):
            ctx.limit_items(item, f"faults.{key}[{i}]", rngs, expected)
    seed, (lo, hi) = t.get("seed"), ranges.SEED_RANGE
    if isinstance(seed, int) and not isinstance(seed, bool) and not lo <= seed <= hi:
        raise ctx.error("faults.seed", "an integer in [-2**63, 2**63 - 1] (a TOML integer)", seed)


# -- the scenario ---------------------------------------------------------------

@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Build it with :func:`load_scenario`, :func:`parse_scenario`
    or :func:`scenario_from_dict`. ``spec`` is the normalised scenario (every default
    filled in, numbers as floats); two scenarios are equal when their specs are.

    name: the scenario's name (outputs, figure titles).  robot: wheel layout and bounds.
    path: the desired path.  heading: the desired heading profile.  gains: the controller
    gains.  dt: control period [s]; t_max: simulated time limit [s]; start: pose of Q in the
    world frame, or None for the path start with theta_d(0); faults: the ``[faults]``
    table, or None when the file has none; warnings: what the file asks that is not applied
    (e.g. a PathPlanner file's velocity limits and event markers), one sentence each;
    position_tolerance [m], heading_tolerance [rad]: how close to the end pose the robot must
    be for the end to count as reached (:func:`steerpath.sim.simulate`); plant: ``"kinematic"``
    or ``"mujoco"`` (:mod:`steerpath.physics`), with its ``physics``
    (:class:`~steerpath.physics.PhysicsParameters`) and ``feedback`` (``"truth"``: the
    controller sees the true pose; ``"odometry"``: the pose integrated from the wheel joints);
    latency [s]: ``[controller] latency``, None when not given (see :meth:`run_latency`);
    steering_delay [s]: ``[controller] steering_delay``, None when not given (see
    :meth:`run_steering_delay`).
    """

    name: str
    robot: Robot = field(compare=False)
    path: Path = field(compare=False)
    heading: HeadingProfile = field(compare=False)
    gains: Gains = field(compare=False)
    start: Pose2d | None = field(compare=False)
    dt: float = field(compare=False)
    t_max: float = field(compare=False)
    spec: dict = field(repr=False)
    faults: Faults | None = field(default=None, compare=False)
    warnings: tuple[str, ...] = field(default=(), compare=False)
    position_tolerance: float = field(default=POSITION_TOLERANCE, compare=False)
    heading_tolerance: float = field(default=HEADING_TOLERANCE, compare=False)
    plant: str = field(default="kinematic", compare=False)
    feedback: str = field(default="truth", compare=False)
    physics: Any = field(default=None, compare=False)
    latency: float | None = field(default=None, compare=False)
    steering_delay: float | None = field(default=None, compare=False)

    def __hash__(self) -> int:
        return hash(self.to_toml())

    def to_toml(self) -> str:
        """The normalised scenario as TOML text; :func:`parse_scenario` reads it back to an
        equal scenario (floats are written with ``repr``, so they round-trip exactly)."""
        return spec_to_toml(self.spec)

    def run_latency(self, plant=None) -> float:
        """The controller's latency compensation [s] in a run on ``plant``: ``[controller]
        latency`` when given, else the physics plant's own lag (:meth:`MujocoPlant.lag
        <steerpath.physics.MujocoPlant.lag>`), 0 on the kinematic plant (which does each
        command at once) and on any plant without ``lag(dt)``."""
        return self._timing(self.latency, plant, "lag")

    def run_steering_delay(self, plant=None) -> float:
        """The delay [s] of the steering set-points in a run on ``plant``: ``[controller]
        steering_delay`` when given, else the physics plant's own (:meth:`MujocoPlant.steering_delay
        <steerpath.physics.MujocoPlant.steering_delay>`: how much later its drives do their
        commands than its steering), 0 on the kinematic plant and on any plant without
        ``steering_delay(dt)``."""
        return self._timing(self.steering_delay, plant, "steering_delay")

    def timing_filters(self, plant=None, inner=None) -> tuple:
        """The pose and command filters of a run on ``plant``: a
        :class:`~steerpath.filters.LatencyCompensation` by :meth:`run_latency` around the pose
        filter ``inner`` (None: none), and a :class:`~steerpath.filters.SteeringDelay` by
        :meth:`run_steering_delay`; where a time is 0, ``inner`` and None."""
        from .filters import LatencyCompensation, SteeringDelay

        latency, delay = self.run_latency(plant), self.run_steering_delay(plant)
        return (LatencyCompensation(latency, inner, self.robot) if latency > 0.0 else inner,
                SteeringDelay(delay) if delay > 0.0 else None)

    def _timing(self, given: float | None, plant, method: str) -> float:
        """``given`` [s] when not None, else ``plant``'s ``method(dt)``, else 0."""
        if given is not None:
            return given
        own = getattr(plant, method, None)
        return own(self.dt) if callable(own) else 0.0

    def run(self, progress: Callable[[float, float], None] | None = None, recorder=None,
            should_stop: Callable[[], bool] | None = None, controller=None, name: str | None = None,
            plant=None):
        """Simulate the closed loop (:func:`steerpath.sim.simulate`) -> SimulationResult.
        ``progress``: called as ``progress(s, length)`` [m] about every 1000 steps.
        ``recorder``: a :class:`steerpath.sim.Recorder` to stream the rows into.
        ``should_stop``: polled every period; True ends the run there, marked incomplete.
        ``controller``: replaces the steerpath follower (e.g. a baseline,
        :mod:`steerpath.baselines`); ``name``: the result's name (default the scenario's);
        ``plant``: drives this plant instead of the one ``[plant]`` makes (e.g. a
        :class:`~steerpath.physics.MujocoPlant` to read afterwards), with the same latency
        compensation and steering delay (:meth:`run_latency`, :meth:`run_steering_delay`)."""
        from .sim import simulate

        pose_filter = None
        if plant is None and self.plant == "mujoco":
            from .physics import JointOdometry, MujocoPlant

            plant = MujocoPlant(self.robot, self.physics)
            pose_filter = JointOdometry(self.robot, plant) if self.feedback == "odometry" else None
        pose_filter, command_filter = self.timing_filters(plant, pose_filter)
        result = simulate(self.robot, self.path, self.heading, self.gains, self.start,
                          self.dt, self.t_max, self.name if name is None else name, progress,
                          controller=controller, recorder=recorder,
                          faults=self.faults, should_stop=should_stop,
                          position_tolerance=self.position_tolerance, heading_tolerance=self.heading_tolerance,
                          plant=plant, pose_filter=pose_filter, command_filter=command_filter)
        for part in (plant, pose_filter, command_filter):
            if part is not None:
                result.extra.update(part.summary())
        return result


# -- writing --------------------------------------------------------------------

def _toml_string(value: str) -> str:
    out = []
    for ch in value:
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch in "\b\t\n\f\r":
            out.append({"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_float(value: float) -> str:
    if not math.isfinite(value):
        return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan")
    return repr(float(value))  # always has a "." or an exponent: a TOML float


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _toml_float(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):  # an inline table
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {value!r} as a TOML value")


def _toml_table(header: str, table: dict) -> list[str]:
    return [header] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]


def spec_to_toml(spec: dict) -> str:
    """TOML text for a normalised scenario spec (the schema of docs/scenario.md)."""
    lines = [f"name = {_toml_value(spec['name'])}", ""]
    lines += _toml_table("[robot]", spec["robot"]) + [""]
    for seg in spec["path"]:
        lines += _toml_table("[[path]]", seg) + [""]
    lines += _toml_table("[heading]", spec["heading"]) + [""]
    for section in ("start", "controller", "sim", "faults", "plant"):
        if section in spec:
            lines += _toml_table(f"[{section}]", spec[section]) + [""]
    return "\n".join(lines[:-1]) + "\n"


__all__ = ["CONTINUITY_TOLERANCE", "Scenario", "ScenarioError", "load_scenario", "parse_scenario",
           "scenario_from_dict", "spec_to_toml"]
