"""The Python API refuses bad values like a scenario file does: one test per constructor and
rule, the message text compared with the scenario-file message for the same mistake."""

from __future__ import annotations

import copy
import math
import pickle
from fractions import Fraction

import numpy as np
import pytest

from steerpath.errors import (InvalidParameter, check_array, check_bool, check_integer, check_number,
                              check_numbers, check_point, check_points, describe, is_number)
from steerpath.faults import Faults
from steerpath.follower import Gains
from steerpath.heading import ConstantHeading, LinearHeading, SmoothstepHeading, TangentHeading
from steerpath.paths import Arc, Bezier, Line, Path
from steerpath.robot import Robot
from steerpath.scenario import ScenarioError, scenario_from_dict

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
ROBOT = dict(wheels=IMORO, wheel_radius=0.105, max_drive_speed=0.05, max_steer_rate=0.4)
POINT = "a pair of finite numbers [x, y]"
PATH = Path([Line((0.0, 0.0), (2.0, 0.0))])
NAN, INF = math.nan, math.inf


def base() -> dict:
    """A valid scenario dict whose path is the single line [0, 0] -> [2, 0]."""
    return {"robot": copy.deepcopy(ROBOT), "path": [{"type": "line", "to": [2.0, 0.0]}],
            "heading": {"type": "constant", "value": 0.0}}


def api_error(make) -> InvalidParameter:
    with pytest.raises(InvalidParameter) as info:
        make()
    err = info.value
    assert isinstance(err, ValueError) and not isinstance(err, ScenarioError)
    return err


def file_error(mutate) -> ScenarioError:
    d = base()
    mutate(d)
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(d, "s.toml")
    return info.value


def robot(**kw):
    return lambda: Robot(**(ROBOT | kw))


def in_robot(**kw):
    return lambda d: d["robot"].update(kw)


def first_segment(seg: dict):
    return lambda d: d.__setitem__("path", [seg])


def heading(h: dict):
    return lambda d: d.__setitem__("heading", h)


def section(name: str, table: dict):
    return lambda d: d.__setitem__(name, table)


CUSP = [[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]]  # B'(1/2) = 0, B(1/2) = (0.5, 0.75)
GAP = [Line((0.0, 0.0), (1.0, 0.0)), Line((1.0, 0.01), (2.0, 0.0))]

