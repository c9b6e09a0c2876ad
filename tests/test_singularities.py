"""Singular configurations: the instantaneous centre of rotation (ICR) exactly on, or close
to, a steering axis, in closed loop.

The main construction (docs/controller.md, Singularities): a rectangular robot with every wheel at |l| = 0.5 m from
Q, a straight line along +x of length pi/2 and a heading linear in s at 2 rad/m. The ICR is
then 1/theta_d' = 0.5 m left of Q; in the body frame it sits at 0.5 (sin theta, cos theta), so
it sweeps the circle through all four steering axes. Wheel (lx, ly) is exactly singular where
theta = atan2(lx, ly) (mod 2 pi): the front-left wheel at theta = th0 = atan2(0.8, 0.6), the
front-right one at pi - th0, the rear-right at th0 - pi and the rear-left at -th0.

Independent references used below (no controller formula):
* the contact-point velocity from the rigid-body formula, dr_i/ds = t_hat + theta' J R(theta) l_i;
* T* integrated from the analytic wheel rates along the zero-error motion (:func:`analytic_tstar`),
  plus pi / max_steer_rate for each exact cusp passed inside the path when wheels may not reverse;
* hand-derived junction times and the closed form v*_min = max_steer_rate * gap of a near pass.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from steerpath import (Arc, Bezier, Line, LinearHeading, Mode, Path, PathFollower,
                       Pose2d, Robot, SmoothstepHeading, TangentHeading, simulate)
from steerpath.analysis import motion_across_wheels, pose_measured_rates
from steerpath.lower_bound import lower_bound

W4 = ((0.4, 0.3), (-0.4, 0.3), (-0.4, -0.3), (0.4, -0.3))  # FL, RL, RR, FR; |l| = 0.5 m
VMAX, WMAX, DT = 0.2, 1.0, 0.01
TH0 = math.atan2(0.8, 0.6)
LENGTH = math.pi / 2
#: heading (start, end) over the line: exact singular configurations where the name says
CASES = {"start": (TH0, TH0 + math.pi), "middle": (0.0, math.pi), "end": (TH0 - math.pi, TH0)}


# -- independent geometry ---------------------------------------------------------------
def robot4(reversal: bool) -> Robot:
    return Robot(W4, 0.1, VMAX, WMAX, reversal)


def line(s0: float = 0.0, s1: float = LENGTH) -> Path:
    return Path([Line((s0, 0.0), (s1, 0.0))])


def contact_velocity(wheel, theta: float, rate: float) -> np.ndarray:
    """World velocity [m/m] of a steering axis per metre of Q along a +x line (rigid body:
    v_Q + omega x R(theta) l with v_Q = (1, 0) and omega = theta' per metre)."""
    lx, ly = wheel
    rx, ry = math.cos(theta) * lx - math.sin(theta) * ly, math.sin(theta) * lx + math.cos(theta) * ly
    return np.array([1.0 - rate * ry, rate * rx])


def body_direction(wheel, theta: float, rate: float) -> float:
    """Body-frame direction [rad] of a steering axis' velocity (its wheel angle)."""
    vx, vy = contact_velocity(wheel, theta, rate)
    return math.atan2(vy, vx) - theta


def singular_points(wheels, start: float, rate: float, length: float) -> list[tuple[int, float]]:
    """(wheel, s) where the ICR, at (1/rate)(sin theta, cos theta) in the body frame, is exactly
    on a steering axis, for theta = start + rate s on [0, length]."""
    out = []
    for i, (lx, ly) in enumerate(wheels):
        if abs(math.hypot(lx, ly) - 1.0 / rate) > 1e-12:
            continue
        gap = (math.atan2(lx, ly) - start) % (2 * math.pi)
        if gap > 2 * math.pi - 1e-9:
            gap -= 2 * math.pi
        s = gap / rate
        if s <= length + 1e-9:
            out.append((i, min(max(s, 0.0), length)))
    return sorted(out, key=lambda p: p[1])


def kind(s: float, length: float) -> str:
    return "start" if s < 1e-9 else "end" if s > length - 1e-9 else "middle"


def analytic_tstar(wheels, vmax: float, wmax: float, theta0: float, rate: float, length: float,
                   n: int = 400_000) -> tuple[float, float]:
    """(T* with wheel reversal [s], min v* [m/s]) on a +x line with theta = theta0 + rate s.

    From the analytic zero-error wheel rates, midpoint rule: w_i = dr_i/ds = e_x + rate R J l_i,
    dw_i/ds = -rate^2 R l_i, dphi_i/ds = (w_i x w_i') / |w_i|^2 - rate, and
    1 / v* = max_i max(|w_i| / vmax, |dphi_i/ds| / wmax). Exact cusps are not counted."""
    s = (np.arange(n) + 0.5) * (length / n)
    th = (theta0 + rate * s)[:, None]
    c, sn = np.cos(th), np.sin(th)
    lx = np.array([w[0] for w in wheels])[None, :]
    ly = np.array([w[1] for w in wheels])[None, :]
    rx, ry = c * lx - sn * ly, sn * lx + c * ly
    wx, wy = 1.0 - rate * ry, rate * rx
    dwx, dwy = -rate**2 * rx, -rate**2 * ry
    d2 = wx * wx + wy * wy
    dphi = (wx * dwy - wy * dwx) / d2 - rate
    cost = np.maximum(np.sqrt(d2) / vmax, np.abs(dphi) / wmax).max(axis=1)
    return float(cost.sum() * length / n), float((1.0 / cost).min())


def same_axis(a: float, b: float, reversal: bool) -> float:
    """Distance [rad] between two wheel angles, modulo pi with reversal, else modulo 2 pi."""
    period = math.pi if reversal else 2 * math.pi
    return abs((a - b + 0.5 * period) % period - 0.5 * period)


# -- assertions on a run ---------------------------------------------------------------
def assert_clean_run(res, measured: float = 1.01) -> None:
    """Finite log, end reached, commanded and pose-measured bounds, no angle jumps."""
    r = res.robot
    assert res.reached_end
    assert np.all(np.isfinite(res.data)), "NaN or inf in the log"
    assert np.max(np.abs(res.wheel_columns("speed"))) <= r.max_drive_speed * (1 + 1e-9)
    assert np.max(np.abs(res.wheel_columns("steer_rate"))) <= r.max_steer_rate * (1 + 1e-9)
    speed, rate = pose_measured_rates(res)
    assert np.max(speed) <= measured * r.max_drive_speed
    assert np.nanmax(rate) <= measured * r.max_steer_rate
    step = np.max(np.abs(np.diff(res.wheel_columns("phi"), axis=0)))
    assert step <= 1.5 * r.max_steer_rate * res.dt


def assert_time_near(time: float, t_star: float, dt: float = DT) -> None:
    assert abs(time - t_star) <= 3e-3 * t_star + 3 * dt, (time, t_star)


def blocks(mask: np.ndarray) -> list[np.ndarray]:
    """Row indices of each run of consecutive True values."""
    idx = np.flatnonzero(mask)
    return [b for b in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1) if len(b)] if len(idx) else []


