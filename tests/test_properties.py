"""Property-based tests of the closed loop (hypothesis).

Random robots (2-8 wheels, any placement relative to Q, random bounds, with and without
wheel reversal), random regular paths (Bezier curves of degree 2-5; line/arc chains with
tangential joints and corners), random heading profiles and random start errors. Every run
of ``simulate`` must

* keep the commanded wheel speeds and steering rates within the bounds (to 1e-9 relative);
* log only finite numbers;
* reach the end of the path well within t_max = 3 T* + 30 s, T* the zero-error lower bound
  (:func:`steerpath.lower_bound.lower_bound`, ds = 2 mm);
* stop to steer at every corner that needs it, and spot-turn once at every heading jump;
* keep the pose-measured rates (finite differences of the simulated poses alone,
  :mod:`steerpath.analysis`) within 1 % of the bounds, and never stop to steer on a smooth
  path when started on it.

The cases that first broke the last two (no look-ahead in the first period; set-points that
lagged for good after a step in the steering demand; periods straddling a jump of the rates)
are kept as regression tests and pass. What remains is discretisation: where the steering demand
changes within one period faster than the look-ahead predicts (the period crossing a smooth
junction where the curvature jumps, a wheel near the ICR, a wheel that barely rolls), the
pose-measured ratio exceeds 1.01 in about 0.6 % of random cases at dt = 10-20 ms (worst seen
1.024 in 1,000 cases, most near 1.011). That property is an ``xfail(strict=True)`` test.

The cases are plain dicts of numbers, so a falsifying example can be pasted into
``@example(...)`` as it is printed. ``derandomize=True`` makes every CI run the same cases.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from steerpath import (Arc, Bezier, ConstantHeading, Line, LinearHeading, Mode, Path, Pose2d,
                       Robot, SmoothstepHeading, TangentHeading, simulate)
from steerpath.analysis import measured_bound_ratios
from steerpath.follower import SLOW_WHEEL
from steerpath.lower_bound import lower_bound

#: lower-bound grid spacing [m] used to choose t_max
LB_DS = 2e-3
#: tolerance of the commanded bounds (relative) and of the pose-measured ones (ratio)
COMMAND_TOL = 1e-9
MEASURED_LIMIT = 1.01
#: a case whose zero-error lower bound needs more control periods than this is skipped
#: (assume), to keep the file within its CI time budget
MAX_LB_STEPS = 1500

#: executed cases per property test (explicit examples included)
CASES: Counter = Counter()

SETTINGS = dict(deadline=None, derandomize=True, database=None, print_blob=False,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


# -- strategies: plain data ------------------------------------------------------------


@st.composite
def robots(draw, n_wheels=st.integers(2, 8)) -> dict:
    """Wheel positions on a 4 cm grid within +-0.6 m, each jittered by up to 1 cm (so any
    two are at least 2 cm apart), random bounds and reversal flag."""
    n = draw(n_wheels)
    cells = draw(st.lists(st.tuples(st.integers(-15, 15), st.integers(-15, 15)),
                          min_size=n, max_size=n, unique=True))
    jitter = st.floats(-0.01, 0.01, allow_nan=False)
    wheels = [[0.04 * i + draw(jitter), 0.04 * j + draw(jitter)] for i, j in cells]
    return {"wheels": wheels,
            "max_drive_speed": draw(st.floats(0.05, 0.5)),
            "max_steer_rate": draw(st.floats(0.3, 3.0)),
            "wheel_reversal": draw(st.booleans())}


@st.composite
def bezier_paths(draw) -> dict:
    """A regular Bezier curve of degree 2-5: control points with strictly increasing x
    (so dB/dt has a positive x component everywhere) and bounded y jitter, scaled to a
    chord of 0.2-1.5 m, rotated and translated."""
    degree = draw(st.integers(2, 5))
    dx = draw(st.lists(st.floats(0.05, 1.0), min_size=degree, max_size=degree))
    ys = draw(st.lists(st.floats(-0.6, 0.6), min_size=degree + 1, max_size=degree + 1))
    xs = np.concatenate([[0.0], np.cumsum(dx)])
    size = draw(st.floats(0.2, 1.5))
    scale = size / xs[-1]
    rot = draw(st.floats(-math.pi, math.pi))
    ox, oy = draw(st.floats(-2.0, 2.0)), draw(st.floats(-2.0, 2.0))
    c, s = math.cos(rot), math.sin(rot)
    pts = [[float(ox + scale * (c * x - s * y)), float(oy + scale * (s * x + c * y))]
           for x, y in zip(xs, ys)]
    return {"kind": "bezier", "points": pts}


@st.composite
def chain_paths(draw, corners: bool = True, min_segments: int = 1) -> dict:
    """1-4 lines and arcs; each joint after the first is tangential or (with ``corners``)
    a corner of 0.1-2.8 rad either way. Lengths and radii are scaled so that the total
    length is within 0.2-1.5 m."""
    n = draw(st.integers(min_segments, 4))
    segs = []
    for k in range(n):
        corner = 0.0
        if k > 0 and corners and draw(st.booleans()):
            corner = draw(st.floats(0.1, 2.8)) * draw(st.sampled_from([-1.0, 1.0]))
        if draw(st.booleans()):
            segs.append(["line", draw(st.floats(0.05, 0.5)), corner])
        else:
            radius = draw(st.floats(0.05, 1.0))
            angle = draw(st.floats(0.1, math.pi)) * draw(st.sampled_from([-1.0, 1.0]))
            angle = math.copysign(min(abs(angle), 0.5 / radius), angle)  # arc length <= 0.5 m
            segs.append(["arc", radius, angle, corner])
    total = sum(seg[1] if seg[0] == "line" else seg[1] * abs(seg[2]) for seg in segs)
    scale = min(max(total, 0.2), 1.5) / total  # lengths and radii scale, angles stay
    for seg in segs:
        seg[1] *= scale
    return {"kind": "chain", "start": [draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.0, 1.0))],
            "direction": draw(st.floats(-math.pi, math.pi)), "segments": segs}


def headings(tangent: bool = True):
    """("constant", value), ("linear"|"smoothstep", start, end, fraction of the path length
    over which the blend runs) or ("tangent", offset)."""
    angle = st.floats(-math.pi, math.pi)
    blend = st.tuples(st.sampled_from(["linear", "smoothstep"]), angle,
                      st.floats(-2 * math.pi, 2 * math.pi),
                      st.one_of(st.just(1.0), st.floats(0.3, 1.0)))
    options = [st.tuples(st.just("constant"), angle), blend]
    if tangent:
        options.append(st.tuples(st.just("tangent"), angle))
    return st.one_of(*options).map(list)


starts = st.one_of(st.none(), st.tuples(st.floats(-0.07, 0.07), st.floats(-0.07, 0.07),
                                        st.floats(-0.5, 0.5)).map(list))
dts = st.floats(0.01, 0.02)


def cases(robot=robots(), path=st.one_of(bezier_paths(), chain_paths()), heading=headings()):
    return st.fixed_dictionaries({"robot": robot, "path": path, "heading": heading,
                                  "start": starts, "dt": dts})


# -- building and running a case ---------------------------------------------------------


def build_path(spec: dict) -> Path:
    if spec["kind"] == "bezier":
        return Path([Bezier(spec["points"])])
    x, y = spec["start"]
    direction = spec["direction"]
    segments = []
    for seg in spec["segments"]:
        direction += seg[-1]  # corner before the segment
        if seg[0] == "line":
            length = seg[1]
            end = (x + length * math.cos(direction), y + length * math.sin(direction))
            piece = Line((x, y), end)
        else:
            piece = Arc((x, y), direction, seg[1], seg[2])
            direction += seg[2]
        segments.append(piece)
        x, y = piece.end
    return Path(segments)


def build_heading(spec: list, path: Path):
    kind = spec[0]
    if kind == "constant":
        return ConstantHeading(spec[1])
    if kind == "tangent":
        return TangentHeading(path, spec[1])
    cls = LinearHeading if kind == "linear" else SmoothstepHeading
    return cls(spec[1], spec[2], spec[3] * path.length)


def build(case: dict):
    r = case["robot"]
    robot = Robot(r["wheels"], 0.1, r["max_drive_speed"], r["max_steer_rate"], r["wheel_reversal"])
    path = build_path(case["path"])
    heading = build_heading(case["heading"], path)
    start = None
    if case["start"] is not None:
        dx, dy, dth = case["start"]
        f0 = path.frame(0.0)
        start = Pose2d(f0.x + dx, f0.y + dy, heading.evaluate(0.0, f0).theta + dth)
    return robot, path, heading, start


def simulate_case(case: dict, check_steps: bool = True):
    """Simulate one case with t_max = 3 T* + 30 s; returns (result, T*)."""
    robot, path, heading, start = build(case)
    dt = case["dt"]
    t_star = lower_bound(robot, path, heading, LB_DS).time
    if check_steps:
        assume(t_star / dt <= MAX_LB_STEPS)
    res = simulate(robot, path, heading, start=start, dt=dt, t_max=3.0 * t_star + 30.0)
    return res, t_star


def check_run(res, t_star: float) -> None:
    """Commanded bounds, finite log, and the end reached within t_max."""
    robot, path = res.robot, res.path
    describe = f"T* = {t_star:.4g} s, t = {res.traversal_time:.4g} s"
    assert np.all(np.isfinite(res.data)), "NaN or inf in the log: " + describe
    assert Mode.FAULT not in res.modes
    speeds = np.abs(res.wheel_columns("speed"))
    rates = np.abs(res.wheel_columns("steer_rate"))
    assert speeds.max() <= robot.max_drive_speed * (1 + COMMAND_TOL), describe
    assert rates.max() <= robot.max_steer_rate * (1 + COMMAND_TOL), describe
    assert res.reached_end, f"t_max ran out at s = {res.data[-1, 4]:.4g} of {path.length:.4g} m; {describe}"
    assert res.modes[-1] == Mode.DONE
    assert res.data[-1, 4] == pytest.approx(path.length, abs=1e-9)


def check_measured(res) -> None:
    """Wheel speeds and steering rates measured from the poses alone within 1 % of the bounds."""
    measured = measured_bound_ratios(res)
    assert measured["drive"] <= MEASURED_LIMIT, f"pose-measured drive ratio {measured['drive']:.4f}"
    assert measured["steer"] <= MEASURED_LIMIT, f"pose-measured steer ratio {measured['steer']:.4f}"


def junction_wheel_jump(robot: Robot, path: Path, heading, index: int) -> float:
    """Largest change [rad] of a wheel's zero-error direction across junction ``index``,
    from the geometry alone: dr_i/ds = t_hat + theta_d' R(theta_d) J l_i on either side,
    compared modulo pi with wheel reversal (2 pi without). A wheel rolling at under
    SLOW_WHEEL of the speed of Q on either side counts only for a jump over pi / 2 (the
    follower steers such a wheel while driving, see PathFollower)."""
    s = path.segment_start(index)
    period = math.pi if robot.wheel_reversal else 2.0 * math.pi
    sides = []
    for seg in (index - 1, index):
        f = path.frame(s, seg)
        h = heading.evaluate(s, f)
        c, sn = math.cos(h.theta), math.sin(h.theta)
        wheels = []
        for lx, ly in robot.wheels:
            bx, by = c * lx - sn * ly, sn * lx + c * ly
            dx, dy = math.cos(f.tangent_angle) - h.rate * by, math.sin(f.tangent_angle) + h.rate * bx
            wheels.append((math.atan2(dy, dx), math.hypot(dx, dy)))
        sides.append(wheels)
    jumps = []
    for (a, da), (b, db) in zip(*sides):
        jump = abs((b - a + 0.5 * period) % period - 0.5 * period)
        if min(da, db) >= SLOW_WHEEL or jump > 0.5 * math.pi:
            jumps.append(jump)
    return max(jumps, default=0.0)


def max_junction_jump(res) -> float:
    return max([junction_wheel_jump(res.robot, res.path, res.heading, j.index)
                for j in res.path.junctions], default=0.0)


def steer_step(res) -> float:
    """The follower's junction threshold: jump_factor (1.5) steering steps [rad]."""
    return 1.5 * res.robot.max_steer_rate * res.dt


