"""Scenario files: validation (one test per rule), defaults, round trip, path building."""

from __future__ import annotations

import copy
import math
import pickle
import tomllib
from pathlib import Path as FilePath

import numpy as np
import pytest

from steerpath.errors import InvalidParameter
from steerpath.follower import Gains
from steerpath.heading import ConstantHeading, LinearHeading, SmoothstepHeading, TangentHeading
from steerpath.paths import Arc, Bezier, Line
from steerpath.scenario import (Scenario, ScenarioError, load_scenario, parse_scenario,
                                scenario_from_dict)

EXAMPLES = sorted((FilePath(__file__).resolve().parents[1] / "examples").glob("*.toml"))

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]


def base() -> dict:
    """A valid scenario as loaded TOML: Bezier, line, arc, smoothstep heading."""
    return {
        "robot": {"wheels": copy.deepcopy(IMORO), "wheel_radius": 0.105, "max_drive_speed": 0.05,
                  "max_steer_rate": 0.4},
        "path": [{"type": "bezier", "points": [[0.0, 0.0], [1.2, -0.4], [1.8, 2.4], [3.0, 2.0]]},
                 {"type": "line", "to": [4.0, 2.0]},
                 {"type": "arc", "radius": 1.0, "angle": 1.5708}],
        "heading": {"type": "smoothstep", "from": 0.0, "to": 2 * math.pi},
    }


def refused(data: dict, source: str = "s.toml") -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data, source)
    err = info.value
    text = str(err)
    assert "\n" not in text and text.startswith(f"{source}: ")
    return err


def refused_with(mutate, key: str, *words: str) -> ScenarioError:
    data = base()
    mutate(data)
    err = refused(data)
    assert err.key == key, str(err)
    assert f"s.toml: {key}: " in str(err)
    for w in words:
        assert w in str(err), str(err)
    return err


def setter(*path_and_value):
    *path, value = path_and_value

    def mutate(d):
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value
    return mutate


def deleter(*path):
    def mutate(d):
        for k in path[:-1]:
            d = d[k]
        del d[path[-1]]
    return mutate


# -- file level ------------------------------------------------------------------

def test_toml_syntax_error_names_the_line():
    text = "[robot]\nwheels = [[0.3, 0.1], [-0.3, 0.1]]\nwheel_radius = 0.1\nmax_drive_speed = = 0.05\n"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "bad.toml")
    msg = str(info.value)
    assert msg.startswith("bad.toml: line 4: ") and "Invalid value" in msg and "\n" not in msg


def test_toml_syntax_error_at_end_of_document():
    with pytest.raises(ScenarioError) as info:
        parse_scenario('name = "x"\nwheels = [1,\n', "bad.toml")
    assert str(info.value).startswith("bad.toml: line 2: ")


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError) as info:
        load_scenario(missing)
    assert str(info.value) == f"{missing}: no such file"


def test_directory_is_not_a_file(tmp_path):
    with pytest.raises(ScenarioError, match="directory"):
        load_scenario(tmp_path)


def test_not_utf8(tmp_path):
    f = tmp_path / "latin.toml"
    f.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ScenarioError, match="line 1: not UTF-8"):
        load_scenario(f)


def test_error_is_an_invalid_parameter_and_pickles():
    err = refused_with(setter("robot", "max_drive_speed", -1.0), "robot.max_drive_speed")
    assert isinstance(err, InvalidParameter) and isinstance(err, ValueError)
    assert err.source == "s.toml"
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == str(err) and again.key == err.key


# -- missing tables and keys --------------------------------------------------------

@pytest.mark.parametrize("table", ["robot", "path", "heading"])
def test_missing_required_table(table):
    refused_with(deleter(table), table, "missing")


@pytest.mark.parametrize("key", ["wheels", "wheel_radius", "max_drive_speed", "max_steer_rate"])
def test_missing_robot_key(key):
    refused_with(deleter("robot", key), f"robot.{key}", "missing")


@pytest.mark.parametrize("index,key", [(0, "type"), (0, "points"), (1, "to"), (2, "radius"), (2, "angle")])
def test_missing_segment_key(index, key):
    refused_with(deleter("path", index, key), f"path[{index}].{key}", "missing")