@functools.lru_cache(maxsize=None)
def run_case(case: str, reversal: bool):
    a, b = CASES[case]
    return simulate(robot4(reversal), line(), LinearHeading(a, b, LENGTH), dt=DT, t_max=60.0)


@functools.lru_cache(maxsize=None)
def bound_case(case: str, reversal: bool) -> float:
    a, b = CASES[case]
    return lower_bound(robot4(reversal), line(), LinearHeading(a, b, LENGTH), 1e-4).time


# -- 1. the ICR exactly on a steering axis ---------------------------------------------
#: derived by hand from theta_i = atan2(lx, ly): the "start" profile th0 .. th0 + pi also
#: meets the front-right axis at pi - th0 and the rear-right one at th0 + pi (its end)
EXPECTED_KINDS = {"start": ["start", "middle", "end"], "middle": ["middle", "middle"],
                  "end": ["start", "middle", "end"]}


@pytest.mark.parametrize("case", CASES)
def test_exact_singular_configuration_geometry(case):
    """At each singular s the wheel's contact point stands still (rigid-body formula) while
    every other wheel moves."""
    a, b = CASES[case]
    rate = (b - a) / LENGTH
    assert rate == pytest.approx(2.0, abs=1e-15)
    points = singular_points(W4, a, rate, LENGTH)
    assert [kind(s, LENGTH) for _, s in points] == EXPECTED_KINDS[case]
    for i, s in points:
        theta = a + rate * s
        assert np.linalg.norm(contact_velocity(W4[i], theta, rate)) <= 1e-12
        others = [np.linalg.norm(contact_velocity(w, theta, rate)) for j, w in enumerate(W4) if j != i]
        assert min(others) > 0.1
        # next to the point the wheel direction flips by pi: a cusp of the contact-point path
        before = body_direction(W4[i], theta - 1e-6 * rate, rate)
        after = body_direction(W4[i], theta + 1e-6 * rate, rate)
        assert same_axis(after, before + math.pi, False) < 1e-5


@pytest.mark.parametrize("case", CASES)
def test_lower_bound_counts_only_inner_cusps(case):
    """T* with reversal is the analytic integral; without reversal it adds pi / max_steer_rate
    per exact cusp inside the path, and nothing for a cusp at the start or the end."""
    a, b = CASES[case]
    rate = (b - a) / LENGTH
    inner = sum(kind(s, LENGTH) == "middle" for _, s in singular_points(W4, a, rate, LENGTH))
    t_flip, _ = analytic_tstar(W4, VMAX, WMAX, a, rate, LENGTH)
    assert bound_case(case, True) == pytest.approx(t_flip, rel=1e-7)
    extra = bound_case(case, False) - bound_case(case, True)
    # the discrete bound misses O(ds / v*) ~ 1e-3 s per cusp (docs/controller.md, The minimum time T*)
    assert extra == pytest.approx(inner * math.pi / WMAX, abs=2e-3 * inner + 1e-9)
    assert inner == (2 if case == "middle" else 1)