def record(name: str, res) -> None:
    CASES[name] += 1
    ratios = measured_bound_ratios(res)
    MEASURED.append(max(ratios["drive"], ratios["steer"]))


#: largest pose-measured bound ratio of every case the four properties ran
MEASURED: list[float] = []


# -- the properties ------------------------------------------------------------------------


@settings(max_examples=420, **SETTINGS)
@given(case=cases(path=bezier_paths()))
def test_bezier_paths(case):
    """Smooth single-segment paths, every heading type, any robot."""
    res, t_star = simulate_case(case)
    check_run(res, t_star)
    assert Mode.SPOT_TURN not in res.modes
    record("bezier", res)


@settings(max_examples=420, **SETTINGS)
@given(case=cases(path=chain_paths(corners=True), heading=headings(tangent=False)))
def test_chains_with_corners(case):
    """Line/arc chains with corners and a continuous heading: no spot turn; started on the
    path, the robot stops to steer at a corner whose wheel directions jump by clearly more
    than a steering step."""
    res, t_star = simulate_case(case)
    check_run(res, t_star)
    assert Mode.SPOT_TURN not in res.modes
    if case["start"] is None and max_junction_jump(res) > 1.2 * steer_step(res):
        assert Mode.REORIENT in res.modes
    record("chains", res)


