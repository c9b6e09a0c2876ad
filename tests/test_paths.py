"""Path geometry (docs/controller.md: notation, junctions) against independent computations.

Bezier curves are re-evaluated here from their control points (de Casteljau),
their arc length is integrated with scipy's adaptive quadrature and inverted with
brentq; lines and arcs are checked against trigonometry; tangent angle, curvature
and curvature rate against central finite differences in s. Units: m, rad.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from steerpath import Arc, Bezier, InvalidParameter, Line, Path

REFERENCE_POINTS = [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 2.0]]

BEZIERS = {
    "quadratic": [[0.0, 0.0], [1.0, 1.5], [2.5, 0.0]],
    "reference_cubic": REFERENCE_POINTS,
    "s_cubic": [[0.0, 0.0], [2.0, 0.0], [-1.0, 1.5], [1.0, 1.5]],
    "quartic": [[0.0, 0.0], [0.5, 1.0], [1.5, -1.0], [2.0, 0.5], [3.0, 0.0]],
    "quintic_turning": [[0.0, 0.0], [2.0, 0.0], [2.5, 2.0], [0.0, 2.5], [-0.5, 0.5], [1.0, 0.3]],
}


# -- an independent Bezier: de Casteljau and numerical arc length --------------------------
def de_casteljau(points: np.ndarray, t: float) -> np.ndarray:
    """B(t) [m] for control points of shape (n + 1, 2)."""
    p = np.array(points, dtype=float)
    while len(p) > 1:
        p = (1.0 - t) * p[:-1] + t * p[1:]
    return p[0]


def hodograph(points: np.ndarray) -> np.ndarray:
    """Control points of dB/dt."""
    p = np.asarray(points, dtype=float)
    return (len(p) - 1) * np.diff(p, axis=0)


class ReferenceBezier:
    """Arc-length parametrisation by quad + brentq, no shared code with steerpath."""

    def __init__(self, points, intervals: int = 64):
        self.p = np.asarray(points, dtype=float)
        self.d1 = hodograph(self.p)
        self.d2 = hodograph(self.d1) if len(self.d1) > 1 else np.zeros((1, 2))
        self.tg = np.linspace(0.0, 1.0, intervals + 1)
        pieces = [self._arc(a, b) for a, b in zip(self.tg[:-1], self.tg[1:])]
        self.cum = np.concatenate([[0.0], np.cumsum(pieces)])
        self.length = float(self.cum[-1])

    def speed(self, t: float) -> float:
        return float(np.hypot(*de_casteljau(self.d1, t)))

    def _arc(self, a: float, b: float) -> float:
        return quad(self.speed, a, b, epsabs=1e-14, epsrel=1e-13, limit=200)[0]

    def t_of_s(self, s: float) -> float:
        i = int(np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self.tg) - 2))
        a, b = self.tg[i], self.tg[i + 1]
        f = lambda t: self.cum[i] + self._arc(a, t) - s  # noqa: E731
        if f(b) <= 0.0:
            return float(b)
        return brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps)

    def point(self, t: float) -> np.ndarray:
        return de_casteljau(self.p, t)

    def tangent(self, t: float) -> float:
        d = de_casteljau(self.d1, t)
        return math.atan2(d[1], d[0])

    def curvature(self, t: float) -> float:
        d1, d2 = de_casteljau(self.d1, t), de_casteljau(self.d2, t)
        return float((d1[0] * d2[1] - d1[1] * d2[0]) / np.hypot(*d1) ** 3)


@pytest.fixture(scope="module", params=sorted(BEZIERS))
def bezier_pair(request):
    pts = BEZIERS[request.param]
    return Path([Bezier(pts)]), ReferenceBezier(pts)


def angle_diff(a, b):
    """a - b wrapped to [-pi, pi)."""
    return (np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi


def test_reference_bezier_length():
    ref = ReferenceBezier(REFERENCE_POINTS)
    path = Path([Bezier(REFERENCE_POINTS)])
    assert ref.length == pytest.approx(2.990563, abs=5e-7)  # docs/controller.md, Reference values
    assert path.length == pytest.approx(ref.length, abs=1e-10)


def test_bezier_length_and_degree(bezier_pair):
    path, ref = bezier_pair
    assert path.length == pytest.approx(ref.length, abs=1e-10)
    assert path.segments[0].degree == len(ref.p) - 1


def test_bezier_arc_length_inversion(bezier_pair):
    """Path.frame(s) lands where the exact s -> t inversion puts B(t): position and tangent
    angle within the table tolerance (1e-9 m, 1e-9 rad), curvature within 1e-6 / m."""
    path, ref = bezier_pair
    rng = np.random.default_rng(1)
    ss = np.concatenate([[0.0, path.length], rng.uniform(0.0, path.length, 45)])
    worst_pos = worst_psi = worst_k = 0.0
    for s in ss:
        t = ref.t_of_s(s)
        f = path.frame(s)
        worst_pos = max(worst_pos, float(np.hypot(f.x - ref.point(t)[0], f.y - ref.point(t)[1])))
        worst_psi = max(worst_psi, abs(float(angle_diff(f.tangent_angle, ref.tangent(t)))))
        worst_k = max(worst_k, abs(f.curvature - ref.curvature(t)))
    assert worst_pos < 1e-9
    assert worst_psi < 1e-9
    assert worst_k < 1e-6


def test_bezier_table_is_continuous_across_its_nodes(bezier_pair):
    """The frame table's quintics meet at every node with equal position, tangent angle,
    curvature and curvature rate (they match the exact values and two derivatives there):
    one ulp left and right of each node agree to 1e-12; the nodes run from 0 to L."""
    path, _ = bezier_pair
    nodes = path.segments[0].table_nodes
    assert nodes[0] == 0.0 and nodes[-1] == path.length and np.all(np.diff(nodes) > 0.0)
    worst = 0.0
    for s in nodes[1:-1]:
        left, right = path.frame(math.nextafter(s, -math.inf)), path.frame(math.nextafter(s, math.inf))
        worst = max(worst, max(abs(a - b) for a, b in zip(left, right)))
    assert worst < 1e-12


def test_bezier_endpoints_and_parameter(bezier_pair):
    path, ref = bezier_pair
    seg = path.segments[0]
    np.testing.assert_allclose(path.frame(0.0)[:2], ref.p[0], atol=1e-12)
    np.testing.assert_allclose(path.frame(path.length)[:2], ref.p[-1], atol=1e-10)
    for t in (0.0, 0.3, 0.71, 1.0):
        np.testing.assert_allclose(seg.point_at_parameter(t), ref.point(t), atol=1e-12)


def test_bezier_derivatives_by_finite_differences(bezier_pair):
    """psi_t and Cc from central differences of positions; Cc' from those of Cc."""
    path, _ = bezier_pair
    L = path.length
    s = np.linspace(0.02 * L, 0.98 * L, 41)
    h1, h2, hk = 1e-5, 1e-3, 1e-4
    fr = path.frames(s)
    # tangent angle: direction of the central chord
    d = path.position(s + h1) - path.position(s - h1)
    psi_fd = np.arctan2(d[:, 1], d[:, 0])
    np.testing.assert_allclose(np.hypot(d[:, 0], d[:, 1]) / (2 * h1), 1.0, atol=1e-6)  # unit speed in s
    assert np.max(np.abs(angle_diff(fr[:, 2], psi_fd))) < 1e-6
    # curvature: P' x P'' from central differences (|P'| = 1 checks the arc-length parametrisation)
    p_m, p_0, p_p = path.position(s - h2), path.position(s), path.position(s + h2)
    d1 = (p_p - p_m) / (2 * h2)
    d2 = (p_p - 2 * p_0 + p_m) / h2**2
    k_fd = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
    scale = max(1.0, np.max(np.abs(fr[:, 3])))
    assert np.max(np.abs(fr[:, 3] - k_fd)) < 2e-4 * scale
    # curvature = d psi_t / ds (unwrapped angle)
    dpsi = (path.tangent_angle(s + hk) - path.tangent_angle(s - hk)) / (2 * hk)
    assert np.max(np.abs(dpsi - fr[:, 3])) < 1e-5 * scale
    # curvature rate: central differences of the curvature
    dk = (path.curvature(s + hk) - path.curvature(s - hk)) / (2 * hk)
    kscale = max(1.0, np.max(np.abs(fr[:, 4])))
    assert np.max(np.abs(dk - fr[:, 4])) < 1e-4 * kscale
    # the test has teeth: the curvature rate is far from zero on these curves
    assert np.max(np.abs(fr[:, 4])) > 0.1


