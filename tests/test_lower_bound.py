"""The zero-error minimum time T*, against independently computed reference values, the
controller's closed forms, and closed-loop runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath import (Arc, Bezier, ConstantHeading, Line, LinearHeading, Path, Robot,
                       SmoothstepHeading, TangentHeading, simulate)
from steerpath.lower_bound import closed_form_time, lower_bound

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]


def bezier_spin(reversal):
    path = Path([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
    return Robot(IMORO, 0.105, 0.05, 0.4, reversal), path, SmoothstepHeading(0, 2 * math.pi, path.length)


def singular_pass(reversal):
    path = Path([Line((0, 0), (math.pi / 2, 0))])
    robot = Robot([[0.4, 0.3], [-0.4, 0.3], [-0.4, -0.3], [0.4, -0.3]], 0.1, 0.2, 1.0, reversal)
    return robot, path, LinearHeading(0.0, math.pi, path.length)


def straight_crab(reversal):
    path = Path([Line((0, 0), (2, 0))])
    return Robot(IMORO, 0.105, 0.05, 0.4, reversal), path, ConstantHeading(1.0)


# docs/controller.md, Reference values: computed independently by dense sampling, an analytic integral and toppra
REFERENCE = [(bezier_spin, False, 104.080264), (bezier_spin, True, 104.080264),
             (singular_pass, False, 21.549813), (singular_pass, True, 15.268827),
             (straight_crab, False, 40.0), (straight_crab, True, 40.0)]


@pytest.mark.parametrize("make, reversal, expected", REFERENCE)
def test_reference_values(make, reversal, expected):
    lb = lower_bound(*make(reversal), ds=1e-4)
    assert lb.time == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("make", [bezier_spin, straight_crab])
def test_agrees_with_closed_forms_on_smooth_paths(make):
    """Geometry alone and the controller's (12a), (12b), (13) at zero error: two derivations."""
    args = make(True)
    assert lower_bound(*args, ds=1e-4).time == pytest.approx(closed_form_time(*args, ds=1e-4), rel=1e-6)


def test_agrees_with_closed_forms_on_a_chain():
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    path = Path([Line((0, 0), (0.5, 0)), Arc((0.5, 0), 0.0, 0.8, 1.2)])
    heading = LinearHeading(0.3, -1.0, path.length)
    lb = lower_bound(robot, path, heading, ds=1e-4)
    assert lb.junction_time == 0.0  # tangential joint with a smooth heading
    assert lb.time == pytest.approx(closed_form_time(robot, path, heading, ds=1e-4), rel=1e-6)


def test_converges_under_refinement():
    args = bezier_spin(True)
    coarse, fine = lower_bound(*args, ds=1e-3).time, lower_bound(*args, ds=1e-4).time
    assert abs(coarse - fine) / fine < 1e-5
    # an exact cusp without reversal converges like O(ds) (docs/controller.md, The minimum time T*)
    args = singular_pass(False)
    coarse, fine = lower_bound(*args, ds=1e-3).time, lower_bound(*args, ds=1e-4).time
    assert abs(coarse - 21.549813) > abs(fine - 21.549813)


def test_speed_profile_is_the_pointwise_bound():
    robot, path, heading = bezier_spin(True)
    lb = lower_bound(robot, path, heading, ds=1e-3)
    assert lb.min_speed > 0 and np.max(lb.speed) <= robot.max_drive_speed * (1 + 1e-12)
    assert np.sum(lb.ds / lb.speed) == pytest.approx(lb.time, rel=1e-3)


def test_corner_costs_the_reorientation():
    """At a 90 degree corner with constant heading every wheel turns by pi/2."""
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    path = Path([Line((0, 0), (1, 0)), Line((1, 0), (1, 1))])
    lb = lower_bound(robot, path, ConstantHeading(0.0), ds=1e-3)
    assert lb.junction_time == pytest.approx((math.pi / 2) / robot.max_steer_rate, rel=1e-12)
    assert lb.time == pytest.approx(2.0 / robot.max_drive_speed + lb.junction_time, rel=1e-9)