@settings(max_examples=300, **SETTINGS)
@given(case=cases(path=st.one_of(chain_paths(corners=True, min_segments=2), bezier_paths()),
                  heading=st.tuples(st.just("tangent"), st.floats(-math.pi, math.pi)).map(list)))
def test_tangent_headings_with_spot_turns(case):
    """Tangent headings: one spot turn at every corner (the heading jumps there)."""
    res, t_star = simulate_case(case)
    check_run(res, t_star)
    corners = sum(abs(j.turn) > 1e-9 for j in res.path.junctions)
    modes = res.modes
    turns = sum(m == Mode.SPOT_TURN and (k == 0 or modes[k - 1] != Mode.SPOT_TURN)
                for k, m in enumerate(modes))
    assert turns == corners
    record("tangent", res)


@settings(max_examples=260, **SETTINGS)
@given(case=cases(robot=robots(n_wheels=st.just(2))))
def test_two_wheel_robots(case):
    """The smallest robot: two steered wheels, anywhere relative to Q."""
    res, t_star = simulate_case(case)
    check_run(res, t_star)
    record("two_wheels", res)


def test_enough_cases_ran():
    """The four properties together ran at least 1000 cases (when all of them ran)."""
    expected = {"bezier", "chains", "tangent", "two_wheels"}
    if set(CASES) != expected:
        pytest.skip("not all property tests ran in this session")
    over = sum(m > MEASURED_LIMIT for m in MEASURED)
    print(f"\nproperty cases: {dict(CASES)}, total {sum(CASES.values())}; "
          f"pose-measured ratio > {MEASURED_LIMIT}: {over} ({over / len(MEASURED):.1%})")
    assert sum(CASES.values()) >= 1000