# (id, API call, API key, "expected ..., found ...", scenario mutation, scenario key)
CASES = [
    # Robot
    ("robot-negative", robot(max_drive_speed=-1.0), "max_drive_speed",
     "expected a finite number > 0, found -1.0", in_robot(max_drive_speed=-1.0), "robot.max_drive_speed"),
    ("robot-zero", robot(wheel_radius=0), "wheel_radius",
     "expected a finite number > 0, found 0", in_robot(wheel_radius=0), "robot.wheel_radius"),
    ("robot-string", robot(wheel_radius="0.1"), "wheel_radius",
     'expected a finite number > 0, found "0.1" (a string)', in_robot(wheel_radius="0.1"), "robot.wheel_radius"),
    ("robot-bool", robot(max_steer_rate=True), "max_steer_rate",
     "expected a finite number > 0, found true (a boolean)", in_robot(max_steer_rate=True), "robot.max_steer_rate"),
    ("robot-nan", robot(max_steer_rate=NAN), "max_steer_rate",
     "expected a finite number > 0, found nan", in_robot(max_steer_rate=NAN), "robot.max_steer_rate"),
    ("robot-inf", robot(max_drive_speed=INF), "max_drive_speed",
     "expected a finite number > 0, found inf", in_robot(max_drive_speed=INF), "robot.max_drive_speed"),
    ("wheels-string", robot(wheels="abcd"), "wheels",
     'expected an array of [x, y] pairs, found "abcd" (a string)', in_robot(wheels="abcd"), "robot.wheels"),
    ("wheels-number", robot(wheels=4), "wheels",
     "expected an array of [x, y] pairs, found 4", in_robot(wheels=4), "robot.wheels"),
    ("wheels-one", robot(wheels=[[0.1, 0.0]]), "wheels",
     "expected at least 2 wheels, found 1 wheel", in_robot(wheels=[[0.1, 0.0]]), "robot.wheels"),
    ("wheels-duplicate", robot(wheels=[[0.1, 0.0], [-0.1, 0.0], [0.1, 0.0]]), "wheels[2]",
     "expected a position distinct from wheels[0], found [0.1, 0.0]",
     in_robot(wheels=[[0.1, 0.0], [-0.1, 0.0], [0.1, 0.0]]), "robot.wheels[2]"),
    ("wheel-string", robot(wheels=[[0.1, 0.0], "ab"]), "wheels[1]",
     f'expected {POINT}, found "ab" (a string)', in_robot(wheels=[[0.1, 0.0], "ab"]), "robot.wheels[1]"),
    ("wheel-string-coordinate", robot(wheels=[[0.1, 0.0], [0.1, "0.2"]]), "wheels[1]",
     f'expected {POINT}, found [0.1, "0.2"]', in_robot(wheels=[[0.1, 0.0], [0.1, "0.2"]]), "robot.wheels[1]"),
    ("wheel-triple", robot(wheels=[[0.1, 0.0, 0.0], [0.2, 0.0]]), "wheels[0]",
     f"expected {POINT}, found [0.1, 0.0, 0.0]", in_robot(wheels=[[0.1, 0.0, 0.0], [0.2, 0.0]]), "robot.wheels[0]"),
    ("wheel-nan", robot(wheels=[[0.1, 0.0], [NAN, 0.2]]), "wheels[1]",
     f"expected {POINT}, found [nan, 0.2]", in_robot(wheels=[[0.1, 0.0], [NAN, 0.2]]), "robot.wheels[1]"),
    ("reversal-int", robot(wheel_reversal=1), "wheel_reversal",
     "expected a boolean (true or false), found 1", in_robot(wheel_reversal=1), "robot.wheel_reversal"),
    ("reversal-string", robot(wheel_reversal="yes"), "wheel_reversal",
     'expected a boolean (true or false), found "yes" (a string)', in_robot(wheel_reversal="yes"),
     "robot.wheel_reversal"),
    # Line
    ("line-string-start", lambda: Line(("1", 0), (1, 0)), "start",
     f'expected {POINT}, found ["1", 0]', first_segment({"type": "line", "from": ["1", 0], "to": [1, 0]}),
     "path[0].from"),
    ("line-string-end", lambda: Line((0, 0), "ab"), "end",
     f'expected {POINT}, found "ab" (a string)', first_segment({"type": "line", "to": "ab"}), "path[0].to"),
    ("line-bool", lambda: Line((0, 0), (1, True)), "end",
     f"expected {POINT}, found [1, true]", first_segment({"type": "line", "to": [1, True]}), "path[0].to"),
    ("line-inf", lambda: Line((0, 0), (-INF, 0)), "end",
     f"expected {POINT}, found [-inf, 0]", first_segment({"type": "line", "to": [-INF, 0]}), "path[0].to"),
    ("line-triple", lambda: Line((0, 0, 0), (1, 0)), "start",
     f"expected {POINT}, found [0, 0, 0]", first_segment({"type": "line", "from": [0, 0, 0], "to": [1, 0]}),
     "path[0].from"),
    ("line-zero-length", lambda: Line((1.0, 2.0), (1.0, 2.0)), "end",
     "expected a point different from the line's start [1.0, 2.0], found [1.0, 2.0]",
     first_segment({"type": "line", "from": [1.0, 2.0], "to": [1.0, 2.0]}), "path[0].to"),
    # Arc
    ("arc-radius-zero", lambda: Arc((0, 0), 0.0, 0.0, 1.0), "radius",
     "expected a finite number > 0, found 0.0", first_segment({"type": "arc", "radius": 0.0, "angle": 1.0}),
     "path[0].radius"),
    ("arc-radius-negative", lambda: Arc((0, 0), 0.0, -1, 1.0), "radius",
     "expected a finite number > 0, found -1", first_segment({"type": "arc", "radius": -1, "angle": 1.0}),
     "path[0].radius"),
    ("arc-radius-string", lambda: Arc((0, 0), 0.0, "1", 1.0), "radius",
     'expected a finite number > 0, found "1" (a string)',
     first_segment({"type": "arc", "radius": "1", "angle": 1.0}), "path[0].radius"),
    ("arc-angle-zero", lambda: Arc((0, 0), 0.0, 1.0, 0.0), "angle",
     "expected a finite number != 0, found 0.0", first_segment({"type": "arc", "radius": 1.0, "angle": 0.0}),
     "path[0].angle"),
    ("arc-angle-bool", lambda: Arc((0, 0), 0.0, 1.0, True), "angle",
     "expected a finite number != 0, found true (a boolean)",
     first_segment({"type": "arc", "radius": 1.0, "angle": True}), "path[0].angle"),
    ("arc-angle-inf", lambda: Arc((0, 0), 0.0, 1.0, INF), "angle",
     "expected a finite number != 0, found inf", first_segment({"type": "arc", "radius": 1.0, "angle": INF}),
     "path[0].angle"),
    ("arc-too-short", lambda: Arc((0, 0), 0.0, 1e-3, 1e-7), "angle",
     "expected a turning angle with radius * |angle| >= 1e-09 m, found 1e-07",
     first_segment({"type": "arc", "radius": 1e-3, "angle": 1e-7}), "path[0].angle"),
    ("arc-direction-nan", lambda: Arc((0, 0), NAN, 1.0, 1.0), "direction",
     "expected a finite number, found nan",
     first_segment({"type": "arc", "direction": NAN, "radius": 1.0, "angle": 1.0}), "path[0].direction"),
    ("arc-direction-string", lambda: Arc((0, 0), "0", 1.0, 1.0), "direction",
     'expected a finite number, found "0" (a string)',
     first_segment({"type": "arc", "direction": "0", "radius": 1.0, "angle": 1.0}), "path[0].direction"),
    ("arc-start-string", lambda: Arc("origin", 0.0, 1.0, 1.0), "start",
     f'expected {POINT}, found "origin" (a string)',
     first_segment({"type": "arc", "from": "origin", "radius": 1.0, "angle": 1.0}), "path[0].from"),
    # Bezier
    ("bezier-string", lambda: Bezier("abcd"), "points",
     'expected an array of [x, y] pairs, found "abcd" (a string)',
     first_segment({"type": "bezier", "points": "abcd"}), "path[0].points"),
    ("bezier-one-point", lambda: Bezier([[0.0, 0.0]]), "points",
     "expected at least 2 control points, found 1 point",
     first_segment({"type": "bezier", "points": [[0.0, 0.0]]}), "path[0].points"),
    ("bezier-all-equal", lambda: Bezier([[1.0, 2.0]] * 3), "points",
     "expected control points that are not all equal, found [[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]]",
     first_segment({"type": "bezier", "points": [[1.0, 2.0]] * 3}), "path[0].points"),
    ("bezier-cusp", lambda: Bezier(CUSP), "points",
     "expected a regular curve (B'(t) != 0), found derivative vanishing at t = 0.5, point [0.5, 0.75] "
     "(a cusp: split the curve there into two segments)",
     first_segment({"type": "bezier", "points": CUSP}), "path[0].points"),
    ("bezier-point-string", lambda: Bezier([[0.0, 0.0], "ab"]), "points[1]",
     f'expected {POINT}, found "ab" (a string)',
     first_segment({"type": "bezier", "points": [[0.0, 0.0], "ab"]}), "path[0].points[1]"),
    ("bezier-point-nan", lambda: Bezier([[0.0, 0.0], [1.0, NAN]]), "points[1]",
     f"expected {POINT}, found [1.0, nan]",
     first_segment({"type": "bezier", "points": [[0.0, 0.0], [1.0, NAN]]}), "path[0].points[1]"),
    # Path: a later segment starts at the previous end (in a file only a later Bezier can break it)
    ("path-gap", lambda: Path(GAP), "segments[1]",
     "expected a start at the previous segment's end [1.0, 0.0], found [1.0, 0.01] (0.01 m away)",
     lambda d: d.__setitem__("path", [{"type": "line", "to": [1.0, 0.0]},
                                      {"type": "bezier", "points": [[1.0, 0.01], [2.0, 0.0]]}]),
     "path[1].points[0]"),
    # heading profiles
    ("constant-string", lambda: ConstantHeading("1.0"), "value",
     'expected a finite number, found "1.0" (a string)', heading({"type": "constant", "value": "1.0"}),
     "heading.value"),
    ("constant-bool", lambda: ConstantHeading(False), "value",
     "expected a finite number, found false (a boolean)", heading({"type": "constant", "value": False}),
     "heading.value"),
    ("constant-nan", lambda: ConstantHeading(NAN), "value",
     "expected a finite number, found nan", heading({"type": "constant", "value": NAN}), "heading.value"),
    ("linear-start", lambda: LinearHeading("0", 1.0, 2.0), "start",
     'expected a finite number, found "0" (a string)', heading({"type": "linear", "from": "0", "to": 1.0}),
     "heading.from"),
    ("linear-end", lambda: LinearHeading(0.0, INF, 2.0), "end",
     "expected a finite number, found inf", heading({"type": "linear", "from": 0.0, "to": INF}), "heading.to"),
    ("smoothstep-end", lambda: SmoothstepHeading(0.0, [1.0], 2.0), "end",
     "expected a finite number, found [1.0]", heading({"type": "smoothstep", "from": 0.0, "to": [1.0]}),
     "heading.to"),
    ("tangent-offset", lambda: TangentHeading(PATH, "0.1"), "offset",
     'expected a finite number, found "0.1" (a string)', heading({"type": "tangent", "offset": "0.1"}),
     "heading.offset"),
    # follower.Gains and faults.Faults check their own ranges; the file re-raises them
    ("gains-k1", lambda: Gains(along_track=0.0), "k1", None, section("controller", {"k1": 0.0}), "controller.k1"),
    ("gains-k2", lambda: Gains(approach_sine=1.5), "k2", None, section("controller", {"k2": 1.5}), "controller.k2"),
    ("gains-k3", lambda: Gains(heading=-1.0), "k3", None, section("controller", {"k3": -1.0}), "controller.k3"),
    ("gains-epsilon-nan", lambda: Gains(boundary_layer=NAN), "epsilon", None,
     section("controller", {"epsilon": NAN}), "controller.epsilon"),
    ("faults-noise", lambda: Faults(position_noise=-0.1), "position_noise", None,
     section("faults", {"position_noise": -0.1}), "faults.position_noise"),
    ("faults-lag", lambda: Faults(actuator_lag=-1.0), "actuator_lag", None,
     section("faults", {"actuator_lag": -1.0}), "faults.actuator_lag"),
    ("faults-jitter", lambda: Faults(dt_min=0.02, dt_max=0.01), "dt_max", None,
     section("faults", {"dt_min": 0.02, "dt_max": 0.01}), "faults.dt_max"),
    ("faults-span", lambda: Faults(invalid_poses=((2.0, 1.0),)), "invalid_poses[0]", None,
     section("faults", {"invalid_poses": [[2.0, 1.0]]}), "faults.invalid_poses[0]"),
    ("faults-jump-time", lambda: Faults(pose_jumps=((-1.0, 0.0, 0.0, 0.0),)), "pose_jumps[0]", None,
     section("faults", {"pose_jumps": [[-1.0, 0.0, 0.0, 0.0]]}), "faults.pose_jumps[0]"),
    ("faults-seed", lambda: Faults(seed=1.5), "seed", None, section("faults", {"seed": 1.5}), "faults.seed"),
]