def test_bezier_tangent_unwrapped_along_the_curve():
    """A quintic that turns by more than pi: psi_t is continuous, not wrapped."""
    path = Path([Bezier(BEZIERS["quintic_turning"])])
    s = np.linspace(0.0, path.length, 4001)
    psi = path.tangent_angle(s)
    ds = s[1] - s[0]
    kmax = np.max(np.abs(path.curvature(s)))
    assert np.max(np.abs(np.diff(psi))) < 1.01 * kmax * ds + 1e-9
    turn = psi[-1] - psi[0]
    ref = ReferenceBezier(BEZIERS["quintic_turning"])
    tt = np.linspace(0.0, 1.0, 20001)
    unwrapped = np.unwrap([ref.tangent(t) for t in tt])
    assert abs(turn) > math.pi
    assert turn == pytest.approx(unwrapped[-1] - unwrapped[0], abs=1e-9)


# -- lines and arcs --------------------------------------------------------------------------
@pytest.mark.parametrize("start,direction,radius,angle", [
    ((0.0, 0.0), 0.0, 1.0, 1.5),
    ((1.0, -2.0), 2.5, 0.4, -2.2),
    ((0.3, 0.7), -3.0, 2.0, 7.0),
    ((-1.0, 1.0), 1.0, 0.25, -6.5),
])
def test_arc_closed_form(start, direction, radius, angle):
    arc = Arc(start, direction, radius, angle)
    path = Path([arc])
    assert path.length == pytest.approx(radius * abs(angle), rel=1e-14)
    sign = math.copysign(1.0, angle)
    center = np.array(start) + sign * radius * np.array([-math.sin(direction), math.cos(direction)])
    for u in np.linspace(0.0, path.length, 17):
        psi = direction + sign * u / radius
        expect = center + sign * radius * np.array([math.sin(psi), -math.cos(psi)])
        f = path.frame(u)
        np.testing.assert_allclose(f[:2], expect, atol=1e-12)
        assert float(angle_diff(f.tangent_angle, psi)) == pytest.approx(0.0, abs=1e-12)
        assert f.curvature == pytest.approx(sign / radius, rel=1e-14)
        assert f.curvature_rate == 0.0
    end = center + sign * radius * np.array([math.sin(direction + angle), -math.cos(direction + angle)])
    np.testing.assert_allclose(arc.end, end, atol=1e-12)
    # unwrapped end tangent: start (wrapped) plus the full turning angle
    assert path.frame(path.length).tangent_angle - path.frame(0.0).tangent_angle == pytest.approx(angle, abs=1e-12)


