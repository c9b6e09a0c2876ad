"""Accepted ranges (steerpath.ranges, docs/scenario.md): a value just beyond a range is
refused with the range in the message, exit status 2; a value at either end of it is
accepted and runs (every logged number finite); the cases of issue 12 that used to crash
are refused; the documented table is the code's."""

from __future__ import annotations

import copy
import json
import math
import random
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from steerpath import ranges
from steerpath.cli import MAX_BOUND_SAMPLES, main
from steerpath.errors import RULES, describe
from steerpath.faults import FaultInjector, Faults
from steerpath.geometry import Pose2d
from steerpath.scenario import MAX_FILE_BYTES, ScenarioError, scenario_from_dict, spec_to_toml

ROOT = Path(__file__).resolve().parents[1]


def base() -> dict:
    return {"name": "r",
            "robot": {"wheels": [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]], "wheel_radius": 0.05,
                      "max_drive_speed": 1.0, "max_steer_rate": 5.0},
            "path": [{"type": "line", "to": [1.0, 0.0]}],
            "heading": {"type": "linear", "from": 0.0, "to": 1.0},
            "sim": {"dt": 0.01, "t_max": 0.05}}


def setter(*keys):
    """A function setting ``data[keys...] = value`` (the last table created if missing)."""
    def put(data, value):
        d = data
        for k in keys[:-1]:
            d = d.setdefault(k, {}) if isinstance(k, str) else d[k]
        d[keys[-1]] = value
    return put


def point_setter(*keys, index: int):
    def put(data, value):
        setter(*keys)(data, None)
        d = data
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = [0.0, 0.0]
        d[keys[-1]][index] = value
    return put


#: key path in messages -> (how to set it, its range); values are set on base()
CASES = {
    "robot.wheel_radius": (setter("robot", "wheel_radius"), ranges.WHEEL_RADIUS),
    "robot.max_drive_speed": (setter("robot", "max_drive_speed"), ranges.DRIVE_SPEED),
    "robot.max_steer_rate": (setter("robot", "max_steer_rate"), ranges.STEER_RATE),
    "path[0].radius": (lambda d, v: d.update(path=[{"type": "arc", "radius": v, "angle": 1e-3 / min(v, 1.0)}]),
                       ranges.ARC_RADIUS),
    "path[0].angle": (lambda d, v: d.update(path=[{"type": "arc", "radius": 1e-3, "angle": v}]), ranges.ARC_ANGLE),
    "path[0].direction": (lambda d, v: d.update(path=[{"type": "arc", "radius": 1.0, "angle": 1.0, "direction": v}]),
                          ranges.ANGLE),
    "heading.to": (setter("heading", "to"), ranges.ANGLE),
    "heading.from": (setter("heading", "from"), ranges.ANGLE),
    "controller.k1": (setter("controller", "k1"), ranges.GAIN),
    "controller.k3": (setter("controller", "k3"), ranges.GAIN),
    "controller.epsilon": (setter("controller", "epsilon"), ranges.BOUNDARY_LAYER),
    "sim.dt": (lambda d, v: d.update(sim={"dt": v, "t_max": 3 * v}), ranges.PERIOD),
    "sim.t_max": (lambda d, v: d.update(sim={"dt": min(max(v / 5, 1e-6), 10.0), "t_max": v}), ranges.T_MAX),
    "faults.position_noise": (setter("faults", "position_noise"), ranges.POSITION_NOISE),
    "faults.heading_noise": (setter("faults", "heading_noise"), ranges.HEADING_NOISE),
    "faults.actuator_lag": (setter("faults", "actuator_lag"), ranges.ACTUATOR_LAG),
    "faults.dt_min": (lambda d, v: d.update(faults={"dt_min": v, "dt_max": 10.0}, sim={"dt": 0.01, "t_max": 3 * v}),
                      ranges.PERIOD),
    "robot.max_drive_accel": (setter("robot", "max_drive_accel"), ranges.DRIVE_ACCEL),
    "robot.max_steer_accel": (setter("robot", "max_steer_accel"), ranges.STEER_ACCEL),
    "path[0].angle_deg": (lambda d, v: d.update(path=[{"type": "arc", "radius": 1e-3, "angle_deg": v}]),
                          ranges.ARC_ANGLE_DEG),
    "path[0].direction_deg": (lambda d, v: d.update(path=[{"type": "arc", "radius": 1.0, "angle": 1.0,
                                                            "direction_deg": v}]), ranges.ANGLE_DEG),
    "path[0].start_direction": (lambda d, v: d.update(path=[{"type": "spline", "points": SPLINE, "start_direction": v}]),
                                ranges.ANGLE),
    "path[0].end_direction_deg": (lambda d, v: d.update(path=[{"type": "spline", "points": SPLINE,
                                                                "end_direction_deg": v}]), ranges.ANGLE_DEG),
    "heading.to_deg": (lambda d, v: d.update(heading={"type": "smoothstep", "from": 0.0, "to_deg": v}), ranges.ANGLE_DEG),
    "heading.value_deg": (lambda d, v: d.update(heading={"type": "constant", "value_deg": v}), ranges.ANGLE_DEG),
    "heading.keyframes[1].angle": (lambda d, v: d.update(heading=_keyframes("angle", v)), ranges.ANGLE),
    "heading.keyframes[1].angle_deg": (lambda d, v: d.update(heading=_keyframes("angle_deg", v)), ranges.ANGLE_DEG),
}
SPLINE = [[0.0, 0.0], [0.5, 0.2], [1.0, 0.0]]