@pytest.mark.parametrize("case", CASES)
def test_inner_cusps_are_found_where_the_icr_crosses_an_axis(case):
    """steerpath.cusps.segment_cusps against the analytic singular points (the ICR on a
    steering axis): every one inside the path found to 1e-9 m, none at the ends, none with
    wheel reversal, and none where the ICR misses the axis by 1 um or 1 mm (a fast turn of
    the wheel, not a reversal)."""
    from steerpath.cusps import segment_cusps

    a, b = CASES[case]
    rate = (b - a) / LENGTH
    heading = LinearHeading(a, b, LENGTH)
    inner = sorted(s for _, s in singular_points(W4, a, rate, LENGTH) if kind(s, LENGTH) == "middle")
    found = segment_cusps(robot4(False), line(), heading, 0)
    assert found == pytest.approx(inner, abs=1e-9)
    assert segment_cusps(robot4(True), line(), heading, 0) == []
    for miss in (1e-6, 1e-3):
        wider = Robot(tuple((x * (1 + miss), y * (1 + miss)) for x, y in W4), 0.1, VMAX, WMAX, False)
        assert segment_cusps(wider, line(), heading, 0) == []


def test_t_acc_stops_at_inner_cusps_without_reversal():
    """T*_acc without wheel reversal: the path cut at its two inner cusps ("middle"), each
    stretch planned rest to rest on its own, plus a half turn of the cusp wheel at its rate
    and acceleration limits (rest to rest, the closed form) at each: the same time, to 1e-6
    relative (each piece's end node there on the cusp itself, its rates interpolated). With
    reversal nothing stops there."""
    from steerpath.lower_bound import lower_bound_accel, rest_to_rest_time

    a, b = CASES["middle"]
    rate = (b - a) / LENGTH
    robot = dataclasses.replace(robot4(False), max_drive_accel=0.05, max_steer_accel=0.5)
    cuts = [0.0, *sorted(s for _, s in singular_points(W4, a, rate, LENGTH) if kind(s, LENGTH) == "middle"), LENGTH]
    pieces = sum(lower_bound_accel(robot, line(s0, s1), LinearHeading(a + rate * s0, a + rate * s1, s1 - s0),
                                   1e-3).time for s0, s1 in zip(cuts, cuts[1:]))
    flips = 2 * rest_to_rest_time(math.pi, WMAX, 0.5)
    whole = lower_bound_accel(robot, line(), LinearHeading(a, b, LENGTH), 1e-3)
    assert whole.time == pytest.approx(pieces + flips, rel=1e-6)
    assert whole.junction_time == pytest.approx(flips, rel=1e-6)  # (the angles CUSP_EVAL either side)
    with_reversal = lower_bound_accel(dataclasses.replace(robot, wheel_reversal=True), line(),
                                      LinearHeading(a, b, LENGTH), 1e-3)
    assert with_reversal.junction_time == 0.0 and with_reversal.time < pieces


@pytest.mark.parametrize("gap", [1e-4, 2e-3])
def test_t_acc_beside_a_cusp_near_the_start_is_a_lower_bound(gap):
    """A cusp ``gap`` metres after the start (the heading shifted by 2 gap): T*_acc the same
    on grids of 1 mm and 0.1 mm (to 1e-5; the rates next to the cusp were rounding noise,
    hundreds of rad/m, and T*_acc rose with the grid, above the loop's time), and the closed
    loop, which halts there too, within 1 % above it and not below it by more than a period."""
    from steerpath.lower_bound import lower_bound_accel

    robot = dataclasses.replace(robot4(False), max_drive_accel=0.05, max_steer_accel=0.5)
    heading = LinearHeading(TH0 - 2 * gap, TH0 - 2 * gap + math.pi, LENGTH)
    coarse, fine = (lower_bound_accel(robot, line(), heading, ds).time for ds in (1e-3, 1e-4))
    assert fine == pytest.approx(coarse, rel=1e-5)
    res = simulate(robot, line(), heading, start=None, dt=DT, t_max=200.0)
    assert res.reached_end
    assert coarse - 2 * DT <= res.traversal_time <= 1.01 * coarse


def test_a_cusp_beside_steering_angle_limits_is_passed():
    """singular_pass without reversal, steering-angle limits [0, 2 pi + 0.04] (the wheel's
    direction before the cusp lies outside them as atan2 gives it): the held wheel is taken
    at its equivalent inside the limits, so the halt does not re-orient for ever (it did),
    every bound is kept and the angles stay inside."""
    robot = dataclasses.replace(robot4(False), max_drive_accel=0.05, max_steer_accel=0.5,
                                steer_angle_limits=(0.0, 2 * math.pi + 0.04))
    res = simulate(robot, line(), LinearHeading(0.0, math.pi, LENGTH), start=None, dt=DT, t_max=300.0)
    assert res.reached_end and res.traversal_time < 100.0
    s = res.summary()
    assert max(s["max_drive_accel_ratio"], s["max_steer_accel_ratio"], s["max_drive_ratio"],
               s["max_steer_ratio"]) <= 1 + 1e-9
    angles = res.wheel_columns("phi")
    assert angles.min() >= -1e-9 and angles.max() <= 2 * math.pi + 0.04 + 1e-9


