"""The per-wheel math (steerpath.wheels) against independent computations: numpy vectors for
w_i, D_i, N_i; a brute-force search over the equivalent angles for the nearest wheel
direction; numpy polynomial fits for a period's quadratic means; and the cap rule of the
set-points, for 1 to 8 wheels, with and without reversal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath.commands import TrackingErrors
from steerpath.feedback import ControlTerms
from steerpath.speed import mean_weights
from steerpath.wheels import SINGULAR_D, setpoints, wheel_pass, wheel_rates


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


def numpy_rates(wheels, terms, theta):
    """w_i = v_hat + kb J l_i, D_i = |w_i|^2, N_i = w_i . ((kv - kb) v_hat + kb' l_i)."""
    l = np.array(wheels)
    alpha = terms.velocity_direction - theta
    vhat = np.array([math.cos(alpha), math.sin(alpha)])
    jl = np.stack([-l[:, 1], l[:, 0]], axis=1)
    w = vhat + terms.yaw * jl
    g = (terms.velocity_turn - terms.yaw) * vhat + terms.yaw_change * l
    d = np.sum(w * w, axis=1)
    n = np.sum(w * g, axis=1)
    return w, np.sqrt(d), np.where(d > SINGULAR_D, n / np.where(d > 0, d, 1.0), 0.0)


def nearest_by_search(direction: float, previous: float, reversal: bool) -> tuple[float, float]:
    """The candidate direction + k pi (reversal: any k, sign (-1)^k; else even k) nearest
    ``previous``, found by trying k in -8..8 after a coarse shift."""
    base = direction + 2 * math.pi * round((previous - direction) / (2 * math.pi))
    best = None
    for k in range(-8, 9):
        if not reversal and k % 2:
            continue
        a = base + k * math.pi
        if best is None or abs(a - previous) < abs(best[0] - previous) - 1e-12:
            best = (a, -1.0 if k % 2 else 1.0)
    return best


@pytest.mark.parametrize("n", range(1, 9))
@pytest.mark.parametrize("reversal", [False, True])
def test_wheel_pass_against_numpy_and_a_brute_force_nearest_angle(n, reversal):
    rng = np.random.default_rng(100 * n + reversal)
    flips = jumps = 0
    for case in range(150):
        terms, theta, wheels = random_state(rng, n, singular=case % 7 == 0)
        prev = list(rng.uniform(-8, 8, n))
        limit = float(rng.uniform(0.05, 2.0))
        slow = 0.3 if case % 3 else 0.0
        alpha = terms.velocity_direction - theta
        dk = terms.velocity_turn - terms.yaw
        got = wheel_pass(wheels, math.cos(alpha), math.sin(alpha), terms.yaw, dk * math.cos(alpha),
                         dk * math.sin(alpha), terms.yaw_change, prev, reversal, limit, slow)
        w, drive, steer = numpy_rates(wheels, terms, theta)
        np.testing.assert_allclose(got.drive, drive, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got.steer, steer, rtol=1e-9, atol=1e-9)
        assert got.directions == []  # (kept only without set-points)
        rates = wheel_pass(wheels, math.cos(alpha), math.sin(alpha), terms.yaw, dk * math.cos(alpha),
                           dk * math.sin(alpha), terms.yaw_change)
        np.testing.assert_allclose(rates.directions, w, rtol=1e-12, atol=1e-15)
        jumped = False
        for i in range(n):
            if drive[i] ** 2 <= SINGULAR_D:
                assert got.angles[i] == prev[i] and got.signs[i] == 1.0
                continue
            a, sign = nearest_by_search(math.atan2(w[i, 1], w[i, 0]), prev[i], reversal)
            assert got.angles[i] == pytest.approx(a, abs=1e-9)
            assert got.signs[i] == sign
            flips += sign < 0
            lag = abs(a - prev[i])
            jumped |= lag > limit and (drive[i] >= slow or lag > 0.5 * math.pi)
        assert got.jumped == jumped
        jumps += jumped
    assert jumps > 0 and (flips > 0) == reversal


def test_wheel_rates_is_the_wheel_pass_without_set_points():
    rng = np.random.default_rng(3)
    for _ in range(50):
        terms, theta, wheels = random_state(rng, 4, singular=False)
        rates = wheel_rates(wheels, terms, theta)
        w, drive, steer = numpy_rates(wheels, terms, theta)
        np.testing.assert_allclose(rates.drive, drive, rtol=1e-12)
        np.testing.assert_allclose(rates.steer, steer, rtol=1e-9, atol=1e-12)


def random_geometry(rng, n: int):
    terms, theta, wheels = random_state(rng, n, singular=False)
    alpha = terms.velocity_direction - theta
    dk = terms.velocity_turn - terms.yaw
    ca, sa = math.cos(alpha), math.sin(alpha)
    return (wheels, ca, sa, terms.yaw, dk * ca, dk * sa, terms.yaw_change)


@pytest.mark.parametrize("quadratic", [False, True])
def test_period_means_are_the_mean_of_the_polynomial_through_the_states(quadratic):
    """f + wa (f - fa) + wb (f - fb) with mean_weights equals the mean over [0, h] of the
    numpy polynomial through the states (a line through two, a quadratic through three)."""
    rng = np.random.default_rng(11 + quadratic)
    for _ in range(200):
        n = int(rng.integers(1, 6))
        geometry = random_geometry(rng, n)
        now = wheel_pass(*geometry)
        last, before = (rng.uniform(0.1, 2.0, n) for _ in range(2))
        steer_last, steer_before = (rng.normal(0, 3, n) for _ in range(2))
        d1, d2, h = rng.uniform(1e-4, 0.05, 3)
        xs = [-d1 - d2, -d1, 0.0] if quadratic else [-d1, 0.0]
        wa, wb = mean_weights(h, -d1, -d1 - d2 if quadratic else None)
        third = (before, steer_before) if quadratic else (last, steer_last)
        got = wheel_pass(*geometry, ahead=(list(last), list(steer_last), list(third[0]), list(third[1]), wa, wb))
        for values, out in ((np.array([before, last, now.drive]), got.mean_drive),
                            (np.array([steer_before, steer_last, now.steer]), got.mean_steer)):
            rows = values if quadratic else values[1:]
            for i in range(n):
                p = np.polyint(np.polyfit(xs, rows[:, i], len(xs) - 1))
                want = (np.polyval(p, h) - np.polyval(p, 0.0)) / h
                assert out[i] == pytest.approx(want, rel=1e-9, abs=1e-9)
        assert got.peak_mean_drive == pytest.approx(max(map(abs, got.mean_drive)))
        assert got.peak_mean_steer == pytest.approx(max(map(abs, got.mean_steer)))
        assert got.drive == now.drive and got.peak_drive == max(now.drive)


def test_catch_up_speed_brings_each_lagging_set_point_within_a_step():
    """The catch-up speed is the largest v at which every set-point lagging (in the direction
    of its rate) by at most ``near`` steps ends within one step of its desired angle; larger
    lags do not slow down; no steps: inf."""
    rng = np.random.default_rng(5)
    dt = 0.01
    for _ in range(300):
        n = 4
        geometry = random_geometry(rng, n)
        rates = wheel_pass(*geometry)
        desired = [math.atan2(wy, wx) for wx, wy in rates.directions]
        steps = list(rng.uniform(0.002, 0.01, n))
        prev = [a - float(rng.uniform(-2.0, 2.0)) * st for a, st in zip(desired, steps)]
        got = wheel_pass(*geometry, prev, True, math.inf, 0.0, None, steps, 1.5, dt)
        lags = [a - p for a, p in zip(got.angles, prev)]
        candidates = [(st - abs(lag)) / (abs(r) * dt) for lag, r, st in zip(lags, rates.steer, steps)
                      if lag * r > 0 and abs(lag) <= 1.5 * st]
        want = max(min(candidates, default=math.inf), 0.0)
        assert got.catch_up == pytest.approx(want, rel=1e-12)
        for lag, r, st in zip(lags, rates.steer, steps):  # at that speed each such set-point catches up
            if lag * r > 0 and abs(lag) <= 1.5 * st and want > 0:
                assert abs(lag) - want * abs(r) * dt <= st * (1 + 1e-9)
        assert wheel_pass(*geometry, prev).catch_up == math.inf


def test_mean_drive_below_zero_is_kept_only_with_reversal():
    """A mean drive speed extrapolated below 0 (the wheel passes the ICR within the period)
    stays signed with reversal and is clipped at 0 without."""
    geometry = ([(0.0, 0.0)], 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # a wheel at Q: drive 1 per unit v
    for reversal in (False, True):
        got = wheel_pass(*geometry, None, reversal, ahead=([1.5], [0.0], [1.5], [0.0], 3.0, 0.0))
        assert got.mean_drive[0] == (pytest.approx(-0.5) if reversal else 0.0)
        assert got.peak_mean_drive == (pytest.approx(0.5) if reversal else 0.0)


@pytest.mark.parametrize("n", range(1, 9))
def test_setpoints_move_each_set_point_at_most_its_cap(n):
    rng = np.random.default_rng(n)
    for _ in range(100):
        signs = list(rng.choice([-1.0, 1.0], n))
        mean_drive, mean_steer = list(rng.uniform(0, 2, n)), list(rng.normal(0, 5, n))
        prev = list(rng.uniform(-5, 5, n))
        angles = [p + rng.normal(0, 0.05) for p in prev]
        v, dt = float(rng.uniform(0, 0.5)), float(rng.uniform(0.002, 0.05))
        caps = list(rng.uniform(0.2, 2.0, n))
        start, speeds, rates = setpoints(signs, mean_drive, angles, prev, mean_steer, v, caps, dt)
        want = np.clip((np.array(angles) - prev) / dt + v * np.array(mean_steer), -np.array(caps), caps)
        assert start == tuple(prev)
        np.testing.assert_allclose(speeds, [s * v * d for s, d in zip(signs, mean_drive)], rtol=1e-15)
        np.testing.assert_allclose(rates, want, rtol=1e-12, atol=1e-12)
        assert all(abs(r) <= c for r, c in zip(rates, caps))
    first = setpoints([1.0], [1.0], [0.3], None, [2.0], 0.5, [0.1], 0.01)
    assert first == ((0.3,), (0.5,), (1.0,))  # no set-points yet: start as desired, no cap


def test_a_held_wheel_keeps_its_set_point_and_sets_no_steering_bound():
    """held_wheels over a pass whose held wheels were given their own directions (facing):
    the held wheels keep their set-points, steer at 0 (now and the period's mean) and never
    jump however far their direction is from the set-point; every other wheel's values are
    those of the plain pass, and the peaks are the others' largest, by brute force."""
    from steerpath.wheels import facing, held_wheels

    rng = np.random.default_rng(5)
    for _ in range(200):
        n = int(rng.integers(2, 6))
        geometry = random_geometry(rng, n)
        prev = list(rng.uniform(-3, 3, n))
        held = [bool(h) for h in rng.integers(0, 2, n)]
        held[int(rng.integers(n))] = True
        wheels, ca, sa, kb = geometry[:4]
        ahead = (list(rng.uniform(0.1, 2, n)), list(rng.normal(0, 3, n)), list(rng.uniform(0.1, 2, n)),
                 list(rng.normal(0, 3, n)), -0.5, 0.1)
        plain = wheel_pass(*geometry, prev, False, 0.1, 0.0, ahead)
        got = held_wheels(wheel_pass(*geometry, facing(wheels, ca, sa, kb, prev, held), False, 0.1, 0.0, ahead),
                          held, prev)
        for i in range(n):
            if held[i]:
                assert got.angles[i] == prev[i] and got.steer[i] == 0.0 and got.mean_steer[i] == 0.0
            else:
                assert got.angles[i] == plain.angles[i] and got.steer[i] == plain.steer[i]
                assert got.mean_steer[i] == plain.mean_steer[i]
            assert got.drive[i] == plain.drive[i] and got.mean_drive[i] == plain.mean_drive[i]
        others = [i for i in range(n) if not held[i]]
        assert got.peak_steer == max((abs(plain.steer[i]) for i in others), default=0.0)
        assert got.peak_mean_steer == max((abs(plain.mean_steer[i]) for i in others), default=0.0)
        # a jump only where an unheld wheel is more than the limit from its set-point
        lags = [abs((plain.angles[i] - prev[i] + math.pi) % (2 * math.pi) - math.pi) for i in others]
        assert got.jumped == any(lag > 0.1 for lag in lags)
