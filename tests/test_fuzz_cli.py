"""The command line's contract, fuzzed: for any scenario file (generated from the schema:
lines, arcs, Beziers, splines and PathPlanner files, constant, linear, smoothstep, tangent,
keyframes and PathPlanner headings, angles in radians or degrees, robots with and without
acceleration bounds; with values at and beyond every accepted range, wrong types, odd keys,
deep nesting and odd bytes) and any --out, ``steerpath run`` and ``steerpath bound`` end with exit status
0, 2 or 3, never a traceback, with one line on stderr for a refusal, and within a time
proportional to the work (the control periods run).

The examples are fixed (derandomised) so `make test` is repeatable; set
STEERPATH_FUZZ_EXAMPLES (e.g. 2000) and STEERPATH_FUZZ_SEED to explore further.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import time
from pathlib import Path

from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from steerpath import ranges
from steerpath.cli import main
from steerpath.scenario import ScenarioError, _toml_value, load_scenario

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures" / "pathplanner"
EXAMPLES = int(os.environ.get("STEERPATH_FUZZ_EXAMPLES", "0"))
SEED = int(os.environ.get("STEERPATH_FUZZ_SEED", "0"))
#: at most this many control periods in a generated run that is accepted
MAX_PERIODS = 300


def fuzz_settings(examples: int):
    """Hypothesis settings: ``examples`` by default (derandomised), more from the environment."""
    return settings(max_examples=EXAMPLES or examples, deadline=None, derandomize=not SEED,
                    suppress_health_check=list(HealthCheck), database=None)


def seeded(test):
    return seed(SEED)(test) if SEED else test


# ------------------------------------------------------------------- values

EXTREMES = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-300, 1e-12, 1e-9, 1e-7, 1e7, 1e10,
            1e200, -1e200, 1e308, 1.7976931348623157e308, -1.7976931348623157e308, math.inf, -math.inf, math.nan]


def odd_value():
    """Values of the wrong kind: strings, booleans, integers beyond the float range, arrays,
    tables, deep arrays."""
    return st.one_of(
        st.text(max_size=8), st.booleans(), st.just(10**400), st.just(-(2**64)),
        st.lists(st.floats(), max_size=3), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
        st.integers(min_value=1, max_value=60).map(lambda d: _nested(d)))


def _nested(depth: int):
    value: object = [1.0]
    for _ in range(depth):
        value = [value]
    return value


def _beside(x: float) -> list[float]:
    return [math.nextafter(x, -math.inf), x, math.nextafter(x, math.inf)]


def rarely(usual, unusual, one_in: int = 25):
    """``usual``, or one time in ``one_in`` ``unusual``: a generated scenario has a few odd
    values at most, so that many of them run (and show whether the accepted values do)."""
    # a Random, not st.integers, which hypothesis draws at its ends far more often
    return st.randoms(use_true_random=True).flatmap(lambda r: unusual if r.random() * one_in < 1 else usual)


def number(rng: ranges.Range, typical: tuple[float, float]):
    """A number for a key with range ``rng``: mostly ``typical`` (lo, hi) values, rarely
    one anywhere in the range, at or just beyond its ends, a float extreme or a value of
    the wrong kind."""
    return rarely(st.floats(min_value=typical[0], max_value=typical[1]), st.one_of(
        st.sampled_from(_beside(rng.lo) + _beside(rng.hi)),
        st.sampled_from(EXTREMES),
        st.floats(min_value=rng.lo, max_value=rng.hi),
        odd_value()))


@st.composite
def point(draw, near=None):
    """A point 0.2 to 3 m from ``near`` (default [0, 0]), rarely with an odd coordinate, or
    an odd value."""
    x0, y0 = near if _is_point(near) else (0.0, 0.0)
    r, a = draw(st.floats(0.2, 3.0)), draw(st.floats(-math.pi, math.pi))
    p = [x0 + r * math.cos(a), y0 + r * math.sin(a)]
    p[draw(st.sampled_from([0, 1]))] = draw(rarely(st.just(p[0]), number(ranges.COORDINATE, (-3.0, 3.0)), 15))
    return draw(rarely(st.just(p), odd_value(), 40))


def _is_point(p) -> bool:
    return isinstance(p, list) and len(p) == 2 and all(isinstance(c, float) and math.isfinite(c) for c in p)


def odd_key():
    return st.text(alphabet=st.characters(codec="utf-8"), min_size=1, max_size=6)


# ------------------------------------------------------------------- scenarios

@st.composite
def robots(draw) -> dict:
    n = draw(st.integers(min_value=2, max_value=6))
    a, b = draw(st.floats(0.1, 1.0)), draw(st.floats(0.1, 1.0))  # wheels around an ellipse
    offset = draw(st.floats(0.0, 2 * math.pi / n))
    wheels = [[a * math.cos(offset + 2 * math.pi * i / n), b * math.sin(offset + 2 * math.pi * i / n)]
              for i in range(n)]
    for w in wheels:
        w[draw(st.sampled_from([0, 1]))] = draw(rarely(st.just(w[0]), number(ranges.WHEEL_COORDINATE, (-1, 1)), 10))
    wheels = draw(rarely(st.just(wheels), st.one_of(odd_value(), st.just(wheels * 20))))
    robot = {"wheels": wheels,
             "wheel_radius": draw(number(ranges.WHEEL_RADIUS, (0.01, 0.2))),
             "max_drive_speed": draw(number(ranges.DRIVE_SPEED, (0.05, 5.0))),
             "max_steer_rate": draw(number(ranges.STEER_RATE, (0.2, 20.0)))}
    if draw(st.booleans()):
        robot["wheel_reversal"] = draw(rarely(st.booleans(), odd_value()))
    for key, rng, typical in (("max_drive_accel", ranges.DRIVE_ACCEL, (0.5, 20.0)),
                              ("max_steer_accel", ranges.STEER_ACCEL, (5.0, 100.0)),
                              ("max_base_speed", ranges.DRIVE_SPEED, (0.02, 5.0)),
                              ("max_yaw_rate", ranges.STEER_RATE, (0.2, 10.0)),
                              ("max_base_accel", ranges.DRIVE_ACCEL, (0.5, 20.0))):
        if draw(st.integers(0, 3)) == 0:
            robot[key] = draw(number(rng, typical))
    if draw(st.integers(0, 5)) == 0:  # speed zones: [start, end, max_speed]
        zone = [draw(number(ranges.COORDINATE, (0.0, 3.0))), draw(number(ranges.COORDINATE, (0.5, 6.0))),
                draw(number(ranges.DRIVE_SPEED, (0.02, 2.0)))]
        robot["speed_zones"] = draw(rarely(st.just([zone]), st.one_of(odd_value(), st.just(zone)), 15))
    return robot


def angle_key(draw, table: dict, name: str, rng: ranges.Range, typical: tuple[float, float]) -> None:
    """``table[name]`` in radians, or now and then ``name_deg`` in degrees (rarely both)."""
    how = draw(rarely(st.sampled_from(["rad", "deg"]), st.just("both"), 40))
    if how in ("rad", "both"):
        table[name] = draw(number(rng, typical))
    if how in ("deg", "both"):
        table[f"{name}_deg"] = draw(number(ranges.DEGREES[rng], tuple(math.degrees(v) for v in typical)))


#: PathPlanner files for a pathplanner path (absolute: a scenario's own folder is a temporary
#: one), and files that are not one
PATHPLANNER_FILES = [str(FIXTURES / "Hooked2025.path"), str(FIXTURES / "Pickup2024.path"),
                     str(ROOT / "examples" / "paths" / "ExampleRoute.path")]
ODD_FILES = [str(FIXTURES.parent / "not_json.path"), str(FIXTURES), "/dev/zero", "missing.path", ""]


@st.composite
def segment(draw, prev_end, first: bool) -> dict:
    kinds = ["line", "arc"] + (["bezier", "spline"] if prev_end is not None or first else [])
    kind = draw(rarely(st.sampled_from(kinds + ["pathplanner"] * first), st.sampled_from(["spiral", "pathplanner"])))
    seg: dict = {"type": kind}
    if kind == "line":
        if first and draw(st.booleans()):
            seg["from"] = prev_end = draw(point())
        seg["to"] = draw(point(prev_end))
    elif kind == "arc":
        if first and draw(st.booleans()):
            seg["from"] = draw(point())
            seg["direction"] = draw(number(ranges.ANGLE, (-7.0, 7.0)))
            angle_key(draw, seg, "direction", ranges.ANGLE, (-7.0, 7.0))
        seg["radius"] = draw(number(ranges.ARC_RADIUS, (0.1, 5.0)))
        angle_key(draw, seg, "angle", ranges.ARC_ANGLE, (-7.0, 7.0))
    elif kind in ("bezier", "spline"):
        pts = [prev_end if prev_end is not None else draw(point())]
        for _ in range(draw(rarely(st.integers(1, 5), st.integers(6, 12)))):
            pts.append(draw(point(pts[-1])))
        seg["points"] = pts
        if kind == "spline":
            for name in ("start_direction", "end_direction"):
                if draw(st.integers(0, 2)) == 0:
                    angle_key(draw, seg, name, ranges.ANGLE, (-3.2, 3.2))
    elif kind == "pathplanner":
        seg["file"] = draw(rarely(st.sampled_from(PATHPLANNER_FILES), st.sampled_from(ODD_FILES), 6))
        if draw(st.booleans()):
            seg["alliance"] = draw(rarely(st.sampled_from(["blue", "red"]), odd_value()))
            seg["symmetry"] = draw(rarely(st.sampled_from(["rotational", "mirrored"]), odd_value()))
        if draw(st.integers(0, 3)) == 0:
            seg["field_size"] = draw(rarely(st.lists(number(ranges.FIELD_SIZE, (8.0, 20.0)), min_size=2, max_size=2),
                                            odd_value()))
    return seg


@st.composite
def paths(draw) -> list:
    segs, end = [], None
    for i in range(draw(st.integers(1, 3))):
        seg = draw(segment(end, i == 0))
        segs.append(seg)
        end = seg.get("to") if seg["type"] == "line" else seg.get("points", [None])[-1]  # arcs, files: None
    return segs


@st.composite
def keyframes(draw) -> list:
    """Mostly 1 to 5 keyframes in increasing s, each at a fraction of the path or at an s
    (the fraction times 0.2 m, within the shortest generated path), its angle in radians or
    degrees; rarely none or 30, and rarely one with both or neither of s and fraction, or an
    odd value."""
    n = draw(rarely(st.integers(1, 5), st.sampled_from([0, 30])))
    fractions = sorted(i / 1000 for i in draw(st.lists(st.integers(0, 1000), min_size=n, max_size=n, unique=True)))
    frames = []
    mixed = draw(rarely(st.just(False), st.just(True), 10))
    by_s = draw(st.booleans())
    for f in fractions:
        k: dict = {"s": 0.2 * f} if (draw(st.booleans()) if mixed else by_s) else {"fraction": f}
        angle_key(draw, k, "angle", ranges.ANGLE, (-7.0, 7.0))
        frames.append(k)
    odd = st.one_of(st.just({"s": 0.0, "fraction": 0.0, "angle": 0.0}), st.just({"angle": 1.0}),
                    st.builds(dict, s=odd_value(), angle=odd_value()))
    if frames and draw(rarely(st.just(False), st.just(True), 15)):
        frames[draw(st.integers(0, len(frames) - 1))] = draw(odd)
    return frames


@st.composite
def headings(draw, pathplanner: bool = False) -> dict:
    kinds = ["linear", "keyframes", "smoothstep", "constant", "tangent"] + (["pathplanner"] * 3 if pathplanner else [])
    kind = draw(rarely(st.sampled_from(kinds), st.sampled_from(["wobble", "pathplanner"])))
    keys = {"constant": ("value",), "linear": ("from", "to"), "smoothstep": ("from", "to"),
            "tangent": ("offset",), "wobble": ("value",), "keyframes": (), "pathplanner": ()}[kind]
    h: dict = {"type": kind}
    for k in keys:
        if kind != "tangent" or draw(st.booleans()):
            angle_key(draw, h, k, ranges.ANGLE, (-7.0, 7.0))
    if kind in ("linear", "smoothstep", "keyframes") and draw(st.booleans()):
        h["shortest"] = draw(rarely(st.booleans(), odd_value()))
    if kind == "keyframes":
        h["keyframes"] = draw(rarely(keyframes(), odd_value(), 40))
        if draw(st.booleans()):
            h["blend"] = draw(rarely(st.sampled_from(["cosine", "smoothstep"]), odd_value()))
    return h


@st.composite
def sims(draw) -> dict:
    """[sim]: a dt, and a t_max of at most MAX_PERIODS periods, or one that is refused;
    sometimes the arrival tolerances."""
    dt = draw(number(ranges.PERIOD, (0.005, 0.05)))
    sim = {"dt": dt}
    if isinstance(dt, float) and math.isfinite(dt) and dt > 0:
        sim["t_max"] = draw(rarely(st.integers(1, MAX_PERIODS).map(lambda k: k * dt), st.one_of(
            st.sampled_from([ranges.MAX_STEPS * dt * 1.01, 1e308, -dt, 0.0, math.nan, math.inf]),
            odd_value())))
    for key, rng, typical in (("position_tolerance", ranges.POSITION_TOLERANCE, (0.001, 0.1)),
                              ("heading_tolerance", ranges.HEADING_TOLERANCE, (0.001, 0.2))):
        if draw(st.integers(0, 3)) == 0:  # a quarter of the scenarios set each
            sim[key] = draw(number(rng, typical))
    return sim


@st.composite
def faults(draw, dt) -> dict:
    f: dict = {}
    keys = draw(st.sets(st.sampled_from(["position_noise", "heading_noise", "actuator_lag", "jitter",
                                         "pose_jumps", "invalid_poses", "seed"])))
    for k, rng, typical in (("position_noise", ranges.POSITION_NOISE, (0.0, 0.01)),
                            ("heading_noise", ranges.HEADING_NOISE, (0.0, 0.05)),
                            ("actuator_lag", ranges.ACTUATOR_LAG, (0.0, 0.1))):
        if k in keys:
            f[k] = draw(number(rng, typical))
    if "jitter" in keys:  # periods near dt (at most MAX_PERIODS * 2 of them), or refused ones
        ok = isinstance(dt, float) and math.isfinite(dt) and dt > 0
        lo = draw(rarely(st.floats(0.5, 1.0).map(lambda u: u * dt), st.sampled_from([5e-324, 1e-7, -1.0, 11.0]))
                  if ok else st.sampled_from([5e-324, math.nan, 0.01]))
        f["dt_min"] = lo
        f["dt_max"] = draw(rarely(st.floats(1.0, 1.5).map(lambda u: u * dt if ok else u), st.sampled_from(EXTREMES)))
    if "pose_jumps" in keys:
        f["pose_jumps"] = draw(st.lists(st.lists(number(ranges.COORDINATE, (-0.2, 2.0)), min_size=3, max_size=5),
                                        max_size=3))
    if "invalid_poses" in keys:
        f["invalid_poses"] = draw(st.lists(st.lists(number(ranges.EVENT_TIME, (0.0, 2.0)), min_size=1, max_size=3),
                                           max_size=3))
    if "seed" in keys:
        f["seed"] = draw(rarely(st.integers(-2**63, 2**63 - 1), st.one_of(st.just(2**63), odd_value()), 5))
    return f


@st.composite
def scenarios(draw) -> dict:
    doc: dict = {}
    if draw(st.booleans()):
        doc["name"] = draw(rarely(st.text(max_size=12), st.sampled_from(
            ["a\nsteerpath: error: forged", "$\\frac{1}{0}$ x" * 3, "n" * 256, "n" * 257]), 4))
    doc["robot"] = draw(robots())
    doc["path"] = draw(paths())
    doc["heading"] = draw(headings(any(seg.get("type") == "pathplanner" for seg in doc["path"])))
    if draw(st.booleans()):
        doc["start"] = {"pose": draw(rarely(
            st.lists(number(ranges.COORDINATE, (-0.3, 0.3)), min_size=3, max_size=3), odd_value()))}
    if draw(st.booleans()):
        doc["controller"] = {k: draw(number(rng, typical)) for k, rng, typical in
                             (("k1", ranges.GAIN, (0.5, 4.0)), ("k2", ranges.Range(0.0, 1.0), (0.1, 1.0)),
                              ("k3", ranges.GAIN, (0.5, 4.0)), ("epsilon", ranges.BOUNDARY_LAYER, (0.01, 0.1)))
                             if draw(st.booleans())}
    doc["sim"] = draw(sims())
    if draw(st.integers(0, 3)) == 0:
        doc["faults"] = draw(faults(doc["sim"]["dt"]))
    # now and then: a key that does not exist (odd characters), one missing, a deep value
    mutation = draw(rarely(st.just(None), st.sampled_from(["key", "missing", "heading key"]), 8))
    if mutation == "key":
        doc[draw(odd_key())] = 1.0
    elif mutation == "missing":
        doc["robot"].pop(draw(st.sampled_from(sorted(doc["robot"]))))
    elif mutation == "heading key":
        doc["heading"][draw(odd_key())] = draw(odd_value())
    return doc


# ------------------------------------------------------------------- TOML text

def toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_value(key)


def toml_inline(value) -> str:
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_inline(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(toml_inline(v) for v in value) + "]"
    return _toml_value(value)


def to_toml(doc: dict) -> str:
    """The document as TOML text: scalars first, then tables and arrays of tables."""
    lines = [f"{toml_key(k)} = {toml_inline(v)}" for k, v in doc.items()
             if not isinstance(v, dict) and not (isinstance(v, list) and v and all(isinstance(t, dict) for t in v))]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines += [f"[{toml_key(k)}]"] + [f"{toml_key(a)} = {toml_inline(b)}" for a, b in v.items()]
        elif isinstance(v, list) and v and all(isinstance(t, dict) for t in v):
            for t in v:
                lines += [f"[[{toml_key(k)}]]"] + [f"{toml_key(a)} = {toml_inline(b)}" for a, b in t.items()]
    return "\n".join(lines) + "\n"


@st.composite
def scenario_bytes(draw) -> bytes:
    """A generated scenario as a file: mostly its TOML text, else with odd bytes spliced in,
    cut short, or a value nested thousands of arrays deep."""
    text = to_toml(draw(scenarios())).encode()
    how = draw(rarely(st.just(None), st.integers(0, 4), 4))
    if how == 0:  # odd bytes somewhere
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.binary(min_size=1, max_size=8)) + text[at:]
    elif how == 1:
        text = text[:draw(st.integers(0, len(text)))]
    elif how == 2:
        depth = draw(st.sampled_from([100, 600, 3000, 20000]))
        text += b"deep = " + b"[" * depth + b"]" * depth + b"\n"
    elif how == 3:
        text = b"\xef\xbb\xbf" + text.replace(b"\n", b"\r\n")
    elif how == 4:
        text = text.replace(b"=", b"=\x00", 1)
    return text


# ------------------------------------------------------------------- the contract

def call(argv: list[str]) -> tuple[int, str, str, float]:
    """``main(argv)`` in this process: (status, stdout, stderr, wall time [s]); any
    exception escaping it fails the test (a traceback)."""
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue(), time.perf_counter() - t0


def assert_refusal_or_nothing(status: int, err: str) -> None:
    assert "Traceback" not in err
    if status == 2:
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("steerpath: error: "), err


def check_run(tmp: Path, data: bytes, figures: bool = False) -> None:
    scenario = tmp / "s.toml"
    scenario.write_bytes(data)
    out = tmp / "out"
    argv = ["run", str(scenario), "--out", str(out)] + ([] if figures else ["--no-figures"])
    status, stdout, err, wall = call(argv)
    assert status in (0, 2, 3), (status, err)
    assert_refusal_or_nothing(status, err)
    if status == 2:
        assert not out.exists() or not any(out.iterdir())
        return
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["reached_end"] == (status == 0)
    with open(out / "log.csv") as fh:
        assert sum(1 for _ in fh) == summary["steps"] + 2  # header, a row per period, the final row
    names = {p.name for p in out.iterdir()}
    assert {"log.csv", "summary.json", "scenario.toml"} <= names and not any(n.startswith(".") for n in names)
    assert all(line.startswith("steerpath: warning: ") for line in err.splitlines()), err  # e.g. a missing glyph
    assert len(stdout.splitlines()) == 1
    assert wall < 20.0 + 0.005 * summary["steps"], wall  # proportional to the work, not a hang
    again = load_scenario(out / "scenario.toml")  # the scenario as run is valid, and runs the same
    assert again.to_toml() == (out / "scenario.toml").read_text()


@fuzz_settings(220)
@seeded
@given(data=scenario_bytes())
def test_run_any_scenario_file(tmp_path_factory, data):
    check_run(tmp_path_factory.mktemp("run"), data)


@fuzz_settings(12)
@seeded
@given(doc=scenarios())
def test_run_any_scenario_with_figures(tmp_path_factory, doc):
    check_run(tmp_path_factory.mktemp("fig"), to_toml(doc).encode(), figures=True)


@fuzz_settings(150)
@seeded
@given(data=scenario_bytes(), ds=st.one_of(st.none(), st.sampled_from(
    ["0", "-1", "nan", "inf", "1e-300", "5e-324", "x", "1e300", "0x10"])))
def test_bound_any_scenario_file(tmp_path_factory, data, ds):
    f = tmp_path_factory.mktemp("bound") / "s.toml"
    f.write_bytes(data)
    if ds is None:  # a grid of at most 2,000 samples (the bound takes about 3 us per sample)
        try:
            ds = repr(max(load_scenario(f).path.length / 2000, 1e-4))
        except ScenarioError:
            ds = "0.01"
    status, stdout, err, wall = call(["bound", str(f), "--ds", ds, "--json"])
    assert status in (0, 2), (status, err)
    warnings = [line for line in err.splitlines() if line.startswith("steerpath: warning: ")]  # a PathPlanner file's
    if status == 2:
        assert "Traceback" not in err and err.count("\n") - len(warnings) <= 3, err  # argparse: usage and error lines
    else:
        assert len(warnings) == err.count("\n"), err
        out = json.loads(stdout)
        # T*_acc can be inf on a coarse grid at a PathPlanner hook (the planner's speed reaches 0
        # inside a stretch; lower_bound internals, reported): a positive number, not NaN
        assert math.isfinite(out["lower_bound_time"]) and out.get("lower_bound_time_accel", 1.0) > 0.0
        assert wall < 20.0


# ------------------------------------------------------------------- any --out

OUT_KINDS = ["fresh", "nested", "existing", "file", "under a file", "dangling", "link to a folder",
             "log.csv a folder", "summary.json a folder", "the scenario's folder", "newline", "too long", "empty",
             "nul", "control", "not writable"]


def _out_kinds(tmp: Path, scenario: Path) -> dict[str, str]:
    """Output folders of every kind, made under ``tmp``."""
    (tmp / "file").write_text("x")
    (tmp / "dangling").symlink_to(tmp / "missing")
    (tmp / "real").mkdir()
    (tmp / "link").symlink_to(tmp / "real")
    (tmp / "logdir" / "log.csv").mkdir(parents=True)
    (tmp / "sumdir" / "summary.json").mkdir(parents=True)
    return {
        "fresh": str(tmp / "fresh"), "nested": str(tmp / "a" / "b" / "c"), "existing": str(tmp / "real"),
        "file": str(tmp / "file"), "under a file": str(tmp / "file" / "out"), "dangling": str(tmp / "dangling"),
        "link to a folder": str(tmp / "link"), "log.csv a folder": str(tmp / "logdir"),
        "summary.json a folder": str(tmp / "sumdir"), "the scenario's folder": str(scenario.parent),
        "newline": str(tmp / "a\nsteerpath: error: forged"), "too long": str(tmp / ("n" * 300)),
        "empty": "", "nul": str(tmp / "a\x00b"), "control": str(tmp / "\x1b[31mred"),
        "not writable": "/proc/steerpath-test" if os.path.isdir("/proc") else str(tmp / "file" / "x"),
    }


@fuzz_settings(40)
@seeded
@given(kind=st.sampled_from(OUT_KINDS), t_max=st.sampled_from([0.05, 0.5]))
def test_run_any_out(tmp_path_factory, kind, t_max):
    tmp = tmp_path_factory.mktemp("out")
    scenario = tmp / "in" / "scenario.toml"
    scenario.parent.mkdir()
    text = (Path(__file__).resolve().parents[1] / "examples" / "straight_crab.toml").read_text()
    scenario.write_text(text + f"\n[sim]\nt_max = {t_max}\n")
    before = scenario.read_bytes()
    out = _out_kinds(tmp, scenario)[kind]
    status, stdout, err, _ = call(["run", str(scenario), "--out", out, "--no-figures"])
    assert status in (2, 3), (kind, status, err)
    assert_refusal_or_nothing(status, err)
    assert scenario.read_bytes() == before  # the input is never overwritten
    assert not (Path.cwd() / "summary.json").exists()  # nor is the current folder written into
    if status == 3:
        assert {p.name for p in Path(out).iterdir()} >= {"log.csv", "summary.json", "scenario.toml"}
        assert len(stdout.splitlines()) == 1
    assert len((stdout + err).splitlines()) == 1  # no forged second line
