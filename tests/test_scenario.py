"""Scenario files: validation (one test per rule, exact messages), defaults, round trip,
path building, the [faults] table."""

from __future__ import annotations

import copy
import math
import pickle
import re
import tomllib
from pathlib import Path as FilePath
from string import Template

import numpy as np
import pytest

from steerpath.cli import main as cli_main
from steerpath.errors import InvalidParameter
from steerpath.faults import Faults
from steerpath.follower import Gains, PathFollower
from steerpath.heading import ConstantHeading, LinearHeading, SmoothstepHeading, TangentHeading
from steerpath.paths import Arc, Bezier, Line
from steerpath.scenario import (Scenario, ScenarioError, load_scenario, parse_scenario,
                                scenario_from_dict)

EXAMPLES = sorted((FilePath(__file__).resolve().parents[1] / "examples").glob("*.toml"))

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]

POINT = "a pair of finite numbers [x, y]"
MISSING = "no value (required key missing)"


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
    # every message is "key: expected ..., found ..." or "key: unknown key (...)"
    assert re.fullmatch(rf"{re.escape(source)}: {re.escape(err.key)}: "
                        r"(expected .+, found .+|unknown key \(.+\))", text), text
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


def message(mutate) -> str:
    """The error message for ``base()`` changed by ``mutate``."""
    data = base()
    mutate(data)
    return str(refused(data))


def setter(*path_and_value):
    *path, value = path_and_value

    def mutate(d):
        for k in path[:-1]:
            d = d.setdefault(k, {}) if isinstance(k, str) and k not in d else d[k]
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
    assert re.fullmatch(r"bad\.toml: line 4: Invalid value \(column \d+\)", msg), msg
    assert info.value.key == "line 4"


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
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    assert str(info.value) == f"{tmp_path}: is a directory, not a scenario file"


def test_not_utf8(tmp_path):
    f = tmp_path / "latin.toml"
    f.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert str(info.value) == f"{f}: line 1: not UTF-8 text"


def test_error_is_an_invalid_parameter_and_pickles():
    err = refused_with(setter("robot", "max_drive_speed", -1.0), "robot.max_drive_speed")
    assert isinstance(err, InvalidParameter) and isinstance(err, ValueError)
    assert err.source == "s.toml"
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == str(err) and again.key == err.key


@pytest.mark.parametrize("replace,key", [
    (("max_steer_rate = 0.4", "max_steer_rate = nan"), "robot.max_steer_rate"),
    (("max_steer_rate = 0.4", "max_steer_rat = 0.4"), "robot.max_steer_rat"),
    (("wheel_radius = 0.105", "wheel_radius = = 0.105"), "line "),
    (('type = "smoothstep"', 'type = "cosine"'), "heading.type"),
])
def test_errors_are_exit_status_2_with_one_line(tmp_path, capsys, replace, key):
    """What the command line does with these errors: exit 2, one line naming file and key."""
    f = tmp_path / "bad.toml"
    f.write_text(FilePath(EXAMPLES[0]).read_text().replace(*replace))
    out = tmp_path / "out"
    assert cli_main(["run", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"steerpath: error: {f}: {key}")
    assert not out.exists()


# -- missing tables and keys --------------------------------------------------------

@pytest.mark.parametrize("table,expected", [
    ("robot", "a table [robot]"), ("path", "one or more [[path]] tables"), ("heading", "a table [heading]")])
def test_missing_required_table(table, expected):
    assert message(deleter(table)) == f"s.toml: {table}: expected {expected}, found {MISSING}"


@pytest.mark.parametrize("key,expected", [
    ("wheels", "an array of [x, y] pairs"), ("wheel_radius", "a finite number > 0"),
    ("max_drive_speed", "a finite number > 0"), ("max_steer_rate", "a finite number > 0")])
def test_missing_robot_key(key, expected):
    assert message(deleter("robot", key)) == f"s.toml: robot.{key}: expected {expected}, found {MISSING}"


@pytest.mark.parametrize("index,key,expected", [
    (0, "type", 'one of "line", "arc", "bezier", "spline", "pathplanner"'), (0, "points", "an array of [x, y] pairs"),
    (1, "to", POINT), (2, "radius", "a finite number > 0"), (2, "angle", "a finite number != 0")])
def test_missing_segment_key(index, key, expected):
    assert message(deleter("path", index, key)) == \
        f"s.toml: path[{index}].{key}: expected {expected}, found {MISSING}"


def test_missing_start_pose():
    assert message(setter("start", {})) == \
        f"s.toml: start.pose: expected [x, y, theta] (three finite numbers), found {MISSING}"


@pytest.mark.parametrize("heading,key", [
    ({"type": "constant"}, "heading.value"),
    ({"type": "linear", "to": 1.0}, "heading.from"),
    ({"type": "linear", "from": 1.0}, "heading.to"),
    ({"type": "smoothstep", "from": 0.0}, "heading.to"),
    ({"type": "smoothstep", "to": 0.0}, "heading.from"),
])
def test_heading_missing_its_keys(heading, key):
    assert message(setter("heading", heading)) == f"s.toml: {key}: expected a finite number, found {MISSING}"


def test_heading_missing_its_type():
    assert message(deleter("heading", "type")) == \
        f's.toml: heading.type: expected one of "constant", "linear", "smoothstep", "tangent", "keyframes", "pathplanner", found {MISSING}'


# -- unknown keys -----------------------------------------------------------------

@pytest.mark.parametrize("where,key,suggestion", [
    ((), "controler", "controller"),
    ((), "fault", "faults"),
    (("robot",), "robot.max_steer_rat", "max_steer_rate"),
    (("robot",), "robot.wheel_reversl", "wheel_reversal"),
    (("path", 0), "path[0].point", "points"),
    (("path", 2), "path[2].radus", "radius"),
    (("path", 1), "path[1].too", "to"),
    (("heading",), "heading.form", "from"),
    (("sim",), "sim.tmax", "t_max"),
    (("start",), "start.poses", "pose"),
    (("controller",), "controller.epsilom", "epsilon"),
    (("faults",), "faults.seeds", "seed"),
    (("faults",), "faults.pose_jump", "pose_jumps"),
    (("faults",), "faults.position_nose", "position_noise"),
])
def test_unknown_key_suggests_the_nearest(where, key, suggestion):
    typo = key.rsplit(".", 1)[-1]

    def mutate(d):
        d.setdefault("sim", {})
        d.setdefault("controller", {})
        d.setdefault("faults", {})
        d.setdefault("start", {"pose": [0.0, 0.0, 0.0]})
        for k in where:
            d = d[k]
        d[typo] = 1.0
    assert message(mutate) == f"s.toml: {key}: unknown key (did you mean {suggestion}?)"


@pytest.mark.parametrize("table, suggestion", [("simulation", "sim"), ("control", "controller"),
                                               ("fault", "faults")])
def test_a_table_name_written_out_or_cut_short_suggests_the_key(table, suggestion):
    """A whole word for a short key ([simulation] for [sim]) is too far for difflib's ratio: a
    key it starts with, or one starting with it, is suggested (scenario.md promises the
    nearest valid key; it listed them all)."""
    def mutate(d):
        d[table] = {}
    assert message(mutate) == f"s.toml: {table}: unknown key (did you mean {suggestion}?)"


def test_unknown_key_without_close_match_lists_valid_keys():
    # radius belongs to an arc, not to a line
    assert message(setter("path", 1, "radius", 1.0)) == \
        "s.toml: path[1].radius: unknown key (valid keys: type, from, to)"


def test_heading_keys_of_another_type_are_unknown():
    assert message(setter("heading", {"type": "constant", "value": 1.0, "to": 2.0})) == \
        "s.toml: heading.to: unknown key (valid keys: type, value, value_deg)"


def test_unknown_key_in_toml_text():
    text = (FilePath(EXAMPLES[0]).read_text()).replace("max_steer_rate", "max_steer_rat")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "x.toml")
    assert str(info.value) == "x.toml: robot.max_steer_rat: unknown key (did you mean max_steer_rate?)"