def test_line_closed_form():
    line = Line((1.0, 2.0), (-2.0, 6.0))
    path = Path([line])
    assert path.length == pytest.approx(5.0, rel=1e-15)
    for u in np.linspace(0.0, 5.0, 11):
        f = path.frame(u)
        np.testing.assert_allclose(f[:2], (1.0 - 0.6 * u, 2.0 + 0.8 * u), atol=1e-14)
        assert f.tangent_angle == pytest.approx(math.atan2(0.8, -0.6), abs=1e-15)
        assert f.curvature == 0.0 and f.curvature_rate == 0.0


def line_from(start, heading, length):
    end = (start[0] + length * math.cos(heading), start[1] + length * math.sin(heading))
    return Line(start, end)


def test_tangent_unwrapped_across_segments():
    """line / arc of 7 rad / line: psi_t continuous, ends at start + 7 rad."""
    a = line_from((0.0, 0.0), 0.3, 1.0)
    arc = Arc(a.end, 0.3, 0.5, 7.0)
    b = line_from(arc.end, 0.3 + 7.0, 0.8)
    path = Path([a, arc, b])
    assert path.length == pytest.approx(1.0 + 3.5 + 0.8, rel=1e-14)
    s = np.linspace(0.0, path.length, 5301)
    psi = path.tangent_angle(s)
    ds = s[1] - s[0]
    assert np.max(np.abs(np.diff(psi))) < 2.0 * ds * 1.000001  # |Cc| <= 2 1/m
    assert psi[0] == pytest.approx(0.3, abs=1e-15)
    assert psi[-1] == pytest.approx(7.3, abs=1e-12)
    assert [j.turn for j in path.junctions] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert [j.s for j in path.junctions] == pytest.approx([1.0, 4.5], abs=1e-12)
    assert [j.index for j in path.junctions] == [1, 2]
    # positions continuous across the junctions
    for j in path.junctions:
        left = path.frame(j.s, j.index - 1)
        right = path.frame(j.s, j.index)
        assert math.hypot(left.x - right.x, left.y - right.y) < 1e-12
        assert right.tangent_angle == pytest.approx(left.tangent_angle, abs=1e-12)


