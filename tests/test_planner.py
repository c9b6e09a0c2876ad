"""The speed planner (steerpath.planner) and the acceleration-bounded minimum time T*_acc
(steerpath.lower_bound.lower_bound_accel), against closed forms, brute force and toppra.

toppra (an optional test dependency) solves the same problem as a joint-space path: each
wheel's signed contact-point arc length and steering angle, sampled from the geometry of
the zero-error trajectory and fitted by toppra's own cubic spline (so its derivatives come
from the spline, not from steerpath's formulas), under joint velocity and acceleration
limits, with its LP-based reachability solver on the same grid.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from steerpath import Robot
from steerpath.constraints import (BaseAccel, BaseSpeed, Canonical, ConstraintSet, DriveAccel, DriveSpeed,
                                   SteerAccel, SteerRate, YawAccel)
from steerpath.lower_bound import (_junction_time, _pieces, lower_bound, lower_bound_accel,
                                   rest_to_rest_time, zero_error_profile)
from steerpath.constraints import spot_turn_accel
from steerpath.planner import plan
from steerpath.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def trapezoid_time(length: float, vmax: float, accel: float) -> float:
    return length / vmax + vmax / accel if length >= vmax * vmax / accel else 2.0 * math.sqrt(length / accel)


@pytest.mark.parametrize("length, vmax, accel", [(1.0, 0.5, 1.0), (0.1, 1.0, 0.5), (2.0, 1.0, 0.2)])
def test_plan_of_a_chassis_acceleration_limit_is_the_trapezoid(length, vmax, accel):
    d = np.linspace(0.0, length, 2001)
    k = len(d)
    c = Canonical(np.full(k, vmax * vmax), np.ones((k, 1)), np.zeros((k, 1)), np.array([accel]))
    p = plan(c, d)
    assert p.time == pytest.approx(trapezoid_time(length, vmax, accel), rel=1e-12)
    assert np.all(np.abs(p.u) <= accel * (1 + 1e-12)) and p.x.max() <= vmax * vmax * (1 + 1e-12)
    assert p.x[0] == 0.0 and p.x[-1] == pytest.approx(0.0, abs=1e-12)


def random_canonical(rng, k: int, m: int) -> tuple[np.ndarray, Canonical]:
    d = np.cumsum(rng.uniform(0.005, 0.02, k)) - 0.005
    a = rng.normal(0.0, 1.0, (k, m)).cumsum(axis=0) * 0.2 + rng.normal(0, 1, m)
    b = rng.normal(0.0, 2.0, (k, m))
    return d, Canonical(rng.uniform(0.2, 2.0, k), a, b, rng.uniform(0.2, 2.0, m))


@pytest.mark.parametrize("seed", range(20))
def test_planned_profile_is_feasible_at_every_node_and_no_node_can_go_faster(seed):
    """Every node keeps |a u + b x| <= g and x <= x_max; and x_k is the largest value of a
    feasible profile there: raising x_k by 0.1 % leaves no admissible u at some node ahead
    (checked by the greedy braking of the forward pass from the raised value)."""
    rng = np.random.default_rng(seed)
    d, c = random_canonical(rng, 60, 4)
    p = plan(c, d)
    x, u = p.x, p.u
    assert np.all(x[:-1] <= c.x_max[:-1] * (1 + 1e-9))
    lhs = np.abs(c.a[:-1] * u[:, None] + c.b[:-1] * x[:-1, None])
    assert np.all(lhs <= c.g * (1 + 1e-9) + 1e-12)
    assert np.allclose(x[1:], x[:-1] + 2 * np.diff(d) * u, rtol=1e-9, atol=1e-12)
    # maximality: the ends of the controllable sets are tight (from just above, no admissible
    # control sequence to the end exists: a linear program per node, scipy)
    from scipy.optimize import linprog

    for k in rng.choice(len(d) - 1, 5, replace=False):
        n = len(d) - k  # variables x_k..x_K (u follows from consecutive x)
        steps = np.diff(d[k:])
        A, bnd = [], []
        for j in range(n - 1):
            for sgn in (1.0, -1.0):
                for r in range(c.a.shape[1]):
                    row = np.zeros(n)  # sgn (a (x_j+1 - x_j) / (2 D) + b x_j) <= g
                    row[j + 1] += sgn * c.a[k + j, r] / (2 * steps[j])
                    row[j] += sgn * (c.b[k + j, r] - c.a[k + j, r] / (2 * steps[j]))
                    A.append(row)
                    bnd.append(c.g[r])
        bounds = [(0.0, c.x_max[k + j]) for j in range(n - 1)] + [(0.0, 0.0)]
        best = linprog(-np.eye(n)[0], A_ub=np.array(A), b_ub=np.array(bnd), bounds=bounds, method="highs")
        assert best.status == 0
        assert p.ends[k] == pytest.approx(best.x[0], rel=1e-7, abs=1e-10)


def test_rest_to_rest_time_is_the_best_symmetric_ramp_found_by_search():
    """The closed form against a dense search over the peak speed vp of every symmetric
    accelerate-cruise-brake profile: 2 vp / acc + (dist - vp^2 / acc) / vp."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        dist, rate, acc = rng.uniform(0.01, 4.0), rng.uniform(0.1, 2.0), rng.uniform(0.1, 5.0)
        vp = np.linspace(1e-6, min(rate, math.sqrt(acc * dist)), 200_001)
        best = np.min(2 * vp / acc + (dist - vp * vp / acc) / vp)
        assert rest_to_rest_time(dist, rate, acc) == pytest.approx(best, rel=1e-9)
    assert rest_to_rest_time(1.0, 0.5, math.inf) == 2.0 and rest_to_rest_time(0.0, 1.0, 1.0) == 0.0


