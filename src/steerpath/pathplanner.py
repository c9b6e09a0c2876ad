"""PathPlanner ``.path`` files (the 2025 format and the older "1.0" one) as steerpath objects.

PathPlanner (pathplanner.dev) stores a path as JSON: ``waypoints``, each an ``anchor`` with
a ``prevControl`` and a ``nextControl`` (x, y in metres, field frame with the blue-alliance
origin, REP-103 like steerpath's world frame); ``rotationTargets`` at waypoint-relative
positions (``waypointRelativePos`` p: segment floor(p), curve parameter p - floor(p)) with
``rotationDegrees``; a ``goalEndState`` (``velocity`` m/s, ``rotation`` deg); the starting
rotation in ``idealStartingState`` (2025) or ``previewStartingState`` (1.0); constraints,
constraint zones, event markers and, in 2025, point-towards zones.

What maps: waypoint pair i -> the cubic Bezier [anchor_i, nextControl_i, prevControl_i+1,
anchor_i+1]; the starting rotation, the rotation targets and the goal end rotation ->
keyframes (s, theta) blended by cosine in distance, the short way (PathPlanner's
``cosineInterpolate`` of ``Rotation2d.interpolate``); the first anchor and the starting
rotation -> the default start pose; ``globalConstraints`` -> chassis limits of the robot
(:meth:`PathPlannerPath.chassis_limits`: maxVelocity, maxAcceleration, maxAngularVelocity and
maxAngularAcceleration as max_base_speed, max_base_accel, max_yaw_rate and max_yaw_accel);
constraint zones (their maxVelocity, as arc-length ranges) -> the robot's speed zones. Parsed
and returned, but not applied by a run: a maxAngularAcceleration of 0, the zones' other constraints, end and start velocities, event markers (names at arc lengths), point-towards zones; each one present
gives a warning. A hook (the tangent turning by more than
:data:`HOOK_TURN` within :data:`HOOK_LENGTH` of an end, the control point beside or behind
the anchor) gives a warning too. Warnings are returned as strings (``warnings``), not
raised or printed.

Red alliance: ``alliance="red"`` flips every position and rotation the way PathPlannerLib's
``FlippingUtil`` does, for a field of ``field_size`` = (length, width) [m] (default
PathPlannerLib's 16.54 x 8.07 m; the 2025 field is 17.548 x 8.052 m): ``"rotational"``
symmetry (PathPlannerLib's default) (x, y, theta) -> (L - x, W - y, theta - pi),
``"mirrored"`` (x, y, theta) -> (L - x, y, pi - theta).

The only I/O is reading the file in :func:`load_pathplanner`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Sequence

from .bezier import Bezier
from .errors import InvalidParameter, check_number, describe, is_number
from .files import FileRefused, read_regular_file
from .geometry import Pose2d
from .heading import KeyframesHeading
from .paths import HOOK_LENGTH, HOOK_TURN, Path, end_turn

#: PathPlannerLib's default field size (FlippingUtil.fieldSizeX, fieldSizeY) [m]
FIELD_SIZE = (16.54, 8.07)

SYMMETRIES = ("rotational", "mirrored")
ALLIANCES = ("blue", "red")


class PathPlannerError(InvalidParameter):
    """A ``.path`` file that cannot be read as a PathPlanner path: ``key`` is the place in
    the JSON (e.g. ``waypoints[2].anchor.x``), ``expected`` and ``found`` as for
    :class:`~steerpath.errors.InvalidParameter`."""


@dataclass(frozen=True)
class SpeedZone:
    """A constraint zone of the file: from ``start`` to ``end`` [m] of arc length, the
    robot's speed limited to ``max_velocity`` [m/s]."""

    start: float
    end: float
    max_velocity: float