def test_missing_start_pose():
    refused_with(setter("start", {}), "start.pose", "missing")


# -- unknown keys -----------------------------------------------------------------

@pytest.mark.parametrize("where,key,suggestion", [
    ((), "controler", "controller"),
    (("robot",), "robot.max_steer_rat", "max_steer_rate"),
    (("robot",), "robot.wheel_reversl", "wheel_reversal"),
    (("path", 2), "path[2].radus", "radius"),
    (("path", 1), "path[1].too", "to"),
    (("heading",), "heading.form", "from"),
    (("sim",), "sim.tmax", "t_max"),
    (("start",), "start.poses", "pose"),
    (("controller",), "controller.epsilom", "epsilon"),
])
def test_unknown_key_suggests_the_nearest(where, key, suggestion):
    typo = key.rsplit(".", 1)[-1]

    def mutate(d):
        d.setdefault("sim", {})
        d.setdefault("controller", {})
        d.setdefault("start", {"pose": [0.0, 0.0, 0.0]})
        for k in where:
            d = d[k]
        d[typo] = 1.0
    err = refused_with(mutate, key)
    assert str(err).endswith(f"{key}: unknown key (did you mean {suggestion}?)")


def test_unknown_key_without_close_match_lists_valid_keys():
    # radius belongs to an arc, not to a line
    err = refused_with(setter("path", 1, "radius", 1.0), "path[1].radius", "unknown key", "from", "to")
    assert "did you mean" not in str(err)


def test_unknown_key_in_toml_text():
    text = (FilePath(EXAMPLES[0]).read_text()).replace("max_steer_rate", "max_steer_rat")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "x.toml")
    assert str(info.value) == "x.toml: robot.max_steer_rat: unknown key (did you mean max_steer_rate?)"


# -- types --------------------------------------------------------------------------

@pytest.mark.parametrize("where,key,value", [
    (("robot", "max_drive_speed"), "robot.max_drive_speed", "0.05"),
    (("robot", "max_drive_speed"), "robot.max_drive_speed", True),
    (("robot", "wheel_radius"), "robot.wheel_radius", [0.1]),
    (("controller", "k1"), "controller.k1", True),
    (("controller", "k2"), "controller.k2", "0.5"),
    (("sim", "dt"), "sim.dt", False),
    (("heading", "to"), "heading.to", "6.28"),
    (("path", 2, "radius"), "path[2].radius", "1"),
    (("path", 2, "angle"), "path[2].angle", True),
])
def test_number_expected(where, key, value):
    def mutate(d):
        for k in where[:-1]:
            d = d.setdefault(k, {}) if isinstance(k, str) else d[k]
        d[where[-1]] = value
    err = refused_with(mutate, key, "expected a number")
    assert ("a string" in str(err)) == isinstance(value, str)
    assert ("a boolean" in str(err)) == isinstance(value, bool)


@pytest.mark.parametrize("wheel", [[0.1], [0.1, 0.2, 0.3], "ab", 0.5, [0.1, "0.2"], [True, 0.2], {"x": 1}])
def test_wheel_that_is_not_a_pair(wheel):
    refused_with(setter("robot", "wheels", 1, wheel), "robot.wheels[1]", "a pair of numbers")


@pytest.mark.parametrize("wheels", ["abc", 4, {"a": [0, 0]}])
def test_wheels_not_an_array(wheels):
    refused_with(setter("robot", "wheels", wheels), "robot.wheels", "an array")


@pytest.mark.parametrize("point", [[1.0], "ab", [1.0, True]])
def test_point_that_is_not_a_pair(point):
    refused_with(setter("path", 1, "to", point), "path[1].to", "a pair of numbers")
    refused_with(setter("path", 0, "points", 2, point), "path[0].points[2]", "a pair of numbers")


def test_other_types():
    refused_with(setter("robot", "wheel_reversal", "yes"), "robot.wheel_reversal", "true or false")
    refused_with(setter("name", 3), "name", "a string")
    refused_with(setter("path", {"type": "line", "to": [1.0, 0.0]}), "path", "an array of tables")
    refused_with(setter("path", []), "path", "at least one")
    refused_with(setter("path", 1, 3.0), "path[1]", "a table")
    refused_with(setter("heading", "constant"), "heading", "a table")
    refused_with(setter("controller", 1.0), "controller", "a table")
    refused_with(setter("start", {"pose": [0.0, 0.0]}), "start.pose", "three numbers")
    refused_with(setter("start", {"pose": [0.0, 0.0, "0"]}), "start.pose", "three numbers")
    refused_with(setter("path", 0, "points", {"a": 1}), "path[0].points", "an array")