def _keyframes(key: str, value: float) -> dict:
    return {"type": "keyframes", "keyframes": [{"s": 0.0, "angle": 0.0}, {"fraction": 1.0, key: value}]}


POINTS = {  # key path -> (setter of one coordinate, range); the other coordinate is 0
    "robot.wheels[0]": (lambda d, v, i: d["robot"]["wheels"].__setitem__(0, [v, 0.5] if i == 0 else [0.5, v]),
                        ranges.WHEEL_COORDINATE),
    "path[0].to": (lambda d, v, i: d.update(path=[{"type": "line", "to": [v, 1.0] if i == 0 else [1.0, v]}]),
                   ranges.COORDINATE),
    "path[0].from": (lambda d, v, i: d.update(path=[{"type": "line", "from": [v, 1.0] if i == 0 else [1.0, v],
                                                     "to": [v - math.copysign(1.0, v), 1.0] if i == 0
                                                     else [1.0, v - math.copysign(1.0, v)]}]), ranges.COORDINATE),
    "start.pose": (lambda d, v, i: d.update(start={"pose": [v, 0.0, 0.0] if i == 0 else [0.0, 0.0, v]}), None),
    "path[0].points[1]": (lambda d, v, i: d.update(path=[{"type": "spline", "points": [
        [0.0, 0.0], [v, 1.0] if i == 0 else [1.0, v]]}]), ranges.COORDINATE),
}


def _ends(rng: ranges.Range) -> list[float]:
    """The range's ends that its rule admits (not 0 for "> 0")."""
    return [v for v in (rng.lo, rng.hi) if RULES[rng.rule](v)]


def _beyond(rng: ranges.Range) -> list[float]:
    out = [math.nextafter(rng.hi, math.inf)]
    if rng.lo > 0 or rng.rule in ("", "!= 0"):
        out.append(math.nextafter(rng.lo, -math.inf))
    return out


def _finite_run(data: dict) -> None:
    r = scenario_from_dict(copy.deepcopy(data), "s.toml").run()
    assert r.rows >= 2 and np.isfinite(r.data).all()
    s = r.summary()
    assert all(math.isfinite(v) for v in s.values() if isinstance(v, float)), s
    assert s["lower_bound_time"] > 0.0


@pytest.mark.parametrize("key", sorted(CASES))
def test_a_value_beyond_a_range_is_refused_and_its_ends_run(key):
    """Just beyond an end: refused, the message naming the key and the range; at an end
    (that the key's own rule admits): a run whose every logged number is finite."""
    put, rng = CASES[key]
    for v in _beyond(rng) + _ends(rng):
        data = base()
        put(data, v)
        if rng.lo <= v <= rng.hi:
            _finite_run(data)
            continue
        with pytest.raises(ScenarioError) as info:
            scenario_from_dict(data, "s.toml")
        assert str(info.value) == f"s.toml: {key}: expected {rng.text}, found {describe(v)}"
        assert rng.bounds in str(info.value)