# -- types --------------------------------------------------------------------------

@pytest.mark.parametrize("where,value,expected,shown", [
    (("robot", "max_drive_speed"), "0.05", "a finite number > 0", '"0.05" (a string)'),
    (("robot", "max_drive_speed"), True, "a finite number > 0", "true (a boolean)"),
    (("robot", "wheel_radius"), [0.1], "a finite number > 0", "[0.1]"),
    (("robot", "max_steer_rate"), {"v": 1}, "a finite number > 0", "a table"),
    (("controller", "k1"), True, "a finite number > 0", "true (a boolean)"),
    (("controller", "k2"), "0.5", "a finite number in (0, 1]", '"0.5" (a string)'),
    (("sim", "dt"), False, "a finite number > 0", "false (a boolean)"),
    (("sim", "t_max"), "600", "a finite number > 0", '"600" (a string)'),
    (("heading", "to"), "6.28", "a finite number", '"6.28" (a string)'),
    (("heading", "from"), [0.0], "a finite number", "[0.0]"),
    (("path", 2, "radius"), "1", "a finite number > 0", '"1" (a string)'),
    (("path", 2, "angle"), True, "a finite number != 0", "true (a boolean)"),
])
def test_number_expected(where, value, expected, shown):
    key = ".".join(where[:1]) + "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in where[1:])
    assert message(setter(*where, value)) == f"s.toml: {key}: expected {expected}, found {shown}"


def test_heading_value_and_offset_types():
    assert message(setter("heading", {"type": "constant", "value": "1"})) == \
        's.toml: heading.value: expected a finite number, found "1" (a string)'
    assert message(setter("heading", {"type": "tangent", "offset": False})) == \
        "s.toml: heading.offset: expected a finite number, found false (a boolean)"


def test_first_arc_types():
    def first_arc(**kw):
        def mutate(d):
            d["path"] = [{"type": "arc", "radius": 1.0, "angle": 1.0} | kw]
        return mutate
    assert message(first_arc(direction="0")) == \
        's.toml: path[0].direction: expected a finite number, found "0" (a string)'
    assert message(first_arc(**{"from": "origin"})) == \
        f's.toml: path[0].from: expected {POINT}, found "origin" (a string)'


@pytest.mark.parametrize("wheel,shown", [
    ([0.1], "[0.1]"), ([0.1, 0.2, 0.3], "[0.1, 0.2, 0.3]"), ("ab", '"ab" (a string)'), (0.5, "0.5"),
    ([0.1, "0.2"], '[0.1, "0.2"]'), ([True, 0.2], "[true, 0.2]"), ({"x": 1}, "a table"), ([], "[]")])
def test_wheel_that_is_not_a_pair(wheel, shown):
    assert message(setter("robot", "wheels", 1, wheel)) == \
        f"s.toml: robot.wheels[1]: expected {POINT}, found {shown}"