# -- non-finite numbers ------------------------------------------------------------

@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("mutate,key", [
    (lambda d, v: d["robot"].__setitem__("max_drive_speed", v), "robot.max_drive_speed"),
    (lambda d, v: d["robot"].__setitem__("wheels", [[v, 0.1]] + IMORO[1:]), "robot.wheels[0]"),
    (lambda d, v: d.__setitem__("controller", {"k1": v}), "controller.k1"),
    (lambda d, v: d.__setitem__("sim", {"dt": v}), "sim.dt"),
    (lambda d, v: d.__setitem__("sim", {"t_max": v}), "sim.t_max"),
    (lambda d, v: d["heading"].__setitem__("to", v), "heading.to"),
    (lambda d, v: d.__setitem__("start", {"pose": [0.0, v, 0.0]}), "start.pose"),
    (lambda d, v: d["path"][1].__setitem__("to", [4.0, v]), "path[1].to"),
    (lambda d, v: d["path"][2].__setitem__("radius", v), "path[2].radius"),
    (lambda d, v: d["path"][0]["points"].__setitem__(1, [v, 0.0]), "path[0].points[1]"),
])
def test_non_finite_numbers(mutate, key, value):
    err = refused_with(lambda d: mutate(d, value), key)
    assert "finite" in str(err) or "> 0" in str(err), str(err)


def test_huge_integer_is_not_finite():
    refused_with(setter("robot", "max_drive_speed", 10**400), "robot.max_drive_speed", "finite", "inf")
    refused_with(setter("path", 1, "to", [-10**400, 0]), "path[1].to", "finite")


def test_non_finite_from_toml_text():
    text = FilePath(EXAMPLES[0]).read_text().replace("max_steer_rate = 0.4", "max_steer_rate = nan")
    with pytest.raises(ScenarioError, match=r"robot\.max_steer_rate: expected a finite number > 0, found nan"):
        parse_scenario(text)


# -- robot rules --------------------------------------------------------------------

def test_fewer_than_two_wheels():
    refused_with(setter("robot", "wheels", [[0.3, 0.1]]), "robot.wheels", "at least 2 wheels", "found 1")
    refused_with(setter("robot", "wheels", []), "robot.wheels", "at least 2 wheels", "found 0")


def test_duplicate_wheels():
    wheels = [[0.3, 0.1], [-0.3, 0.1], [0.3, 0.1]]
    refused_with(setter("robot", "wheels", wheels), "robot.wheels[2]", "distinct from wheels[0]")


@pytest.mark.parametrize("key", ["wheel_radius", "max_drive_speed", "max_steer_rate"])
@pytest.mark.parametrize("value", [0.0, -0.1, 0])
def test_non_positive_robot_numbers(key, value):
    refused_with(setter("robot", key, value), f"robot.{key}", "> 0")