@dataclass(frozen=True)
class PathPlannerPath:
    """A PathPlanner path as steerpath objects; units m, rad, s; field frame.

    segments: one cubic :class:`~steerpath.bezier.Bezier` per pair of waypoints.
    keyframes: (s [m], theta [rad]) of the starting rotation, the rotation targets and the
        goal end rotation, in order (see :meth:`heading`).
    start_pose: the first anchor with the starting rotation.
    max_velocity: ``globalConstraints.maxVelocity`` [m/s], None when unlimited or absent.
    zones: the constraint zones as :class:`SpeedZone` ranges of arc length (a scenario
        applies them as speed zones).
    start_velocity, end_velocity: the ideal starting and goal end velocities [m/s].
    markers: (name, s [m]) of each event marker.
    version: the file's format, ``"2025"`` or ``"1.0"``.
    warnings: what was ignored or looks wrong, one sentence each.
    max_acceleration [m/s^2], max_angular_velocity [rad/s], max_angular_acceleration
        [rad/s^2]: the rest of ``globalConstraints`` (None when unlimited or absent).
    """

    segments: tuple[Bezier, ...]
    keyframes: tuple[tuple[float, float], ...]
    start_pose: Pose2d
    max_velocity: float | None
    zones: tuple[SpeedZone, ...]
    start_velocity: float
    end_velocity: float
    markers: tuple[tuple[str, float], ...]
    version: str
    warnings: tuple[str, ...]
    max_acceleration: float | None = None
    max_angular_velocity: float | None = None
    max_angular_acceleration: float | None = None

    def chassis_limits(self) -> dict[str, float]:
        """The global constraints a robot takes on, by its limit names: max_base_speed
        [m/s], max_base_accel [m/s^2], max_yaw_rate [rad/s], max_yaw_accel [rad/s^2] (those
        the file gives; a maxAngularAcceleration of 0 none)."""
        pairs = (("max_base_speed", self.max_velocity), ("max_base_accel", self.max_acceleration),
                 ("max_yaw_rate", self.max_angular_velocity), ("max_yaw_accel", self.max_angular_acceleration))
        return {key: value for key, value in pairs if value is not None and value > 0.0}

    def path(self) -> Path:
        """The segments chained into a :class:`~steerpath.paths.Path`."""
        return Path(self.segments)

    def heading(self, offset: float = 0.0) -> KeyframesHeading:
        """The keyframes as a cosine-blended, shortest-way :class:`KeyframesHeading`, moved
        by ``offset`` [m] along s (where this path starts in a longer one)."""
        return KeyframesHeading([(s + offset, theta) for s, theta in self.keyframes], "cosine", shortest=True)