def test_spot_turn_time():
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    path = Path([Line((0, 0), (1, 0)), Line((1, 0), (1, 1))])
    lb = lower_bound(robot, path, TangentHeading(path), ds=1e-3)
    l_max = math.hypot(0.3275, 0.1675)
    turn = (math.pi / 2) * l_max / robot.max_drive_speed
    # wheels along x -> spot-turn set-up (perpendicular to l_i) -> along the new x: the
    # set-up angle is lambda_i + pi/2 mod pi, and the largest change is pi/2 - |lambda_i|
    lam = math.atan2(0.1675, 0.3275)
    steer = 2 * (math.pi / 2 - lam) / robot.max_steer_rate
    assert lb.junction_time == pytest.approx(turn + steer, rel=1e-9)


@pytest.mark.parametrize("make, reversal", [(bezier_spin, True), (singular_pass, False),
                                             (singular_pass, True), (straight_crab, True)])
def test_closed_loop_is_near_the_bound(make, reversal):
    """From zero initial error the closed loop cannot beat T* by more than the
    discretisation allows, and stays within 0.3 % of it."""
    robot, path, heading = make(reversal)
    res = simulate(robot, path, heading)
    t_star = lower_bound(robot, path, heading, ds=1e-4).time
    assert res.reached_end
    assert 0.999 * t_star <= res.traversal_time <= 1.003 * t_star + res.dt
    assert res.summary()["lower_bound_time"] == pytest.approx(t_star, rel=2e-3)


@pytest.mark.parametrize("reversal", [True, False])
def test_closed_loop_corner_matches_bound(reversal):
    robot = Robot(IMORO, 0.105, 0.05, 0.4, reversal)
    path = Path([Line((0, 0), (1, 0)), Line((1, 0), (1, 1))])
    for heading in (ConstantHeading(0.0), TangentHeading(path)):
        res = simulate(robot, path, heading)
        t_star = lower_bound(robot, path, heading, ds=1e-3).time
        assert res.reached_end
        assert res.traversal_time == pytest.approx(t_star, abs=4 * res.dt)


@pytest.mark.parametrize("bad", [0.0, -1e-3, float("nan"), float("inf"), "1e-3"])
def test_bad_grid_spacing_is_refused_by_name(bad):
    from steerpath.demo import imoro_demo
    from steerpath.errors import InvalidParameter

    sc = imoro_demo()
    with pytest.raises(InvalidParameter, match=r"^ds: expected a finite number > 0"):
        lower_bound(sc.robot, sc.path, sc.heading, bad)


def test_array_forms_match_the_scalar_frames_and_headings():
    """The array forms T* samples with (Path.segment_frames, HeadingProfile.evaluate_array)
    give the scalar frame and heading at every node, on lines, arcs and a Bézier, for every
    heading type (a keyframes heading by the default loop)."""
    from steerpath import (Arc, Bezier, ConstantHeading, KeyframesHeading, Line, LinearHeading, Path,
                           SmoothstepHeading, TangentHeading)

    path = Path([Line((0.0, 0.0), (1.0, 0.0)), Arc((1.0, 0.0), 0.0, 0.7, 1.3),
                 Bezier([(1.0 + 0.7 * math.sin(1.3), 0.7 - 0.7 * math.cos(1.3)), (2.0, 1.5), (2.5, 2.5)])])
    headings = [ConstantHeading(0.3), LinearHeading(0.2, 2.0, 0.6 * path.length),
                SmoothstepHeading(-1.0, 3.0, path.length), TangentHeading(path, 0.4),
                KeyframesHeading([(0.0, 0.0), (1.5, 1.0), (path.length, -0.5)])]
    rng = np.random.default_rng(2)
    for index in range(len(path.segments)):
        a = path.segment_start(index)
        s = np.sort(a + rng.uniform(-0.01, path.segments[index].length + 0.01, 200))
        frames = path.segment_frames(index, s)
        want = np.array([path.frame(v, index) for v in s])
        np.testing.assert_allclose(frames, want, rtol=1e-12, atol=1e-12)
        for h in headings:
            np.testing.assert_allclose(h.evaluate_array(s, frames),
                                       [h.evaluate(v, path.frame(v, index)) for v in s], rtol=1e-12, atol=1e-12)