@pytest.mark.parametrize("wheels,shown", [("abcd", '"abcd" (a string)'), (4, "4"), ({"a": [0, 0]}, "a table")])
def test_wheels_not_an_array(wheels, shown):
    assert message(setter("robot", "wheels", wheels)) == \
        f"s.toml: robot.wheels: expected an array of [x, y] pairs, found {shown}"


@pytest.mark.parametrize("point,shown", [([1.0], "[1.0]"), ("ab", '"ab" (a string)'), ([1.0, True], "[1.0, true]")])
def test_point_that_is_not_a_pair(point, shown):
    assert message(setter("path", 1, "to", point)) == f"s.toml: path[1].to: expected {POINT}, found {shown}"
    assert message(setter("path", 0, "points", 2, point)) == \
        f"s.toml: path[0].points[2]: expected {POINT}, found {shown}"
    assert message(setter("path", 1, "from", point)) == f"s.toml: path[1].from: expected {POINT}, found {shown}"


@pytest.mark.parametrize("mutate,text", [
    (setter("robot", "wheel_reversal", "yes"),
     'robot.wheel_reversal: expected a boolean (true or false), found "yes" (a string)'),
    (setter("robot", "wheel_reversal", 1), "robot.wheel_reversal: expected a boolean (true or false), found 1"),
    (setter("name", 3), "name: expected a string, found 3"),
    (setter("path", {"type": "line", "to": [1.0, 0.0]}), "path: expected an array of tables [[path]], found a table"),
    (setter("path", []), "path: expected at least one [[path]] segment, found []"),
    (setter("path", 1, 3.0), "path[1]: expected a table [[path]], found 3.0"),
    (setter("heading", "constant"), 'heading: expected a table [heading], found "constant" (a string)'),
    (setter("robot", [1.0]), "robot: expected a table [robot], found [1.0]"),
    (setter("controller", 1.0), "controller: expected a table [controller], found 1.0"),
    (setter("sim", "fast"), 'sim: expected a table [sim], found "fast" (a string)'),
    (setter("start", [0.0, 0.0, 0.0]), "start: expected a table [start], found [0.0, 0.0, 0.0]"),
    (setter("faults", True), "faults: expected a table [faults], found true (a boolean)"),
    (setter("start", {"pose": [0.0, 0.0]}), "start.pose: expected [x, y, theta] (three finite numbers), found [0.0, 0.0]"),
    (setter("start", {"pose": [0.0, 0.0, "0"]}),
     'start.pose: expected [x, y, theta] (three finite numbers), found [0.0, 0.0, "0"]'),
    (setter("path", 0, "points", {"a": 1}), "path[0].points: expected an array of [x, y] pairs, found a table"),
    (setter("path", 0, "points", "abcd"), 'path[0].points: expected an array of [x, y] pairs, found "abcd" (a string)'),
])
def test_other_types(mutate, text):
    assert message(mutate) == f"s.toml: {text}"


# -- non-finite numbers: NaN and +-inf in every numeric field of a TOML file -----------

FULL = Template('''name = "full"
[robot]
wheels = [[$w0x, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, $w3y]]
wheel_radius = $wheel_radius
max_drive_speed = $max_drive_speed
max_steer_rate = $max_steer_rate

[[path]]
type = "arc"
from = [$a0x, 0.0]
direction = $a0dir
radius = $a0r
angle = $a0ang

[[path]]
type = "line"
from = [1.0, $l1fy]
to = [1.0, $l1ty]

[[path]]
type = "bezier"
points = [[1.0, 2.0], [$b2x, 3.0], [2.0, 3.0]]

[[path]]
type = "arc"
direction = $a3dir
radius = $a3r
angle = $a3ang

[heading]
$heading

[start]
pose = [$px, 0.0, 0.0]

[controller]
k1 = $k1
k2 = $k2
k3 = $k3
epsilon = $epsilon

[sim]
dt = $dt
t_max = $t_max

[faults]
position_noise = $pn
heading_noise = $hn
actuator_lag = $lag
dt_min = $dtmin
dt_max = $dtmax
pose_jumps = [[1.0, $jdx, 0.0, 0.0]]
invalid_poses = [[2.0, $ipend]]
seed = $seed
''')
HEADINGS = {"linear": 'type = "linear"\nfrom = $hf\nto = $ht', "constant": 'type = "constant"\nvalue = $hv',
            "tangent": 'type = "tangent"\noffset = $ho'}
FULL_VALUES = dict(w0x="0.3275", w3y="-0.1675", wheel_radius="0.105", max_drive_speed="0.05",
                   max_steer_rate="0.4", a0x="0.0", a0dir="0.0", a0r="1.0", a0ang="1.5707963267948966",
                   l1fy="1.0", l1ty="2.0", b2x="1.0", a3dir="0.0", a3r="0.5", a3ang="1.0", hf="0.0",
                   ht="1.0", hv="0.5", ho="0.25", px="0.0", k1="1.0", k2="0.5", k3="1.0", epsilon="0.05",
                   dt="0.01", t_max="600.0", pn="0.001", hn="0.002", lag="0.05", dtmin="0.009",
                   dtmax="0.011", jdx="0.05", ipend="2.5", seed="7")