@pytest.mark.parametrize("make,key,detail,mutate,file_key", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_api_message_equals_the_file_message(make, key, detail, mutate, file_key):
    err = api_error(make)
    assert err.key == key
    if detail is not None:  # the wording of steerpath's own constructors, exactly
        assert str(err) == f"{key}: {detail}" and err.detail == detail
    assert str(err).startswith(f"{key}: expected ")
    ferr = file_error(mutate)
    assert ferr.key == file_key
    assert str(ferr) == f"s.toml: {file_key}: {err.detail}"  # the same mistake, the same words


@pytest.mark.parametrize("make,key,detail", [
    (lambda: Bezier([[0.0, 0.0], [1.0, 0.0]], tolerance=0.0), "tolerance", "expected a finite number > 0, found 0.0"),
    (lambda: Bezier([[0.0, 0.0], [1.0, 0.0]], tolerance="1e-9"), "tolerance",
     'expected a finite number > 0, found "1e-9" (a string)'),
    (lambda: Bezier({"a": 1}), "points", "expected an array of [x, y] pairs, found a table"),
    (lambda: Bezier(5), "points", "expected an array of [x, y] pairs, found 5"),
    (lambda: Path([]), "segments", "expected at least one segment, found []"),
    (lambda: Path("ab"), "segments", 'expected an array of segments (Line, Arc, Bezier, Spline), found "ab" (a string)'),
    (lambda: Path([Line((0, 0), (1, 0)), (1, 0)]), "segments[1]", "expected a segment (Line, Arc, Bezier, Spline), found [1, 0]"),
    (lambda: Path(GAP, continuity_tolerance=-1.0), "continuity_tolerance",
     "expected a finite number >= 0, found -1.0"),
    (lambda: Path(GAP, continuity_tolerance=NAN), "continuity_tolerance", "expected a finite number >= 0, found nan"),
    (lambda: SmoothstepHeading(0.0, 1.0, 0), "length", "expected a finite number > 0, found 0"),
    (lambda: LinearHeading(0.0, 1.0, -2.0), "length", "expected a finite number > 0, found -2.0"),
    (lambda: LinearHeading(0.0, 1.0, "2"), "length", 'expected a finite number > 0, found "2" (a string)'),
    (lambda: TangentHeading("path"), "path", 'expected a Path, found "path" (a string)'),
    (lambda: TangentHeading(PATH, NAN), "offset", "expected a finite number, found nan"),
    (lambda: Robot(wheels=[[0.1, 0.0], {"x": 1}], wheel_radius=0.1, max_drive_speed=1.0, max_steer_rate=1.0),
     "wheels[1]", f"expected {POINT}, found a table"),
    (lambda: Robot(wheels={(0.1, 0.0), (0.2, 0.0)}, wheel_radius=0.1, max_drive_speed=1.0, max_steer_rate=1.0),
     "wheels", "expected an array of [x, y] pairs, found {(0.1, 0.0), (0.2, 0.0)} (a set)"),
    (lambda: Robot(wheels=IMORO, wheel_radius=0.1, max_drive_speed=1.0, max_steer_rate=None),
     "max_steer_rate", "expected a finite number > 0, found None"),
])
def test_api_only_rules(make, key, detail):
    err = api_error(make)
    assert err.key == key
    if key == "wheels" and "set" in detail:  # the order a set prints in is not fixed
        assert str(err).startswith("wheels: expected an array of [x, y] pairs, found {") and "(a set)" in str(err)
    else:
        assert str(err) == f"{key}: {detail}"


def test_gains_and_faults_refuse_strings():
    """follower.Gains and faults.Faults refuse a string (their message wording is their own)."""
    assert api_error(lambda: Gains(heading="1")).key == "k3"
    assert api_error(lambda: Faults(heading_noise="0.1")).key == "heading_noise"
    assert api_error(lambda: Faults(seed="1")).key == "seed"


# -- what is accepted ------------------------------------------------------------------------

def test_numpy_values_and_arrays_are_accepted():
    r = Robot(wheels=np.array(IMORO), wheel_radius=np.float32(0.125), max_drive_speed=np.int64(2),
              max_steer_rate=np.float64(0.4), wheel_reversal=np.bool_(False))
    assert r.wheels == tuple(tuple(w) for w in IMORO)
    assert all(type(c) is float for w in r.wheels for c in w)
    assert (r.wheel_radius, r.max_drive_speed, r.max_steer_rate) == (0.125, 2.0, 0.4)
    assert type(r.max_drive_speed) is float and r.wheel_reversal is False
    line = Line(np.array([0.0, 0.0]), (np.float32(1.5), 0))
    assert line.end == (1.5, 0.0) and line.length == 1.5
    b = Bezier(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]))
    assert b.length == pytest.approx(2.0, abs=1e-12)
    arc = Arc((0, 0), Fraction(1, 2), 2, -1)  # any real number: int, Fraction
    assert (arc.direction, arc.radius, arc.angle) == (0.5, 2.0, -1.0)
    assert Path((s for s in [line])).length == 1.5  # any iterable of segments
    assert Robot(wheels=(w for w in IMORO), wheel_radius=1, max_drive_speed=1, max_steer_rate=1).n_wheels == 4