def test_without_acceleration_bounds_t_acc_approaches_t_star():
    """No second-order constraint: T*_acc is T* up to the rest-to-rest ends of its grid (the
    first and last intervals start and end at rest: 2 ds / v each)."""
    sc = load_scenario(EXAMPLES / "bezier_spin.toml")
    t_star = lower_bound(sc.robot, sc.path, sc.heading, 1e-4).time
    for ds in (1e-3, 2.5e-4):
        t_acc = lower_bound_accel(sc.robot, sc.path, sc.heading, ds).time
        assert 0 < t_acc - t_star < 4 * ds / 0.05 * 1.01


# -- toppra as the reference ------------------------------------------------------------------

toppra = pytest.importorskip("toppra", reason="toppra (a test extra) is not installed")


def toppra_time(robot: Robot, cs: ConstraintSet, path, heading, s: np.ndarray, index: int) -> float:
    """toppra's rest-to-rest optimum on segment ``index`` over the grid ``s`` (see the module
    docstring): the joint path is sampled 4x finer than the grid."""
    import toppra.algorithm as ta
    import toppra.constraint as tc
    from toppra.interpolator import SplineInterpolator

    fine = np.linspace(s[0], s[-1], 4 * (len(s) - 1) + 1)
    frames = [path.frame(v, index) for v in fine]
    head = np.array([heading.evaluate(v, f)[:2] for v, f in zip(fine, frames)])
    x, y, psi = (np.array([f[i] for f in frames]) for i in range(3))
    c, sn = np.cos(head[:, 0]), np.sin(head[:, 0])
    n = robot.n_wheels
    rho, ang = np.zeros((len(fine), n)), np.zeros((len(fine), n))
    for i, (lx, ly) in enumerate(robot.wheels):
        px, py = x + c * lx - sn * ly, y + sn * lx + c * ly                 # contact point
        vx, vy = np.cos(psi) - head[:, 1] * (sn * lx + c * ly), np.sin(psi) + head[:, 1] * (c * lx - sn * ly)
        sign = np.concatenate([[1.0], np.cumprod(np.where(vx[1:] * vx[:-1] + vy[1:] * vy[:-1] < 0, -1.0, 1.0))])
        rho[:, i] = np.concatenate([[0.0], np.cumsum(sign[1:] * np.hypot(np.diff(px), np.diff(py)))])
        a = np.arctan2(vy, vx)
        ang[:, i] = (np.unwrap(2 * a) / 2 if robot.wheel_reversal else np.unwrap(a)) - head[:, 0]
    joints, vel = [rho, ang], [cs.limits("drive"), cs.limits("steer")]
    acc = [cs.limits("drive", 2), cs.limits("steer", 2)]
    if cs.limit("yaw", 2) < math.inf:  # the body heading as one more joint
        joints.append(head[:, :1])
        vel.append([min(cs.limit("yaw"), 1e6)])
        acc.append([cs.limit("yaw", 2)])
    spline = SplineInterpolator(fine - fine[0], np.concatenate(joints, axis=1))
    vel, acc = np.concatenate(vel), np.concatenate(acc)
    constraints = [tc.JointVelocityConstraint(np.stack([-vel, vel], axis=1)),
                   tc.JointAccelerationConstraint(np.stack([-acc, acc], axis=1),
                                                  discretization_scheme=tc.DiscretizationType.Collocation)]
    solver = ta.TOPPRA(constraints, spline, gridpoints=s - s[0], parametrizer="ParametrizeConstAccel")
    _, sd, _ = solver.compute_parameterization(0.0, 0.0)
    assert np.all(np.isfinite(sd))
    v = np.sqrt(np.maximum(sd ** 2, 0.0))
    return float(np.sum(2.0 * np.diff(s) / (v[1:] + v[:-1])))


