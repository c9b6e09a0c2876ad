"""Heading profiles theta_d(s): rates against central finite differences in s [m]."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath import Arc, Bezier, ConstantHeading, Line, LinearHeading, Path, SmoothstepHeading, TangentHeading

TWO_PI = 2.0 * math.pi
PATH = Path([Bezier([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 2.0]])])


def profiles():
    return {
        "constant": ConstantHeading(0.7),
        "linear": LinearHeading(0.3, -2.0, 2.5),
        "smoothstep": SmoothstepHeading(0.0, TWO_PI, PATH.length),
        "smoothstep_down": SmoothstepHeading(1.0, -0.5, 1.7),
        "tangent": TangentHeading(PATH, 0.4),
    }


def evaluate(profile, s):
    return np.array([profile.evaluate(float(v)) for v in np.atleast_1d(s)])


@pytest.mark.parametrize("name", sorted(profiles()))
def test_rate_and_acceleration_by_finite_differences(name):
    prof = profiles()[name]
    length = getattr(prof, "length", PATH.length)
    s = np.linspace(0.03 * length, 0.97 * length, 37)
    h = 1e-4
    th = lambda x: evaluate(prof, x)  # noqa: E731
    mid, plus, minus = th(s), th(s + h), th(s - h)
    plus2, minus2 = th(s + 2 * h), th(s - 2 * h)
    # 4th-order central differences
    rate_fd = (minus2[:, 0] - 8 * minus[:, 0] + 8 * plus[:, 0] - plus2[:, 0]) / (12 * h)
    acc_fd = (minus2[:, 1] - 8 * minus[:, 1] + 8 * plus[:, 1] - plus2[:, 1]) / (12 * h)
    second_fd = (plus[:, 0] - 2 * mid[:, 0] + minus[:, 0]) / h**2
    scale = max(1.0, np.max(np.abs(mid[:, 1])), np.max(np.abs(mid[:, 2])))
    assert np.max(np.abs(rate_fd - mid[:, 1])) < 1e-7 * scale
    assert np.max(np.abs(acc_fd - mid[:, 2])) < 1e-5 * scale
    assert np.max(np.abs(second_fd - mid[:, 2])) < 1e-4 * scale


def test_closed_forms():
    """Linear and smoothstep against their formulas at a few points."""
    lin = LinearHeading(0.3, -2.0, 2.5)
    smo = SmoothstepHeading(1.0, -0.5, 1.7)
    for s in (0.0, 0.4, 1.25, 1.7, 2.5):
        assert lin.evaluate(s) == pytest.approx((0.3 - 2.3 * s / 2.5, -2.3 / 2.5, 0.0), abs=1e-15)
    for s in (0.0, 0.3, 0.85, 1.6, 1.7):
        u = s / 1.7
        assert smo.evaluate(s) == pytest.approx(
            (1.0 - 1.5 * (3 * u**2 - 2 * u**3), -1.5 * (6 * u - 6 * u**2) / 1.7, -1.5 * (6 - 12 * u) / 1.7**2),
            abs=1e-14)
    assert ConstantHeading(-1.2).evaluate(0.9) == (-1.2, 0.0, 0.0)


def test_smoothstep_endpoints():
    """from at s = 0 and to at s = length, both with zero rate; midpoint halfway."""
    for a, b, L in ((0.0, TWO_PI, PATH.length), (1.0, -0.5, 1.7), (-3.0, 3.0, 0.2)):
        prof = SmoothstepHeading(a, b, L)
        start, end, mid = prof.evaluate(0.0), prof.evaluate(L), prof.evaluate(0.5 * L)
        assert start.theta == a and start.rate == 0.0
        assert end.theta == pytest.approx(b, abs=1e-15) and end.rate == pytest.approx(0.0, abs=1e-15)
        assert mid.theta == pytest.approx(0.5 * (a + b), abs=1e-15)
        assert mid.rate == pytest.approx(1.5 * (b - a) / L, rel=1e-14)  # the peak rate
        assert mid.acceleration == pytest.approx(0.0, abs=1e-12)
        # the acceleration is +-6 (b - a) / L^2 at the ends
        assert start.acceleration == pytest.approx(6 * (b - a) / L**2, rel=1e-14)
        assert end.acceleration == pytest.approx(-6 * (b - a) / L**2, rel=1e-14)


def test_profiles_clamp_outside_the_path():
    prof = SmoothstepHeading(0.2, 1.2, 2.0)
    assert prof.evaluate(-1.0).theta == pytest.approx(0.2)
    assert prof.evaluate(3.0).theta == pytest.approx(1.2)
    lin = LinearHeading(0.2, 1.2, 2.0)
    assert lin.evaluate(-1.0).theta == pytest.approx(0.2)
    assert lin.evaluate(3.0).theta == pytest.approx(1.2)


def test_tangent_heading_follows_the_path():
    """theta_d = psi_t + offset, theta_d' = Cc, theta_d'' = Cc' (also with a given frame)."""
    arc_path = Path([Line((0.0, 0.0), (1.0, 0.0)), Arc((1.0, 0.0), 0.0, 0.5, 7.0)])
    for path in (PATH, arc_path):
        prof = TangentHeading(path, -0.25)
        for s in np.linspace(0.0, path.length, 29):
            f = path.frame(s)
            expect = (f.tangent_angle - 0.25, f.curvature, f.curvature_rate)
            assert prof.evaluate(s) == pytest.approx(expect, abs=1e-15)
            assert prof.evaluate(s, f) == pytest.approx(expect, abs=1e-15)
        # unwrapped: an arc of 7 rad raises theta_d by 7 rad
        end = prof.evaluate(path.length).theta - prof.evaluate(0.0).theta
        assert end == pytest.approx(path.frame(path.length).tangent_angle - path.frame(0.0).tangent_angle)
    assert TangentHeading(arc_path).evaluate(arc_path.length).theta == pytest.approx(7.0, abs=1e-12)


def test_samples_array_form():
    prof = SmoothstepHeading(0.0, 2.0, 3.0)
    s = np.linspace(0.0, 3.0, 12).reshape(3, 4)
    out = prof.samples(s)
    assert out.shape == (3, 4, 3)
    np.testing.assert_array_equal(out.reshape(-1, 3), evaluate(prof, s.ravel()))


@pytest.mark.parametrize("cls", [LinearHeading, SmoothstepHeading])
def test_one_ulp_past_the_end_is_past_it(cls):
    """The follower evaluates a breakpoint's right-hand side one ulp past it: there the blend
    has ended (rate 0, the end value) for every length, and one ulp before it has not."""
    rng = np.random.default_rng(5)
    for length in rng.uniform(0.05, 20.0, 2000):
        h = cls(-2.0, 1.5, float(length))
        after = h.evaluate(math.nextafter(length, math.inf))
        assert after.rate == 0.0 and after.acceleration == 0.0 and after.theta == 1.5
        if cls is LinearHeading:
            assert h.evaluate(math.nextafter(length, 0.0)).rate == pytest.approx(3.5 / length)