def test_ints_become_floats():
    h = LinearHeading(0, 1, 2)
    assert (h.start, h.end, h.length) == (0.0, 1.0, 2.0) and all(type(v) is float for v in (h.start, h.end, h.length))
    assert type(ConstantHeading(1).value) is float and type(TangentHeading(PATH, 1).offset) is float


# -- the shared checks (steerpath.errors) ---------------------------------------------------

@pytest.mark.parametrize("rule,accepted,refused", [
    ("", [0, -1e300, 5e-324, 2.5], [NAN, INF, -INF]),
    ("> 0", [5e-324, 1, 1e300], [0, 0.0, -0.0, -5e-324, INF]),
    (">= 0", [0, 0.0, -0.0, 1e-300], [-5e-324, -1, INF]),
    ("!= 0", [5e-324, -5e-324, -3], [0, 0.0, -0.0, NAN]),
    ("in (0, 1]", [1, 1.0, 0.5, 5e-324], [0.0, 1.0000000000000002, -0.5, 2, NAN]),
])
def test_check_number_rules(rule, accepted, refused):
    for v in accepted:
        got = check_number(v, "k", rule)
        assert got == float(v) and type(got) is float
    expected = f"a finite number {rule}".rstrip()
    for v in refused + ["1", True, None, [1.0], np.bool_(True)]:
        with pytest.raises(InvalidParameter) as info:
            check_number(v, "k", rule)
        assert info.value.key == "k" and info.value.expected == expected
        assert str(info.value) == f"k: expected {expected}, found {describe(v)}"