def toppra_reference(robot: Robot, path, heading, ds: float) -> float:
    """toppra's optimum of every stretch between stops (:func:`toppra_time`) plus steerpath's
    manoeuvres between them, on the grid of ``lower_bound_accel`` with spacing ``ds`` [m]."""
    cs = ConstraintSet(robot.constraints, robot.n_wheels)
    period = math.pi if robot.wheel_reversal else 2.0 * math.pi
    ref = 0.0
    for (_, s), after in _pieces(robot, path, heading, cs, ds):
        ref += toppra_time(robot, cs, path, heading, s, path.segment_index(0.5 * (s[0] + s[-1])))
        if after is not None:
            ref += _junction_time(robot, cs, *after, period, spot_turn_accel(robot.wheels, cs))
    return ref


@pytest.mark.parametrize("name", ["bezier_spin", "corner", "six_wheel", "straight_spin", "tangent_corner"])
@pytest.mark.parametrize("scale", [1.0, 0.1])
def test_t_acc_matches_toppra_within_a_thousandth(name, scale):
    """At the iMoro-like limits (0.05 m/s^2, 0.5 rad/s^2) and at 0.1x (where the interior of
    the path binds, not just the ramps): smooth paths, corners with re-orientation, a spot
    turn. (Not the exact singular pass: there toppra's spline through a wheel's reversal gives
    grid-dependent derivatives, 51.17 / 51.43 / 51.20 / 52.14 s at 0.1x on grids of 2, 1, 0.5,
    0.25 mm, while T*_acc converges; see the next test.) The stops and manoeuvres between stretches are steerpath's
    (rest-to-rest trapezoids, checked by brute force above); toppra plans every stretch."""
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    robot = dataclasses.replace(sc.robot, max_drive_accel=0.05 * scale, max_steer_accel=0.5 * scale)
    ds = 1e-3
    ours = lower_bound_accel(robot, sc.path, sc.heading, ds).time
    assert ours == pytest.approx(toppra_reference(robot, sc.path, sc.heading, ds), rel=1e-3)


@pytest.mark.parametrize("name,yaw_accel", [("bezier_spin", 0.004), ("straight_spin", 0.002)])
def test_t_acc_with_a_yaw_acceleration_bound_matches_toppra(name, yaw_accel):
    """A yaw-acceleration bound (robot.max_yaw_accel, a YawAccel in canonical form: a = kb,
    b = kb') tight enough to bind (T*_acc at least 5 % longer than without it): toppra gets
    the body heading as one more joint with that acceleration limit."""
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    robot = dataclasses.replace(sc.robot, max_drive_accel=0.05, max_steer_accel=0.5)
    ds = 1e-3
    plain = lower_bound_accel(robot, sc.path, sc.heading, ds).time
    robot = dataclasses.replace(robot, max_yaw_accel=yaw_accel)
    ours = lower_bound_accel(robot, sc.path, sc.heading, ds).time
    assert ours > 1.05 * plain
    assert ours == pytest.approx(toppra_reference(robot, sc.path, sc.heading, ds), rel=1e-3)


