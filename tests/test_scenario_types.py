"""Scenario files with the spline and keyframes types and angles in degrees: each maps
onto the object built directly in Python with the same values (degrees converted here with
math.radians), is refused with the key path when wrong, and the scenario as run (SI, no
_deg keys) reads back equal."""

from __future__ import annotations

import copy
import math

import pytest

from steerpath.heading import KeyframesHeading, LinearHeading, SmoothstepHeading, TangentHeading
from steerpath.paths import Arc, Path
from steerpath.scenario import ScenarioError, parse_scenario, scenario_from_dict
from steerpath.spline import Spline

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
AISLE = [[0.0, 0.0], [2.0, 0.5], [4.0, 0.0], [6.0, 0.5], [8.0, 0.0]]


def scenario(path, heading=None) -> dict:
    return {"robot": {"wheels": copy.deepcopy(IMORO), "wheel_radius": 0.105, "max_drive_speed": 0.05,
                      "max_steer_rate": 0.4},
            "path": path, "heading": heading or {"type": "constant", "value": 0.0}}


def load(d):
    s = scenario_from_dict(d, "s.toml")
    again = parse_scenario(s.to_toml(), "again.toml")
    assert again.spec == s.spec and again.to_toml() == s.to_toml()
    assert "_deg" not in s.to_toml()
    return s


def refused(d) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(d, "s.toml")
    return info.value


def same_frames(a: Path, b: Path):
    assert a.length == pytest.approx(b.length, abs=1e-12)
    for k in range(11):
        s = a.length * k / 10
        assert tuple(a.frame(s)) == pytest.approx(tuple(b.frame(s)), abs=1e-12)


def test_spline_maps_onto_spline():
    s = load(scenario([{"type": "spline", "points": AISLE, "end_direction_deg": -30.0}]))
    same_frames(s.path, Path([Spline(AISLE, end_direction=math.radians(-30.0))]))
    assert s.spec["path"][0] == {"type": "spline", "points": AISLE, "end_direction": math.radians(-30.0)}
    assert s.path.junctions == ()


def test_a_later_spline_starts_along_the_previous_end():
    """Without start_direction a later spline continues the previous segment's direction:
    a line into it is a G2 junction (no stop); the spec says the direction it took."""
    s = load(scenario([{"type": "line", "to": [1.0, 1.0]},
                       {"type": "spline", "points": [[1.0, 1.0], [3.0, 1.5], [5.0, 1.0]]}]))
    assert [j.continuity for j in s.path.junctions] == [2]
    assert s.spec["path"][1]["start_direction"] == pytest.approx(math.pi / 4)
    d = scenario([{"type": "line", "to": [1.0, 1.0]},
                  {"type": "spline", "points": [[1.0, 1.0], [3.0, 1.5]], "start_direction_deg": 90.0}])
    assert scenario_from_dict(d).path.junctions[0].continuity == 0  # asked for a corner


@pytest.mark.parametrize("path,key,words", [
    ([{"type": "spline", "points": [[0.0, 0.0]]}], "path[0].points", "at least 2 points"),
    ([{"type": "spline", "points": [[0.0, 0.0], [0.0, 0.0]]}], "path[0].points[1]", "a point different from"),
    ([{"type": "spline", "points": AISLE, "start_direction": "0"}], "path[0].start_direction", "a finite number"),
    ([{"type": "spline", "points": AISLE, "start_direction_deg": math.nan}], "path[0].start_direction_deg",
     "a finite number"),
    ([{"type": "spline", "points": AISLE, "end_direction": 0.0, "end_direction_deg": 0.0}],
     "path[0].end_direction_deg", "either end_direction (rad) or end_direction_deg (degrees), found both"),
    ([{"type": "line", "to": [1.0, 0.0]}, {"type": "spline", "points": [[1.0, 0.5], [2.0, 0.0]]}],
     "path[1].points[0]", "a start at the previous segment's end"),
    ([{"type": "spline", "points": AISLE, "direction": 0.0}], "path[0].direction", "unknown key"),
])
def test_spline_errors_name_the_key(path, key, words):
    err = refused(scenario(path))
    assert err.key == key and words in str(err), str(err)


def test_arc_and_headings_in_degrees_match_radians():
    d = scenario([{"type": "arc", "direction_deg": 30.0, "radius": 1.0, "angle_deg": 90.0}],
                 {"type": "linear", "from_deg": 10.0, "to_deg": 100.0})
    s = load(d)
    same_frames(s.path, Path([Arc((0.0, 0.0), math.radians(30.0), 1.0, math.radians(90.0))]))
    assert (s.heading.start, s.heading.end) == (math.radians(10.0), math.radians(100.0))
    assert s.spec["heading"] == {"type": "linear", "from": math.radians(10.0), "to": math.radians(100.0)}
    assert load(scenario([{"type": "line", "to": [1.0, 0.0]}], {"type": "constant", "value_deg": 45.0})
                ).heading.value == math.radians(45.0)
    t = load(scenario([{"type": "line", "to": [1.0, 0.0]}], {"type": "tangent", "offset_deg": -90.0})).heading
    assert isinstance(t, TangentHeading) and t.offset == math.radians(-90.0)
    err = refused(scenario([{"type": "arc", "radius": 1.0, "angle_deg": 0.0}]))
    assert err.key == "path[0].angle_deg" and "!= 0" in str(err)
    err = refused(scenario([{"type": "line", "to": [1.0, 0.0]}], {"type": "constant", "value": 1.0, "value_deg": 1.0}))
    assert err.key == "heading.value_deg"
    err = refused(scenario([{"type": "line", "to": [1.0, 0.0]}], {"type": "linear", "from_deg": 1.0}))
    assert err.key == "heading.to" and "required key missing" in str(err)


