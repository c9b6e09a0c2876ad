"""Scenario files: TOML -> validated objects, and back (INTERFACE.md "Scenario file").

A scenario names a robot, a path of one or more segments, a desired heading profile
theta_d(s), an optional start pose, controller gains and simulation settings. Units are
SI (m, rad, s), frames REP-103 (x forward, y left, angles counter-clockwise).

Validation is strict: unknown keys (with the nearest valid key suggested), missing keys,
wrong types (a boolean is not a number), NaN/inf and out-of-range values are refused with
a :class:`ScenarioError` whose one-line message names the file and the key path, e.g.
``robot.max_drive_speed``, ``path[2].radius`` (0-based index of the ``[[path]]`` table),
``heading.to``, ``controller.k2``, ``start.pose``, ``sim.dt``. This module checks the
structure and the types; the range and geometry rules are those of the core constructors
(:class:`~steerpath.robot.Robot`, :class:`~steerpath.follower.Gains`, the segments and
:class:`~steerpath.paths.Path`), whose errors are re-raised under the key path.

Path building: the first segment starts at its ``from`` (default [0, 0]); a first arc also
takes ``direction``, its start tangent angle [rad] (default 0). Every later segment starts
at the previous segment's end (tolerance :data:`CONTINUITY_TOLERANCE`):

* a later ``line`` may repeat ``from``, accepted only when it equals the previous end;
* a later ``bezier``'s first control point must equal the previous end;
* a later ``arc`` continues tangentially from the previous end, along the previous end
  tangent. It may repeat ``from`` (accepted only when equal to the previous end) and
  ``direction`` (accepted only when equal, modulo 2 pi, to the previous end direction);
  anything else is refused rather than silently ignored, since an arc cannot start at a
  corner.

Repeated ``from`` / ``direction`` keys of later segments carry no information, so the
normalised :attr:`Scenario.spec` leaves them out, and later segments are built from the
previous end exactly. The spec holds every default filled in (first segment ``from`` and
``direction``, ``robot.wheel_reversal``, the tangent heading ``offset``, ``controller``,
``sim`` and ``name``) with all numbers as floats; ``start`` is absent when not given.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any, Callable

from .errors import InvalidParameter
from .follower import Gains
from .geometry import Pose2d, wrap_angle
from .heading import (ConstantHeading, HeadingProfile, LinearHeading, SmoothstepHeading,
                      TangentHeading)
from .paths import Arc, Bezier, Line, Path, Segment
from .robot import Robot

#: largest gap [m] (and tangent mismatch [rad]) accepted between consecutive segments
CONTINUITY_TOLERANCE = 1e-9

_MISSING = object()

_TOP_KEYS = ("name", "robot", "path", "heading", "start", "controller", "sim")
_ROBOT_KEYS = ("wheels", "wheel_radius", "max_drive_speed", "max_steer_rate", "wheel_reversal")
_SEGMENT_KEYS = {
    "line": ("type", "from", "to"),
    "arc": ("type", "from", "direction", "radius", "angle"),
    "bezier": ("type", "points"),
}
_HEADING_KEYS = {
    "constant": ("type", "value"),
    "linear": ("type", "from", "to"),
    "smoothstep": ("type", "from", "to"),
    "tangent": ("type", "offset"),
}
_CONTROLLER_DEFAULTS = {"k1": 1.0, "k2": 0.5, "k3": 1.0, "epsilon": 0.05}
_SIM_DEFAULTS = {"dt": 0.01, "t_max": 600.0}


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
        body = self.message if self.message is not None else (
            f"expected {self.expected}, found {self.found if isinstance(self.found, str) else _show(self.found)}")
        return f"{self.source}: {self.key}: {body}" if self.key else f"{self.source}: {body}"

    def __reduce__(self):
        return (type(self), (self.source, self.key, self.expected, self.found, self.message))

    def within(self, prefix: str) -> "ScenarioError":
        """The same error with its key placed under ``prefix``."""
        key = InvalidParameter(self.key, self.expected, self.found).within(prefix).key
        return ScenarioError(self.source, key, self.expected, self.found, self.message)


def _show(value: object) -> str:
    """A short TOML-like description of a value found in a file."""
    if value is _MISSING:
        return "no value (required key missing)"
    if isinstance(value, str):
        return f"{_toml_string(value)} (a string)"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, float):
        return _toml_float(value) if math.isfinite(value) else str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, (list, tuple)):
        inner = ", ".join(_show(v) if isinstance(v, (list, tuple)) else _show_plain(v) for v in value)
        return f"[{inner}]"
    return f"{value} (a {type(value).__name__})"


def _show_plain(value: object) -> str:
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, dict):
        return "{...}"
    return _show(value)


def _float(value: int | float) -> float:
    """float(value), with an integer too large for a float read as +-inf (refused later)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