FINITE = "a finite number"
NON_FINITE_CASES = [  # placeholder, heading type, key path, expected, found (V: the value)
    ("w0x", "linear", "robot.wheels[0]", POINT, "[V, 0.1675]"),
    ("w3y", "linear", "robot.wheels[3]", POINT, "[0.3275, V]"),
    ("wheel_radius", "linear", "robot.wheel_radius", f"{FINITE} > 0", "V"),
    ("max_drive_speed", "linear", "robot.max_drive_speed", f"{FINITE} > 0", "V"),
    ("max_steer_rate", "linear", "robot.max_steer_rate", f"{FINITE} > 0", "V"),
    ("a0x", "linear", "path[0].from", POINT, "[V, 0.0]"),
    ("a0dir", "linear", "path[0].direction", FINITE, "V"),
    ("a0r", "linear", "path[0].radius", f"{FINITE} > 0", "V"),
    ("a0ang", "linear", "path[0].angle", f"{FINITE} != 0", "V"),
    ("l1fy", "linear", "path[1].from", POINT, "[1.0, V]"),
    ("l1ty", "linear", "path[1].to", POINT, "[1.0, V]"),
    ("b2x", "linear", "path[2].points[1]", POINT, "[V, 3.0]"),
    ("a3dir", "linear", "path[3].direction", FINITE, "V"),
    ("a3r", "linear", "path[3].radius", f"{FINITE} > 0", "V"),
    ("a3ang", "linear", "path[3].angle", f"{FINITE} != 0", "V"),
    ("hf", "linear", "heading.from", FINITE, "V"),
    ("ht", "linear", "heading.to", FINITE, "V"),
    ("hv", "constant", "heading.value", FINITE, "V"),
    ("ho", "tangent", "heading.offset", FINITE, "V"),
    ("px", "linear", "start.pose", "[x, y, theta] (three finite numbers)", "[V, 0.0, 0.0]"),
    ("k1", "linear", "controller.k1", f"{FINITE} > 0", "V"),
    ("k2", "linear", "controller.k2", f"{FINITE} in (0, 1]", "V"),
    ("k3", "linear", "controller.k3", f"{FINITE} > 0", "V"),
    ("epsilon", "linear", "controller.epsilon", f"{FINITE} > 0", "V"),
    ("dt", "linear", "sim.dt", f"{FINITE} > 0", "V"),
    ("t_max", "linear", "sim.t_max", f"{FINITE} > 0", "V"),
    ("pn", "linear", "faults.position_noise", f"{FINITE} >= 0", "V"),
    ("hn", "linear", "faults.heading_noise", f"{FINITE} >= 0", "V"),
    ("lag", "linear", "faults.actuator_lag", f"{FINITE} >= 0", "V"),
    ("dtmin", "linear", "faults.dt_min", f"{FINITE} > 0", "V"),
    ("dtmax", "linear", "faults.dt_max", f"{FINITE} > 0", "V"),
    ("jdx", "linear", "faults.pose_jumps[0]", "[t, dx, dy, dtheta] (four finite numbers)", "[1.0, V, 0.0, 0.0]"),
    ("ipend", "linear", "faults.invalid_poses[0]", "[t_start, t_end] (two finite numbers)", "[2.0, V]"),
    ("seed", "linear", "faults.seed", "an integer", "V"),
]


def full_text(heading: str = "linear", **values: str) -> str:
    return Template(FULL.template.replace("$heading", HEADINGS[heading])).substitute(FULL_VALUES | values)


@pytest.mark.parametrize("heading", sorted(HEADINGS))
def test_full_template_is_valid(heading):
    s = parse_scenario(full_text(heading))
    assert [type(g) for g in s.path.segments] == [Arc, Line, Bezier, Arc]
    assert s.faults == Faults(0.001, 0.002, 0.05, 0.009, 0.011, ((1.0, 0.05, 0.0, 0.0),), ((2.0, 2.5),), 7)
    assert {p for p, *_ in NON_FINITE_CASES} == set(FULL_VALUES)  # every numeric field is covered


@pytest.mark.parametrize("literal", ["nan", "inf", "-inf", "+inf", "-nan"])
@pytest.mark.parametrize("placeholder,heading,key,expected,found", NON_FINITE_CASES,
                         ids=[c[2] for c in NON_FINITE_CASES])
def test_non_finite_numbers(placeholder, heading, key, expected, found, literal):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(full_text(heading, **{placeholder: literal}), "f.toml")
    shown = str(float(literal))  # how Python writes the value TOML reads: nan, inf, -inf
    assert str(info.value) == f"f.toml: {key}: expected {expected}, found {found.replace('V', shown)}"


def test_huge_integer_is_not_finite():
    big = 10**400
    assert message(setter("robot", "max_drive_speed", big)) == \
        "s.toml: robot.max_drive_speed: expected a finite number > 0, found 100000... (an integer of 401 digits)"
    refused_with(setter("path", 1, "to", [-big, 0]), "path[1].to", f"expected {POINT}")


# -- robot rules --------------------------------------------------------------------

def test_fewer_than_two_wheels():
    assert message(setter("robot", "wheels", [[0.3, 0.1]])) == \
        "s.toml: robot.wheels: expected at least 2 wheels, found 1 wheel"
    assert message(setter("robot", "wheels", [])) == "s.toml: robot.wheels: expected at least 2 wheels, found 0 wheels"


def test_duplicate_wheels():
    wheels = [[0.3, 0.1], [-0.3, 0.1], [0.3, 0.1]]
    assert message(setter("robot", "wheels", wheels)) == \
        "s.toml: robot.wheels[2]: expected a position distinct from wheels[0], found [0.3, 0.1]"


@pytest.mark.parametrize("key", ["wheel_radius", "max_drive_speed", "max_steer_rate"])
@pytest.mark.parametrize("value", [0.0, -0.1, 0, -0.0])
def test_non_positive_robot_numbers(key, value):
    assert message(setter("robot", key, value)) == \
        f"s.toml: robot.{key}: expected a finite number > 0, found {value!r}"


