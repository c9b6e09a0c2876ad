"""PathPlanner .path files: fixtures written for these tests in PathPlanner's documented
formats (2025 and "1.0"), read back against the raw JSON (json module), arc lengths by
scipy's quad of the cubic's speed written out here, the heading against PathPlanner's own
interpolation (cosine in distance of WPILib's Rotation2d.interpolate: robotpy-wpimath when
installed, else that formula; its rotateBy and relativeTo, as this robotpy has no
interpolate), and red-alliance flips against the geometry of the blue path.
"""

from __future__ import annotations

import json
import math
from pathlib import Path as FilePath

import numpy as np
import pytest
from scipy.integrate import quad

from steerpath.pathplanner import (FIELD_SIZE, PathPlannerError, load_pathplanner, parse_pathplanner)
from steerpath.scenario import ScenarioError, parse_scenario, scenario_from_dict

FIXTURES = FilePath(__file__).resolve().parent / "fixtures" / "pathplanner"
HOOKED = FIXTURES / "Hooked2025.path"
OLD = FIXTURES / "Pickup2024.path"
FRC_ROBOT = {"wheels": [[0.2794, 0.2794], [-0.2794, 0.2794], [-0.2794, -0.2794], [0.2794, -0.2794]],
             "wheel_radius": 0.0508, "max_drive_speed": 4.5, "max_steer_rate": 12.0}

try:
    from wpimath.geometry import Rotation2d
except ImportError:  # pragma: no cover - the formula instead
    Rotation2d = None


def raw(file):
    return json.loads(FilePath(file).read_text())


def cubics(data):
    """The control points of each segment, from the raw JSON."""
    w = data["waypoints"]
    xy = lambda p: (p["x"], p["y"])  # noqa: E731
    return [[xy(a["anchor"]), xy(a["nextControl"]), xy(b["prevControl"]), xy(b["anchor"])] for a, b in zip(w, w[1:])]


def cubic_speed(p, t):
    p = np.asarray(p, dtype=float)
    d = 3 * ((1 - t) ** 2 * (p[1] - p[0]) + 2 * t * (1 - t) * (p[2] - p[1]) + t * t * (p[3] - p[2]))
    return float(np.hypot(*d))


def arc_length(data, pos):
    """s at waypoint-relative position ``pos`` by quad."""
    segs = cubics(data)
    i = min(int(pos), len(segs) - 1)
    before = sum(quad(lambda t, p=p: cubic_speed(p, t), 0.0, 1.0, epsabs=1e-13, limit=200)[0] for p in segs[:i])
    return before + quad(lambda t: cubic_speed(segs[i], t), 0.0, pos - i, epsabs=1e-13, limit=200)[0]


def interpolate(a: float, b: float, fraction: float) -> float:
    """WPILib's Rotation2d.interpolate, start.plus(end.minus(start).times(fraction)) (the
    short way), of angles in radians, with robotpy-wpimath's Rotation2d when installed."""
    if Rotation2d is not None:
        start = Rotation2d(a)
        return start.rotateBy(Rotation2d(Rotation2d(b).relativeTo(start).radians() * fraction)).radians()
    return a + math.remainder(b - a, 2 * math.pi) * fraction


@pytest.mark.parametrize("file", [HOOKED, OLD])
def test_fixture_reads_back_against_the_raw_json(file):
    data = raw(file)
    pp = load_pathplanner(file)
    assert pp.version == ("2025" if isinstance(data["version"], str) else "1.0")
    assert [seg.points for seg in pp.segments] == [tuple(map(tuple, c)) for c in cubics(data)]
    length = arc_length(data, len(data["waypoints"]) - 1)
    assert pp.path().length == pytest.approx(length, abs=1e-9)
    start = data.get("idealStartingState") or data.get("previewStartingState")
    first = data["waypoints"][0]["anchor"]
    assert tuple(pp.start_pose) == pytest.approx((first["x"], first["y"], math.radians(start["rotation"])))
    targets = sorted(data["rotationTargets"], key=lambda r: r["waypointRelativePos"])
    expected = [(0.0, math.radians(start["rotation"]))]
    expected += [(arc_length(data, r["waypointRelativePos"]), math.radians(r["rotationDegrees"])) for r in targets]
    expected += [(length, math.radians(data["goalEndState"]["rotation"]))]
    assert len(pp.keyframes) == len(expected)
    for (s, theta), (s_ref, theta_ref) in zip(pp.keyframes, expected):
        assert s == pytest.approx(s_ref, abs=1e-9) and theta == pytest.approx(theta_ref, abs=1e-15)
    for (name, s), m in zip(pp.markers, data["eventMarkers"]):
        assert name == m["name"] and s == pytest.approx(arc_length(data, m["waypointRelativePos"]), abs=1e-9)
    assert pp.max_velocity == data["globalConstraints"]["maxVelocity"]
    for zone, z in zip(pp.zones, data["constraintZones"]):
        assert zone.start == pytest.approx(arc_length(data, z["minWaypointRelativePos"]), abs=1e-9)
        assert zone.end == pytest.approx(arc_length(data, z["maxWaypointRelativePos"]), abs=1e-9)
        assert zone.max_velocity == z["constraints"]["maxVelocity"]