def test_corners_take_the_shortest_turn():
    """Corner turns are the shortest rotation and are reported in Path.junctions."""
    turns = [2.5, -2.0, 3.0, -3.0, 0.4]
    segs = [line_from((0.0, 0.0), 0.0, 1.0)]
    heading = 0.0
    for t in turns:
        heading += t
        segs.append(line_from(segs[-1].end, heading, 1.0))
    # an arc turning 7 rad then a corner of -1 rad: the shortest turn is measured from psi = 7
    segs.append(Arc(segs[-1].end, heading, 0.3, 7.0))
    heading += 7.0
    segs.append(line_from(segs[-1].end, heading - 1.0, 0.5))
    path = Path(segs)
    expected_turns = turns + [0.0, -1.0]
    assert [j.turn for j in path.junctions] == pytest.approx(expected_turns, abs=1e-12)
    for j, t in zip(path.junctions, expected_turns):
        left = path.frame(j.s, j.index - 1).tangent_angle
        right = path.frame(j.s, j.index).tangent_angle
        assert right - left == pytest.approx(t, abs=1e-12)
        assert abs(right - left) <= math.pi
        # the right-hand segment answers at the junction itself
        assert path.frame(j.s).tangent_angle == pytest.approx(right, abs=1e-15)
        assert path.segment_index(j.s) == j.index
    assert path.frame(path.length).tangent_angle == pytest.approx(sum(expected_turns) + 7.0, abs=1e-12)


def test_discontinuous_chain_is_refused():
    with pytest.raises(ValueError):
        Path([Line((0, 0), (1, 0)), Line((1.0, 0.01), (2, 0))])


def test_s_is_clamped():
    path = Path([Bezier(REFERENCE_POINTS), Line((2.0, 2.0), (3.0, 2.0))])
    assert path.frame(-0.7) == path.frame(0.0)
    assert path.frame(-1e-9) == path.frame(0.0)
    assert path.frame(path.length + 0.5) == path.frame(path.length)
    np.testing.assert_allclose(path.frame(path.length)[:2], (3.0, 2.0), atol=1e-12)
    np.testing.assert_allclose(path.position([-1.0, path.length + 1.0]), [[0.0, 0.0], [3.0, 2.0]], atol=1e-12)


# -- array helpers ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mixed_path():
    b1 = Bezier([[0.0, 0.0], [1.0, 0.0], [1.5, 1.0], [2.0, 1.2]])
    d = b1.end_direction
    arc = Arc(b1.end, d, 0.8, 1.2)
    b2_start = arc.end
    e = d + 1.2
    b2 = Bezier([list(b2_start), [b2_start[0] + 0.5 * math.cos(e), b2_start[1] + 0.5 * math.sin(e)],
                 [b2_start[0] - 0.5, b2_start[1] + 1.5], [b2_start[0] - 1.0, b2_start[1] + 1.0]])
    return Path([b1, arc, b2])


def test_array_helpers_match_frame(mixed_path):
    path = mixed_path
    s = np.linspace(0.0, path.length, 23).reshape(23, 1)
    frames = np.array([path.frame(float(v)) for v in s.ravel()])
    assert path.frames(s).shape == (23, 1, 5)
    np.testing.assert_array_equal(path.position(s).reshape(-1, 2), frames[:, :2])
    np.testing.assert_array_equal(path.tangent_angle(s).ravel(), frames[:, 2])
    np.testing.assert_array_equal(path.curvature(s).ravel(), frames[:, 3])
    np.testing.assert_array_equal(path(s, 0).reshape(-1, 2), frames[:, :2])
    assert path(0.5).shape == (2,)
    with pytest.raises(ValueError):
        path(s, 3)