@pytest.mark.parametrize("key", ["dt", "t_max"])
@pytest.mark.parametrize("value", [0.0, -1.0, -3])
def test_non_positive_sim_numbers(key, value):
    assert message(setter("sim", {key: value})) == f"s.toml: sim.{key}: expected a finite number > 0, found {value!r}"


# -- gains (ranges checked by follower.Gains, re-raised under controller.) ---------------

@pytest.mark.parametrize("key,value,rule", [
    ("k1", 0.0, "> 0"), ("k1", -1.0, "> 0"), ("k3", 0.0, "> 0"), ("k3", -2.0, "> 0"),
    ("k2", 0.0, "(0, 1]"), ("k2", -0.5, "(0, 1]"), ("k2", 1.0000001, "(0, 1]"),
    ("epsilon", 0.0, "> 0"), ("epsilon", -0.01, "> 0"),
])
def test_gains_out_of_range(key, value, rule):
    text = message(setter("controller", {key: value}))
    assert re.fullmatch(rf"s\.toml: controller\.{key}: expected .*{re.escape(rule)}, found {re.escape(repr(value))}",
                        text), text


def test_gains_at_range_limit_and_mapping():
    d = base()
    d["controller"] = {"k1": 1.5, "k2": 1, "k3": 0.25, "epsilon": 0.01}
    s = scenario_from_dict(d)
    assert s.gains == Gains(along_track=1.5, approach_sine=1.0, heading=0.25, boundary_layer=0.01)
    assert isinstance(s.spec["controller"]["k2"], float)


@pytest.mark.parametrize("key", ["latency", "steering_delay"])
@pytest.mark.parametrize("value,rule", [(-0.01, ">= 0"), (1.5, "[0, 1]"), ("a", "number"), (True, "number")])
def test_latency_out_of_range(key, value, rule):
    text = message(setter("controller", {key: value}))
    assert text.startswith(f"s.toml: controller.{key}: expected") and rule in text, text


def test_latency_is_given_or_absent():
    """[controller] latency: in the spec (and the TOML written back) only when given; a run on
    the kinematic plant compensates exactly what is given, none when absent; the summary
    says how much."""
    d = base()
    plain = scenario_from_dict(d)
    assert plain.latency is None and "latency" not in plain.spec["controller"] and plain.run_latency() == 0.0
    d["controller"] = {"latency": 0.02}
    s = scenario_from_dict(d)
    assert s.latency == 0.02 and s.run_latency() == 0.02
    again = parse_scenario(s.to_toml())
    assert again.latency == 0.02 and again.to_toml() == s.to_toml()
    short = {"sim": {"dt": 0.01, "t_max": 3.0}}
    ran = scenario_from_dict({**d, **short}).run().summary()
    assert ran["latency"] == 0.02 and "latency" not in scenario_from_dict({**base(), **short}).run().summary()


def test_steering_delay_is_given_or_absent():
    """[controller] steering_delay: in the spec only when given; a run delays the steering
    set-points by it (the logged angles are the undelayed run's a delay earlier: the first
    period's at rest, then behind by the plan's rate times the delay), none when absent."""
    d = {**base(), "sim": {"dt": 0.01, "t_max": 3.0}}
    plain = scenario_from_dict(d)
    assert plain.steering_delay is None and "steering_delay" not in plain.spec["controller"]
    assert plain.run_steering_delay() == 0.0
    d["controller"] = {"steering_delay": 0.004}
    s = scenario_from_dict(d)
    assert s.steering_delay == 0.004 and s.run_steering_delay() == 0.004
    again = parse_scenario(s.to_toml())
    assert again.steering_delay == 0.004 and again.to_toml() == s.to_toml()
    follower = PathFollower(s.robot, s.path, s.heading, s.gains)
    planned = []

    class Recording:  # the follower, its commands (the plan) kept
        finished = property(lambda self: follower.finished)
        path_parameter = property(lambda self: follower.path_parameter)

        def update(self, pose, dt):
            planned.append(follower.update(pose, dt))
            return planned[-1]

    ran = s.run(controller=Recording())
    assert ran.summary()["steering_delay"] == 0.004 and "steering_delay" not in plain.run().summary()
    logged = ran.wheel_columns("phi")
    plan = np.array([c.angles for c in planned])
    rates = np.array([c.steer_rates for c in planned])
    assert np.max(np.abs(rates[:20])) > 0.0  # (the wheels steer at the start)
    np.testing.assert_array_equal(logged[0], plan[0])
    np.testing.assert_allclose(logged[1:], plan[1:] - 0.004 * rates[:-1], atol=1e-12)


# -- segment and heading types ---------------------------------------------------------

@pytest.mark.parametrize("kind,shown", [("clothoid", '"clothoid" (a string)'), (3, "3"), (["line"], '["line"]')])
def test_unknown_segment_type(kind, shown):
    assert message(setter("path", 1, "type", kind)) == \
        f's.toml: path[1].type: expected one of "line", "arc", "bezier", "spline", "pathplanner", found {shown}'


@pytest.mark.parametrize("kind,shown", [("cosine", '"cosine" (a string)'), (True, "true (a boolean)")])
def test_unknown_heading_type(kind, shown):
    assert message(setter("heading", "type", kind)) == \
        f's.toml: heading.type: expected one of "constant", "linear", "smoothstep", "tangent", "keyframes", "pathplanner", found {shown}'