@pytest.mark.parametrize("reversal", [False, True])
@pytest.mark.parametrize("case", CASES)
def test_exact_singular_run(case, reversal):
    """No NaN, bounds held, end reached, near T*; stops only for the half turns the inner
    cusps need (none with reversal, where the cusp wheel reverses instead)."""
    res = run_case(case, reversal)
    assert_clean_run(res)
    a, b = CASES[case]
    points = singular_points(W4, a, 2.0, LENGTH)
    inner = [(i, s) for i, s in points if kind(s, LENGTH) == "middle"]
    t_flip, _ = analytic_tstar(W4, VMAX, WMAX, a, 2.0, LENGTH)
    t_star = bound_case(case, reversal)
    assert t_star == pytest.approx(t_flip + (0 if reversal else len(inner)) * math.pi / WMAX, abs=5e-3)
    assert_time_near(res.traversal_time, t_star)

    summary = res.summary()
    modes = np.array(res.modes)
    speeds = res.wheel_columns("speed")
    if reversal:
        assert summary["reorientation_time"] == 0.0
        track = speeds[modes == Mode.TRACK]
        for w in range(4):
            signs = np.sign(track[:, w][track[:, w] != 0])
            flips = np.count_nonzero(np.diff(signs))
            assert flips == sum(i == w for i, _ in inner), f"wheel {w}"
    else:
        assert summary["reorientation_time"] == pytest.approx(len(inner) * math.pi / WMAX, abs=2 * DT)
        assert np.all(speeds >= 0.0)
        s, phi = res.column("s"), res.wheel_columns("phi")
        stops = blocks(modes == Mode.REORIENT)
        assert len(stops) == len(inner)
        for rows, (w, s_cusp) in zip(stops, inner):
            assert np.all(s[rows] == s[rows[0]])          # stopped: the target waits
            assert abs(s[rows[0]] - s_cusp) < 2e-3          # just past the cusp
            turn = phi[rows[-1] + 1] - phi[rows[0]]
            assert abs(abs(turn[w]) - math.pi) < 5e-3     # the cusp wheel turns half a turn
            assert np.max(np.abs(np.delete(turn, w))) < 5e-3


# -- 2. a wheel at the reference point itself ----------------------------------------------
CENTRED = {"3 wheels": ((0.3, 0.2), (-0.3, 0.2), (0.0, 0.0)),
           "5 wheels": ((0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2), (0.0, 0.0))}