# -- known defects: xfail(strict=True) properties and regression cases ------------------------

RESIDUAL = ("discretisation: the steering demand changes within one period faster than the "
            "look-ahead predicts (a wheel near the ICR, the sharp end of a Bezier, a smooth junction); "
            "about 0.6 % of random cases exceed 1.01 at dt = 10-20 ms (worst seen 1.024)")

NO_SHRINK = dict(SETTINGS, phases=[Phase.explicit, Phase.generate])


@pytest.mark.xfail(strict=True, reason=RESIDUAL)
@settings(max_examples=200, **NO_SHRINK)
@given(case=cases())
def test_pose_measured_bounds(case):
    """Measured from the poses alone, wheel speeds and steering rates stay within 1 %."""
    res, _ = simulate_case(case)
    check_measured(res)


#: minimal hand-made cases, one per mechanism, and cases hypothesis found
FIRST_PERIOD = {
    # smoothstep heading: theta_d'' != 0 at s = 0, so the two wheels steer in opposite
    # directions at the bound from the start while their speeds, equal at s = 0, are held:
    # without a look-ahead in the first period the pose-measured steering ratio was 1.15
    "robot": {"wheels": [[0.3, 0.2], [-0.3, -0.2]], "max_drive_speed": 0.3,
              "max_steer_rate": 0.5, "wheel_reversal": True},
    "path": {"kind": "chain", "start": [0.0, 0.0], "direction": 0.0,
             "segments": [["line", 1.0, 0.0]]},
    "heading": ["smoothstep", 0.0, 1.0, 1.0], "start": None, "dt": 0.02}
