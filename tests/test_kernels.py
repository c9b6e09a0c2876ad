"""The generated per-wheel passes (steerpath.kernels) against a direct computation from
wheel_rates and nearest_wheel_direction, for 1 to 8 wheels, with and without reversal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath.follower import ControlTerms, TrackingErrors, wheel_rates
from steerpath.kernels import SLOW_WHEEL, setpoint_pass, wheel_pass
from steerpath.kinematics import nearest_wheel_direction


def random_state(rng, n: int, singular: bool):
    terms = ControlTerms(progress=1.0, yaw=rng.normal(0, 2), velocity_turn=rng.normal(0, 2),
                         yaw_change=rng.normal(0, 3), velocity_direction=rng.uniform(-4, 4),
                         approach_angle=0.0, errors=TrackingErrors(0.0, 0.0, 0.0, 0.0))
    theta = rng.uniform(-4, 4)
    wheels = [tuple(rng.uniform(-0.6, 0.6, 2)) for _ in range(n)]
    if singular:  # wheel 0 exactly on the ICR: v_hat + kb J l = 0
        alpha = terms.velocity_direction - theta
        wheels[0] = (-math.sin(alpha) / terms.yaw, math.cos(alpha) / terms.yaw)
    return terms, theta, wheels


def reference(wheels, terms, theta, prev, last_drive, last_steer, half, before_drive, before_steer,
              half2, limit, slow, reversal, step, near, dt):
    rates = wheel_rates(wheels, terms, theta)
    out = {"drive": list(rates.drive), "steer": list(rates.steer), "angles": [], "signs": [],
           "mean_drive": [], "mean_steer": [], "jumped": False, "v_catch": math.inf}
    for (wx, wy), q, r, p, lq, lr, bq, br in zip(rates.directions, rates.drive, rates.steer, prev,
                                                last_drive, last_steer, before_drive, before_steer):
        if q * q > 1e-24:
            a, sign = nearest_wheel_direction(math.atan2(wy, wx), p, reversal)
        else:
            a, sign = p, 1.0
        lag = a - p
        if abs(lag) > limit and (q >= slow or abs(lag) > 0.5 * math.pi):
            out["jumped"] = True
        md = q + half * (q - lq) + half2 * (q - bq)
        mr = r + half * (r - lr) + half2 * (r - br)
        if not reversal:
            md = max(md, 0.0)  # with reversal a mean < 0 reverses the wheel within the period
        if lag * mr > 0.0 and abs(lag) <= near:
            out["v_catch"] = min(out["v_catch"], max((step - abs(lag)) / (abs(mr) * dt), 0.0))
        out["angles"].append(a)
        out["signs"].append(sign)
        out["mean_drive"].append(md)
        out["mean_steer"].append(mr)
    return out


@pytest.mark.parametrize("n", range(1, 9))
@pytest.mark.parametrize("reversal", [False, True])
def test_wheel_pass_matches_wheel_rates_and_nearest_direction(n, reversal):
    rng = np.random.default_rng(100 * n + reversal)
    kernel = wheel_pass(n)
    seen_jump = seen_catch = seen_flip = seen_negative = 0
    for case in range(60):
        terms, theta, wheels = random_state(rng, n, singular=case % 7 == 0)
        prev = list(rng.uniform(-7, 7, n))
        if case % 2:  # set-points near the wheel directions: the catch-up window
            prev = [math.atan2(wy, wx) + 2 * math.pi * rng.integers(-1, 2) + rng.normal(0, 0.03)
                    for wx, wy in wheel_rates(wheels, terms, theta).directions]
        last_drive, last_steer = list(rng.uniform(0, 3, n)), list(rng.normal(0, 3, n))
        before_drive, before_steer = list(rng.uniform(0, 3, n)), list(rng.normal(0, 3, n))
        half, dt = rng.uniform(0, 1.5), rng.uniform(0.005, 0.05)
        half2 = 0.0 if case % 3 == 0 else rng.uniform(-0.6, 0.0)  # linear / quadratic
        step = rng.uniform(0.001, 0.05)
        near, limit = 1.5 * step, rng.choice([0.3, 1.0, math.inf])
        slow = SLOW_WHEEL if case % 4 else 0.0  # tracking / at a junction
        limits = (rng.choice([math.inf, rng.uniform(0.01, 0.5)]), rng.uniform(0.05, 1.0), rng.uniform(0.1, 2.0))
        alpha = terms.velocity_direction - theta
        dk = terms.velocity_turn - terms.yaw
        got = kernel(tuple(wheels), math.cos(alpha), math.sin(alpha), terms.yaw, dk * math.cos(alpha),
                     dk * math.sin(alpha), terms.yaw_change, prev, last_drive, last_steer, half,
                     before_drive, before_steer, half2, limit, slow, reversal, step, near, dt, limits)
        ref = reference(wheels, terms, theta, prev, last_drive, last_steer, half, before_drive,
                        before_steer, half2, limit, slow, reversal, step, near, dt)
        for k, name in enumerate(("drive", "steer", "angles", "signs", "mean_drive", "mean_steer")):
            np.testing.assert_allclose(got[k], ref[name], rtol=1e-12, atol=1e-12, err_msg=name)
        # the uniform bounds' speeds, at the start state's rates and at the means
        for k, (drive, steer) in enumerate(((ref["drive"], ref["steer"]), (ref["mean_drive"], ref["mean_steer"]))):
            want = min([limits[0]] + [limits[1] / abs(d) for d in drive if d]
                       + [limits[2] / abs(r) for r in steer if r])
            assert got[6 + k] == pytest.approx(want, rel=1e-12)
        assert got[8] == pytest.approx(ref["v_catch"], rel=1e-12)
        assert got[9] is ref["jumped"]
        seen_jump += ref["jumped"]
        seen_catch += ref["v_catch"] < math.inf
        seen_flip += -1.0 in ref["signs"]
        seen_negative += min(ref["mean_drive"]) < 0.0
    # the random cases exercise every branch: jumps, catch-up and (with reversal) half turns
    # and means reversing within the period
    assert seen_jump > 0 and seen_catch > 0
    assert (seen_flip > 0) == reversal and (seen_negative > 0) == reversal


@pytest.mark.parametrize("n", [1, 2, 4, 7])
def test_setpoint_pass_moves_each_set_point_at_most_the_cap(n):
    rng = np.random.default_rng(n)
    kernel = setpoint_pass(n)
    clamped = 0
    for _ in range(100):
        signs = list(rng.choice([-1.0, 1.0], n))
        mean_drive, mean_steer = list(rng.uniform(0, 2, n)), list(rng.normal(0, 2, n))
        angles, prev = list(rng.normal(0, 0.05, n)), list(rng.normal(0, 0.05, n))
        v, cap, dt = rng.uniform(0, 0.5), rng.uniform(0.2, 1.0), rng.uniform(0.005, 0.05)
        start, speeds, rates, ends = kernel(signs, mean_drive, angles, prev, mean_steer, v, cap, dt)
        assert start == tuple(prev)
        want = [min(max((a - p) / dt + v * r, -cap), cap) for a, p, r in zip(angles, prev, mean_steer)]
        np.testing.assert_allclose(speeds, [s * v * d for s, d in zip(signs, mean_drive)], rtol=1e-15)
        np.testing.assert_allclose(rates, want, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ends, [p + w * dt for p, w in zip(prev, want)], rtol=1e-12, atol=1e-14)
        assert isinstance(speeds, tuple) and isinstance(rates, tuple) and isinstance(ends, list)
        clamped += sum(abs(w) == cap for w in rates)
    assert clamped > 0  # the cap was exercised


def test_passes_are_generated_once_per_wheel_count():
    assert wheel_pass(4) is wheel_pass(4) and wheel_pass(4) is not wheel_pass(5)
    assert setpoint_pass(3) is setpoint_pass(3)


@pytest.mark.parametrize("ahead", [False, True])
def test_mean_weights_are_the_mean_of_the_quadratic_through_three_states(ahead):
    """_mean_weights against numpy: the mean over [0, h] of the polynomial fitted through the
    three points (and of the line through two), nodes behind or one of them ahead."""
    from steerpath.follower import _mean_weights

    rng = np.random.default_rng(7 + ahead)
    for _ in range(200):
        d1, d2, h = rng.uniform(1e-4, 2e-2, 3)
        xa, xb = (h, -d1) if ahead else (-d1, -d1 - d2)
        f, fa, fb = rng.normal(0, 3, 3)
        wa, wb = _mean_weights(h, xa, xb)
        poly = np.polyint(np.polyfit([0.0, xa, xb], [f, fa, fb], 2))
        want = (np.polyval(poly, h) - np.polyval(poly, 0.0)) / h
        assert f + wa * (f - fa) + wb * (f - fb) == pytest.approx(want, rel=1e-8, abs=1e-8)
        wa, wb = _mean_weights(h, xa, None)
        assert wb == 0.0
        line = np.polyint(np.polyfit([0.0, xa], [f, fa], 1))
        want = (np.polyval(line, h) - np.polyval(line, 0.0)) / h
        assert f + wa * (f - fa) == pytest.approx(want, rel=1e-8, abs=1e-8)