@pytest.mark.parametrize("key", ["dt", "t_max"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_sim_numbers(key, value):
    refused_with(setter("sim", {key: value}), f"sim.{key}", "> 0")


# -- gains ------------------------------------------------------------------------------

@pytest.mark.parametrize("key,value,words", [
    ("k1", 0.0, "> 0"), ("k1", -1.0, "> 0"), ("k3", 0.0, "> 0"), ("k3", -2.0, "> 0"),
    ("k2", 0.0, "(0, 1]"), ("k2", -0.5, "(0, 1]"), ("k2", 1.0000001, "(0, 1]"),
    ("epsilon", 0.0, "> 0"), ("epsilon", -0.01, "> 0"),
])
def test_gains_out_of_range(key, value, words):
    refused_with(setter("controller", {key: value}), f"controller.{key}", words)


def test_gains_at_range_limit_and_mapping():
    d = base()
    d["controller"] = {"k1": 1.5, "k2": 1, "k3": 0.25, "epsilon": 0.01}
    s = scenario_from_dict(d)
    assert s.gains == Gains(along_track=1.5, approach_sine=1.0, heading=0.25, boundary_layer=0.01)
    assert isinstance(s.spec["controller"]["k2"], float)


# -- segment and heading types ---------------------------------------------------------

def test_unknown_segment_type():
    refused_with(setter("path", 1, "type", "spline"), "path[1].type", '"line", "arc", "bezier"', '"spline"')


def test_unknown_heading_type():
    refused_with(setter("heading", "type", "cosine"), "heading.type", '"constant"', '"tangent"', '"cosine"')
    refused_with(deleter("heading", "type"), "heading.type", "missing")


@pytest.mark.parametrize("heading,key", [
    ({"type": "constant"}, "heading.value"),
    ({"type": "linear", "to": 1.0}, "heading.from"),
    ({"type": "linear", "from": 1.0}, "heading.to"),
    ({"type": "smoothstep", "from": 0.0}, "heading.to"),
])
def test_heading_missing_its_keys(heading, key):
    refused_with(setter("heading", heading), key, "missing")


def test_heading_keys_of_another_type_are_unknown():
    refused_with(setter("heading", {"type": "constant", "value": 1.0, "to": 2.0}), "heading.to", "unknown key")


# -- degenerate geometry ----------------------------------------------------------------

def test_bezier_with_fewer_than_two_points():
    refused_with(setter("path", 0, "points", [[0.0, 0.0]]), "path[0].points", "at least 2 control points")


def test_bezier_with_all_points_equal():
    refused_with(setter("path", 0, "points", [[0.0, 0.0]] * 3), "path[0].points", "not all equal")


def test_zero_length_line():
    d = base()
    d["path"] = [{"type": "line", "from": [1.0, 2.0], "to": [1.0, 2.0]}]
    err = refused(d)
    assert err.key == "path[0].to" and "different from the line's start" in str(err)


def test_zero_length_later_line():
    refused_with(setter("path", 1, "to", [3.0, 2.0]), "path[1].to", "different from the line's start")


@pytest.mark.parametrize("value", [0.0, -1.0])
def test_arc_radius_not_positive(value):
    refused_with(setter("path", 2, "radius", value), "path[2].radius", "> 0")


def test_arc_angle_zero():
    refused_with(setter("path", 2, "angle", 0.0), "path[2].angle", "non-zero")


def test_bezier_cusp_is_refused():
    # B(t) = (2t(1-t), 0): B'(1/2) = 0, the curve runs out and back along x
    err = refused_with(setter("path", 0, "points", [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]),
                       "path[0].points", "regular curve", "cusp", "t = 0.5")
    assert "split it" in str(err)


# -- continuity -------------------------------------------------------------------------

def test_later_line_from_must_equal_previous_end():
    refused_with(setter("path", 1, "from", [3.0, 2.1]), "path[1].from", "previous segment's end",
                 "[3.0, 2.0]", "[3.0, 2.1]")


def test_later_bezier_must_start_at_previous_end():
    def mutate(d):
        d["path"].append({"type": "bezier", "points": [[9.0, 9.0], [10.0, 9.0]]})
    err = refused_with(mutate, "path[3].points[0]", "previous segment's end")
    assert "[9.0, 9.0]" in str(err)


def test_continuity_tolerance_is_1e_9():
    ok = base()
    ok["path"][1]["from"] = [3.0 + 5e-10, 2.0]
    end = Arc((4.0, 2.0), 0.0, 1.0, 1.5708).end  # where the base path ends
    ok["path"].append({"type": "bezier", "points": [[end[0], end[1] + 5e-10], [6.0, 3.0]]})
    s = scenario_from_dict(ok)
    assert "from" not in s.spec["path"][1]  # redundant, left out of the normalised spec
    bad = copy.deepcopy(ok)
    bad["path"][1]["from"] = [3.0, 2.0 + 2e-9]
    assert refused(bad).key == "path[1].from"
    bad = copy.deepcopy(ok)
    bad["path"][-1]["points"][0] = [end[0] + 2e-9, end[1]]
    assert refused(bad).key == "path[3].points[0]"


def test_later_arc_from_and_direction():
    # the arc after the line [3, 2] -> [4, 2] starts at [4, 2] heading along +x (0 rad)
    d = base()
    d["path"][2].update({"from": [4.0, 2.0], "direction": 2 * math.pi})  # same direction mod 2 pi
    s = scenario_from_dict(d)
    assert "from" not in s.spec["path"][2] and "direction" not in s.spec["path"][2]
    assert s.spec == scenario_from_dict(base()).spec
    refused_with(setter("path", 2, "from", [4.0, 2.5]), "path[2].from", "previous segment's end")
    refused_with(setter("path", 2, "direction", 0.3), "path[2].direction", "end direction", "0.3")


# -- path building and headings ---------------------------------------------------------

def test_arc_continues_tangentially_after_bezier():
    d = base()
    d["path"] = [d["path"][0], {"type": "arc", "radius": 0.5, "angle": -1.0}]
    s = scenario_from_dict(d)
    bez, arc = s.path.segments
    # independent end tangent of the cubic: direction of P3 - P2
    p2, p3 = np.array([1.8, 2.4]), np.array([3.0, 2.0])
    assert arc.start == pytest.approx((3.0, 2.0), abs=1e-12)
    assert math.cos(arc.start_direction - math.atan2(*(p3 - p2)[::-1])) == pytest.approx(1.0, abs=1e-12)
    assert s.path.junctions[0].turn == pytest.approx(0.0, abs=1e-9)
    # arc end from the centre: centre is radius to the right of the start tangent
    a0 = math.atan2(*(p3 - p2)[::-1])
    centre = p3 + 0.5 * np.array([math.sin(a0), -math.cos(a0)])
    end = centre + 0.5 * np.array([-math.sin(a0 - 1.0), math.cos(a0 - 1.0)])
    assert s.path.end == pytest.approx(tuple(end), abs=1e-12)
    assert s.path.length == pytest.approx(bez.length + 0.5, abs=1e-12)


def test_first_arc_from_and_direction():
    d = base()
    d["path"] = [{"type": "arc", "from": [1.0, 1.0], "direction": math.pi / 2, "radius": 2.0, "angle": math.pi}]
    s = scenario_from_dict(d)
    assert s.path.end == pytest.approx((-3.0, 1.0), abs=1e-12)  # half circle about [-1, 1]
    assert s.path.length == pytest.approx(2 * math.pi, abs=1e-12)


def test_headings():
    d = base()
    d["path"] = [{"type": "line", "to": [2.0, 0.0]}, {"type": "line", "to": [2.0, 1.0]}]
    for heading, cls in (({"type": "constant", "value": 0.5}, ConstantHeading),
                         ({"type": "linear", "from": 1.0, "to": 2.0}, LinearHeading),
                         ({"type": "smoothstep", "from": 1.0, "to": 2.0}, SmoothstepHeading),
                         ({"type": "tangent", "offset": 0.25}, TangentHeading)):
        d["heading"] = heading
        h = scenario_from_dict(d).heading
        assert isinstance(h, cls)
    # linear and smoothstep run over the whole path length (3 m): theta_d(L) = to
    d["heading"] = {"type": "linear", "from": 1.0, "to": 2.0}
    h = scenario_from_dict(d).heading
    assert h.evaluate(1.5).theta == pytest.approx(1.5) and h.evaluate(3.0).theta == pytest.approx(2.0)
    d["heading"] = {"type": "tangent", "offset": 0.25}
    h = scenario_from_dict(d).heading
    assert h.evaluate(2.5).theta == pytest.approx(math.pi / 2 + 0.25)


# -- defaults -----------------------------------------------------------------------------

def test_defaults_filled():
    d = {"robot": {"wheels": [[1, 0], [-1, 0]], "wheel_radius": 1, "max_drive_speed": 2, "max_steer_rate": 3},
         "path": [{"type": "line", "to": [1, 1]}],
         "heading": {"type": "tangent"}}
    s = scenario_from_dict(d)
    assert s.spec == {
        "name": "scenario",
        "robot": {"wheels": [[1.0, 0.0], [-1.0, 0.0]], "wheel_radius": 1.0, "max_drive_speed": 2.0,
                  "max_steer_rate": 3.0, "wheel_reversal": True},
        "path": [{"type": "line", "from": [0.0, 0.0], "to": [1.0, 1.0]}],
        "heading": {"type": "tangent", "offset": 0.0},
        "controller": {"k1": 1.0, "k2": 0.5, "k3": 1.0, "epsilon": 0.05},
        "sim": {"dt": 0.01, "t_max": 600.0},
    }
    assert all(type(v) is float for w in s.spec["robot"]["wheels"] for v in w)
    assert s.start is None and "start" not in s.spec
    assert s.gains == Gains(1.0, 0.5, 1.0, 0.05)
    assert (s.dt, s.t_max, s.name) == (0.01, 600.0, "scenario")
    assert s.robot.wheel_reversal is True
    d["path"] = [{"type": "arc", "radius": 1, "angle": 1}]
    assert s_first(d) == {"type": "arc", "from": [0.0, 0.0], "direction": 0.0, "radius": 1.0, "angle": 1.0}


def s_first(d):
    return scenario_from_dict(d).spec["path"][0]


def test_name_defaults_to_file_stem(tmp_path):
    text = FilePath(EXAMPLES[0]).read_text()
    text = "\n".join(line for line in text.splitlines() if not line.startswith("name ="))
    f = tmp_path / "my_run.toml"
    f.write_text(text)
    assert load_scenario(f).name == "my_run"
    assert parse_scenario(text).name == "scenario"
    assert load_scenario(f).spec["name"] == "my_run"


def test_tuples_accepted_in_a_dict():
    d = base()
    d["robot"]["wheels"] = tuple(tuple(w) for w in IMORO)
    d["path"] = (d["path"][0] | {"points": tuple(tuple(p) for p in d["path"][0]["points"])},)
    d["start"] = {"pose": (0.0, 0.0, 0.0)}
    b = base()
    b["path"] = b["path"][:1]
    b["start"] = {"pose": [0.0, 0.0, 0.0]}
    assert scenario_from_dict(d).spec == scenario_from_dict(b).spec


def test_start_pose():
    d = base()
    d["start"] = {"pose": [-0.1, -0.15, 0.2]}
    s = scenario_from_dict(d)
    assert tuple(s.start) == (-0.1, -0.15, 0.2) and s.spec["start"] == {"pose": [-0.1, -0.15, 0.2]}


# -- writing and round trip ----------------------------------------------------------------

@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.stem)
def test_round_trip_examples(example):
    s = load_scenario(example)
    text = s.to_toml()
    assert tomllib.loads(text) == s.spec  # the writer writes exactly the spec
    again = parse_scenario(text)
    assert again.spec == s.spec and again == s
    assert again.to_toml() == text
    assert again.path.length == s.path.length and again.path.end == s.path.end


def test_round_trip_awkward_values():
    d = base()
    d["name"] = 'a "quoted"\\ name\twith\nnewline, ünïcode \x01'
    d["robot"]["max_drive_speed"] = 0.1 + 0.2
    d["robot"]["wheel_radius"] = 1e-05
    d["robot"]["max_steer_rate"] = 1.2345678901234567e300
    d["robot"]["wheel_reversal"] = False
    d["robot"]["wheels"][0] = [-0.0, 1e-300]
    d["heading"] = {"type": "linear", "from": -0.0, "to": 1 / 3}
    d["start"] = {"pose": [1e20, -5e-324, math.pi]}
    d["sim"] = {"dt": 0.001, "t_max": 7}
    s = scenario_from_dict(d)
    again = parse_scenario(s.to_toml())
    assert again.spec == s.spec and again.name == d["name"]
    assert math.copysign(1.0, again.spec["heading"]["from"]) == -1.0
    assert again.robot.max_drive_speed == 0.1 + 0.2 and again.start.y == -5e-324
    assert hash(again) == hash(s)


def test_scenarios_compare_by_spec():
    a, b = scenario_from_dict(base()), scenario_from_dict(base())
    assert a == b
    d = base()
    d["controller"] = {"k1": 2.0}
    assert scenario_from_dict(d) != a


def test_run_uses_the_scenario():
    d = {"name": "tiny", "robot": {"wheels": IMORO, "wheel_radius": 0.1, "max_drive_speed": 0.5,
                                   "max_steer_rate": 1.0},
         "path": [{"type": "line", "to": [0.2, 0.0]}], "heading": {"type": "constant", "value": 0.0},
         "start": {"pose": [0.0, 0.01, 0.0]}, "sim": {"dt": 0.02, "t_max": 0.1}}
    r = scenario_from_dict(d).run()
    assert r.name == "tiny" and r.dt == 0.02
    assert tuple(r.data[0, 1:4]) == (0.0, 0.01, 0.0)
    assert r.data[-1, 0] <= 0.1 + 1e-12 and not r.reached_end  # 0.2 m at <= 0.5 m/s needs >= 0.4 s


# -- the reference scenarios ---------------------------------------------------------------

REFERENCE = {
    "bezier_spin": ('''name = "bezier_spin"
[robot]
wheels = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
wheel_radius = 0.105
max_drive_speed = 0.05
max_steer_rate = 0.4
[[path]]
type = "bezier"
points = [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 2.0]]
[heading]
type = "smoothstep"
from = 0.0
to = 6.283185307179586
''', 2.990563),
    "singular_pass": ('''name = "singular_pass"
[robot]
wheels = [[0.4, 0.3], [-0.4, 0.3], [-0.4, -0.3], [0.4, -0.3]]
wheel_radius = 0.1
max_drive_speed = 0.2
max_steer_rate = 1.0
[[path]]
type = "line"
to = [1.5707963267948966, 0.0]
[heading]
type = "linear"
from = 0.0
to = 3.141592653589793
''', 1.570796),
    "straight_crab": ('''name = "straight_crab"
[robot]
wheels = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
wheel_radius = 0.105
max_drive_speed = 0.05
max_steer_rate = 0.4
[[path]]
type = "line"
to = [2.0, 0.0]
[heading]
type = "constant"
value = 1.0
''', 2.0),
}


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_reference_scenarios(name):
    text, length = REFERENCE[name]
    s = parse_scenario(text)
    assert s.name == name
    assert round(s.path.length, 6) == length
    if name == "bezier_spin":
        # independent length: chords of the cubic at 200 000 parameter steps
        t = np.linspace(0.0, 1.0, 200_001)[:, None]
        p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 2.0]])
        b = ((1 - t) ** 3) * p[0] + 3 * t * (1 - t) ** 2 * p[1] + 3 * t * t * (1 - t) * p[2] + t ** 3 * p[3]
        assert s.path.length == pytest.approx(np.hypot(*np.diff(b, axis=0).T).sum(), abs=1e-8)
    # the example files hold the same scenarios
    example = [p for p in EXAMPLES if p.stem == name]
    if example:
        assert load_scenario(example[0]).spec == s.spec