LINE_ARC_TURNING = {
    # line into a tangential arc (R = 0.15 m) with a linear heading: the steering demand
    # jumps at the smooth junction; before the catch-up the set-points lagged for seconds
    # (pose-measured steering ratio about 1.4)
    "robot": {"wheels": [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]],
              "max_drive_speed": 0.5, "max_steer_rate": 1.0, "wheel_reversal": True},
    "path": {"kind": "chain", "start": [0.0, 0.0], "direction": 0.0,
             "segments": [["line", 0.3, 0.0], ["arc", 0.15, 1.5, 0.0]]},
    "heading": ["linear", 0.0, 1.0, 1.0], "start": None, "dt": 0.02}
LINE_ARC_TRANSLATING = {
    # found by hypothesis (simplified): pure translation (constant heading) from a line into a
    # tangential arc of R = 1 m, steering-limited on the arc (Cc vmax > max_steer_rate). Before
    # the catch-up the lag grew to 0.5 rad, |ye| to 7 cm, and the robot stopped mid-arc
    "robot": {"wheels": [[0.0, 0.0], [0.0, 0.04]], "max_drive_speed": 0.4375,
              "max_steer_rate": 0.3125, "wheel_reversal": False},
    "path": {"kind": "chain", "start": [0.0, 0.0], "direction": 0.0,
             "segments": [["line", 0.5, 0.0], ["arc", 1.0, -1.0, 0.0]]},
    "heading": ["constant", 0.0], "start": None, "dt": 0.01}
BEZIER_END = {
    # found by hypothesis: three wheels in a row through Q, a start error, the sharp end of
    # a Bezier; the set-points lag after an inflection, pose-measured steering ratio 1.017
    "robot": {"wheels": [[0.0, 0.0], [0.0, -0.08], [0.0, -0.2]],
              "max_drive_speed": 0.42894873452439536, "max_steer_rate": 1.313373012954759,
              "wheel_reversal": False},
    "heading": ["constant", 0.0], "start": [0.0, 0.026976638449910495, -0.3333333333333333],
    "path": {"kind": "bezier", "points": [
        [0.0, 0.0], [0.19497633149844704, 0.0], [0.36775531928843747, 0.0],
        [0.4888726095801662, 0.0], [0.5148481229931785, 0.10108372228192387],
        [0.5245969395681008, 0.07339529453702485]]},
    "dt": 0.041860983121568426}