def test_path_derivatives_by_finite_differences(mixed_path):
    """path(s, 1) = dP/ds (unit), path(s, 2) = d2P/ds2 = Cc n, away from junctions."""
    path = mixed_path
    js = [j.s for j in path.junctions]
    s = np.linspace(0.01, path.length - 0.01, 61)
    s = s[np.min(np.abs(s[:, None] - np.array(js)[None, :]), axis=1) > 0.01]
    h1, h2 = 1e-5, 1e-3
    t_fd = (path(s + h1) - path(s - h1)) / (2 * h1)
    np.testing.assert_allclose(path(s, 1), t_fd, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(path(s, 1), axis=1), 1.0, atol=1e-15)
    n_fd = (path(s + h2) - 2 * path(s) + path(s - h2)) / h2**2
    np.testing.assert_allclose(path(s, 2), n_fd, atol=3e-4)
    # and P'' is normal to P' with length |Cc|
    np.testing.assert_allclose(np.sum(path(s, 1) * path(s, 2), axis=1), 0.0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(path(s, 2), axis=1), np.abs(path.curvature(s)), rtol=1e-12)
    # tangential joints: psi_t continuous at the Bezier/arc junctions (curvature may jump)
    assert [j.turn for j in path.junctions] == pytest.approx([0.0, 0.0], abs=1e-9)


def test_bezier_tolerance_tightens_the_parametrisation():
    """A tighter table tolerance makes s a better arc length: |dP/ds| = 1 and dpsi_t/ds = Cc."""
    pts = BEZIERS["s_cubic"]
    ref = ReferenceBezier(pts)
    s = np.linspace(0.1, 2.6, 26)
    h = 1e-4
    worst = {}
    for tol in (1e-9, 1e-12):
        path = Path([Bezier(pts, tolerance=tol)])
        assert path.segments[0].max_table_error < tol
        pos = max(np.hypot(*(np.array(path.frame(x)[:2]) - ref.point(ref.t_of_s(x)))) for x in s)
        assert pos < tol
        # 4th-order central differences: truncation ~1e-12 at this h
        p = [path.position(s + k * h) for k in (-2, -1, 1, 2)]
        d1 = (p[0] - 8 * p[1] + 8 * p[2] - p[3]) / (12 * h)
        worst[tol] = np.max(np.abs(np.hypot(d1[:, 0], d1[:, 1]) - 1.0))
    assert worst[1e-9] < 1e-6
    assert worst[1e-12] < 5e-9
    assert worst[1e-12] < worst[1e-9] / 30.0


@pytest.mark.parametrize("name", sorted(BEZIERS))
def test_bezier_curvature_rate_is_the_derivative_of_curvature(name):
    """dCc/ds of every degree (the cubic has its own unrolled evaluation) against central
    differences of the curvature in s; a line as a degree-1 Bezier has Cc = Cc' = 0."""
    path = Path([Bezier(BEZIERS[name], tolerance=1e-12)])
    h = 1e-4
    for s in np.linspace(0.05, path.length - 0.05, 23):
        fd = (path.frame(s + h).curvature - path.frame(s - h).curvature) / (2 * h)
        assert path.frame(s).curvature_rate == pytest.approx(fd, rel=1e-5, abs=1e-6)
    line = Path([Bezier([[0.0, 0.0], [1.0, 2.0]])]).frame(0.7)
    assert line.curvature == 0.0 and line.curvature_rate == 0.0
    assert (line.x, line.y) == pytest.approx((0.7 / math.sqrt(5), 1.4 / math.sqrt(5)), abs=1e-12)


# -- any degree: exact rationals, hooks, near-cusps, huge and far-away curves ---------------
def exact_derivatives(points, t, order: int = 3):
    """B^(r)(t) for r = 0..order from the definition sum_i C(k, i) t^i (1-t)^(k-i) Q_i
    (Q the r-th hodograph, k = n - r), in exact rational arithmetic."""
    t = Fraction(t)
    pts = [(Fraction(x), Fraction(y)) for x, y in points]
    n = len(pts) - 1
    out = []
    for r in range(order + 1):
        k = n - r
        if k < 0:
            out.append((Fraction(0), Fraction(0)))
            continue
        tp, up = [Fraction(1)], [Fraction(1)]
        for _ in range(k):
            tp.append(tp[-1] * t)
            up.append(up[-1] * (1 - t))
        f = math.factorial(n) // math.factorial(k)
        out.append(tuple(f * sum(math.comb(k, i) * tp[i] * up[k - i] * p[c] for i, p in enumerate(pts))
                         for c in (0, 1)))
        pts = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:])]
    return out