def test_check_number_huge_integer():
    with pytest.raises(InvalidParameter, match=r"^k: expected a finite number, found 100000\.\.\. "
                                               r"\(an integer of 401 digits\)$"):
        check_number(10**400, "k")
    assert check_number(10**300, "k") == 1e300


def test_is_number():
    assert all(is_number(v) for v in (0, 1.5, np.float32(1), np.int8(3), Fraction(1, 3), -INF, NAN))
    assert not any(is_number(v) for v in (True, False, np.bool_(True), "1", b"1", None, [1], 1j))


def test_check_integer_and_bool():
    assert check_integer(-3, "seed") == -3 and type(check_integer(np.int64(4), "seed")) is int
    for v in (1.0, True, "1", None):
        with pytest.raises(InvalidParameter, match=r"^seed: expected an integer, found "):
            check_integer(v, "seed")
    assert check_bool(np.bool_(True), "b") is True and check_bool(False, "b") is False
    for v in (0, 1, "true", None):
        with pytest.raises(InvalidParameter, match=r"^b: expected a boolean \(true or false\), found "):
            check_bool(v, "b")


def test_check_points_and_arrays():
    assert check_point((1, 2.5), "p") == (1.0, 2.5)
    assert check_points([(0, 0), np.array([1.0, 2.0])], "ps") == [(0.0, 0.0), (1.0, 2.0)]
    assert check_numbers([1, 2, 3], "pose", 3, "three") == [1.0, 2.0, 3.0]
    assert check_array(iter([1, 2]), "a", "x") == [1, 2]
    for bad in ("ab", b"ab", {"x": 1, "y": 2}, 3.0, np.float64(1.0), np.array(1.0), [1.0], [1.0, 2.0, 3.0],
                [1.0, True], [1.0, "2"], [1.0, NAN], (INF, 0.0), None):
        with pytest.raises(InvalidParameter) as info:
            check_point(bad, "p")
        assert str(info.value) == f"p: expected {POINT}, found {describe(bad)}"
    with pytest.raises(InvalidParameter, match=r"^ps\[1\]: expected a pair"):
        check_points([(0, 0), "ab"], "ps")
    for bad in ("ab", {"a": 1}, {1, 2}, 5, None):
        with pytest.raises(InvalidParameter, match=r"^a: expected x, found "):
            check_array(bad, "a", "x")