# -- degenerate geometry ----------------------------------------------------------------

def test_bezier_with_fewer_than_two_points():
    assert message(setter("path", 0, "points", [[0.0, 0.0]])) == \
        "s.toml: path[0].points: expected at least 2 control points, found 1 point"
    assert message(setter("path", 0, "points", [])) == \
        "s.toml: path[0].points: expected at least 2 control points, found 0 points"


def test_bezier_with_all_points_equal():
    assert message(setter("path", 0, "points", [[1.0, 2.0]] * 3)) == \
        "s.toml: path[0].points: expected control points that are not all equal, " \
        "found [[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]]"


def test_zero_length_line():
    d = base()
    d["path"] = [{"type": "line", "from": [1.0, 2.0], "to": [1.0, 2.0]}]
    assert str(refused(d)) == \
        "s.toml: path[0].to: expected a point different from the line's start [1.0, 2.0], found [1.0, 2.0]"


def test_zero_length_later_line():
    # the line after the Bezier starts at its end [3, 2]
    assert message(setter("path", 1, "to", [3.0, 2.0])) == \
        "s.toml: path[1].to: expected a point different from the line's start [3.0, 2.0], found [3.0, 2.0]"


@pytest.mark.parametrize("value", [0.0, -1.0, 0])
def test_arc_radius_not_positive(value):
    assert message(setter("path", 2, "radius", value)) == \
        f"s.toml: path[2].radius: expected a finite number > 0, found {value!r}"


@pytest.mark.parametrize("value", [0.0, -0.0, 0])
def test_arc_angle_zero(value):
    assert message(setter("path", 2, "angle", value)) == \
        f"s.toml: path[2].angle: expected a finite number != 0, found {value!r}"


def test_arc_shorter_than_1e_9_m():
    # radius 1 mm, angle 1e-7 rad: an arc of 1e-10 m is degenerate like a zero-length line
    def mutate(d):
        d["path"][2].update(radius=1e-3, angle=-1e-7)
    assert message(mutate) == \
        "s.toml: path[2].angle: expected a turning angle with radius * |angle| >= 1e-09 m, found -1e-07"
    d = base()
    d["path"][2].update(radius=1e-3, angle=2e-6)  # 2e-9 m is accepted
    assert scenario_from_dict(d).path.segments[2].length == pytest.approx(2e-9, rel=1e-12)


def bezier_derivative(points, t):
    """B'(t) of a Bezier curve from the derivative's control points n (P[k+1] - P[k])."""
    p = np.array(points, dtype=float)
    n = len(p) - 1
    q = n * np.diff(p, axis=0)
    return sum(math.comb(n - 1, k) * (1 - t) ** (n - 1 - k) * t**k * q[k] for k in range(n))


def test_bezier_cusp_is_refused():
    # a real cusp: the cubic turns back on itself at t = 1/2, where B'(1/2) = 0 and the
    # tangent direction flips (B' ~ (1 - 2t) (1 - 2t, 1) near t = 1/2)
    points = [[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]]
    assert np.allclose(bezier_derivative(points, 0.5), 0.0, atol=1e-15)
    before, after = bezier_derivative(points, 0.49), bezier_derivative(points, 0.51)
    assert np.dot(before, after) < 0.0  # the direction of travel reverses: a cusp
    d = base()
    d["path"] = [{"type": "bezier", "points": points}]
    # the cusp point: B(1/2) = (P0 + 3 P1 + 3 P2 + P3) / 8 = (0.5, 0.75)
    assert str(refused(d)) == (
        "s.toml: path[0].points: expected a regular curve (B'(t) != 0), found derivative vanishing "
        "at t = 0.5, point [0.5, 0.75] (a cusp: split the curve there into two segments)")


def test_bezier_cusp_split_into_two_segments_is_accepted():
    # the fix the message gives: two segments meeting at the cusp point [0.5, 0.75], each
    # regular up to its ends (no repeated control point there: the de Casteljau halves of
    # the cubic end in a repeated point and are refused like any B'(t) = 0). Here two
    # quadratics with the cubic's end tangents; they meet at a corner, turning half a turn.
    d = base()
    d["path"] = [{"type": "bezier", "points": [[0.0, 0.0], [0.5, 0.5], [0.5, 0.75]]},
                 {"type": "bezier", "points": [[0.5, 0.75], [0.5, 0.5], [1.0, 0.0]]}]
    s = scenario_from_dict(d)
    assert len(s.path.junctions) == 1
    assert abs(s.path.junctions[0].turn) == pytest.approx(math.pi, abs=1e-9)
    assert s.path.end == pytest.approx((1.0, 0.0), abs=1e-12)


@pytest.mark.parametrize("points,where", [
    ([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], "t = 0.5, point [0.5, 0]"),  # runs out and back along x
    ([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [1.0, 0.0]], "t = 0.5, point [0.5, 0]"),  # stops and goes on
    ([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]], "t = 0, point [0, 0]"),  # repeated control point at the start
    ([[0.0, 0.0], [1.0, 2.0], [2.0, 2.0], [2.0, 2.0]], "t = 1, point [2, 2]"),  # and at the end
])
def test_bezier_with_vanishing_derivative(points, where):
    assert np.allclose(bezier_derivative(points, float(where[4:where.index(",")])), 0.0, atol=1e-15)
    err = refused_with(setter("path", 0, "points", points), "path[0].points", "regular curve")
    assert f"found derivative vanishing at {where} (a cusp: split the curve there into two segments)" in str(err)