def wavy(n_points: int, seed: int = 3) -> list[list[float]]:
    """A route of n_points control points 10 m long, each up to 1 m off the x axis."""
    rng = np.random.default_rng(seed)
    return [[i * 10.0 / (n_points - 1), float(rng.uniform(-1.0, 1.0))] for i in range(n_points)]


@pytest.mark.parametrize("degree", [1, 2, 3, 7, 20, 39, 60, 100])
def test_bezier_evaluation_matches_exact_rationals(degree):
    """B, B', B'', B''' at parameters from 0 to 1 within 1e-13 of the exact rational values,
    relative to n!/(n-r)! max|P_i - P_0| (the power basis with Horner was 7 m off at 40
    points)."""
    pts = wavy(degree + 1)
    seg = Bezier(pts)
    rel = np.array(pts) - pts[0]
    worst = 0.0
    for t in (0.0, 1e-9, 0.013, 0.25, 0.5, 0.77, 0.999, 1.0):
        exact = exact_derivatives(pts, t)
        got = seg.derivatives_at_parameter(t)
        for r in range(4):
            scale = math.factorial(degree) / math.factorial(max(degree - r, 0)) * np.abs(rel).max()
            err = max(abs(float(Fraction(g) - e)) for g, e in zip(got[r], exact[r]))
            worst = max(worst, err / scale)
    assert worst < 1e-13
    assert seg.point_at_parameter(1.0) == tuple(pts[-1]) and seg.point_at_parameter(0.0) == tuple(pts[0])


def test_forty_point_bezier_ends_at_its_last_control_point():
    """The 40-point curve ends within 1e-9 m of its last control point and matches the
    independent reference (de Casteljau, quad, brentq) along its length; the next segment's
    continuity is checked against that real end."""
    pts = wavy(40)
    seg = Bezier(pts)
    path = Path([seg])
    end = path.frame(path.length)
    assert math.hypot(end.x - pts[-1][0], end.y - pts[-1][1]) < 1e-9
    assert seg.end == (end.x, end.y)
    ref = ReferenceBezier(pts, intervals=128)
    assert path.length == pytest.approx(ref.length, abs=1e-9)
    for s in np.linspace(0.0, path.length, 9):
        t = ref.t_of_s(s)
        f = path.frame(s)
        assert math.hypot(f.x - ref.point(t)[0], f.y - ref.point(t)[1]) < 1e-9
        assert abs(float(angle_diff(f.tangent_angle, ref.tangent(t)))) < 1e-9
    Path([seg, Line(seg.end, (11.0, 0.0))])  # accepted: starts at the real end
    with pytest.raises(InvalidParameter, match=r"segments\[1\]"):
        Path([seg, Line((pts[-1][0], pts[-1][1] + 1e-6), (11.0, 0.0))])


HOOKS = {
    # the last control point beside / behind the end anchor, 2 cm away: the cubic turns in its
    # last centimetres (PathPlanner paths that set the final direction this way)
    "end-turn": [[0.0, 0.0], [1.5, 0.0], [3.0, 0.28], [3.0, 0.3]],
    "end-overshoot": [[0.0, 0.0], [1.5, 0.0], [3.0, 0.3], [2.98, 0.31]],
    "start-turn": [[3.0, 0.3], [3.0, 0.28], [1.5, 0.0], [0.0, 0.0]],
}


@pytest.mark.parametrize("name", sorted(HOOKS))
def test_hooked_cubics_are_tabulated_accurately(name):
    """A hooked cubic (curvature in the hundreds or thousands of 1/m in its last cm) is
    tabulated within tolerance everywhere, the hook included, with a table of a few hundred
    intervals (the work is bounded: only the intervals near the hook are refined)."""
    pts = HOOKS[name]
    seg = Bezier(pts)
    path = Path([seg])
    ref = ReferenceBezier(pts, intervals=256)
    assert len(seg.table_nodes) < 1000
    assert path.length == pytest.approx(ref.length, abs=1e-9)
    hook = (0.0, 0.03) if name.startswith("start") else (path.length - 0.03, path.length)
    ss = np.concatenate([np.linspace(*hook, 31), np.linspace(0.0, path.length, 11)])
    kmax = 0.0
    for s in ss:
        t = ref.t_of_s(s)
        f = path.frame(s)
        assert math.hypot(f.x - ref.point(t)[0], f.y - ref.point(t)[1]) < 1e-9
        assert abs(float(angle_diff(f.tangent_angle, ref.tangent(t)))) < 1e-9
        kmax = max(kmax, abs(ref.curvature(t)))
    assert kmax > 50.0  # the hook is sampled