BEZIER = Path([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
CORNER = Path([Line((0, 0), (1.0, 0)), Line((1.0, 0), (1.0, 1.0))])


@pytest.mark.parametrize("reversal", [False, True])
@pytest.mark.parametrize("layout", CENTRED)
def test_wheel_at_reference_point_on_bezier(layout, reversal):
    """l_i = 0: that wheel moves with Q, so its ground speed is exactly v."""
    robot = Robot(CENTRED[layout], 0.1, VMAX, WMAX, reversal)
    res = simulate(robot, BEZIER, SmoothstepHeading(0.0, math.pi, BEZIER.length), dt=DT, t_max=100.0)
    assert_clean_run(res)
    track = np.array(res.modes) == Mode.TRACK
    centre = res.wheel_columns("speed")[track, -1]
    assert np.max(np.abs(np.abs(centre) - res.column("v")[track])) <= 1e-12
    assert_time_near(res.traversal_time, res.lower_bound.time)


@pytest.mark.parametrize("reversal", [False, True])
@pytest.mark.parametrize("layout", CENTRED)
def test_wheel_at_reference_point_spot_turn(layout, reversal):
    """A corner with tangent heading: the spot turn about Q puts the ICR exactly on the centre
    wheel's axis. It must not drive (speed 0) and its angle must not move during the set-up;
    the other wheels stand at lambda_i + pi/2 and roll at |omega| |l_i|."""
    wheels = CENTRED[layout]
    robot = Robot(wheels, 0.1, VMAX, WMAX, reversal)
    res = simulate(robot, CORNER, TangentHeading(CORNER), dt=DT, t_max=100.0)
    assert_clean_run(res)
    assert_time_near(res.traversal_time, res.lower_bound.time)
    modes = np.array(res.modes)
    turn = modes == Mode.SPOT_TURN
    assert turn.any()
    first = np.flatnonzero(turn)[0]
    setup = blocks(modes == Mode.REORIENT)[0]
    assert setup[-1] == first - 1  # the set-up directly precedes the turn
    phi, speed, rate = (res.wheel_columns(n) for n in ("phi", "speed", "steer_rate"))
    assert np.all(speed[turn, -1] == 0.0)
    assert np.all(rate[setup, -1] == 0.0)
    assert np.ptp(phi[setup[0]:first + 1, -1]) == 0.0
    omega = res.column("omega")[turn]
    for i, (lx, ly) in enumerate(wheels[:-1]):
        assert same_axis(phi[first, i], math.atan2(ly, lx) + math.pi / 2, reversal) < 1e-12
        assert np.allclose(np.abs(speed[turn, i]), np.abs(omega) * math.hypot(lx, ly), rtol=0, atol=1e-14)
    x, y = res.column("x"), res.column("y")
    rows = np.flatnonzero(turn)
    assert np.hypot(x[rows[0]:rows[-1] + 2] - x[first], y[rows[0]:rows[-1] + 2] - y[first]).max() < 1e-12


# -- 3. a two-wheel robot --------------------------------------------------------------
W2 = ((0.3, 0.0), (-0.3, 0.0))
CORNER_ARC = Path([Line((0, 0), (1.0, 0)), Line((1.0, 0), (1.0, 1.0)),
                   Arc((1.0, 1.0), math.pi / 2, 0.5, math.pi / 2)])


@pytest.mark.parametrize("reversal", [False, True])
def test_two_wheels_bezier(reversal):
    robot = Robot(W2, 0.1, VMAX, WMAX, reversal)
    res = simulate(robot, BEZIER, SmoothstepHeading(0.0, math.pi, BEZIER.length), dt=DT, t_max=100.0)
    assert_clean_run(res)
    assert_time_near(res.traversal_time, res.lower_bound.time)


@pytest.mark.parametrize("reversal", [False, True])
def test_two_wheels_corner(reversal):
    """Tangent heading: at the corner steer 0 -> +-pi/2 (set-up), turn pi/2 about Q at
    Vmax / 0.3 m, steer back to 0; at the line/arc joint theta_d' jumps 0 -> 2 rad/m, so each
    wheel direction jumps to atan2(+-0.6, 1) (w = e_x + 2 J l). Each steering phase rounds up
    to whole periods."""
    robot = Robot(W2, 0.1, VMAX, WMAX, reversal)
    res = simulate(robot, CORNER_ARC, TangentHeading(CORNER_ARC), dt=DT, t_max=100.0)
    assert_clean_run(res)
    assert_time_near(res.traversal_time, res.lower_bound.time)
    summary = res.summary()
    steer = (math.pi / 2 + math.pi / 2 + math.atan(0.6)) / WMAX
    assert steer <= summary["reorientation_time"] <= steer + 3 * DT + 1e-9
    assert summary["spot_turn_time"] == pytest.approx((math.pi / 2) * 0.3 / VMAX, abs=DT + 1e-9)


@pytest.mark.parametrize("reversal", [False, True])
def test_two_wheels_exact_singular_pass(reversal):
    """ICR 0.3 m left of Q sweeping theta 0 -> pi: exactly on the front axis at theta = pi/2.
    While that wheel stands still the motion rests on the other wheel alone."""
    robot = Robot(W2, 0.1, VMAX, WMAX, reversal)
    length = 0.3 * math.pi
    points = singular_points(W2, 0.0, 1 / 0.3, length)
    assert [(i, kind(s, length)) for i, s in points] == [(0, "middle")]
    res = simulate(robot, line(0.0, length), LinearHeading(0.0, math.pi, length), dt=DT, t_max=60.0)
    assert_clean_run(res)
    t_flip, _ = analytic_tstar(W2, VMAX, WMAX, 0.0, 1 / 0.3, length)
    assert_time_near(res.traversal_time, t_flip + (0 if reversal else math.pi / WMAX))
    expected = 0.0 if reversal else math.pi / WMAX
    assert res.summary()["reorientation_time"] == pytest.approx(expected, abs=2 * DT)


# -- 4. starting, or stopped, in the singular configuration ---------------------------------
def leave_direction(wheel, theta: float, rate: float, h: float = 1e-7) -> float:
    """The body-frame direction a singular wheel moves off in, just after the point."""
    return body_direction(wheel, theta + rate * h, rate)


@pytest.mark.parametrize("reversal", [False, True])
def test_start_in_singular_configuration_leaves(reversal):
    """Not a trap: the first command moves (v > 0, no re-orientation), the singular wheel is
    already pointed where it will roll, and two runs are identical."""
    res = run_case("start", reversal)
    first = res.data[0]
    assert np.all(np.isfinite(first))
    assert res.modes[0] == Mode.TRACK and res.column("v")[0] > 0.0
    a, _ = CASES["start"]
    # front-left is singular at the start; its speed grows linearly from 0 over the first
    # period, and the command holds the period's mean: half the end value (rigid body)
    v0 = res.column("v")[0]
    end = v0 * np.linalg.norm(contact_velocity(W4[0], a + 2.0 * v0 * DT, 2.0))
    assert abs(res.wheel_columns("speed")[0, 0]) == pytest.approx(0.5 * end, rel=1e-2)
    assert same_axis(res.wheel_columns("phi")[0, 0], leave_direction(W4[0], a, 2.0), reversal) < 1e-6
    assert res.modes[1] == Mode.TRACK
    again = simulate(robot4(reversal), line(), LinearHeading(*CASES["start"], LENGTH), dt=DT, t_max=60.0)
    assert np.array_equal(again.data, res.data) and again.modes == res.modes
    assert res.reached_end


def restart(reversal: bool, s0: float, wheel_angles=None):
    a, b = CASES["middle"]
    heading = LinearHeading(a, b, LENGTH)
    follower = PathFollower(robot4(reversal), line(), heading)
    follower.reset(s=s0, wheel_angles=wheel_angles)
    start = Pose2d(s0, 0.0, heading.evaluate(s0).theta)
    return simulate(robot4(reversal), line(), heading, start=start, dt=DT, t_max=60.0, controller=follower)


MIDDLE_POINTS = singular_points(W4, 0.0, 2.0, LENGTH)  # [(front-left, s), (front-right, s)]


@pytest.mark.parametrize("reversal", [False, True])
@pytest.mark.parametrize("which", [0, 1])
def test_stopped_mid_path_in_singular_configuration_leaves(which, reversal):
    """PathFollower.reset at the exact singular s, the robot exactly on the path there, no
    wheel angles known: it leaves at once, in the right direction, deterministically, and the
    rest of the path takes its own T* (the cusp it sits on costs nothing)."""
    wheel, s0 = MIDDLE_POINTS[which]
    theta0 = 2.0 * s0
    assert np.linalg.norm(contact_velocity(W4[wheel], theta0, 2.0)) <= 1e-12
    res = restart(reversal, s0)
    assert np.all(np.isfinite(res.data[0]))
    assert res.modes[0] == Mode.TRACK and res.column("v")[0] > 0.0
    assert res.column("s")[0] == s0
    v0 = res.column("v")[0]  # singular wheel: the mean of a speed growing from 0 (as above)
    end = v0 * np.linalg.norm(contact_velocity(W4[wheel], theta0 + 2.0 * v0 * DT, 2.0))
    assert abs(res.wheel_columns("speed")[0, wheel]) == pytest.approx(0.5 * end, rel=1e-2)
    assert same_axis(res.wheel_columns("phi")[0, wheel], leave_direction(W4[wheel], theta0, 2.0),
                     reversal) < 1e-6
    assert_clean_run(res)
    again = restart(reversal, s0)
    assert np.array_equal(again.data, res.data) and again.modes == res.modes
    later = sum(s > s0 + 1e-9 for _, s in MIDDLE_POINTS)
    t_flip, _ = analytic_tstar(W4, VMAX, WMAX, theta0, 2.0, LENGTH - s0)
    cusps = 0 if reversal else later
    assert_time_near(res.traversal_time, t_flip + cusps * math.pi / WMAX)
    assert res.summary()["reorientation_time"] == pytest.approx(cusps * math.pi / WMAX, abs=2 * DT)


@pytest.mark.parametrize("reversal", [False, True])
def test_stopped_with_arrival_wheel_angles(reversal):
    """Stopped on the front-left cusp with the wheels as they arrived (the direction just
    before the point): with reversal the wheel simply reverses, without it the robot moves,
    sees the pi flip and steers the half turn once, then carries on."""
    wheel, s0 = MIDDLE_POINTS[0]
    theta0 = 2.0 * s0
    arrived = [body_direction(w, theta0 - 2.0 * 1e-7, 2.0) for w in W4]
    res = restart(reversal, s0, arrived)
    assert_clean_run(res)
    assert res.modes[0] == Mode.TRACK and res.column("v")[0] > 0.0
    t_flip, _ = analytic_tstar(W4, VMAX, WMAX, theta0, 2.0, LENGTH - s0)
    cusps = 0 if reversal else 2  # the one it sits on plus the front-right one later
    assert_time_near(res.traversal_time, t_flip + cusps * math.pi / WMAX)
    assert res.summary()["reorientation_time"] == pytest.approx(cusps * math.pi / WMAX, abs=2 * DT)
    if not reversal:
        assert blocks(np.array(res.modes) == Mode.REORIENT)[0][0] <= 2  # right after leaving


# -- 5. near-singular passes -------------------------------------------------------------
def near_heading(gap: float) -> tuple[float, float]:
    """Heading start and rate so the ICR passes ``gap`` [m] outside (> 0) or inside (< 0)
    the wheel circle: rate = 1 / (0.5 + gap), end held at pi over the same line."""
    rate = 1.0 / (0.5 + gap)
    return math.pi - rate * LENGTH, rate


@pytest.mark.parametrize("reversal", [False, True])
@pytest.mark.parametrize("gap", [1e-3, -1e-3, 1e-2, -1e-2])
def test_near_singular_pass(gap, reversal):
    """The front wheels pass |gap| from the ICR. There v*(s) = max_steer_rate |gap| (a wheel
    |gap| from the ICR turns at theta'/(1 - rho), rho = |l| theta'): the robot slows to that,
    with the passing wheel steering at its bound, and needs no stop."""
    start, rate = near_heading(gap)
    heading = LinearHeading(start, math.pi, LENGTH)
    s_grid = np.linspace(0.0, LENGTH, 200_001)
    passes = []
    for w in (0, 3):  # front-left, front-right
        theta_pass = math.atan2(*W4[w])
        s_pass = (theta_pass - start) / rate
        th = start + rate * s_grid
        lx, ly = W4[w]
        vx = 1.0 - rate * (np.sin(th) * lx + np.cos(th) * ly)  # contact_velocity, vectorised
        vy = rate * (np.cos(th) * lx - np.sin(th) * ly)
        assert np.min(np.hypot(vx, vy)) / rate == pytest.approx(abs(gap), rel=1e-4)  # |v_i| = omega d_ICR
        closest = np.linalg.norm(contact_velocity(W4[w], theta_pass, rate)) / rate
        assert closest == pytest.approx(abs(gap), rel=1e-12)
        passes.append((w, s_pass))

    res = simulate(robot4(reversal), line(), heading, dt=DT, t_max=60.0)
    assert_clean_run(res)
    assert res.summary()["reorientation_time"] == 0.0
    t_flip, v_min = analytic_tstar(W4, VMAX, WMAX, start, rate, LENGTH)
    assert v_min == pytest.approx(WMAX * abs(gap), rel=1e-4)
    t_star = lower_bound(robot4(reversal), line(), heading, 1e-4).time
    assert t_star == pytest.approx(t_flip, rel=1e-5)
    assert_time_near(res.traversal_time, t_star)

    v = res.column("v")[:-2]  # the last period lands s on L with a smaller v
    s = res.column("s")[:-2]
    steer = np.abs(res.wheel_columns("steer_rate")[:-2])
    for w, s_pass in passes:
        window = np.abs(s - s_pass) < 0.05
        k = np.flatnonzero(window)[np.argmin(v[window])]
        assert v[k] == pytest.approx(WMAX * abs(gap), rel=0.02)
        assert abs(s[k] - s_pass) < abs(gap)
        assert steer[k, w] >= 0.999 * WMAX
    # wherever it is slow it is steering-limited; the look-ahead bounds the start-of-period,
    # mean and (where the rates change fast, as here) end-of-period rates, so off the peak it
    # sits a little below the bound (>= 0.945 seen)
    slow = v < 0.2 * v.max()
    assert slow.sum() > 100
    assert np.all(steer[slow].max(axis=1) >= 0.94 * WMAX)
    assert np.mean(steer[slow].max(axis=1) >= 0.999 * WMAX) > 0.5


def test_near_singular_pose_overshoot():
    """At a 1 mm pass the rates per metre change fast; the look-ahead then also bounds the
    state each period ends in, so the pose-measured steering rate stays within 0.1 % of its
    bound at dt = 10 ms and 5 ms (a plain zero-order hold overshoots by about 1 %)."""
    start, _ = near_heading(1e-3)
    heading = LinearHeading(start, math.pi, LENGTH)
    for dt in (0.01, 0.005):
        res = simulate(robot4(False), line(), heading, dt=dt, t_max=60.0)
        assert res.summary()["measured_max_steer_ratio"] <= 1.001
    plain = PathFollower(robot4(False), line(), heading, look_ahead=False, catch_up=False)
    res = simulate(robot4(False), line(), heading, dt=0.01, t_max=60.0, controller=plain)
    assert res.summary()["measured_max_steer_ratio"] > 1.005


# -- a near pass made by the tracking errors ----------------------------------------------
@pytest.mark.parametrize("jump", [1e-5, 6e-4, 1e-3])
def test_a_near_pass_made_by_tracking_errors_costs_no_stop(jump, monkeypatch):
    """The "middle" case with wheel reversal: its front wheels pass exactly through their ICR
    at zero error. A heading jump of ``jump`` rad just before the first pass makes the ICR
    miss the wheel, whose direction then turns half a turn within about that much travel; at
    the steering bound that was a crawl of about pi / max_steer_rate (+6.4 s, 42 %, at 1e-5
    rad). Taken along dw_i/dd (wheels.ICR_ZONE) it costs at most 2 % over the undisturbed
    run, every command within the bounds, and no wheel slips: each steering axis' motion
    across its commanded angle (from the poses, per period, the jump's period left out)
    stays within 0.2 % of Q's speed, as in the undisturbed run (0.1 %, the period's
    discretisation). With the shortcut made unreachable (ICR_RATE = inf) the crawl comes
    back."""
    import steerpath.wheels as wheels
    from steerpath import Faults

    heading = LinearHeading(*CASES["middle"], LENGTH)
    plain = simulate(robot4(True), line(), heading, dt=DT, t_max=60.0)
    s_pass = min(s for _, s in MIDDLE_POINTS)
    t_jump = float(plain.column("t")[np.searchsorted(plain.column("s"), s_pass - 0.02)])
    faults = Faults(pose_jumps=((t_jump, 0.0, 0.0, jump),))
    res = simulate(robot4(True), line(), heading, dt=DT, t_max=60.0, faults=faults)
    assert res.reached_end and res.traversal_time <= 1.02 * plain.traversal_time
    assert np.max(np.abs(res.wheel_columns("speed"))) <= VMAX * (1 + 1e-9)
    assert np.max(np.abs(res.wheel_columns("steer_rate"))) <= WMAX * (1 + 1e-9)
    across, q_motion = motion_across_wheels(res)
    counted = np.abs(res.column("t")[:-1] - t_jump) > 1.5 * DT  # (the jump shows in a displacement)
    for i in range(len(W4)):
        assert np.all(across[counted, i] <= 2e-3 * q_motion[counted] + 1e-15), i
    monkeypatch.setattr(wheels, "ICR_RATE", math.inf)
    crawl = simulate(robot4(True), line(), heading, dt=DT, t_max=60.0, faults=faults)
    assert crawl.traversal_time > plain.traversal_time + 0.5 * math.pi / WMAX


@pytest.mark.parametrize("gap", [1e-3, -1e-3])
def test_a_near_pass_by_the_paths_design_is_steered_through(gap, monkeypatch):
    """A pass the path itself makes |gap| from the ICR (no tracking error) is found by
    cusps.near_passes (the zero-error direction turns half a turn there) and steered
    through at the bound, as T* counts, with wheel reversal too: no shortcut that T* does
    not know of (T stays within test_near_singular_pass's margin of T*)."""
    import steerpath.follower
    from steerpath.cusps import near_passes

    start, rate = near_heading(gap)
    heading = LinearHeading(start, math.pi, LENGTH)
    passes = near_passes(robot4(True), line(), heading)
    assert [w for _, _, (w,) in passes] == [0, 3]  # front-left, front-right
    for (lo, hi, (w,)) in passes:
        s_pass = (math.atan2(*W4[w]) - start) / rate
        assert lo < s_pass < hi and hi - lo < 0.05
    assert near_passes(robot4(True), line(), LinearHeading(*CASES["middle"], LENGTH)) == []  # exact passes
    assert near_passes(robot4(False), line(), heading) == []
    res = simulate(robot4(True), line(), heading, dt=DT, t_max=60.0)
    t_star = lower_bound(robot4(True), line(), heading, 1e-4).time
    assert_time_near(res.traversal_time, t_star)
    # without the windows the passes would be taken along dw_i/dd, faster than T* allows
    monkeypatch.setattr(steerpath.follower, "near_passes", lambda *args: [])
    assert simulate(robot4(True), line(), heading, dt=DT, t_max=60.0).traversal_time < t_star - 1.0


def test_pose_measured_rates_skip_a_wheel_slower_than_the_icr_zone_with_reversal():
    """analysis.measured_rates: a wheel moving at under wheels.ICR_ZONE times Q's speed (here
    its ICR passing 1 mm from it, its track turning half a turn within a few periods) sets no
    pose-measured steering rate with wheel reversal (the follower may steer it along the
    pass instead); without reversal it does, and a wheel at 10 % of Q's speed does in both."""
    from steerpath.analysis import measured_rates
    from steerpath.wheels import ICR_ZONE

    t = np.arange(41) * 1e-3
    theta = 2.0 * (t - t[20])  # 2 rad/s at 1 m/s along x: the ICR 0.5 m left of Q
    x, y = t.copy(), np.zeros_like(t)
    for gap, counted in ((1e-3, False), (0.05, True)):
        wheels = [(0.0, 0.5 + gap), (0.3, -0.2)]  # the first |gap| from the ICR at t[20]
        for reversal in (True, False):
            speed, rate = measured_rates(Robot(wheels, 0.1, 1.0, 1.0, reversal), t, x, y, theta)
            slow = speed[:, 0] < ICR_ZONE * 1.0
            assert slow.any() == (gap < 0.01)
            assert np.isfinite(rate[:, 1]).all()
            assert np.isfinite(rate[:, 0]).all() == (counted or not reversal)


@pytest.mark.parametrize("reversal", [True, False])
@pytest.mark.parametrize("cut", [0.0, 1e-6])
def test_an_icr_at_or_just_past_the_path_end_with_acceleration_bounds(reversal, cut):
    """The "end" case with acceleration bounds (0.05 m/s^2, 0.5 rad/s^2): the front-left
    wheel is exactly singular at the path end, or (``cut``) 1 um past it. The plan now
    resolves the braking there (prediction.HALT_NODES) and, with reversal, the pass next to
    the ICR is taken along dw_i/dd (wheels.ICR_ZONE): T 59.8 s / 146.3 s before with reversal,
    150.1 s / 70.5 s without, against T*_acc 19.28 s and 28.43 s; now within 1 % of T*_acc
    with reversal and 12 % without (1.09, 1.05 seen), every command within the bounds."""
    from steerpath.lower_bound import lower_bound_accel

    length = LENGTH - cut
    heading = LinearHeading(TH0 - math.pi, TH0 - math.pi + 2.0 * length, length)
    robot = dataclasses.replace(robot4(reversal), max_drive_accel=0.05, max_steer_accel=0.5)
    res = simulate(robot, line(0.0, length), heading, dt=DT, t_max=200.0)
    assert res.reached_end
    s = res.summary()
    assert max(s["max_drive_accel_ratio"], s["max_steer_accel_ratio"]) <= 1 + 1e-9
    assert max(s["max_drive_ratio"], s["max_steer_ratio"]) <= 1 + 1e-9
    t_acc = lower_bound_accel(robot, line(0.0, length), heading, 1e-3).time
    assert t_acc - 2 * DT <= res.traversal_time <= (1.01 if reversal else 1.12) * t_acc


@pytest.mark.parametrize("where", ["split at the pass", "started at the pass"])
def test_a_designed_near_pass_cut_by_a_junction_or_the_path_start_is_steered_through(where):
    """The front wheels 0.1 % farther out than the ICR's radius: a near pass by design, 0.5 mm
    off. A junction in the middle of the dip (or the path starting there) cuts the dip, so its
    turn is not seen whole; it still counts as designed (cusps.near_passes), and T stays
    within 1 % above T* (it fell 108 periods below it when the half-dips were taken as
    exact)."""
    k = 1.001
    robot = Robot(((0.4 * k, 0.3 * k), (-0.4, 0.3), (-0.4, -0.3), (0.4 * k, -0.3 * k)), 0.1, VMAX, WMAX)
    middle = math.atan2(0.4, 0.3) / 2.0  # theta = 2 s reaches the front-left wheel's direction
    if where == "split at the pass":
        path, heading = Path([Line((0, 0), (middle, 0)), Line((middle, 0), (LENGTH, 0))]), LinearHeading(0, math.pi, LENGTH)
    else:
        path, heading = line(0.0, LENGTH - middle), LinearHeading(2 * middle, math.pi, LENGTH - middle)
    from steerpath.cusps import near_passes

    assert any(w == (0,) and lo <= middle + (0 if where == "split at the pass" else -middle) <= hi
               for lo, hi, w in near_passes(robot, path, heading))
    res = simulate(robot, path, heading, dt=DT, t_max=60.0)
    assert res.reached_end
    t_star = lower_bound(robot, path, heading, 1e-4).time
    assert t_star - 2 * DT <= res.traversal_time <= 1.01 * t_star