class _Context:
    """Error factory for one source."""

    def __init__(self, source: str):
        self.source = source

    def error(self, key: str, expected: str, found: object) -> ScenarioError:
        return ScenarioError(self.source, key, expected, _show(found))

    def wrap(self, err: InvalidParameter, prefix: str | None) -> ScenarioError:
        key = err.within(prefix).key if prefix else err.key
        found = err.found if isinstance(err.found, str) else _show(err.found)
        return ScenarioError(self.source, key, err.expected, found)

    def table(self, value: object, key: str, allowed: tuple[str, ...], what: str) -> dict:
        """``value`` as a table whose keys are all in ``allowed``."""
        if not isinstance(value, dict):
            raise self.error(key, f"a table {what}", value)
        for k in value:
            if k not in allowed:
                path = f"{key}.{k}" if key else k
                close = difflib.get_close_matches(k, allowed, n=1, cutoff=0.6)
                hint = f"did you mean {close[0]}?" if close else f"valid keys: {', '.join(allowed)}"
                raise ScenarioError(self.source, path, f"one of {', '.join(allowed)}", k,
                                    message=f"unknown key ({hint})")
        return value

    def number(self, table: dict, key: str, path: str, expected: str, default: object = _MISSING) -> float:
        """A number (int or float, not bool) at ``table[key]``; finiteness is left to the caller."""
        value = table.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(path, expected, value)
        return _float(value)

    def finite_positive(self, table: dict, key: str, path: str, unit: str, default: object = _MISSING) -> float:
        v = self.number(table, key, path, f"a number > 0 [{unit}]", default)
        if not math.isfinite(v) or v <= 0.0:
            raise self.error(path, f"a finite number > 0 [{unit}]", v)
        return v

    def numbers(self, value: object, path: str, count: int, expected: str) -> list[float]:
        """A list of ``count`` numbers (finiteness left to the caller)."""
        if (not isinstance(value, (list, tuple)) or len(value) != count
                or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in value)):
            raise self.error(path, expected, value)
        return [_float(c) for c in value]


# -- parsing ------------------------------------------------------------------