def test_near_cusp_is_refused_with_the_reason():
    """[[0,0],[1,0],[0,1e-5],[1,1e-5]] turns by pi/2 and back within 1e-8 m (curvature
    ~1e8 1/m at t = 1/2): refused, naming the curvature, where it peaks, and the fix."""
    with pytest.raises(InvalidParameter) as info:
        Bezier([[0.0, 0.0], [1.0, 0.0], [0.0, 1e-5], [1.0, 1e-5]])
    err = info.value
    assert err.key == "points"
    m = re.search(r"curvature up to ([0-9.e+]+) 1/m .* at t = ([0-9.]+)", str(err))
    assert m and float(m.group(1)) > 1e6 and float(m.group(2)) == pytest.approx(0.5, abs=1e-3)
    assert "near-cusp" in str(err) and "split the curve there" in str(err)


def test_curve_beyond_the_coordinate_range_is_refused():
    with pytest.raises(InvalidParameter, match=r"points: expected coordinates within \+-1e\+09 m .* 2e\+300 m"):
        Bezier([[1e300, 0.0], [1e300, 1e290], [2e300, 1e290], [2e300, 0.0]])


def test_ten_km_cubic():
    """A 10 km cubic (the reference one scaled by 5000): its length against quad, its end,
    and positions within 1e-9 m of the reference."""
    pts = [[5000.0 * x, 5000.0 * y] for x, y in REFERENCE_POINTS]
    seg = Bezier(pts)
    ref = ReferenceBezier(pts)
    assert seg.length == pytest.approx(ref.length, rel=1e-13)
    assert seg.end == (10000.0, 10000.0)
    for s in np.linspace(0.0, seg.length, 7):
        t = ref.t_of_s(s)
        f = seg.local(s)
        assert math.hypot(f.x - ref.point(t)[0], f.y - ref.point(t)[1]) < 1e-9


def test_cubic_far_from_the_origin_keeps_its_shape():
    """The reference cubic moved 1e6 m away: the same frames, translated, within 16 ulps of
    1e6 m (the table's tolerance there: 3.6e-9 m)."""
    near = Path([Bezier(REFERENCE_POINTS)])
    far = Path([Bezier([[x + 1e6, y - 1e6] for x, y in REFERENCE_POINTS])])
    assert far.length == pytest.approx(near.length, abs=1e-9)
    for s in np.linspace(0.0, near.length, 13):
        a, b = near.frame(s), far.frame(s)
        assert abs(b.x - 1e6 - a.x) < 8e-9 and abs(b.y + 1e6 - a.y) < 8e-9
        assert abs(b.tangent_angle - a.tangent_angle) < 1e-8


def test_junction_continuity_by_hand():
    """Corner (G0), line into an arc (G1: the curvature jumps by 1/r), arc into an arc of
    the same curvature (G2), arc into the opposite arc (G1, jump -2/r), arc into a line."""
    a = Line((0.0, 0.0), (1.0, 0.0))
    corner = Line((1.0, 0.0), (1.0, 1.0))
    arc1 = Arc((1.0, 0.0), 0.0, 0.5, 1.0)
    arc2 = Arc(arc1.end, arc1.end_direction, 0.5, 0.5)
    arc3 = Arc(arc2.end, arc2.end_direction, 0.5, -0.7)
    tail = line_from(arc3.end, arc3.end_direction, 0.4)
    assert [(j.continuity, j.curvature_jump) for j in Path([a, corner]).junctions] == [(0, 0.0)]
    got = [(j.continuity, j.curvature_jump) for j in Path([a, arc1, arc2, arc3, tail]).junctions]
    assert [c for c, _ in got] == [1, 2, 1, 1]
    assert [k for _, k in got] == pytest.approx([2.0, 0.0, -4.0, 2.0], abs=1e-12)