@pytest.mark.parametrize("key", sorted(POINTS))
def test_points_beyond_and_at_their_range(key):
    put, rng = POINTS[key]
    for i in (0, 1):
        r = rng or (ranges.COORDINATE if i == 0 else ranges.ANGLE)
        for v in (r.hi, r.lo):
            data = base()
            put(data, v, i)
            _finite_run(data)
        data = base()
        put(data, math.nextafter(r.hi, math.inf), i)
        with pytest.raises(ScenarioError, match=re.escape(r.bounds)) as info:
            scenario_from_dict(data, "s.toml")
        assert info.value.key == key


def test_the_step_count_limit():
    data = base()
    data["sim"] = {"dt": 1e-6, "t_max": 10.0}  # exactly 1e7 periods: accepted (not run here)
    scenario_from_dict(data)
    data["sim"]["t_max"] = math.nextafter(10.0, 11.0)
    with pytest.raises(ScenarioError, match=r"sim.t_max: expected at most 1e\+07 control periods \(t_max <= 10 s"):
        scenario_from_dict(data)
    data = base()
    data["sim"] = {"dt": 0.01, "t_max": 100.0}
    data["faults"] = {"dt_min": 1e-5, "dt_max": 0.01}  # 1e7 periods of dt_min
    scenario_from_dict(data)
    data["faults"]["dt_min"] = 9.99e-6
    with pytest.raises(ScenarioError, match=r"at faults.dt_min = 9.99e-06 s\), found 100.0"):
        scenario_from_dict(data)


def test_counts_and_sizes():
    data = base()
    data["robot"]["wheels"] = [[math.cos(k / 10), math.sin(k / 10)] for k in range(ranges.MAX_WHEELS)]
    _finite_run(data)
    data["robot"]["wheels"].append([2.0, 2.0])
    with pytest.raises(ScenarioError, match="robot.wheels: expected at most 64 wheels, found 65 wheels"):
        scenario_from_dict(data)
    data = base()
    n = ranges.MAX_BEZIER_POINTS
    pts = [[k * 1e4 / (n - 1), 100.0 * (-1.0) ** k] for k in range(n)]  # 10 km, alternating by 100 m
    data["path"] = [{"type": "bezier", "points": pts}]
    data["sim"]["dt"], data["sim"]["t_max"] = 1.0, 3.0
    _finite_run(data)
    data["path"][0]["points"] = pts + [[1e4 + 1.0, 0.0]]
    with pytest.raises(ScenarioError, match=r"path\[0\].points: expected at most 400 control points .*found 401 points"):
        scenario_from_dict(data)
    data = base()
    data["path"] = [{"type": "arc", "radius": 1e6, "angle": 10.0}]  # 1e7 m: the longest path
    scenario_from_dict(data)
    data["path"][0]["angle"] = 10.000001
    with pytest.raises(ScenarioError, match="path: expected a path of at most 1e\\+07 m, found one of 1e\\+07 m"):
        scenario_from_dict(data)
    data = base()
    data["name"] = "n" * ranges.MAX_NAME_LENGTH
    scenario_from_dict(data)
    data["name"] += "n"
    with pytest.raises(ScenarioError, match="name: expected a string of at most 256 characters, found one of 257"):
        scenario_from_dict(data)
    data = base()
    data["faults"] = {"seed": 2**63 - 1}
    assert scenario_from_dict(data).faults.seed == 2**63 - 1
    data["faults"] = {"seed": -2**63 - 1}
    with pytest.raises(ScenarioError, match=r"faults.seed: expected an integer in \[-2\*\*63, 2\*\*63 - 1\]"):
        scenario_from_dict(data)