def load_pathplanner(file, alliance: str = "blue", symmetry: str = "rotational",
                     field_size: Sequence[float] = FIELD_SIZE, max_segments: int | None = None) -> PathPlannerPath:
    """Read the ``.path`` ``file`` (a path-like) and convert it (see :func:`parse_pathplanner`
    for ``alliance``, ``symmetry``, ``field_size`` and ``max_segments``). Only a regular file of
    at most :data:`~steerpath.files.MAX_FILE_BYTES` is read (a FIFO or a device is refused
    without reading from it, :func:`steerpath.files.read_regular_file`), as UTF-8 (a leading
    byte order mark skipped). A file that cannot be read or is not JSON raises
    :class:`PathPlannerError` with key ``""``."""
    try:
        text = read_regular_file(file, "PathPlanner .path file").decode("utf-8-sig")
    except FileRefused as exc:
        raise PathPlannerError("", "a PathPlanner .path file", str(exc)) from None
    except UnicodeDecodeError as exc:
        raise PathPlannerError("", "UTF-8 text", f"an undecodable byte at offset {exc.start}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PathPlannerError("", "JSON", f"{exc.msg} at line {exc.lineno}, column {exc.colno}") from None
    except RecursionError:
        raise PathPlannerError("", "JSON", "arrays or objects nested too deeply") from None
    except ValueError:  # an integer of over 4300 digits
        raise PathPlannerError("", "JSON", "an integer too long to read (more than 4300 digits)") from None
    return parse_pathplanner(data, alliance, symmetry, field_size, max_segments)


def parse_pathplanner(data: Any, alliance: str = "blue", symmetry: str = "rotational",
                      field_size: Sequence[float] = FIELD_SIZE, max_segments: int | None = None) -> PathPlannerPath:
    """Convert the JSON object ``data`` of a ``.path`` file (module docstring).

    alliance: ``"blue"`` (as drawn) or ``"red"`` (flipped to the other side of the field).
    symmetry: ``"rotational"`` or ``"mirrored"``, the field's symmetry for ``"red"``.
    field_size: (length, width) [m] of the field, for ``"red"``.
    max_segments: most cubics (waypoints less one) accepted, refused before any is built
        (None: no limit).
    """
    flip = _flipper(alliance, symmetry, field_size)
    top = _object(data, "")
    version = _version(top.get("version", None))
    warnings: list[str] = []
    waypoints = _array(top, "waypoints", "")
    if len(waypoints) < 2:
        raise PathPlannerError("waypoints", "at least 2 waypoints", f"{len(waypoints)}")
    if max_segments is not None and len(waypoints) - 1 > max_segments:
        raise PathPlannerError("waypoints", f"at most {max_segments + 1} waypoints (the path has room for "
                               f"{max_segments} more cubics)", f"{len(waypoints)}")
    segments = _segments(waypoints, flip)
    starts = [0.0]
    for seg in segments:
        starts.append(starts[-1] + seg.length)

    def arc_length(pos: float, key: str) -> float:
        p = _check(pos, key)
        p = min(max(p, 0.0), float(len(segments)))
        i = min(int(p), len(segments) - 1)
        return starts[i] + segments[i].arc_length_at(p - i)

    start_rotation, start_velocity = _starting_state(top, version, warnings)
    goal = _object(top.get("goalEndState"), "goalEndState")
    end_rotation = _degrees(goal, "rotation", "goalEndState")
    end_velocity = _number(goal, "velocity", "goalEndState", 0.0)
    if goal.get("rotateFast"):
        warnings.append("goalEndState.rotateFast is ignored (the heading blends by distance)")
    keyframes = [(0.0, flip.angle(start_rotation))]
    for i, target in enumerate(_sorted(_array(top, "rotationTargets", ""), "rotationTargets")):
        key = f"rotationTargets[{i}]"
        s = arc_length(target.get("waypointRelativePos"), f"{key}.waypointRelativePos")
        theta = flip.angle(_degrees(target, "rotationDegrees", key))
        if target.get("rotateFast"):
            warnings.append(f"{key}.rotateFast is ignored (the heading blends by distance)")
        if s <= keyframes[-1][0] + 1e-9 or s >= starts[-1] - 1e-9:
            warnings.append(f"{key} at s = {s:.3f} m is ignored: it coincides with the previous keyframe "
                            "or the path end")
            continue
        keyframes.append((s, theta))
    keyframes.append((starts[-1], flip.angle(end_rotation)))

    limits, zones = _constraints(top, arc_length, warnings)
    markers = tuple((str(m.get("name", "")), arc_length(m.get("waypointRelativePos"),
                                                        f"eventMarkers[{i}].waypointRelativePos"))
                    for i, m in enumerate(_objects(top, "eventMarkers")))
    _warn_ignored(top, markers, start_velocity, end_velocity, warnings)
    warnings += _hooks(segments)
    anchor = segments[0].start
    return PathPlannerPath(tuple(segments), tuple(keyframes), Pose2d(anchor[0], anchor[1], keyframes[0][1]),
                           limits[0], zones, start_velocity, end_velocity, markers, version, tuple(warnings),
                           *limits[1:])


# -- pieces of the file ----------------------------------------------------------------

class _Flip:
    """Positions and rotations of the blue side, as they are on the chosen alliance's."""

    def __init__(self, red: bool, mirrored: bool, length: float, width: float):
        self.red, self.mirrored, self.length, self.width = red, mirrored, length, width

    def point(self, x: float, y: float) -> tuple[float, float]:
        if not self.red:
            return x, y
        return (self.length - x, y) if self.mirrored else (self.length - x, self.width - y)

    def angle(self, theta: float) -> float:
        if not self.red:
            return theta
        return math.pi - theta if self.mirrored else theta - math.pi


def _flipper(alliance: object, symmetry: object, field_size: object) -> _Flip:
    if alliance not in ALLIANCES:
        raise InvalidParameter("alliance", 'one of "blue", "red"', describe(alliance))
    if symmetry not in SYMMETRIES:
        raise InvalidParameter("symmetry", 'one of "rotational", "mirrored"', describe(symmetry))
    if not isinstance(field_size, (list, tuple)) or len(field_size) != 2:
        raise InvalidParameter("field_size", "[length, width] (two finite numbers > 0)", describe(field_size))
    length, width = (check_number(v, "field_size", "> 0") for v in field_size)
    return _Flip(alliance == "red", symmetry == "mirrored", length, width)


def _object(value: object, key: str) -> dict:
    if not isinstance(value, dict):
        raise PathPlannerError(key or "(the file)", "a JSON object", describe(value))
    return value


def _array(table: dict, name: str, prefix: str) -> list:
    key = f"{prefix}.{name}" if prefix else name
    value = table.get(name, [])
    if not isinstance(value, list):
        raise PathPlannerError(key, "a JSON array", describe(value))
    return value


def _objects(table: dict, name: str) -> list[dict]:
    return [_object(v, f"{name}[{i}]") for i, v in enumerate(_array(table, name, ""))]


def _sorted(items: list, name: str) -> list[dict]:
    objs = [_object(v, f"{name}[{i}]") for i, v in enumerate(items)]
    return sorted(objs, key=lambda o: o.get("waypointRelativePos", 0.0) if is_number(o.get("waypointRelativePos"))
                  else 0.0)


def _version(value: object) -> str:
    if isinstance(value, str) and value.split(".")[0] == "2025":
        return "2025"
    if is_number(value) and float(value) == 1.0:
        return "1.0"
    raise PathPlannerError("version", '"2025.x" or 1.0 (the formats steerpath reads)', describe(value))


def _check(value: object, key: str) -> float:
    """``value`` as a float, or a :class:`PathPlannerError` at ``key``."""
    try:
        return check_number(value, key)
    except InvalidParameter as err:
        raise PathPlannerError(err.key, err.expected, err.found) from None


def _number(table: dict, name: str, prefix: str, default: float | None = None) -> float:
    key = f"{prefix}.{name}" if prefix else name
    if name not in table:
        if default is not None:
            return default
        raise PathPlannerError(key, "a number", "no value (key missing)")
    return _check(table[name], key)


def _degrees(table: dict, name: str, prefix: str) -> float:
    return math.radians(_number(table, name, prefix))


def _point(value: object, key: str, flip: _Flip) -> tuple[float, float]:
    obj = _object(value, key)
    return flip.point(_number(obj, "x", key), _number(obj, "y", key))


def _segments(waypoints: list, flip: _Flip) -> list[Bezier]:
    segments = []
    for i in range(len(waypoints) - 1):
        a, b = (_object(w, f"waypoints[{k}]") for k, w in ((i, waypoints[i]), (i + 1, waypoints[i + 1])))
        points = [_point(a.get("anchor"), f"waypoints[{i}].anchor", flip),
                  _point(a.get("nextControl"), f"waypoints[{i}].nextControl", flip),
                  _point(b.get("prevControl"), f"waypoints[{i + 1}].prevControl", flip),
                  _point(b.get("anchor"), f"waypoints[{i + 1}].anchor", flip)]
        try:
            segments.append(Bezier(points))
        except InvalidParameter as err:
            raise PathPlannerError(f"waypoints[{i}..{i + 1}]", err.expected, err.found) from None
    return segments


def _starting_state(top: dict, version: str, warnings: list[str]) -> tuple[float, float]:
    """(rotation [rad], velocity [m/s]) of the starting state; 0 rad with a warning when
    the file has none."""
    name = "idealStartingState" if version == "2025" else "previewStartingState"
    state = top.get(name)
    if state is None:
        warnings.append(f"{name} is absent: the heading starts at 0 deg (PathPlanner's preview default)")
        return 0.0, 0.0
    state = _object(state, name)
    return _degrees(state, "rotation", name), _number(state, "velocity", name, 0.0)


#: globalConstraints' keys read, each with its factor to SI units (degrees to radians)
GLOBAL_CONSTRAINTS = (("maxVelocity", 1.0), ("maxAcceleration", 1.0), ("maxAngularVelocity", math.pi / 180.0),
                      ("maxAngularAcceleration", math.pi / 180.0))


def _constraints(top: dict, arc_length, warnings: list[str]) -> tuple[tuple, tuple[SpeedZone, ...]]:
    """((maxVelocity [m/s], maxAcceleration [m/s^2], maxAngularVelocity [rad/s],
    maxAngularAcceleration [rad/s^2]), each None when absent or unlimited; the zones)."""
    glob = top.get("globalConstraints")
    limits: tuple = (None,) * len(GLOBAL_CONSTRAINTS)
    unlimited = glob.get("unlimited", False) if isinstance(glob, dict) else True
    if not isinstance(unlimited, bool):
        raise PathPlannerError("globalConstraints.unlimited", "true or false", describe(unlimited))
    if not unlimited:
        limits = tuple((_positive if name != "maxAngularAcceleration" else _non_negative)(glob, name, "globalConstraints")
                       * factor if name in glob else None for name, factor in GLOBAL_CONSTRAINTS)
        if limits[3] == 0.0:
            warnings.append("globalConstraints.maxAngularAcceleration (0 deg/s^2) is not applied (0: no bound); "
                            "the rest bound the chassis")
    zones = []
    for i, z in enumerate(_objects(top, "constraintZones")):
        key = f"constraintZones[{i}]"
        c = _object(z.get("constraints"), f"{key}.constraints")
        zone = SpeedZone(arc_length(z.get("minWaypointRelativePos"), f"{key}.minWaypointRelativePos"),
                         arc_length(z.get("maxWaypointRelativePos"), f"{key}.maxWaypointRelativePos"),
                         _positive(c, "maxVelocity", f"{key}.constraints"))
        if zone.end > zone.start:
            zones.append(zone)
        else:
            warnings.append(f"{key} is ignored: it covers no stretch of the path (s = {zone.start:.3f}..{zone.end:.3f} m)")
    if zones:
        warnings.append("constraint zones limit the speed only (" + ", ".join(
            f"{z.max_velocity:g} m/s over s = {z.start:.3f}..{z.end:.3f} m" for z in zones)
            + "): their acceleration and angular limits are not applied")
    return limits, tuple(zones)


def _non_negative(table: dict, name: str, prefix: str) -> float:
    value = _number(table, name, prefix)
    if not value >= 0.0:
        raise PathPlannerError(f"{prefix}.{name}", "a number >= 0 (0: no bound)", describe(table[name]))
    return value


def _positive(table: dict, name: str, prefix: str) -> float:
    value = _number(table, name, prefix)
    if not value > 0.0:
        raise PathPlannerError(f"{prefix}.{name}", "a number > 0", describe(table[name]))
    return value


def _warn_ignored(top: dict, markers, start_velocity: float, end_velocity: float, warnings: list[str]) -> None:
    if markers:
        listed = ", ".join(f"{name!r} at s = {s:.3f} m" for name, s in markers)
        warnings.append(f"event markers are ignored (steerpath runs no commands): {listed}")
    if top.get("pointTowardsZones"):
        warnings.append(f"{len(top['pointTowardsZones'])} point-towards zone(s) ignored: the heading follows "
                        "the rotation targets only")
    if top.get("reversed"):
        warnings.append("reversed is ignored (a differential-drive option; the heading comes from the rotations)")
    if start_velocity != 0.0:
        warnings.append(f"the starting velocity {start_velocity:g} m/s is ignored: the robot starts at rest")
    if end_velocity != 0.0:
        warnings.append(f"goalEndState.velocity {end_velocity:g} m/s is ignored: steerpath stops at the path end")


def _hooks(segments: list[Bezier]) -> list[str]:
    """A warning for each end of the path whose tangent turns by more than HOOK_TURN within
    HOOK_LENGTH of it."""
    out = []
    for where, seg, at_end, control in (("start", segments[0], False, "first waypoint's nextControl"),
                                        ("end", segments[-1], True, "last waypoint's prevControl")):
        turn = end_turn(seg, at_end)
        if turn.hook:
            out.append(f"{where} hook: the path turns {math.degrees(turn.turn):.0f} deg within "
                       f"{100 * turn.length:.0f} cm of its {where} (curvature up to {turn.peak_curvature:.3g} 1/m): "
                       f"the {control} lies beside or behind its anchor; the robot follows that turn (set the "
                       "rotation with the start or end state instead)")
    return out

__all__ = ["ALLIANCES", "FIELD_SIZE", "HOOK_LENGTH", "HOOK_TURN", "PathPlannerError", "PathPlannerPath",
           "SYMMETRIES", "SpeedZone", "load_pathplanner", "parse_pathplanner"]