@pytest.mark.parametrize("value,text", [
    ("1.0", '"1.0" (a string)'), ('say "hi"\n', '"say \\"hi\\"\\n" (a string)'), (True, "true (a boolean)"),
    (np.bool_(False), "false (a boolean)"), (0.1 + 0.2, "0.30000000000000004"), (np.float64(1.5), "1.5"),
    (np.float32(0.5), "0.5"), (-0.0, "-0.0"), (NAN, "nan"), (-INF, "-inf"), (7, "7"), (np.int64(-2), "-2"),
    ({"a": 1}, "a table"), ([1, "a", True, [2.0, None]], '[1, "a", true, [2.0, None]]'), ((0.5, 1), "[0.5, 1]"),
    (np.array([1.0, 2.0]), "[1.0, 2.0]"), (list(range(10)), "[0, 1, 2, 3, 4, 5, 6, 7, ... (10 items)]"),
    ([{"x": 1}], "[{...}]"), (None, "None"),
])
def test_describe(value, text):
    assert describe(value) == text


def test_invalid_parameter_within_and_pickle():
    err = InvalidParameter("radius", "a finite number > 0", describe(-1.0))
    assert str(err) == "radius: expected a finite number > 0, found -1.0"
    assert str(err.within("path[2]")) == "path[2].radius: expected a finite number > 0, found -1.0"
    assert str(InvalidParameter("[3]", "x", "y").within("path")) == "path[3]: expected x, found y"
    assert str(InvalidParameter("", "x", "y").within("faults")) == "faults: expected x, found y"
    again = pickle.loads(pickle.dumps(err))
    assert type(again) is InvalidParameter and str(again) == str(err) and again.key == "radius"
    # a value that is not a string is described; a string is taken as its description
    assert str(InvalidParameter("k", "x", [1.0, NAN])) == "k: expected x, found [1.0, nan]"
    assert InvalidParameter("k", "x", True).found_text == "true (a boolean)"