ISSUE_CASES = [  # (what, TOML lines appended or replacing, key named)
    ("dt = 5e-324", ("dt = 0.01", "dt = 5e-324"), "sim.dt"),
    ("t_max = 1e308", ("t_max = 1.0", "t_max = 1e308"), "sim.t_max"),
    ("a tiny max_drive_speed", ("max_drive_speed = 1.0", "max_drive_speed = 1e-300"), "robot.max_drive_speed"),
    ("a subnormal faults.dt_min", ("#faults", "[faults]\ndt_min = 5e-324\ndt_max = 0.01"), "faults.dt_min"),
    ("a wheel at 1e200", ("[0.3, 0.2], [-0.3", "[1e200, 0.2], [-0.3"), "robot.wheels[0]"),
    ("a heading span of +-1e308", ('from = 0.0\nto = 1.0', 'from = -1e308\nto = 1e308'), "heading.from"),
    ("an infinite line", ("to = [1.0, 0.0]", "to = [1e308, 0.0]"), "path[0].to"),
    ("bounds of 1e308", ("max_steer_rate = 5.0", "max_steer_rate = 1e308"), "robot.max_steer_rate"),
    ("a 1e7 m line", ("to = [1.0, 0.0]", "to = [1e7, 0.0]"), "path[0].to"),
    ("an r = 1e9 arc", ('type = "line"\nto = [1.0, 0.0]', 'type = "arc"\nradius = 1e9\nangle = 1.0'), "path[0].radius"),
    ("arrays nested 3,000 deep", ("#faults", "deep = " + "[" * 3000 + "]" * 3000), "nested too deeply"),
]

ISSUE_TEXT = """name = "r"
[robot]
wheels = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]
wheel_radius = 0.05
max_drive_speed = 1.0
max_steer_rate = 5.0
[[path]]
type = "line"
to = [1.0, 0.0]
[heading]
type = "linear"
from = 0.0
to = 1.0
[sim]
dt = 0.01
t_max = 1.0
#faults
"""


@pytest.mark.parametrize("what, change, key", ISSUE_CASES, ids=[c[0] for c in ISSUE_CASES])
@pytest.mark.parametrize("command", ["run", "bound"])
def test_the_issues_crashing_scenarios_are_refused(tmp_path, capsys, what, change, key, command):
    assert change[0] in ISSUE_TEXT
    f = tmp_path / "s.toml"
    f.write_text(ISSUE_TEXT.replace(change[0], change[1], 1))
    argv = [command, str(f)] + (["--out", str(tmp_path / "out")] if command == "run" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"steerpath: error: {f}: ") and key in err
    assert not (tmp_path / "out").exists()


