"""The spline through waypoints against a second derivation, and a route along it.

The reference solves for the quintic pieces directly (collocation: interpolation, continuity
of P', P'', P''', P'''' at every interior point, P'' = 0 at the ends and P'''' = 0 at a free
end or the unit tangent at a given one; the stationarity conditions of the energy that
steerpath minimises instead), in monomials with numpy's dense solver; its arc length by
scipy's quad. Units: m, rad.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from steerpath import ConstantHeading, InvalidParameter, Line, Path, Robot, simulate
from steerpath.lower_bound import lower_bound
from steerpath.spline import Spline

ROUTES = {
    "aisle": ([[0.0, 0.0], [2.0, 0.5], [4.0, 0.0], [6.0, 0.5], [8.0, 0.0]], None, None),
    "uneven": ([[0.0, 0.0], [0.3, 0.1], [2.5, 1.5], [2.6, 1.4], [5.0, -1.0]], None, None),
    "directed": ([[0.0, 0.0], [1.0, 1.0], [3.0, 1.0]], 0.0, -math.pi / 2),
    "two-points-turning": ([[0.0, 0.0], [1.0, 0.0]], math.pi / 2, -math.pi / 2),
    "two-points-free": ([[1.0, 2.0], [4.0, 6.0]], None, None),
}


class ReferenceSpline:
    """Quintic pieces in v = tau - tau_i from collocation (see the module docstring)."""

    def __init__(self, points, start=None, end=None):
        p = np.asarray(points, dtype=float)
        self.h = np.hypot(*np.diff(p, axis=0).T)
        n = len(self.h)
        rows, rhs = [], []

        def deriv_row(piece, order, v):
            r = np.zeros(6 * n)
            for j in range(order, 6):
                r[6 * piece + j] = math.factorial(j) / math.factorial(j - order) * v ** (j - order)
            return r

        for i in range(n):
            rows += [deriv_row(i, 0, 0.0), deriv_row(i, 0, self.h[i])]
            rhs += [p[i], p[i + 1]]
        for i in range(n - 1):
            for order in (1, 2, 3, 4):
                rows.append(deriv_row(i, order, self.h[i]) - deriv_row(i + 1, order, 0.0))
                rhs.append(np.zeros(2))
        for piece, v, direction in ((0, 0.0, start), (n - 1, self.h[-1], end)):
            rows.append(deriv_row(piece, 2, v))
            rhs.append(np.zeros(2))
            if direction is None:
                rows.append(deriv_row(piece, 4, v))
                rhs.append(np.zeros(2))
            else:
                rows.append(deriv_row(piece, 1, v))
                rhs.append(np.array([math.cos(direction), math.sin(direction)]))
        self.c = np.linalg.solve(np.array(rows), np.array(rhs)).reshape(n, 6, 2)
        self.tau = np.concatenate([[0.0], np.cumsum(self.h)])
        self.s_knots = np.concatenate([[0.0], np.cumsum([quad(self.speed, a, b, epsabs=1e-14, epsrel=1e-13,
                                                              limit=200)[0]
                                                         for a, b in zip(self.tau[:-1], self.tau[1:])])])
        self.length = float(self.s_knots[-1])

    def derivative(self, tau: float, order: int, side: int = 1) -> np.ndarray:
        i = int(np.clip(np.searchsorted(self.tau, tau, side="right" if side > 0 else "left") - 1,
                        0, len(self.h) - 1))
        v = tau - self.tau[i]
        return sum(math.factorial(j) / math.factorial(j - order) * v ** (j - order) * self.c[i, j]
                   for j in range(order, 6))

    def speed(self, tau: float) -> float:
        return float(np.hypot(*self.derivative(tau, 1)))

    def tau_of_s(self, s: float) -> float:
        i = int(np.clip(np.searchsorted(self.s_knots, s, side="right") - 1, 0, len(self.h) - 1))
        a, b = self.tau[i], self.tau[i + 1]
        f = lambda t: self.s_knots[i] + quad(self.speed, a, t, epsabs=1e-14, epsrel=1e-13)[0] - s  # noqa: E731
        return float(b) if f(b) <= 0.0 else brentq(f, a, b, xtol=1e-15)

    def curvature(self, tau: float, side: int = 1) -> float:
        d1, d2 = self.derivative(tau, 1, side), self.derivative(tau, 2, side)
        return float((d1[0] * d2[1] - d1[1] * d2[0]) / np.hypot(*d1) ** 3)


def angle_diff(a, b):
    return (a - b + math.pi) % (2.0 * math.pi) - math.pi


@pytest.mark.parametrize("name", sorted(ROUTES))
def test_spline_matches_the_collocation_reference(name):
    """Positions and tangent angles within 1e-9 of the reference along the whole curve; the
    length within 1e-9 m; through every point; zero curvature at both ends; the given end
    directions."""
    points, start, end = ROUTES[name]
    seg = Spline(points, start, end)
    ref = ReferenceSpline(points, start, end)
    assert seg.length == pytest.approx(ref.length, abs=1e-9)
    for s in np.linspace(0.0, seg.length, 41):
        tau = ref.tau_of_s(s)
        f = seg.local(s)
        q, d = ref.derivative(tau, 0), ref.derivative(tau, 1)
        assert math.hypot(f.x - q[0], f.y - q[1]) < 1e-9
        assert abs(angle_diff(f.tangent_angle, math.atan2(d[1], d[0]))) < 1e-9
        assert f.curvature == pytest.approx(ref.curvature(tau), abs=1e-6)
    for i, p in enumerate(points):  # through every point, at the reference's arc length of it
        f = seg.local(ref.s_knots[i])
        assert math.hypot(f.x - p[0], f.y - p[1]) < 1e-9
        assert seg.arc_length_at(i) == pytest.approx(ref.s_knots[i], abs=1e-9)
    assert seg.local(0.0).curvature == pytest.approx(0.0, abs=1e-9)
    assert seg.local(seg.length).curvature == pytest.approx(0.0, abs=1e-9)
    if start is not None:
        assert angle_diff(seg.start_direction, start) == pytest.approx(0.0, abs=1e-12)
    if end is not None:
        assert angle_diff(seg.end_direction, end) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("name", ["aisle", "uneven"])
def test_spline_curvature_and_its_rate_are_continuous_at_the_points(name):
    """At every interior point the reference's left and right curvature and curvature rate
    agree (C4 in tau), and steerpath's tabulated curvature there matches central differences
    of the tangent angle taken across the point."""
    points, start, end = ROUTES[name]
    seg = Spline(points, start, end)
    ref = ReferenceSpline(points, start, end)
    h = 1e-4
    for i in range(1, len(points) - 1):
        tau = ref.tau[i]
        assert ref.curvature(tau, -1) == pytest.approx(ref.curvature(tau, +1), abs=1e-9)
        s = ref.s_knots[i]
        dpsi = (seg.local(s + h).tangent_angle - seg.local(s - h).tangent_angle) / (2 * h)
        assert seg.local(s).curvature == pytest.approx(dpsi, abs=1e-6)
        dk = (seg.local(s + h).curvature - seg.local(s - h).curvature) / (2 * h)
        assert seg.local(s).curvature_rate == pytest.approx(dk, rel=1e-4, abs=1e-5)


def test_a_later_spline_joins_a_line_curvature_continuously():
    """A spline that starts along the line before it (its start direction given as the line's)
    meets it with continuity 2 (G2: zero curvature at the spline's start), one junction; a
    free start makes a corner (G0)."""
    line = Line((-1.0, 0.0), (0.0, 0.0))
    tangent = Path([line, Spline([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]], start_direction=0.0)])
    assert [(j.continuity, j.index) for j in tangent.junctions] == [(2, 1)]
    assert tangent.junctions[0].curvature_jump == pytest.approx(0.0, abs=1e-9)
    free = Path([line, Spline([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]])])
    assert free.junctions[0].continuity == 0 and abs(free.junctions[0].turn) > 0.1


@pytest.mark.parametrize("make,key,expected", [
    (lambda: Spline([[0.0, 0.0]]), "points", "at least 2 points"),
    (lambda: Spline([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]]), "points[2]", "a point different from points[1]"),
    (lambda: Spline([[0.0, 0.0], [1.0, 0.0]], start_direction=math.nan), "start_direction", "a finite number"),
    (lambda: Spline([[0.0, 0.0], [1.0, 0.0]], end_direction="0"), "end_direction", "a finite number"),
    (lambda: Spline([[0.0, 0.0], [1.0, math.inf]]), "points[1]", "a pair of finite numbers"),
])
def test_spline_refuses_bad_input(make, key, expected):
    with pytest.raises(InvalidParameter) as info:
        make()
    assert info.value.key == key and expected in str(info.value)


def test_five_waypoint_spline_route_has_no_stop_and_runs_at_the_bound():
    """The five aisle waypoints as one spline: the iMoro robot drives through without a stop
    (v > 0 in every period but the last, never re-orienting) in at most 1 % over T*."""
    robot = Robot(wheels=[(0.3275, 0.1675), (-0.3275, 0.1675), (-0.3275, -0.1675), (0.3275, -0.1675)],
                  wheel_radius=0.105, max_drive_speed=0.05, max_steer_rate=0.4)
    path = Path([Spline(ROUTES["aisle"][0])])
    heading = ConstantHeading(0.0)
    assert path.junctions == ()
    r = simulate(robot, path, heading, dt=0.01)
    assert r.reached_end
    v = r.column("v")[:-1]
    assert v.min() > 0.0 and "reorient" not in r.modes and "spot_turn" not in r.modes
    t_star = lower_bound(robot, path, heading, ds=1e-3).time
    assert r.traversal_time <= 1.01 * t_star
    assert r.traversal_time >= t_star - 2 * 0.01