def test_t_acc_converges_through_an_exact_singular_pass():
    """The front wheels' ICR crossing (singular_pass) at 0.1x: T*_acc on grids of 2, 1, 0.5 and
    0.25 mm changes by less than 3e-5 relative, and the profile never stops on the way."""
    sc = load_scenario(EXAMPLES / "singular_pass.toml")
    robot = dataclasses.replace(sc.robot, max_drive_accel=0.005, max_steer_accel=0.05)
    times = [lower_bound_accel(robot, sc.path, sc.heading, ds) for ds in (2e-3, 1e-3, 5e-4, 2.5e-4)]
    assert max(t.time for t in times) / min(t.time for t in times) - 1 < 3e-5
    assert times[-1].speed[1:-1].min() > 0.0


def test_zero_error_rates_match_finite_differences_of_the_geometry():
    """q_i = |dr_i/ds| and r_i = dphi_i/ds of zero_error_profile against central differences
    of the contact points and wheel angles computed from poses alone."""
    from steerpath.analysis import contact_points

    sc = load_scenario(EXAMPLES / "bezier_spin.toml")
    s = np.linspace(0.05 * sc.path.length, 0.95 * sc.path.length, 2801)
    prof, phi = zero_error_profile(sc.robot, sc.path, sc.heading, 0, s)
    frames = np.array([sc.path.frame(v) for v in s])
    theta = np.array([sc.heading.evaluate(v).theta for v in s])
    r = contact_points(sc.robot, frames[:, 0], frames[:, 1], theta)
    h = s[1] - s[0]
    chord = np.hypot(*np.moveaxis(r[2:] - r[:-2], -1, 0)) / (2 * h)
    np.testing.assert_allclose(np.abs(prof.drive[1:-1]), chord, rtol=2e-5)
    dr = np.gradient(r, s, axis=0)
    angle = np.unwrap(np.arctan2(dr[..., 1], dr[..., 0]), axis=0) - theta[:, None]
    np.testing.assert_allclose(prof.steer[2:-2], np.gradient(angle, s, axis=0)[2:-2], rtol=1e-3, atol=1e-3)


def test_every_built_in_constraint_has_the_canonical_form_of_its_quantity():
    """Drive and steering accelerations read (a, b) = (c, c') of their quantity; a base-speed
    and a base-acceleration bound (a = 1, b = 0) plan the trapezoid."""
    sc = load_scenario(EXAMPLES / "straight_crab.toml")
    prof, _ = zero_error_profile(sc.robot, sc.path, sc.heading, 0, np.linspace(0, sc.path.length, 101))
    cs = ConstraintSet([DriveSpeed(1.0), SteerRate(1.0), DriveAccel([0.1, 0.2, 0.3, 0.4]), SteerAccel(0.5)], 4)
    can = cs.canonical(prof)
    np.testing.assert_array_equal(can.a, np.concatenate([prof.drive, prof.steer], axis=1))
    np.testing.assert_array_equal(can.b, np.concatenate([prof.drive_slope, prof.steer_slope], axis=1))
    np.testing.assert_array_equal(can.g, [0.1, 0.2, 0.3, 0.4, 0.5, 0.5, 0.5, 0.5])
    base = ConstraintSet([BaseSpeed(0.5), BaseAccel(0.25)], 4)
    assert plan(base.canonical(prof), prof.d).time == pytest.approx(trapezoid_time(sc.path.length, 0.5, 0.25))
    spin = load_scenario(EXAMPLES / "bezier_spin.toml")  # (its heading turns: kb, kb' not 0)
    prof, _ = zero_error_profile(spin.robot, spin.path, spin.heading, 0, np.linspace(0, spin.path.length, 101))
    yaw = ConstraintSet([YawAccel(0.3)], 4).canonical(prof)  # (a, b) = (kb, kb')
    assert np.max(np.abs(prof.yaw)) > 0.0 and np.max(np.abs(prof.yaw_slope)) > 0.0
    np.testing.assert_array_equal(yaw.a[:, 0], prof.yaw)
    np.testing.assert_array_equal(yaw.b[:, 0], prof.yaw_slope)
    assert yaw.g.tolist() == [0.3]