def test_bound_refuses_a_grid_too_fine(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(ISSUE_TEXT.replace("to = [1.0, 0.0]", "to = [1e5, 0.0]"))
    assert main(["bound", str(f), "--ds", "1e-4"]) == 2  # 1e9 samples
    err = capsys.readouterr().err
    assert err == ("steerpath: error: --ds: expected a grid of at most 1e+08 samples over the path's 100000 m, "
                   "i.e. ds >= 0.001 m, found 0.0001\n")
    assert main(["bound", str(f), "--ds", "1e300"]) == 0  # coarser than the path: one interval


def _doc_tables() -> list[list[list[str]]]:
    """The tables of docs/scenario.md's "Accepted ranges" section, as rows of cells (header
    and rule lines dropped, backticks removed)."""
    text = (ROOT / "docs" / "scenario.md").read_text().split("## Accepted ranges", 1)[1].split("\n## ", 1)[0]
    tables, rows = [], []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            rows.append([c.strip().replace("`", "") for c in line.strip().strip("|").split("|")])
        elif rows:
            tables.append(rows[2:])
            rows = []
    return tables


def test_the_documented_table_is_the_codes():
    """docs/scenario.md, "Accepted ranges": every row's range and limit is the one the code
    uses (read from the tables, compared with steerpath.ranges)."""
    values, limits = _doc_tables()
    by_key = {"sim.dt, faults.dt_min, faults.dt_max": ranges.PERIOD, "sim.t_max": ranges.T_MAX,
              "sim.position_tolerance": ranges.POSITION_TOLERANCE, "sim.heading_tolerance": ranges.HEADING_TOLERANCE,
              "robot.wheel_radius": ranges.WHEEL_RADIUS, "robot.max_drive_speed": ranges.DRIVE_SPEED,
              "robot.max_steer_rate": ranges.STEER_RATE,
              "robot.wheels, robot.footprint (each coordinate)": ranges.WHEEL_COORDINATE,
              "plant.mass, plant.wheel_mass": ranges.MASS, "plant.inertia": ranges.YAW_INERTIA,
              "plant.friction": ranges.FRICTION, "plant.timestep": ranges.PHYSICS_STEP,
              "path coordinates, start.pose x and y, faults.pose_jumps dx and dy": ranges.COORDINATE,
              "heading values, keyframe angles, arc direction, spline start_direction and end_direction, "
              "start.pose theta, faults.pose_jumps dtheta": ranges.ANGLE,
              "the same angles in degrees (_deg keys)": ranges.ANGLE_DEG,
              "arc radius": ranges.ARC_RADIUS, "arc angle": ranges.ARC_ANGLE, "arc angle_deg": ranges.ARC_ANGLE_DEG,
              "pathplanner field_size (length and width)": ranges.FIELD_SIZE,
              "robot.max_drive_accel": ranges.DRIVE_ACCEL, "robot.max_steer_accel": ranges.STEER_ACCEL,
              "robot.max_base_speed, robot.speed_zones max_speed": ranges.DRIVE_SPEED,
              "robot.max_yaw_rate": ranges.STEER_RATE, "robot.max_base_accel": ranges.DRIVE_ACCEL,
              "robot.max_yaw_accel": ranges.STEER_ACCEL,
              "robot.speed_zones start and end": ranges.COORDINATE,
              "controller.k1, controller.k3": ranges.GAIN, "controller.epsilon": ranges.BOUNDARY_LAYER,
              "controller.latency": ranges.LATENCY, "controller.steering_delay": ranges.STEERING_DELAY,
              "faults.position_noise": ranges.POSITION_NOISE, "faults.heading_noise": ranges.HEADING_NOISE,
              "faults.actuator_lag": ranges.ACTUATOR_LAG, "faults.pose_jumps t, faults.invalid_poses": ranges.EVENT_TIME}
    assert {row[0]: (float(row[1]), float(row[2]), row[3]) for row in values} == {
        k: (r.lo, r.hi, r.unit) for k, r in by_key.items()}
    assert {row[0]: float(row[1]) for row in limits} == {
        "control periods of a run (t_max / dt)": ranges.MAX_STEPS, "wheels": ranges.MAX_WHEELS,
        "Bezier control points": ranges.MAX_BEZIER_POINTS, "path length [m]": ranges.MAX_PATH_LENGTH,
        "points of all the curves of a path (Bezier, spline, 4 per PathPlanner cubic)": ranges.MAX_CURVE_POINTS,
        "arc-length table intervals of all the curves of a path": ranges.MAX_TABLE_INTERVALS,
        "segments of a path ([[path]] tables and PathPlanner cubics)": ranges.MAX_SEGMENTS,
        "keyframes of a heading (a PathPlanner file: its rotation targets and 2)": ranges.MAX_KEYFRAMES,
        "name length [characters]": ranges.MAX_NAME_LENGTH, "scenario file size [bytes]": MAX_FILE_BYTES,
        "samples of steerpath bound (length / ds)": MAX_BOUND_SAMPLES}


def test_dropout_lookup_against_brute_force():
    """The injector's merged, bisected spans against checking every span, at random times
    (and at every span's ends)."""
    rng = random.Random(5)
    for _ in range(50):
        spans = [sorted((rng.uniform(0, 10), rng.uniform(0, 10))) for _ in range(rng.randint(0, 12))]
        spans += [[t, t] for t in (rng.uniform(0, 10) for _ in range(2))]  # empty spans
        injector = FaultInjector(Faults(invalid_poses=spans), 0.01)
        times = [rng.uniform(-1, 11) for _ in range(200)] + [t for s in spans for t in s]
        for t in times:
            expected = any(a <= t < b for a, b in spans)
            assert math.isnan(injector.measure(Pose2d(0.0, 0.0, 0.0), t).x) == expected, (spans, t)


def test_accepted_ends_write_back_exactly():
    """A scenario with every range at an end round-trips through the scenario as run."""
    data = base()
    data["robot"].update(wheel_radius=1e3, max_drive_speed=1e-6, max_steer_rate=1e3)
    data["controller"] = {"k1": 1e6, "k3": 1e-6, "epsilon": 1e-9}
    data["sim"] = {"dt": 10.0, "t_max": 1e7}
    s = scenario_from_dict(data)
    assert scenario_from_dict(tomllib.loads(spec_to_toml(s.spec))).spec == s.spec


def _quadratic(delta: float) -> tuple[float, float]:
    """Largest curvature x length and length of the quadratic Bezier (0, 0), (1, 0), (0,
    delta), in closed form: B' = 2 (1 - 2t, t delta), B' x B'' = 4 delta (constant), so the
    curvature peaks where |B'| is least, at t = 2 / (4 + delta^2); the length by quadrature."""
    from scipy.integrate import quad

    t = 2.0 / (4.0 + delta**2)
    slowest = 2.0 * math.hypot(1 - 2 * t, t * delta)
    length = quad(lambda u: 2.0 * math.hypot(1 - 2 * u, u * delta), 0.0, 1.0, points=[t], epsabs=1e-13)[0]
    return 4.0 * delta / slowest**3 * length, length


@pytest.mark.parametrize("delta", [0.0895, 1e-2, 1e-3])
def test_sharp_turns_load_at_once(delta):
    """Quadratics far sharper than the old limit (curvature x length 500; here 5e2 .. 5e5)
    load within a second, their length the quadrature's; a cusp is refused naming where."""
    import time

    sharpness, length = _quadratic(delta)
    assert sharpness > 500.0
    data = base()
    data["path"] = [{"type": "bezier", "points": [[0.0, 0.0], [1.0, 0.0], [0.0, delta]]}]
    t0 = time.perf_counter()
    s = scenario_from_dict(data)
    assert time.perf_counter() - t0 < 5.0  # about 30 ms here: a generous ceiling for a loaded machine
    assert s.path.length == pytest.approx(length, rel=1e-9)
    data["path"][0]["points"][2][1] = 0.0
    with pytest.raises(ScenarioError, match=r"expected a regular curve \(B'\(t\) != 0\), found derivative vanishing "
                                            r"at t = 0.5, point \[0.5, 0\]"):
        scenario_from_dict(data)


def _spline_points(n: int, x0: float = 0.0) -> list[list[float]]:
    return [[x0 + k, 0.1 * math.sin(k / 7)] for k in range(n)]


def _pathplanner_file(folder: Path, start: list[float], cubics: int, name: str = "p.path") -> str:
    """A 2025 .path file ``name`` of ``cubics`` straight cubics from ``start``; returns its name."""
    def waypoint(x, y):
        return {"anchor": {"x": x, "y": y}, "prevControl": {"x": x - 0.3, "y": y}, "nextControl": {"x": x + 0.3, "y": y}}

    (folder / name).write_text(json.dumps({"version": "2025.0", "goalEndState": {"rotation": 0.0},
                                           "waypoints": [waypoint(start[0] + k, start[1]) for k in range(cubics + 1)]}))
    return name


def test_the_curves_of_a_path_share_one_point_budget(tmp_path):
    """Points of Beziers, splines and PathPlanner cubics (4 each) count together: up to
    MAX_CURVE_POINTS is accepted; one more, or a file with more waypoints than the cubics
    left, is refused before it is built, naming the key and the count before it."""
    n = ranges.MAX_CURVE_POINTS
    data = base()
    spline = _spline_points(n - 4)
    x, y = spline[-1]
    data["path"] = [{"type": "spline", "points": spline},
                    {"type": "bezier", "points": [[x, y], [x + 1.0, y + 0.1], [x + 2.0, y + 0.1], [x + 3.0, y]]}]
    data["heading"] = {"type": "tangent"}
    scenario_from_dict(copy.deepcopy(data))
    data["path"][1]["points"].append([x + 4.0, y])
    with pytest.raises(ScenarioError, match=rf"path\[1\].points: expected at most {n} points over all the curves .* "
                                            rf"{n - 4} before this one\).*found 5 points"):
        scenario_from_dict(data)
    data["path"][1] = {"type": "pathplanner", "file": _pathplanner_file(tmp_path, [x, y], 2)}  # 1 cubic left
    with pytest.raises(ScenarioError, match=r"path\[1\].file: p.path: waypoints: expected at most 2 waypoints "
                                            r"\(the path has room for 1 more cubics\), found 3"):
        scenario_from_dict(data, base_dir=tmp_path)
    data["path"][0]["points"] = spline = spline[:-4]  # 8 points left: both cubics
    _pathplanner_file(tmp_path, spline[-1], 2)
    assert len(scenario_from_dict(data, base_dir=tmp_path).path.segments) == 3


def test_the_curves_tables_share_one_interval_budget(monkeypatch):
    """The arc-length tables of a path's curves, counted as the curves are built (each
    Bezier's own table_nodes, built independently here): at the limit accepted, one
    interval beyond refused at the curve that crosses it."""
    from steerpath.paths import Bezier

    curves = [[[2.0 * k, 0.0], [2.0 * k + 0.5, 1.0], [2.0 * k + 1.5, -1.0], [2.0 * k + 2.0, 0.0]] for k in range(3)]
    total = sum(len(Bezier(c).table_nodes) - 1 for c in curves)
    data = base()
    data["path"] = [{"type": "bezier", "points": c} for c in curves]
    monkeypatch.setattr(ranges, "MAX_TABLE_INTERVALS", total)
    scenario_from_dict(copy.deepcopy(data))
    monkeypatch.setattr(ranges, "MAX_TABLE_INTERVALS", total - 1)
    with pytest.raises(ScenarioError, match=rf"path\[2\]: expected curves whose arc-length tables hold at most "
                                            rf"{total - 1} intervals in all .* found {total} with this one"):
        scenario_from_dict(data)


def test_segment_and_keyframe_counts(tmp_path):
    """MAX_SEGMENTS segments load (a PathPlanner file's cubics counted too, before they are
    built), one more is refused naming it; so are keyframes beyond MAX_KEYFRAMES."""
    n = ranges.MAX_SEGMENTS
    data = base()
    data["path"] = [{"type": "line", "to": [0.01 * (k + 1), 0.0]} for k in range(n)]
    assert len(scenario_from_dict(copy.deepcopy(data)).path.segments) == n
    data["path"].append({"type": "line", "to": [1.0, 1.0]})
    with pytest.raises(ScenarioError, match=rf"path\[{n}\]: expected a path of at most {n} segments .*found "
                                            rf"segment {n + 1}"):
        scenario_from_dict(data)
    data["path"] = data["path"][:n - 1]  # n - 1 lines and the file's one cubic
    end = data["path"][-1]["to"]
    data["path"].append({"type": "pathplanner", "file": _pathplanner_file(tmp_path, end, 1)})
    assert len(scenario_from_dict(copy.deepcopy(data), base_dir=tmp_path).path.segments) == n
    _pathplanner_file(tmp_path, end, 2)
    with pytest.raises(ScenarioError, match=r"p.path: waypoints: expected at most 2 waypoints \(the path has room "
                                            r"for 1 more cubics\), found 3"):
        scenario_from_dict(data, base_dir=tmp_path)
    data = base()
    k = ranges.MAX_KEYFRAMES
    data["heading"] = {"type": "keyframes", "keyframes": [{"fraction": j / (k - 1), "angle": 0.1 * (j % 3)}
                                                          for j in range(k)]}
    assert len(scenario_from_dict(copy.deepcopy(data)).heading.keyframes) == k
    data["heading"]["keyframes"].insert(0, {"s": 0.0, "angle": 0.0})
    data["heading"]["keyframes"][1] = {"s": 1e-6, "angle": 0.0}
    with pytest.raises(ScenarioError, match=rf"heading.keyframes: expected at most {k} keyframes, found {k + 1}"):
        scenario_from_dict(data)


def test_pathplanner_files_within_the_ranges(tmp_path):
    """field_size in FIELD_SIZE (its ends run); the red alliance's control points, flipped
    by hand here, must lie in COORDINATE; rotation targets up to MAX_KEYFRAMES - 2."""
    data = base()
    start = [1.0, 2.0]
    data["path"] = [{"type": "pathplanner", "file": _pathplanner_file(tmp_path, start, 2), "alliance": "red"}]
    data["heading"] = {"type": "pathplanner"}
    for size in (ranges.FIELD_SIZE.lo, ranges.FIELD_SIZE.hi):
        data["path"][0]["field_size"] = [size, size]
        s = scenario_from_dict(copy.deepcopy(data), base_dir=tmp_path)
        assert s.path.segments[0].points[0] == pytest.approx((size - start[0], size - start[1]))  # rotational flip
        _finite_run_in(data, tmp_path)
    data["path"][0]["field_size"] = [math.nextafter(ranges.FIELD_SIZE.hi, math.inf), 8.0]
    with pytest.raises(ScenarioError, match=r"path\[0\].field_size: expected \[length, width\] in \[1e-06, 1e\+06\]"):
        scenario_from_dict(data, base_dir=tmp_path)
    far = _pathplanner_file(tmp_path, [-999999.5, 2.0], 2, "far.path")
    data["path"][0].update(file=far, field_size=[2.0, 8.0])  # the first anchor at x = 2 + 999999.5 once flipped
    with pytest.raises(ScenarioError, match=r"far.path: waypoints\[0..1\]: expected control points in \[-1e\+06, "
                                            r"1e\+06\] \(m\) \(on the alliance's side of the field\), found "
                                            r"\[1000001.5, 6.0\]"):
        scenario_from_dict(data, base_dir=tmp_path)
    doc = json.loads((tmp_path / "p.path").read_text())
    k = ranges.MAX_KEYFRAMES - 2
    for count in (k, k + 1):
        doc["rotationTargets"] = [{"waypointRelativePos": 2.0 * (j + 1) / (count + 1), "rotationDegrees": j % 7}
                                  for j in range(count)]
        (tmp_path / "rot.path").write_text(json.dumps(doc))
        data["path"][0].update(file="rot.path")
        if count == k:
            assert len(scenario_from_dict(copy.deepcopy(data), base_dir=tmp_path).heading.keyframes) == k + 2
            continue
        with pytest.raises(ScenarioError, match=rf"rot.path: rotationTargets: expected at most {k} rotation targets "
                                                rf".*found {k + 1}"):
            scenario_from_dict(data, base_dir=tmp_path)


def _finite_run_in(data: dict, base_dir: Path) -> None:
    r = scenario_from_dict(copy.deepcopy(data), "s.toml", base_dir=base_dir).run()
    assert r.rows >= 2 and np.isfinite(r.data).all() and math.isfinite(r.summary()["lower_bound_time"])


def test_keyframes_at_least_the_gap_apart():
    """Keyframes MIN_KEYFRAME_GAP apart run (every number finite); closer ones are refused
    naming the keyframe; in Python, a gap whose square underflows (it divided by zero) is
    refused with InvalidParameter."""
    from steerpath.errors import InvalidParameter
    from steerpath.heading import KeyframesHeading

    data = base()
    gap = ranges.MIN_KEYFRAME_GAP
    data["heading"] = {"type": "keyframes", "keyframes": [{"s": 0.5, "angle": 0.0}, {"s": 0.5 + gap, "angle": 1e3}]}
    _finite_run(data)
    data["heading"]["keyframes"][1]["s"] = math.nextafter(0.5 + gap, 0.0)
    with pytest.raises(ScenarioError, match=r"heading.keyframes\[1\]: expected an arc length s >= 0.500001 "
                                            r"\(keyframes at least 1e-06 m apart\), found s = 0.50000099"):
        scenario_from_dict(data)
    with pytest.raises(InvalidParameter, match=r"keyframes\[1\]: expected a keyframe far enough from the previous"):
        KeyframesHeading([(0.0, 0.0), (1e-170, 1.0)])
    with pytest.raises(InvalidParameter, match=r"keyframes\[2\]"):
        KeyframesHeading([(0.0, 0.0), (1.0, 0.0), (1.0 + 1e-160, 1e300)])