# -- continuity -------------------------------------------------------------------------

def test_later_line_from_must_equal_previous_end():
    assert message(setter("path", 1, "from", [3.0, 2.1])) == \
        "s.toml: path[1].from: expected the previous segment's end [3.0, 2.0], found [3.0, 2.1] (0.1 m away)"


def arc_end() -> tuple[float, float]:
    """End of the base path's arc: from [4, 2] along +x, radius 1, turning 1.5708 rad left
    about the centre [4, 3]."""
    return (4.0 + math.sin(1.5708), 3.0 - math.cos(1.5708))


def test_later_bezier_must_start_at_previous_end():
    def mutate(d):
        d["path"].append({"type": "bezier", "points": [[9.0, 9.0], [10.0, 9.0]]})
    err = refused_with(mutate, "path[3].points[0]", "expected a start at the previous segment's end [")
    x, y = arc_end()
    gap = math.hypot(9.0 - x, 9.0 - y)
    assert re.fullmatch(r"s\.toml: path\[3\]\.points\[0\]: expected a start at the previous segment's end "
                        r"\[(\S+), (\S+)\], found \[9\.0, 9\.0\] \((\S+) m away\)", str(err))
    got = [float(v) for v in re.findall(r"\[(\S+), (\S+)\], found", str(err))[0]]
    assert got == pytest.approx([x, y], abs=1e-12)
    assert f"({gap:.3g} m away)" in str(err)


def test_continuity_tolerance_is_1e_9():
    ok = base()
    ok["path"][1]["from"] = [3.0 + 5e-10, 2.0]
    end = arc_end()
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
    assert message(setter("path", 2, "from", [4.0, 2.5])) == \
        "s.toml: path[2].from: expected the previous segment's end [4.0, 2.0], found [4.0, 2.5] (0.5 m away)"
    assert message(setter("path", 2, "direction", 0.3)) == (
        "s.toml: path[2].direction: expected the previous segment's end direction 0.0 "
        "(a later arc continues tangentially; leave direction out), found 0.3")
    assert message(setter("path", 2, "direction", "0")) == \
        's.toml: path[2].direction: expected a finite number, found "0" (a string)'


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
    assert s.faults is None and "faults" not in s.spec and "[faults]" not in s.to_toml()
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
    d["robot"]["max_steer_rate"] = 999.99999999999989  # the largest float below the range's 1000
    d["robot"]["wheel_reversal"] = False
    d["robot"]["wheels"][0] = [-0.0, 1e-300]
    d["heading"] = {"type": "linear", "from": -0.0, "to": 1 / 3}
    d["start"] = {"pose": [1e6, -5e-324, math.pi]}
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


# -- the [faults] table -------------------------------------------------------------------

FAULTS = {"position_noise": 0.002, "heading_noise": 0.01, "actuator_lag": 0.05, "dt_min": 0.009,
          "dt_max": 0.011, "pose_jumps": [[3.0, 0.1, -0.05, 0.2], [1.0, 0.0, 0.0, -0.1]],
          "invalid_poses": [[2.0, 2.5]], "seed": 42}


def with_faults(faults: dict) -> dict:
    d = base()
    d["faults"] = copy.deepcopy(faults)
    return d


def test_faults_table_maps_onto_faults():
    s = scenario_from_dict(with_faults(FAULTS))
    assert s.faults == Faults(position_noise=0.002, heading_noise=0.01, actuator_lag=0.05, dt_min=0.009,
                              dt_max=0.011, pose_jumps=((1.0, 0.0, 0.0, -0.1), (3.0, 0.1, -0.05, 0.2)),
                              invalid_poses=((2.0, 2.5),), seed=42)
    # the spec holds the jumps in time order, as Faults applies them
    assert s.spec["faults"] == FAULTS | {"pose_jumps": [[1.0, 0.0, 0.0, -0.1], [3.0, 0.1, -0.05, 0.2]]}


def test_faults_defaults():
    s = scenario_from_dict(with_faults({}))
    assert s.faults == Faults()
    assert s.spec["faults"] == {"position_noise": 0.0, "heading_noise": 0.0, "actuator_lag": 0.0,
                                "pose_jumps": [], "invalid_poses": [], "seed": 0}
    s = scenario_from_dict(with_faults({"position_noise": 1, "pose_jumps": [[0, 1, 2, 3]]}))
    assert s.spec["faults"]["position_noise"] == 1.0 and s.spec["faults"]["pose_jumps"] == [[0.0, 1.0, 2.0, 3.0]]
    assert all(type(v) is float for v in s.spec["faults"]["pose_jumps"][0])
    assert "dt_min" not in s.spec["faults"] and "dt_max" not in s.spec["faults"]


@pytest.mark.parametrize("faults", [FAULTS, {}, {"seed": -3, "heading_noise": 1e-300}])
def test_faults_round_trip(faults):
    s = scenario_from_dict(with_faults(faults))
    text = s.to_toml()
    assert "\n[faults]\n" in text
    assert tomllib.loads(text) == s.spec
    again = parse_scenario(text)
    assert again.spec == s.spec and again.faults == s.faults and again.to_toml() == text


def test_faults_from_toml_text():
    text = FilePath(EXAMPLES[0]).read_text() + (
        "\n[faults]\nposition_noise = 0.001  # m\nactuator_lag = 0.1\n"
        "pose_jumps = [[2.0, 0.05, 0.0, 0.0]]\ninvalid_poses = [[1.0, 1.5], [3.0, 3.25]]\nseed = 7\n")
    s = parse_scenario(text)
    assert s.faults == Faults(position_noise=0.001, actuator_lag=0.1, pose_jumps=((2.0, 0.05, 0.0, 0.0),),
                              invalid_poses=((1.0, 1.5), (3.0, 3.25)), seed=7)