def _rigid_cases():
    """Pieces along which the robot moves rigidly: (robot, path, heading, exact T*) with T*
    from the geometry alone: a translation at the drive bound; a rigid turn about the arc's
    centre, limited by the wheel farthest from it; an arc at constant heading, every wheel
    at the path's speed and steering at Cc per metre."""
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    line = Path([Line((0.0, 0.0), (30.0, 4.0))])
    yield robot, line, ConstantHeading(0.7), line.length / 0.05
    radius, angle, direction, offset = 2.0, 1.5, 0.4, 0.3
    arc = Path([Arc((1.0, -1.0), direction, radius, angle)])
    centre = np.array([1.0 - radius * math.sin(direction), -1.0 + radius * math.cos(direction)])
    theta = direction + offset
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    farthest = max(np.linalg.norm(np.array([1.0, -1.0]) + rot @ np.array(w) - centre) for w in IMORO)
    yield robot, arc, TangentHeading(arc, offset), arc.length * farthest / radius / 0.05
    slow_steer = Robot(IMORO, 0.105, 0.05, 0.02)
    yield slow_steer, arc, ConstantHeading(-0.2), arc.length * max(1 / 0.05, (1 / radius) / 0.02)


@pytest.mark.parametrize("case", range(3))
def test_rigid_pieces_against_their_closed_forms(case):
    robot, path, heading, exact = list(_rigid_cases())[case]
    lb = lower_bound(robot, path, heading, ds=1e-4)
    # the grid takes chords: 2 R sin(ds / 2R) per ds on an arc, (ds Cc)^2 / 24 relative below
    assert lb.time == pytest.approx(exact, rel=1e-8)
    assert lb.time <= exact * (1 + 1e-10)  # (the angle steps: atan2 differences)
    assert np.all(np.isfinite(lb.speed)) and lb.speed.size > 100


def test_rigid_pieces_take_the_full_grid_result(monkeypatch):
    """A congruent piece is evaluated on one interval for all of its grid; with that shortcut
    off every interval is evaluated, and T*, the junction time and the profile agree."""
    import steerpath.lower_bound as lb_module

    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    path = Path([Line((0.0, 0.0), (3.0, 0.0)), Arc((3.0, 0.0), 0.0, 1.5, 1.2),
                 Line((3.0 + 1.5 * math.sin(1.2), 1.5 - 1.5 * math.cos(1.2)),
                      (3.0 + 1.5 * math.sin(1.2) + 2 * math.cos(1.2), 1.5 - 1.5 * math.cos(1.2) + 2 * math.sin(1.2)))])
    cases = [TangentHeading(path, 0.5), ConstantHeading(1.1), SmoothstepHeading(0.0, 2.0, 2.0),
             LinearHeading(0.0, 1.0, 4.0)]
    for heading in cases:
        fast = lower_bound(robot, path, heading, ds=1e-4)
        with monkeypatch.context() as m:
            m.setattr(lb_module, "_congruent", lambda *args: False)
            full = lower_bound(robot, path, heading, ds=1e-4)
        assert fast.time == pytest.approx(full.time, rel=1e-12, abs=0.0), heading
        assert fast.junction_time == pytest.approx(full.junction_time, rel=1e-12, abs=1e-15)
        assert fast.min_speed == pytest.approx(full.min_speed, rel=1e-9)
        inner = np.min(np.abs(full.s[:, None] - np.array([path.segment_start(i) for i in range(3)] + [path.length])[None, :]), axis=1) > 1e-3  # off the junctions
        np.testing.assert_allclose(np.interp(full.s, fast.s, fast.speed)[inner], full.speed[inner], rtol=1e-9)