def test_interface_example_parses():
    text = '''
name = "imoro-bezier"
[robot]
wheels = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
wheel_radius = 0.105
max_drive_speed = 0.05
max_steer_rate = 0.4
wheel_reversal = true
[[path]]
type = "bezier"
points = [[0.0, 0.0], [1.2, -0.4], [1.8, 2.4], [3.0, 2.0]]
[[path]]
type = "line"
to = [4.0, 2.0]
[[path]]
type = "arc"
radius = 1.0
angle = 1.5708
[heading]
type = "smoothstep"
from = 0.0
to = 6.283185307179586
[start]
pose = [-0.10, -0.15, 0.2]
[controller]
k1 = 1.0
k2 = 0.5
k3 = 1.0
epsilon = 0.05
[sim]
dt = 0.01
t_max = 600.0
'''
    s = parse_scenario(text)
    assert [type(g) for g in s.path.segments] == [Bezier, Line, Arc]
    assert s.path.length == pytest.approx(s.path.segments[0].length + 1.0 + 1.5708, abs=1e-12)
    # a corner where the line (along +x) meets the Bezier's end direction P3 - P2 = [1.2, -0.4],
    # then a tangential junction line -> arc
    assert s.path.junctions[0].turn == pytest.approx(math.atan2(0.4, 1.2), abs=1e-9)
    assert s.path.junctions[1].turn == pytest.approx(0.0, abs=1e-12)
    assert s.spec == scenario_from_dict(base() | {
        "name": "imoro-bezier", "start": {"pose": [-0.1, -0.15, 0.2]}}).spec
    assert isinstance(s, Scenario)