KNOWN_CASES = {"first-period": FIRST_PERIOD, "line-arc-turning": LINE_ARC_TURNING,
               "bezier-end": BEZIER_END}


@pytest.mark.parametrize("name", sorted(KNOWN_CASES))
def test_known_cases_keep_the_other_properties(name):
    res, t_star = simulate_case(KNOWN_CASES[name], check_steps=False)
    check_run(res, t_star)


@pytest.mark.parametrize("name", ["first-period", "line-arc-turning",
    pytest.param("bezier-end", marks=pytest.mark.xfail(strict=True, reason=RESIDUAL))])
def test_known_cases_pose_measured_bounds(name):
    res, _ = simulate_case(KNOWN_CASES[name], check_steps=False)
    check_measured(res)


#: smooth paths (tangential joints, constant heading), started on the path, on which the
#: robot used to stop to steer: the set-points lagged until angle_tolerance (0.5 rad)
SMOOTH_STOPS = {
    "line-arc": LINE_ARC_TRANSLATING,
    # found by hypothesis: three arcs; lag 0.49 rad, |ye| 4.2 cm, stop at s = 1.18 of 1.19 m
    "three-arcs": {
        "robot": {"wheels": [[-0.28, 0.0], [0.56, -0.32], [-0.19747332949841057, 0.12]],
                  "max_drive_speed": 0.4930307174034882, "max_steer_rate": 0.3146776186241581,
                  "wheel_reversal": False},
        "path": {"kind": "chain", "start": [0.0, -0.17277075118518614],
                 "direction": -1.508122696136422,
                 "segments": [["arc", 0.07839734824295455, -2.3993204539960375, 0.0],
                              ["arc", 0.9887182026525047, 0.5057052643095014, 0.0],
                              ["arc", 0.3146776186241581, 1.5889277482971726, 0.0]]},
        "heading": ["constant", -0.5832964731147237], "start": None, "dt": 0.0408464766722427},
    # found by hypothesis: arcs then lines; lag 0.49 rad, |ye| 3.1 cm, stop at s = 0.64 of 1.5 m
    "arcs-lines": {
        "robot": {"wheels": [[-0.3156899752280245, 0.0], [-0.36001, 0.40788170708209975],
                             [-0.3956194422188757, -0.16253726001566468], [0.3524287118121904, -0.2]],
                  "max_drive_speed": 0.3753714188397134, "max_steer_rate": 1.1,
                  "wheel_reversal": False},
        "path": {"kind": "chain", "start": [0.0, 0.710070772852792], "direction": 0.0,
                 "segments": [["arc", 0.273690828252223, -1.4061460936140127, 0.0],
                              ["arc", 0.1495479231401177, 2.573417810986687, 0.0],
                              ["line", 0.3735810364113273, 0.0], ["line", 0.35672038557897867, 0.0]]},
        "heading": ["constant", 0.0], "start": None, "dt": 0.041088523792192154},
}


@pytest.mark.parametrize("name", sorted(SMOOTH_STOPS))
def test_smooth_stop_cases_keep_the_other_properties(name):
    res, t_star = simulate_case(SMOOTH_STOPS[name], check_steps=False)
    check_run(res, t_star)
    check_measured(res)  # pure translation: the wheel velocities stay one rigid motion
    assert max_junction_jump(res) < 1e-12  # smooth: no wheel direction jumps at a junction


@pytest.mark.parametrize("name", sorted(SMOOTH_STOPS))
def test_smooth_stop_cases(name):
    """Started on a smooth path, the robot never stops to steer (controller.md: nothing
    happens at a smooth junction) and stays within 5 mm of it."""
    res, _ = simulate_case(SMOOTH_STOPS[name], check_steps=False)
    assert Mode.REORIENT not in res.modes
    assert np.max(np.abs(res.column("ye"))) < 0.005