def load_scenario(path) -> Scenario:
    """Read and validate the scenario file at ``path``; ``name`` defaults to the file stem."""
    source = str(path)
    try:
        raw = FilePath(path).read_bytes()
    except FileNotFoundError:
        raise ScenarioError(source, "", message="no such file") from None
    except IsADirectoryError:
        raise ScenarioError(source, "", message="is a directory, not a scenario file") from None
    except OSError as exc:
        raise ScenarioError(source, "", message=f"cannot read ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ScenarioError(source, f"line {line}", message="not UTF-8 text") from None
    return parse_scenario(text, source, default_name=FilePath(path).stem)


def parse_scenario(text: str, source: str = "<string>", *, default_name: str = "scenario") -> Scenario:
    """Validate the TOML scenario ``text``; ``source`` names it in error messages."""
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
    return scenario_from_dict(data, source, default_name=default_name)


def scenario_from_dict(data: dict, source: str = "<dict>", *, default_name: str = "scenario") -> Scenario:
    """Validate a scenario given as the dict a TOML file loads to."""
    ctx = _Context(source)
    ctx.table(data, "", _TOP_KEYS, "(the scenario)")
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise ctx.error("name", "a string", name)

    robot, robot_spec = _robot(ctx, data.get("robot", _MISSING))
    path, path_spec = _path(ctx, data.get("path", _MISSING))
    heading, heading_spec = _heading(ctx, data.get("heading", _MISSING), path)

    spec: dict[str, Any] = {"name": name, "robot": robot_spec, "path": path_spec, "heading": heading_spec}
    start = None
    if "start" in data:
        t = ctx.table(data["start"], "start", ("pose",), "[start]")
        pose = ctx.numbers(t.get("pose", _MISSING), "start.pose", 3, "[x, y, theta] (three numbers)")
        if not all(math.isfinite(c) for c in pose):
            raise ctx.error("start.pose", "finite numbers [x, y, theta]", pose)
        start = Pose2d(*pose)
        spec["start"] = {"pose": pose}

    t = ctx.table(data.get("controller", {}), "controller", tuple(_CONTROLLER_DEFAULTS), "[controller]")
    k = {key: ctx.number(t, key, f"controller.{key}", "a number", default)
         for key, default in _CONTROLLER_DEFAULTS.items()}
    try:
        gains = Gains(along_track=k["k1"], approach_sine=k["k2"], heading=k["k3"], boundary_layer=k["epsilon"])
    except InvalidParameter as err:
        raise ctx.wrap(err, "controller") from None
    spec["controller"] = k

    t = ctx.table(data.get("sim", {}), "sim", tuple(_SIM_DEFAULTS), "[sim]")
    dt = ctx.finite_positive(t, "dt", "sim.dt", "s", _SIM_DEFAULTS["dt"])
    t_max = ctx.finite_positive(t, "t_max", "sim.t_max", "s", _SIM_DEFAULTS["t_max"])
    spec["sim"] = {"dt": dt, "t_max": t_max}

    return Scenario(name, robot, path, heading, gains, start, dt, t_max, spec)


def _robot(ctx: _Context, value: object) -> tuple[Robot, dict]:
    t = ctx.table(value, "robot", _ROBOT_KEYS, "[robot]")
    wheels = t.get("wheels", _MISSING)
    if not isinstance(wheels, (list, tuple)):
        raise ctx.error("robot.wheels", "an array of [x, y] pairs [m]", wheels)
    for i, w in enumerate(wheels):
        ctx.numbers(w, f"robot.wheels[{i}]", 2, "a pair of numbers [x, y] [m]")
    args = {}
    for key, unit in (("wheel_radius", "m"), ("max_drive_speed", "m/s"), ("max_steer_rate", "rad/s")):
        args[key] = ctx.number(t, key, f"robot.{key}", f"a number > 0 [{unit}]")
    reversal = t.get("wheel_reversal", True)
    if not isinstance(reversal, bool):
        raise ctx.error("robot.wheel_reversal", "true or false", reversal)
    try:
        robot = Robot(wheels=wheels, wheel_reversal=reversal, **args)
    except InvalidParameter as err:
        raise ctx.wrap(err, "robot") from None
    spec = {"wheels": [list(w) for w in robot.wheels], "wheel_radius": robot.wheel_radius,
            "max_drive_speed": robot.max_drive_speed, "max_steer_rate": robot.max_steer_rate,
            "wheel_reversal": robot.wheel_reversal}
    return robot, spec


def _point(ctx: _Context, value: object, path: str) -> list[float]:
    return ctx.numbers(value, path, 2, "a pair of numbers [x, y] [m]")


def _path(ctx: _Context, value: object) -> tuple[Path, list[dict]]:
    if value is _MISSING:
        raise ctx.error("path", "one or more [[path]] tables", value)
    if not isinstance(value, (list, tuple)):
        raise ctx.error("path", "an array of tables [[path]]", value)
    if not value:
        raise ctx.error("path", "at least one [[path]] segment", "an empty array")
    segments: list[Segment] = []
    specs: list[dict] = []
    for i, item in enumerate(value):
        key = f"path[{i}]"
        if not isinstance(item, dict):
            raise ctx.error(key, "a table [[path]]", item)
        kind = item.get("type", _MISSING)
        if kind not in _SEGMENT_KEYS:
            raise ctx.error(f"{key}.type", 'one of "line", "arc", "bezier"', kind)
        ctx.table(item, key, _SEGMENT_KEYS[kind], f"[[path]] of type {kind}")
        prev = segments[-1] if segments else None
        try:
            seg, spec = _segment(ctx, kind, item, key, prev)
        except InvalidParameter as err:
            if isinstance(err, ScenarioError):
                raise
            raise ctx.wrap(err, key) from None
        segments.append(seg)
        specs.append(spec)
    try:
        path = Path(segments, CONTINUITY_TOLERANCE)
    except InvalidParameter as err:
        # the only rule Path adds: a later segment starts where the previous one ends;
        # for the segments built here only a later Bezier's first point can break it
        m = re.fullmatch(r"path\[(\d+)\]", err.key)
        key = f"{err.key}.points[0]" if m and specs[int(m.group(1))]["type"] == "bezier" else err.key
        raise ScenarioError(ctx.source, key, err.expected, err.found) from None
    return path, specs


def _segment(ctx: _Context, kind: str, item: dict, key: str, prev: Segment | None) -> tuple[Segment, dict]:
    if kind == "bezier":
        points = item.get("points", _MISSING)
        if not isinstance(points, (list, tuple)):
            raise ctx.error(f"{key}.points", "an array of [x, y] control points [m]", points)
        pts = [_point(ctx, p, f"{key}.points[{j}]") for j, p in enumerate(points)]
        return Bezier(pts), {"type": "bezier", "points": pts}

    start = None
    if "from" in item:
        start = _point(ctx, item["from"], f"{key}.from")
    if prev is not None:
        end = list(prev.end)
        if start is not None:
            if not all(math.isfinite(c) for c in start):
                raise ctx.error(f"{key}.from", "finite numbers", start)
            gap = math.hypot(start[0] - end[0], start[1] - end[1])
            if gap > CONTINUITY_TOLERANCE:
                raise ScenarioError(ctx.source, f"{key}.from", f"the previous segment's end {_show(end)}",
                                    f"{_show(start)} ({gap:.3g} m away)")
        start = end
    elif start is None:
        start = [0.0, 0.0]

    if kind == "line":
        to = _point(ctx, item.get("to", _MISSING), f"{key}.to")
        try:
            seg = Line(start, to)
        except InvalidParameter as err:  # Line names its points start / end
            raise ctx.wrap(InvalidParameter({"start": "from", "end": "to"}.get(err.key, err.key),
                                            err.expected, err.found), key) from None
        spec = {"type": "line", "from": list(seg.start), "to": list(seg.end)}
        if prev is not None:
            del spec["from"]
        return seg, spec

    # arc
    radius = ctx.number(item, "radius", f"{key}.radius", "a number > 0 [m]")
    angle = ctx.number(item, "angle", f"{key}.angle", "a number != 0 [rad] (the signed turning angle)")
    if prev is None:
        direction = ctx.number(item, "direction", f"{key}.direction", "a number [rad]", 0.0)
    else:
        direction = prev.end_direction
        if "direction" in item:
            given = ctx.number(item, "direction", f"{key}.direction", "a number [rad]")
            if not (math.isfinite(given) and abs(wrap_angle(given - direction)) <= CONTINUITY_TOLERANCE):
                raise ScenarioError(
                    ctx.source, f"{key}.direction",
                    f"the previous segment's end direction {wrap_angle(direction)!r} "
                    "(a later arc continues tangentially; leave direction out)", _show(given))
    seg = Arc(start, direction, radius, angle)
    spec = {"type": "arc", "from": list(seg.start), "direction": seg.direction,
            "radius": seg.radius, "angle": seg.angle}
    if prev is not None:
        del spec["from"], spec["direction"]
    return seg, spec


def _heading(ctx: _Context, value: object, path: Path) -> tuple[HeadingProfile, dict]:
    if not isinstance(value, dict):
        raise ctx.error("heading", "a table [heading]", value)
    kind = value.get("type", _MISSING)
    if kind not in _HEADING_KEYS:
        raise ctx.error("heading.type", 'one of "constant", "linear", "smoothstep", "tangent"', kind)
    ctx.table(value, "heading", _HEADING_KEYS[kind], f"[heading] of type {kind}")
    try:
        if kind == "constant":
            v = ctx.number(value, "value", "heading.value", "a number [rad]")
            return ConstantHeading(v), {"type": kind, "value": v}
        if kind == "tangent":
            offset = ctx.number(value, "offset", "heading.offset", "a number [rad]", 0.0)
            return TangentHeading(path, offset), {"type": kind, "offset": offset}
        a = ctx.number(value, "from", "heading.from", "a number [rad]")
        b = ctx.number(value, "to", "heading.to", "a number [rad]")
        cls = LinearHeading if kind == "linear" else SmoothstepHeading
        return cls(a, b, path.length), {"type": kind, "from": a, "to": b}
    except InvalidParameter as err:
        if isinstance(err, ScenarioError):
            raise
        raise ctx.wrap(err, "heading") from None


# -- the scenario ---------------------------------------------------------------

@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Build it with :func:`load_scenario`, :func:`parse_scenario`
    or :func:`scenario_from_dict`. ``spec`` is the normalised scenario (every default
    filled in, numbers as floats); two scenarios are equal when their specs are.

    dt: control period [s]; t_max: simulated time limit [s]; start: pose of Q in the
    world frame, or None for the path start with theta_d(0).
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

    def __hash__(self) -> int:
        return hash(self.to_toml())

    def to_toml(self) -> str:
        """The normalised scenario as TOML text; :func:`parse_scenario` reads it back to an
        equal scenario (floats are written with ``repr``, so they round-trip exactly)."""
        return spec_to_toml(self.spec)

    def run(self, progress: Callable[[float, float], None] | None = None, recorder=None):
        """Simulate the closed loop (:func:`steerpath.sim.simulate`) -> SimulationResult.
        ``recorder``: a :class:`steerpath.sim.Recorder` to stream the rows into."""
        from .sim import simulate

        return simulate(self.robot, self.path, self.heading, self.gains, self.start,
                        self.dt, self.t_max, self.name, progress, recorder=recorder,
                        faults=getattr(self, "faults", None))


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
    raise TypeError(f"cannot write {value!r} as a TOML value")


def _toml_table(header: str, table: dict) -> list[str]:
    return [header] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]


def spec_to_toml(spec: dict) -> str:
    """TOML text for a normalised scenario spec (the schema of INTERFACE.md)."""
    lines = [f"name = {_toml_value(spec['name'])}", ""]
    lines += _toml_table("[robot]", spec["robot"]) + [""]
    for seg in spec["path"]:
        lines += _toml_table("[[path]]", seg) + [""]
    lines += _toml_table("[heading]", spec["heading"]) + [""]
    for section in ("start", "controller", "sim"):
        if section in spec:
            lines += _toml_table(f"[{section}]", spec[section]) + [""]
    return "\n".join(lines[:-1]) + "\n"


__all__ = ["CONTINUITY_TOLERANCE", "Scenario", "ScenarioError", "load_scenario", "parse_scenario",
           "scenario_from_dict", "spec_to_toml"]