@pytest.mark.parametrize("file", [HOOKED, OLD])
def test_heading_is_pathplanners_cosine_interpolation(file):
    """Between consecutive keyframes theta_d = interpolate(prev, next, (1 - cos(pi t)) / 2),
    t the distance fraction, the short way (modulo 2 pi)."""
    pp = load_pathplanner(file)
    heading = pp.heading()
    frames = pp.keyframes
    for (s0, a0), (s1, a1) in zip(frames, frames[1:]):
        for t in np.linspace(0.0, 1.0, 9):
            expected = interpolate(a0, a1, (1.0 - math.cos(math.pi * t)) / 2.0)
            got = heading.evaluate(s0 + t * (s1 - s0)).theta
            assert math.remainder(got - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    # 180 deg to the goal's -90 deg turns +90 deg, not -270 deg
    if file == HOOKED:
        assert heading.evaluate(pp.path().length).theta - heading.evaluate(frames[-2][0]).theta == \
            pytest.approx(math.pi / 2)


@pytest.mark.parametrize("symmetry", ["rotational", "mirrored"])
def test_red_alliance_is_the_blue_path_flipped(symmetry):
    """Rotational: (x, y, theta) -> (L - x, W - y, theta - pi), the same path turned by pi;
    mirrored: (L - x, y, pi - theta), the mirror image (curvature negated)."""
    size = (17.548, 8.052)
    blue = load_pathplanner(HOOKED)
    red = load_pathplanner(HOOKED, alliance="red", symmetry=symmetry, field_size=size)
    bp, rp = blue.path(), red.path()
    assert rp.length == pytest.approx(bp.length, abs=1e-9)
    for s in np.linspace(0.0, bp.length, 23):
        b, r = bp.frame(s), rp.frame(s)
        if symmetry == "rotational":
            assert (r.x, r.y) == pytest.approx((size[0] - b.x, size[1] - b.y), abs=1e-9)
            assert math.remainder(r.tangent_angle - b.tangent_angle - math.pi, 2 * math.pi) == pytest.approx(0, abs=1e-9)
            assert r.curvature == pytest.approx(b.curvature, rel=1e-6, abs=1e-6)
        else:
            assert (r.x, r.y) == pytest.approx((size[0] - b.x, b.y), abs=1e-9)
            assert math.remainder(r.tangent_angle - (math.pi - b.tangent_angle), 2 * math.pi) == \
                pytest.approx(0, abs=1e-9)
            assert r.curvature == pytest.approx(-b.curvature, rel=1e-6, abs=1e-6)
    flip = (lambda a: a - math.pi) if symmetry == "rotational" else (lambda a: math.pi - a)
    for (sb, ab), (sr, ar) in zip(blue.keyframes, red.keyframes):
        assert sr == pytest.approx(sb, abs=1e-9) and ar == pytest.approx(flip(ab), abs=1e-15)
    assert FIELD_SIZE == (16.54, 8.07)


def test_warnings_name_what_is_ignored_and_the_hook():
    hooked = load_pathplanner(HOOKED).warnings
    text = " | ".join(hooked)
    assert "end hook" in text and "constraint zones limit the speed only (2 m/s over s = " in text
    assert "'intake' at s = " in text and "maxAngularAcceleration" not in text  # (applied: max_yaw_accel)
    assert load_pathplanner(HOOKED).chassis_limits()["max_yaw_accel"] == pytest.approx(4.0 * math.pi)
    old = " | ".join(load_pathplanner(OLD).warnings)
    assert "hook" not in old and "'shoot' at s = " in old
    # nothing to ignore, nothing said
    quiet = raw(OLD) | {"eventMarkers": [], "globalConstraints": raw(HOOKED)["globalConstraints"] | {"unlimited": True}}
    assert parse_pathplanner(quiet).warnings == ()
    extra = quiet | {"reversed": True, "goalEndState": {"velocity": 1.5, "rotation": 0.0, "rotateFast": True}}
    said = " | ".join(parse_pathplanner(extra).warnings)
    assert "reversed is ignored" in said and "goalEndState.velocity 1.5 m/s is ignored" in said
    assert "goalEndState.rotateFast is ignored" in said


def test_start_hook_is_warned_too():
    data = raw(OLD)
    data["waypoints"][0]["nextControl"] = {"x": 2.0, "y": 2.02}  # 2 cm beside the first anchor
    assert any(w.startswith("start hook: the path turns") for w in parse_pathplanner(data).warnings)


@pytest.mark.parametrize("change,key,expected", [
    (lambda d: d.update(version="2023.0"), "version", '"2025.x" or 1.0'),
    (lambda d: d.update(waypoints=d["waypoints"][:1]), "waypoints", "at least 2 waypoints"),
    (lambda d: d["waypoints"][1]["anchor"].update(x="4.0"), "waypoints[1].anchor.x", "a finite number"),
    (lambda d: d["waypoints"][0].update(nextControl=None), "waypoints[0].nextControl", "a JSON object"),
    (lambda d: d["waypoints"][0].update(nextControl=d["waypoints"][0]["anchor"]), "waypoints[0..1]",
     "a regular curve"),
    (lambda d: d["goalEndState"].pop("rotation"), "goalEndState.rotation", "a number"),
    (lambda d: d.update(rotationTargets={}), "rotationTargets", "a JSON array"),
])
def test_bad_files_are_refused_with_the_place(change, key, expected):
    data = raw(HOOKED)
    change(data)
    with pytest.raises(PathPlannerError) as info:
        parse_pathplanner(data)
    assert info.value.key == key and expected in str(info.value)


def scenario_text(file, heading="pathplanner", extra=""):
    robot = "\n".join(f"{k} = {json.dumps(v)}" for k, v in FRC_ROBOT.items())
    return (f'[robot]\n{robot}\n\n[[path]]\ntype = "pathplanner"\nfile = "{file}"\n{extra}\n\n'
            f'[heading]\ntype = "{heading}"\n')


@pytest.mark.parametrize("file,alliance", [(HOOKED, "blue"), (OLD, "blue"), (OLD, "red")])
def test_scenarios_of_both_formats_load_round_trip_and_run(file, alliance):
    """The file relative to the scenario; the scenario as run holds its Beziers, keyframes
    and start pose and reads back equal; the run reaches the end."""
    s = parse_scenario(scenario_text(file.name, extra=f'alliance = "{alliance}"'), "x.toml", base_dir=FIXTURES)
    pp = load_pathplanner(file, alliance=alliance)
    assert [seg["points"] for seg in s.spec["path"]] == [[list(p) for p in seg.points] for seg in pp.segments]
    assert s.spec["heading"] == {"type": "keyframes", "keyframes": [{"s": a, "angle": b} for a, b in pp.heading().keyframes],
                                 "blend": "cosine", "shortest": True}
    assert s.spec["start"] == {"pose": list(pp.start_pose)}
    assert tuple(s.start) == tuple(pp.start_pose)
    again = parse_scenario(s.to_toml(), "again.toml")
    assert again.spec == s.spec and again.warnings == ()
    assert s.warnings and all(w.startswith(f"path[0].file {file.name}: ") for w in s.warnings)
    r = s.run()
    assert r.reached_end
    end = s.path.frame(s.path.length)
    assert math.hypot(r.data[-1, 1] - end.x, r.data[-1, 2] - end.y) < 5e-3


def test_scenario_errors_name_the_file_and_the_place():
    with pytest.raises(ScenarioError) as info:
        parse_scenario(scenario_text("Missing.path"), "x.toml", base_dir=FIXTURES)
    assert str(info.value) == "x.toml: path[0].file: Missing.path: expected a PathPlanner .path file, found no such file"
    bad = FIXTURES.parent / "not_json.path"
    with pytest.raises(ScenarioError, match=r"path\[0\]\.file: \.\./not_json\.path: expected JSON, found Expecting value at line 2"):
        parse_scenario(scenario_text("../not_json.path"), "x.toml", base_dir=FIXTURES)
    assert bad.exists()
    with pytest.raises(ScenarioError, match=r'x.toml: path\[0\].alliance: expected one of "blue", "red", found "green"'):
        parse_scenario(scenario_text(HOOKED.name, extra='alliance = "green"'), "x.toml", base_dir=FIXTURES)
    with pytest.raises(ScenarioError, match=r"path\[0\]\.colour: unknown key"):
        parse_scenario(scenario_text(HOOKED.name, extra='colour = "red"'), "x.toml", base_dir=FIXTURES)
    # the pathplanner heading needs exactly one pathplanner path
    d = {"robot": FRC_ROBOT, "path": [{"type": "line", "to": [1.0, 0.0]}], "heading": {"type": "pathplanner"}}
    with pytest.raises(ScenarioError, match=r'heading.type: expected exactly one \[\[path\]\] of type "pathplanner"'):
        scenario_from_dict(d, "x.toml")


def test_a_later_pathplanner_path_must_start_at_the_previous_end():
    d = {"robot": FRC_ROBOT, "path": [{"type": "line", "from": [0.0, 0.0], "to": [1.0, 0.0]},
                                      {"type": "pathplanner", "file": HOOKED.name}],
         "heading": {"type": "constant", "value": 0.0}}
    with pytest.raises(ScenarioError, match=r"path\[1\]\.file: expected a start at the previous segment's end"):
        scenario_from_dict(d, "x.toml", base_dir=FIXTURES)
    d["path"][0] = {"type": "line", "from": [0.0, 5.5], "to": [1.5, 5.5]}
    s = scenario_from_dict(d, "x.toml", base_dir=FIXTURES)
    assert s.path.junctions[0].continuity >= 1 and s.start is None  # the file's start state: only first


@pytest.mark.parametrize("file", [HOOKED, OLD])
def test_a_hooked_end_is_driven_not_skipped(file):
    """Item 6 of the path issue: the run through a PathPlanner end hook (the last control
    point behind the end anchor) no longer ends under T* with the robot off the end; it ends
    no earlier than T* - 2 dt, with the robot within the end tolerances."""
    from steerpath.lower_bound import lower_bound

    s = parse_scenario(scenario_text(file.name), "x.toml", base_dir=FIXTURES)
    r = s.run()
    t_star = lower_bound(s.robot, s.path, s.heading).time
    assert r.reached_end and r.summary()["final_position_error"] <= 0.01
    assert r.traversal_time >= t_star - 2.0 * s.dt


def test_a_hook_is_driven_at_a_bound():
    """Item 6 of the path issue, the rest of it: through the end hook of Hooked2025 without its
    file's chassis limits (the tangent turns 38 deg within 5 cm, most of it in the last mm), each
    period but the one landing on the end runs an actuator at >= 0.7 of its bound (median
    >= 0.9), and the run ends within 3 periods of T* (the lower bound's exact minimum). The
    look-ahead's means over a period taken at the state's own speed stalled the robot there
    (0.14-0.66 of the bounds, T* + 8.6 periods): with ``refine_steps = 0`` (no search below
    that speed) the crawl is back."""
    from steerpath.follower import PathFollower
    from steerpath.lower_bound import lower_bound
    from steerpath.speed import SpeedConfig

    s = parse_scenario(scenario_text(HOOKED.name, extra="apply_constraints = false"), "x.toml", base_dir=FIXTURES)
    t_star = lower_bound(s.robot, s.path, s.heading).time
    limits = s.robot.max_drive_speed, s.robot.max_steer_rate

    def hook_ratios(result):
        ratio = np.maximum(np.abs(result.wheel_columns("speed")).max(axis=1) / limits[0],
                           np.abs(result.wheel_columns("steer_rate")).max(axis=1) / limits[1])
        inside = np.nonzero((result.column("s") >= s.path.length - 0.05) & (ratio > 0.0))[0]
        return ratio[inside[:-1]]  # (the period landing on the end left out)

    r = s.run()
    assert r.reached_end and t_star - 2 * s.dt <= r.traversal_time <= t_star + 3 * s.dt
    ratios = hook_ratios(r)
    assert len(ratios) >= 4 and ratios.min() >= 0.7 and np.median(ratios) >= 0.9
    crawl = s.run(controller=PathFollower(s.robot, s.path, s.heading, s.gains, speed_config=SpeedConfig(refine_steps=0)))
    assert crawl.traversal_time > t_star + 6 * s.dt and np.median(hook_ratios(crawl)) < 0.6


@pytest.mark.parametrize("field,value", [("refine_steps", -1), ("refine_steps", 1.5), ("refine_steps", True),
                                         ("refine", 0.0)])
def test_speed_config_refuses_bad_refinement(field, value):
    from steerpath.errors import InvalidParameter
    from steerpath.speed import SpeedConfig

    with pytest.raises(InvalidParameter, match=field):
        SpeedConfig(**{field: value})
