"""Heading profiles theta_d(s): rates against central finite differences in s [m]."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath import (Arc, Bezier, ConstantHeading, InvalidParameter, KeyframesHeading, Line, LinearHeading, Path,
                       SmoothstepHeading, TangentHeading)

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


# -- keyframes -------------------------------------------------------------------------------
KEYFRAMES = [(0.0, 0.0), (1.0, 1.5), (1.6, 1.5), (3.0, -2.0)]


@pytest.mark.parametrize("blend", ["cosine", "smoothstep"])
def test_keyframes_by_finite_differences_and_closed_forms(blend):
    """theta_d through every keyframe; rate and acceleration against 4th-order central
    differences away from the keyframes; the cosine blend against (1 - cos(pi u)) / 2 written
    out here (PathPlanner's cosineInterpolate), the smoothstep one against 3u^2 - 2u^3."""
    prof = KeyframesHeading(KEYFRAMES, blend)
    for s, theta in KEYFRAMES:
        assert prof.evaluate(s).theta == pytest.approx(theta, abs=1e-15)
    b = {"cosine": lambda u: (1.0 - math.cos(math.pi * u)) / 2.0,
         "smoothstep": lambda u: 3 * u * u - 2 * u ** 3}[blend]
    s = np.concatenate([np.linspace(0.05, 0.95, 10), np.linspace(1.65, 2.95, 10)])
    h = 1e-4
    for x in s:
        k = max(i for i, (sk, _) in enumerate(KEYFRAMES) if sk <= x)
        (s0, a0), (s1, a1) = KEYFRAMES[k], KEYFRAMES[k + 1]
        assert prof.evaluate(x).theta == pytest.approx(a0 + (a1 - a0) * b((x - s0) / (s1 - s0)), abs=1e-14)
        th = [prof.evaluate(x + j * h).theta for j in (-2, -1, 0, 1, 2)]
        rate = (th[0] - 8 * th[1] + 8 * th[3] - th[4]) / (12 * h)
        acc = (-th[0] + 16 * th[1] - 30 * th[2] + 16 * th[3] - th[4]) / (12 * h * h)
        assert prof.evaluate(x).rate == pytest.approx(rate, abs=1e-7)
        assert prof.evaluate(x).acceleration == pytest.approx(acc, abs=2e-4)


def test_keyframes_rate_is_continuous_and_kinks_are_where_the_acceleration_jumps():
    """The rate is 0 at every keyframe (no breakpoint); theta_d'' jumps at the keyframes that
    start or end a turn (here all but none: 0 -> turn, turn -> hold, hold -> turn, turn -> 0)."""
    prof = KeyframesHeading(KEYFRAMES)
    assert prof.breakpoints == ()
    eps = 1e-9
    for s, _ in KEYFRAMES:
        assert abs(prof.evaluate(s - eps).rate) < 1e-6 and abs(prof.evaluate(s + eps).rate) < 1e-6
    jumps = [s for s, _ in KEYFRAMES if abs(prof.evaluate(s + eps).acceleration - prof.evaluate(s - eps).acceleration) > 1e-3]
    assert prof.kinks == pytest.approx(jumps) and len(jumps) == 4
    # two turns of equal size and length in opposite directions meet without a kink
    smooth = KeyframesHeading([(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)])
    assert smooth.kinks == (0.0, 2.0)


def test_keyframes_constant_outside_and_shortest_turns():
    prof = KeyframesHeading([(0.5, 1.0), (2.0, 3.0)])
    assert tuple(prof.evaluate(0.1)) == (1.0, 0.0, 0.0) and tuple(prof.evaluate(9.0)) == (3.0, 0.0, 0.0)
    # 180 deg -> -90 deg: as written a 270 deg turn clockwise, the short way 90 deg counter-clockwise
    long = KeyframesHeading([(0.0, math.pi), (1.0, -math.pi / 2)])
    short = KeyframesHeading([(0.0, math.pi), (1.0, -math.pi / 2)], shortest=True)
    assert long.evaluate(1.0).theta - long.evaluate(0.0).theta == pytest.approx(-1.5 * math.pi)
    assert short.evaluate(1.0).theta - short.evaluate(0.0).theta == pytest.approx(0.5 * math.pi)
    # each step is at most pi, and the unwrapped angles are congruent to the given ones
    angles = [0.0, 3.0, -3.0, 6.0, -1.0, 10.0]
    prof = KeyframesHeading(list(enumerate(angles)), shortest=True)
    got = [theta for _, theta in prof.keyframes]
    assert all(abs(b - a) <= math.pi for a, b in zip(got, got[1:]))
    assert all(abs(math.remainder(g - a, TWO_PI)) < 1e-12 for g, a in zip(got, angles))
    # unwrapping twice changes nothing, to the bit
    again = KeyframesHeading(prof.keyframes, shortest=True)
    assert again.keyframes == prof.keyframes


def test_blend_headings_turn_the_short_way_when_asked():
    h = SmoothstepHeading(math.pi, -math.pi / 2, 2.0, shortest=True)
    assert h.end == pytest.approx(1.5 * math.pi)
    assert LinearHeading(0.0, 5.0, 1.0, shortest=True).end == pytest.approx(5.0 - TWO_PI)
    assert LinearHeading(0.0, 3.0, 1.0, shortest=True).end == 3.0


@pytest.mark.parametrize("make,key,expected", [
    (lambda: KeyframesHeading([]), "keyframes", "at least one keyframe"),
    (lambda: KeyframesHeading([(1.0, 0.0), (1.0, 1.0)]), "keyframes[1]", "an arc length s > 1.0"),
    (lambda: KeyframesHeading([(-1.0, 0.0)]), "keyframes[0]", "an arc length s >= 0"),
    (lambda: KeyframesHeading([(0.0, math.nan)]), "keyframes[0]", "[s, theta] (two finite numbers)"),
    (lambda: KeyframesHeading([(0.0, 0.0)], blend="linear"), "blend", 'one of "cosine", "smoothstep"'),
    (lambda: KeyframesHeading([(0.0, 0.0)], shortest=1), "shortest", "a boolean"),
])
def test_keyframes_refuse_bad_input(make, key, expected):
    with pytest.raises(InvalidParameter) as info:
        make()
    assert info.value.key == key and expected in str(info.value)


def test_a_keyframe_kink_is_a_jump_of_the_steering_rates():
    """At a keyframe between a hold and a blend theta_d'' jumps, so the wheels' steering rates
    per unit v do: the one-sided finite differences of a wheel's angle phi_i(s) (from its
    contact point's direction, the heading's angle alone) differ there, and rates_continuous
    and rate_jump say so, whichever side the heading answers at the keyframe itself."""
    from steerpath import ConstantHeading, Line, Path, Robot
    from steerpath.constraints import ConstraintSet, SteerAccel
    from steerpath.lower_bound import rate_jump, rates_continuous

    robot = Robot([[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]], 0.105, 0.05, 0.4)
    path = Path([Line((0.0, 0.0), (3.0, 0.0))])
    heading = KeyframesHeading([(0.0, 0.0), (1.0, 1.5), (1.5, 1.5), (3.0, -1.0)])
    def phi(i, s, h=1e-8):  # wheel i's steering angle from its contact point's chord
        lx, ly = robot.wheels[i]

        def point(u):
            th = heading.evaluate(u).theta
            return np.array([u + math.cos(th) * lx - math.sin(th) * ly, math.sin(th) * lx + math.cos(th) * ly])
        d = point(s + h) - point(s - h)
        return math.atan2(d[1], d[0]) - heading.evaluate(s).theta

    h = 1e-5
    jumps = [abs((phi(i, 1.5 + h) - phi(i, 1.5)) / h - (phi(i, 1.5) - phi(i, 1.5 - h)) / h) for i in range(4)]
    assert min(jumps) > 0.1
    cs = ConstraintSet([SteerAccel(0.5)], robot.n_wheels)
    assert not rates_continuous(robot, path, heading, 0, 0, 1.5)
    assert rate_jump(robot, path, heading, cs, 0, 0, 1.5) == pytest.approx(max(jumps) / 0.5, rel=0.01)
    assert rates_continuous(robot, path, heading, 0, 0, 2.2) and rate_jump(robot, path, heading, cs, 0, 0, 2.2) == 0.0
    steady = ConstantHeading(0.0)
    assert rates_continuous(robot, path, steady, 0, 0, 1.5)