def tiny(**extra) -> dict:
    return {"name": "tiny", "robot": {"wheels": IMORO, "wheel_radius": 0.1, "max_drive_speed": 0.5,
                                      "max_steer_rate": 1.0},
            "path": [{"type": "line", "to": [0.2, 0.0]}], "heading": {"type": "constant", "value": 0.0},
            "start": {"pose": [0.0, 0.01, 0.0]}, "sim": {"dt": 0.02, "t_max": 0.2}} | extra


def test_run_passes_the_faults():
    # a pose jump due at t = 0 moves the robot before the first row is logged
    r = scenario_from_dict(tiny(faults={"pose_jumps": [[0.0, 0.05, -0.02, 0.1]]})).run()
    assert tuple(r.data[0, 1:4]) == pytest.approx((0.05, -0.01, 0.1), abs=1e-15)
    assert tuple(scenario_from_dict(tiny()).run().data[0, 1:4]) == (0.0, 0.01, 0.0)
    # period jitter: every logged period lies in [dt_min, dt_max], and they differ
    r = scenario_from_dict(tiny(faults={"dt_min": 0.01, "dt_max": 0.03, "seed": 1})).run()
    periods = np.diff(r.column("t"))
    assert periods.min() >= 0.01 - 1e-12 and periods.max() <= 0.03 + 1e-12 and np.ptp(periods) > 1e-3


@pytest.mark.parametrize("faults,text", [
    ({"position_noise": "0.1"}, 'faults.position_noise: expected a finite number >= 0, found "0.1" (a string)'),
    ({"heading_noise": True}, "faults.heading_noise: expected a finite number >= 0, found true (a boolean)"),
    ({"actuator_lag": [0.1]}, "faults.actuator_lag: expected a finite number >= 0, found [0.1]"),
    ({"dt_min": "0.01", "dt_max": 0.02}, 'faults.dt_min: expected a finite number > 0, found "0.01" (a string)'),
    ({"seed": 1.5}, "faults.seed: expected an integer, found 1.5"),
    ({"seed": 1.0}, "faults.seed: expected an integer, found 1.0"),
    ({"seed": "1"}, 'faults.seed: expected an integer, found "1" (a string)'),
    ({"seed": True}, "faults.seed: expected an integer, found true (a boolean)"),
    ({"pose_jumps": 1.0}, "faults.pose_jumps: expected an array of [t, dx, dy, dtheta] (four finite numbers), "
                          "found 1.0"),
    ({"pose_jumps": [1.0, 0.0, 0.0, 0.0]},
     "faults.pose_jumps[0]: expected [t, dx, dy, dtheta] (four finite numbers), found 1.0"),
    ({"pose_jumps": [[1.0, 0.0, 0.0]]},
     "faults.pose_jumps[0]: expected [t, dx, dy, dtheta] (four finite numbers), found [1.0, 0.0, 0.0]"),
    ({"pose_jumps": [[1.0, 0.0, 0.0, 0.0], [2.0, "0", 0.0, 0.0]]},
     'faults.pose_jumps[1]: expected [t, dx, dy, dtheta] (four finite numbers), found [2.0, "0", 0.0, 0.0]'),
    ({"invalid_poses": "always"},
     'faults.invalid_poses: expected an array of [t_start, t_end] (two finite numbers), found "always" (a string)'),
    ({"invalid_poses": [[1.0]]},
     "faults.invalid_poses[0]: expected [t_start, t_end] (two finite numbers), found [1.0]"),
    ({"invalid_poses": [[1.0, False]]},
     "faults.invalid_poses[0]: expected [t_start, t_end] (two finite numbers), found [1.0, false]"),
])
def test_faults_types(faults, text):
    assert str(refused(with_faults(faults))) == f"s.toml: {text}"


@pytest.mark.parametrize("faults,key,shown", [
    # the ranges are those of steerpath.faults.Faults, re-raised under faults.
    ({"position_noise": -0.1}, "faults.position_noise", "-0.1"),
    ({"heading_noise": -1e-9}, "faults.heading_noise", "-1e-09"),
    ({"actuator_lag": -0.5}, "faults.actuator_lag", "-0.5"),
    ({"dt_min": 0.0, "dt_max": 0.01}, "faults.dt_min", "0.0"),
    ({"dt_min": 0.02, "dt_max": 0.01}, "faults.dt_max", "0.01"),
    ({"pose_jumps": [[-1.0, 0.0, 0.0, 0.0]]}, "faults.pose_jumps[0]", "-1.0"),
    ({"invalid_poses": [[2.0, 1.0]]}, "faults.invalid_poses[0]", "[2.0, 1.0]"),
    ({"invalid_poses": [[-1.0, 1.0]]}, "faults.invalid_poses[0]", "-1.0"),
])
def test_faults_out_of_range(faults, key, shown):
    err = refused(with_faults(faults))
    assert err.key == key and shown in str(err).rsplit(", found ", 1)[1], str(err)


@pytest.mark.parametrize("faults", [{"dt_min": 0.01}, {"dt_max": 0.01}])
def test_faults_dt_min_and_dt_max_together(faults):
    err = refused(with_faults(faults))
    assert err.key in ("faults.dt_min", "faults.dt_max") and "dt_min and dt_max" in str(err), str(err)