def test_shortest_blend_heading():
    s = load(scenario([{"type": "line", "to": [2.0, 0.0]}],
                      {"type": "smoothstep", "from_deg": 180.0, "to_deg": -90.0, "shortest": True}))
    ref = SmoothstepHeading(math.pi, -math.pi / 2, 2.0, shortest=True)
    assert (s.heading.start, s.heading.end) == (ref.start, ref.end) == (math.pi, 1.5 * math.pi)
    assert s.spec["heading"]["shortest"] is True
    plain = load(scenario([{"type": "line", "to": [2.0, 0.0]}], {"type": "linear", "from": 0.0, "to": 5.0}))
    assert "shortest" not in plain.spec["heading"] and isinstance(plain.heading, LinearHeading)
    err = refused(scenario([{"type": "line", "to": [2.0, 0.0]}],
                           {"type": "linear", "from": 0.0, "to": 5.0, "shortest": 1}))
    assert err.key == "heading.shortest" and "a boolean" in str(err)


def test_keyframes_at_arc_lengths_and_fractions_in_degrees():
    d = scenario([{"type": "line", "to": [4.0, 0.0]}],
                 {"type": "keyframes", "blend": "smoothstep", "shortest": True,
                  "keyframes": [{"s": 0.0, "angle_deg": 180.0}, {"fraction": 0.5, "angle": -1.5},
                                {"fraction": 1.0, "angle_deg": -90.0}]})
    s = load(d)
    ref = KeyframesHeading([(0.0, math.pi), (2.0, -1.5), (4.0, -math.pi / 2)], "smoothstep", shortest=True)
    assert s.heading.keyframes == ref.keyframes and s.heading.blend == "smoothstep"
    assert s.spec["heading"] == {"type": "keyframes", "blend": "smoothstep", "shortest": True,
                                 "keyframes": [{"s": a, "angle": b} for a, b in ref.keyframes]}
    assert list(s.spec["heading"]) == ["type", "keyframes", "blend", "shortest"]
    assert 'keyframes = [{s = 0.0, angle = 3.141592653589793}, {s = 2.0, angle =' in s.to_toml()
    default = load(scenario([{"type": "line", "to": [4.0, 0.0]}],
                            {"type": "keyframes", "keyframes": [{"s": 1.0, "angle": 1.0}]}))
    assert (default.heading.blend, default.heading.shortest) == ("cosine", False)


@pytest.mark.parametrize("keyframes,key,words", [
    ([], "heading.keyframes", "at least one keyframe"),
    ("abc", "heading.keyframes", "an array of keyframe tables"),
    ([{"s": 0.0}], "heading.keyframes[0].angle", "required key missing"),
    ([{"angle": 0.0}], "heading.keyframes[0].s", "exactly one of s [m] and fraction (of the path length), found neither"),
    ([{"s": 0.0, "fraction": 0.0, "angle": 0.0}], "heading.keyframes[0].s", "found both"),
    ([{"s": 5.0, "angle": 0.0}], "heading.keyframes[0].s", "an arc length in [0, 4.0] (the path length)"),
    ([{"fraction": 1.5, "angle": 0.0}], "heading.keyframes[0].fraction", "a fraction in [0, 1]"),
    ([{"s": -1.0, "angle": 0.0}], "heading.keyframes[0].s", "a finite number >= 0"),
    ([{"s": 2.0, "angle": 0.0}, {"fraction": 0.25, "angle": 1.0}], "heading.keyframes[1]", "an arc length s > 2.0"),
    ([{"s": 0.0, "angle": 0.0, "theta": 1.0}], "heading.keyframes[0].theta", "unknown key"),
    ([{"s": 0.0, "angle_deg": "90"}], "heading.keyframes[0].angle_deg", "a finite number"),
])
def test_keyframes_errors_name_the_key(keyframes, key, words):
    err = refused(scenario([{"type": "line", "to": [4.0, 0.0]}], {"type": "keyframes", "keyframes": keyframes}))
    assert err.key == key and words in str(err), str(err)
    err = refused(scenario([{"type": "line", "to": [4.0, 0.0]}],
                           {"type": "keyframes", "keyframes": [{"s": 0.0, "angle": 0.0}], "blend": "linear"}))
    assert err.key == "heading.blend"


def test_line_spline_route_lines_stop_the_spline_does_not():
    """Five waypoints as four lines stop at three corners; as one spline nowhere."""
    lines = scenario([{"type": "line", "from": AISLE[0], "to": AISLE[1]}] +
                     [{"type": "line", "to": p} for p in AISLE[2:]])
    assert [j.continuity for j in scenario_from_dict(lines).path.junctions] == [0, 0, 0]
    assert scenario_from_dict(scenario([{"type": "spline", "points": AISLE}])).path.junctions == ()
