"""The controller's closed forms (docs/controller.md: error signals, control laws, wheels, speed selection) against finite differences along a
continuous-time trajectory with tracking errors and a varying base speed.

The test integrates its own kinematic model with RK4,

    q_dot = v (cos psi_v, sin psi_v),  theta_dot = kb v,  s_dot = ks v,

with psi_v, kb, ks from ``control_terms`` and v(t) = 0.05 (1 + 0.4 sin 1.7 t) [m/s], so
v_dot != 0. Every time derivative below is a 4th-order central difference of the
sampled trajectory; the closed forms are evaluated at the samples. World frame U,
body frame B (x forward, y left), SI units.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from steerpath import Bezier, Path, Pose2d, Robot, SmoothstepHeading
from steerpath.bounds import DriveSpeedBound, SteerRateBound, UnitRates, admissible_speed, robot_bounds
from steerpath.follower import Gains, control_terms, wheel_rates

WHEELS = ((0.3275, 0.1675), (-0.3275, 0.1675), (-0.3275, -0.1675), (0.3275, -0.1675))
GAINS = Gains(along_track=1.3, approach_sine=0.6, heading=0.8, boundary_layer=0.07)
# A tight arc-length table: with the default tolerance (1e-9 m in position) the derivative
# of the table's t(s) is only good to ~1e-7, so dpsi_t/ds and Cc differ by ~1e-7 relative,
# which would put a ~1e-6 relative floor under the finite-difference checks below.
PATH = Path([Bezier([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 2.0]], tolerance=1e-12)])
HEADING = SmoothstepHeading(0.0, 2.0 * math.pi, PATH.length)
DT = 1e-3          # RK4 step [s]
T_END = 25.0       # [s]
M = 5              # finite-difference step h = M * DT
H = M * DT


def base_speed(t):
    return 0.05 * (1.0 + 0.4 * np.sin(1.7 * t))


def base_accel(t):
    return 0.05 * 0.4 * 1.7 * np.cos(1.7 * t)


def terms_at(z):
    frame = PATH.frame(z[3])
    return control_terms(Pose2d(z[0], z[1], z[2]), frame, HEADING.evaluate(z[3], frame), GAINS)


def rhs(t: float, z: np.ndarray) -> np.ndarray:
    tm = terms_at(z)
    v = base_speed(t)
    return np.array([v * math.cos(tm.velocity_direction), v * math.sin(tm.velocity_direction),
                     tm.yaw * v, tm.progress * v])


def rk4(z0, dt: float, steps: int) -> np.ndarray:
    out = np.empty((steps + 1, 4))
    z = np.array(z0, dtype=float)
    out[0] = z
    t = 0.0
    for k in range(steps):
        k1 = rhs(t, z)
        k2 = rhs(t + 0.5 * dt, z + 0.5 * dt * k1)
        k3 = rhs(t + 0.5 * dt, z + 0.5 * dt * k2)
        k4 = rhs(t + dt, z + dt * k3)
        z = z + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t += dt
        out[k + 1] = z
    return out


def fd(x: np.ndarray) -> np.ndarray:
    """4th-order central difference along axis 0 (step H), on the interior samples."""
    n = len(x)
    a, b, c, d = x[0:n - 4 * M], x[M:n - 3 * M], x[3 * M:n - M], x[4 * M:n]
    return (a - 8.0 * b + 8.0 * c - d) / (12.0 * H)


def interior(x: np.ndarray) -> np.ndarray:
    """The samples that :func:`fd` answers for."""
    return x[2 * M:len(x) - 2 * M]


def wrap(a):
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


@pytest.fixture(scope="module")
def traj():
    """Trajectory from an offset start (xe, ye, theta_e) = (-0.03, 0.047, 0.15)."""
    f0 = PATH.frame(0.0)
    c, s = math.cos(f0.tangent_angle), math.sin(f0.tangent_angle)
    xe0, ye0, te0 = -0.03, 0.047, 0.15
    z0 = [f0.x + c * xe0 - s * ye0, f0.y + s * xe0 + c * ye0, HEADING.evaluate(0.0).theta - te0, 0.0]
    steps = int(round(T_END / DT))
    z = rk4(z0, DT, steps)
    t = DT * np.arange(steps + 1)
    rows = []
    for zk in z:
        frame = PATH.frame(zk[3])
        hs = HEADING.evaluate(zk[3], frame)
        tm = control_terms(Pose2d(*zk[:3]), frame, hs, GAINS)
        wr = wheel_rates(WHEELS, tm, zk[2])
        rows.append((frame, hs, tm, wr))
    frames = np.array([r[0] for r in rows])
    hs = np.array([r[1] for r in rows])
    tm = np.array([[r[2].progress, r[2].yaw, r[2].velocity_turn, r[2].yaw_change,
                    r[2].velocity_direction, r[2].approach_angle] for r in rows])
    errs = np.array([r[2].errors for r in rows])
    dirs = np.array([r[3].directions for r in rows])      # (N, n, 2)
    drive = np.array([r[3].drive for r in rows])          # (N, n)
    steer = np.array([r[3].steer for r in rows])          # (N, n)
    # contact points r_i = q + R(theta) l_i, world frame
    l = np.array(WHEELS)
    ct, st = np.cos(z[:, 2]), np.sin(z[:, 2])
    rx = z[:, 0:1] + ct[:, None] * l[None, :, 0] - st[:, None] * l[None, :, 1]
    ry = z[:, 1:2] + st[:, None] * l[None, :, 0] + ct[:, None] * l[None, :, 1]
    return SimpleNamespace(t=t, z=z, v=base_speed(t), v_dot=base_accel(t), frames=frames, hs=hs,
                           ks=tm[:, 0], kb=tm[:, 1], kv=tm[:, 2], kbp=tm[:, 3], psi_v=tm[:, 4],
                           sigma=tm[:, 5], errs=errs, dirs=dirs, drive=drive, steer=steer, rx=rx, ry=ry)


def test_trajectory_is_a_fair_test(traj):
    """Errors present throughout, v_dot != 0, no wheel at a singularity."""
    e = traj.errs
    assert np.min(np.abs(e[:, 2])) > 0.01          # theta_e never vanishes
    assert np.max(np.abs(e[:, 1])) > 0.04          # a real cross-track error
    assert np.max(np.abs(traj.v_dot)) > 0.03
    assert np.min(traj.drive) ** 2 > 0.01          # D_i bounded away from 0
    assert traj.z[-1, 3] < PATH.length - 0.5       # the target stays inside the path
    assert np.max(np.abs(traj.steer)) > 1.0        # steering rates are not trivial


def test_errors_and_laws_against_their_definitions(traj):
    """(1a)-(1c), (3), (4a)-(4c) recomputed here from pose and path frame."""
    z, f, hs = traj.z, traj.frames, traj.hs
    k1, k2, k3, eps = 1.3, 0.6, 0.8, 0.07
    c, s = np.cos(f[:, 2]), np.sin(f[:, 2])
    dx, dy = z[:, 0] - f[:, 0], z[:, 1] - f[:, 1]
    xe, ye = c * dx + s * dy, -s * dx + c * dy
    te = wrap(hs[:, 0] - z[:, 2])
    np.testing.assert_allclose(traj.errs[:, 0], xe, atol=1e-15)
    np.testing.assert_allclose(traj.errs[:, 1], ye, atol=1e-15)
    np.testing.assert_allclose(traj.errs[:, 2], te, atol=1e-15)
    sigma = -np.arcsin(k2 * ye / (np.abs(ye) + eps))
    np.testing.assert_allclose(traj.sigma, sigma, atol=1e-15)
    # corrected (4c): psi_v = psi_t + sigma, so psi_e = -sigma; for ye > 0 the robot heads right
    np.testing.assert_allclose(traj.psi_v, f[:, 2] + sigma, atol=1e-14)
    np.testing.assert_allclose(traj.errs[:, 3], -sigma, atol=1e-15)
    assert np.all(np.sign(traj.psi_v - f[:, 2]) == -np.sign(ye))
    ks = k1 * xe + np.cos(sigma)
    np.testing.assert_allclose(traj.ks, ks, atol=1e-14)
    np.testing.assert_allclose(traj.kb, k3 * te + hs[:, 1] * ks, atol=1e-13)


def test_error_rates_by_finite_differences(traj):
    """(2a)-(2c) and (14a)-(14c): d(xe, ye, theta_e)/dt = (kx, ky, kth) v."""
    e, f, hs = interior(traj.errs), interior(traj.frames), interior(traj.hs)
    v, ks, sig = interior(traj.v), interior(traj.ks), interior(traj.sigma)
    xe, ye, te = e[:, 0], e[:, 1], e[:, 2]
    cc = f[:, 3]
    kx = ks * (cc * ye - 1.0) + np.cos(sig)
    ky = -ks * cc * xe + np.sin(sig)
    kth = -0.8 * te
    rates = fd(traj.errs[:, :3])
    rates[:, 2] = fd(np.unwrap(traj.errs[:, 2]))
    for got, k in zip(rates.T, (kx, ky, kth)):
        scale = np.max(np.abs(k * v))
        assert scale > 1e-3
        assert np.max(np.abs(got - k * v)) < 1e-8 * scale
    # the general (2a)-(2c) with the inputs s_dot, psi_e, omega_b
    sdot, psi_e, om = ks * v, e[:, 3], interior(traj.kb) * v
    np.testing.assert_allclose(rates[:, 0], sdot * (cc * ye - 1.0) + v * np.cos(psi_e), rtol=0, atol=1e-10)
    np.testing.assert_allclose(rates[:, 1], -sdot * cc * xe - v * np.sin(psi_e), rtol=0, atol=1e-10)
    np.testing.assert_allclose(rates[:, 2], hs[:, 1] * sdot - om, rtol=0, atol=1e-10)


def test_velocity_turn_and_yaw_change(traj):
    """(10b)/(15a): psi_v_dot = kv v; (16): kb_dot = kb' v with k3 (and not with k2);
    (10a): omega_b_dot = kb' v^2 + kb v_dot."""
    v, vd = interior(traj.v), interior(traj.v_dot)
    kv, kb, kbp = interior(traj.kv), interior(traj.kb), interior(traj.kbp)
    psi_rate = fd(np.unwrap(traj.psi_v))
    scale = np.max(np.abs(kv * v))
    assert np.max(np.abs(psi_rate - kv * v)) < 1e-8 * scale
    kb_rate = fd(traj.kb)
    scale = np.max(np.abs(kbp * v))
    err_k3 = np.max(np.abs(kb_rate - kbp * v))
    assert err_k3 < 1e-8 * scale
    # the printed (16), k2 k_theta in place of k3 k_theta, k_theta = -k3 theta_e
    kth = -0.8 * interior(traj.errs[:, 2])
    kbp_printed = kbp + (0.6 - 0.8) * kth
    err_k2 = np.max(np.abs(kb_rate - kbp_printed * v))
    assert err_k2 > 1e-3 * scale
    assert err_k2 > 1e4 * err_k3
    om_rate = fd(traj.kb * traj.v)
    np.testing.assert_allclose(om_rate, kbp * v**2 + kb * vd, rtol=0, atol=1e-8 * np.max(np.abs(om_rate)))


def test_wheel_speed_12a(traj):
    """|r_i_dot| = v sqrt(D_i) for every wheel (contact point finite-differenced)."""
    vx, vy = fd(traj.rx), fd(traj.ry)
    speed = np.hypot(vx, vy)
    expect = interior(traj.v)[:, None] * interior(traj.drive)
    assert np.max(np.abs(speed / expect - 1.0)) < 1e-8


def test_wheel_direction_11(traj):
    """phi_i = atan2(w_i): the body-frame direction of the contact point's velocity."""
    vx, vy = fd(traj.rx), fd(traj.ry)
    th = interior(traj.z[:, 2])[:, None]
    bx = np.cos(th) * vx + np.sin(th) * vy
    by = -np.sin(th) * vx + np.cos(th) * vy
    phi_fd = np.arctan2(by, bx)
    w = interior(traj.dirs)
    phi = np.arctan2(w[..., 1], w[..., 0])
    assert np.max(np.abs(wrap(phi_fd - phi))) < 1e-8
    # and the body-frame velocity itself is v w_i (8b)
    v = interior(traj.v)[:, None]
    np.testing.assert_allclose(bx, v * w[..., 0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(by, v * w[..., 1], rtol=0, atol=1e-10)


def test_steering_rate_12b(traj):
    """phi_i_dot = v N_i / D_i, and the general (9b), for every wheel (v_dot != 0)."""
    w = traj.dirs
    phi = np.unwrap(np.arctan2(w[..., 1], w[..., 0]), axis=0)
    rate = fd(phi)
    v = interior(traj.v)[:, None]
    expect = v * interior(traj.steer)
    scale = np.max(np.abs(expect), axis=0)
    assert np.all(scale > 0.05)
    assert np.all(np.max(np.abs(rate - expect), axis=0) < 1e-7 * scale)
    # the steering angle of the finite-differenced contact velocity turns at the same rate
    th = traj.z[:, 2][:, None]
    vx, vy = fd(traj.rx), fd(traj.ry)
    ith = interior(th)
    phi_b = np.unwrap(np.arctan2(-np.sin(ith) * vx + np.cos(ith) * vy, np.cos(ith) * vx + np.sin(ith) * vy), axis=0)
    rate_b = (phi_b[0:-4 * M] - 8 * phi_b[M:-3 * M] + 8 * phi_b[3 * M:-M] - phi_b[4 * M:]) / (12 * H)
    expect_b = expect[2 * M:-2 * M]
    assert np.all(np.max(np.abs(rate_b - expect_b), axis=0) < 1e-5 * scale)
    # (9b) with eta_i = alpha - lambda_i, the angle FROM l_i TO v_hat
    vd = interior(traj.v_dot)[:, None]
    om = interior(traj.kb)[:, None] * v
    om_dot = fd(traj.kb * traj.v)[:, None]
    om_v = fd(np.unwrap(traj.psi_v))[:, None]
    alpha = interior(traj.psi_v - traj.z[:, 2])[:, None]
    l = np.array(WHEELS)
    ln, lam = np.hypot(l[:, 0], l[:, 1])[None, :], np.arctan2(l[:, 1], l[:, 0])[None, :]
    eta = alpha - lam
    vi2 = v**2 + om**2 * ln**2 + 2 * v * om * ln * np.sin(eta)
    np.testing.assert_allclose(vi2, (v * interior(traj.drive)) ** 2, rtol=1e-12)
    general = (ln * (om_dot * v - vd * om) * np.cos(eta) + v * (om_v - om) * (v + ln * om * np.sin(eta))) / vi2
    assert np.all(np.max(np.abs(rate - general), axis=0) < 1e-7 * scale)
    # the other orientation of eta (from v_hat to l_i) breaks |v_i| (docs/controller.md, Wheels)
    wrong = v**2 + om**2 * ln**2 - 2 * v * om * ln * np.sin(eta)
    assert np.max(np.abs(np.sqrt(wrong) - v * interior(traj.drive))) > 0.1 * np.max(v * interior(traj.drive))


# -- (e) the speed selection (13) ------------------------------------------------------------
def eta_form_rates(wheels, tm, theta: float, v: float):
    """|v_i| [m/s] and |phi_i_dot| [rad/s] at base speed v from (9a), (9b) with
    v_dot = 0: omega_b = kb v, omega_v = kv v, omega_b_dot = kb' v^2."""
    om, om_v, om_dot = tm.yaw * v, tm.velocity_turn * v, tm.yaw_change * v * v
    alpha = tm.velocity_direction - theta
    speeds, steer = [], []
    for lx, ly in wheels:
        ln, eta = math.hypot(lx, ly), alpha - math.atan2(ly, lx)
        vi2 = v * v + om * om * ln * ln + 2.0 * v * om * ln * math.sin(eta)
        speeds.append(math.sqrt(max(vi2, 0.0)))
        num = ln * om_dot * v * math.cos(eta) + v * (om_v - om) * (v + ln * om * math.sin(eta))
        steer.append(abs(num) / vi2)
    return np.array(speeds), np.array(steer)


def brute_force_speed(wheels, tm, theta, vmax, phimax, v_hi=1e3, iters=200):
    """Largest v with every |v_i| <= vmax and |phi_i_dot| <= phimax, by bisection."""
    def ok(v):
        sp, st = eta_form_rates(wheels, tm, theta, v)
        return np.all(sp <= vmax) and np.all(st <= phimax)
    lo, hi = 0.0, v_hi
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        if hi - lo <= 1e-15 * hi:
            break
    return lo


@pytest.mark.parametrize("seed", range(4))
def test_speed_selection_is_the_largest_admissible(seed):
    rng = np.random.default_rng(seed)
    if seed == 0:
        wheels = WHEELS
    else:
        n = int(rng.integers(2, 7))
        wheels = tuple(map(tuple, rng.uniform(-0.6, 0.6, size=(n, 2))))
    vmax, phimax = float(rng.uniform(0.05, 1.0)), float(rng.uniform(0.2, 2.0))
    robot = Robot(wheels, 0.1, vmax, phimax)
    gains = Gains(float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.2, 1.0)),
                  float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.02, 0.2)))
    heading = SmoothstepHeading(float(rng.uniform(-1, 1)), float(rng.uniform(-7, 7)), PATH.length)
    checked = 0
    steer_limited = 0
    for _ in range(60):
        s = float(rng.uniform(0.0, PATH.length))
        f = PATH.frame(s)
        pose = Pose2d(f.x + rng.uniform(-0.2, 0.2), f.y + rng.uniform(-0.2, 0.2),
                      float(rng.uniform(-np.pi, np.pi)))
        tm = control_terms(pose, f, heading.evaluate(s, f), gains)
        wr = wheel_rates(wheels, tm, pose.theta)
        if min(wr.drive) ** 2 < 1e-6:
            continue  # too near a singularity for the eta form to be accurate
        rates = UnitRates(wr.drive, wr.steer)
        bounds = robot_bounds(robot)
        v = min(b.max_base_speed(rates) for b in bounds)
        assert v == admissible_speed(bounds, rates)
        ref = brute_force_speed(wheels, tm, pose.theta, vmax, phimax, v_hi=100.0 * vmax / min(wr.drive))
        assert v == pytest.approx(ref, rel=1e-9)
        # 2n candidates: the minimum is the same
        cands = [vmax / d for d in wr.drive] + [phimax / abs(r) for r in wr.steer if r != 0.0]
        assert v == pytest.approx(min(cands), rel=1e-15)
        # at v: one actuator exactly at its bound, none above
        sp, st = eta_form_rates(wheels, tm, pose.theta, v)
        ratio = np.concatenate([sp / vmax, st / phimax])
        assert np.max(ratio) == pytest.approx(1.0, abs=1e-9)
        assert np.all(ratio <= 1.0 + 1e-9)
        steer_limited += int(np.argmax(ratio) >= len(wheels))
        checked += 1
    assert checked >= 50
    assert 0 < steer_limited < checked  # both kinds of bound are active somewhere


def test_bounds_inverse_closed_forms():
    """(12a), (12b): each bound alone gives the v that puts its worst actuator at the limit."""
    rates = UnitRates((1.2, 0.7, 2.5), (0.3, -4.0, 1.1))
    assert DriveSpeedBound(0.5).max_base_speed(rates) == pytest.approx(0.5 / 2.5)
    assert SteerRateBound(2.0).max_base_speed(rates) == pytest.approx(2.0 / 4.0)
    assert SteerRateBound(2.0).max_base_speed(UnitRates((1.0,), (0.0,))) == math.inf


class PerWheelDriveBound:
    """A bound the follower knows nothing about: a different drive limit per wheel."""

    def __init__(self, limits):
        self.limits = limits

    def max_base_speed(self, rates):
        return min(lim / d if d > 0.0 else math.inf for lim, d in zip(self.limits, rates.drive))


def test_uniform_limits_split():
    from steerpath.bounds import BaseSpeedBound, uniform_limits

    custom = PerWheelDriveBound([1.0, 2.0])
    drive, steer, base, others = uniform_limits(
        [DriveSpeedBound(0.5), SteerRateBound(2.0), DriveSpeedBound(0.3), custom, BaseSpeedBound(0.7)])
    assert (drive, steer, base) == (0.3, 2.0, 0.7)
    assert others == (custom,)
    assert uniform_limits([custom])[:3] == (math.inf, math.inf, math.inf)

    class WithMargin(DriveSpeedBound):  # overrides max_base_speed: no longer the uniform limit
        def max_base_speed(self, rates):
            return 0.8 * super().max_base_speed(rates)

    class Renamed(SteerRateBound):  # inherits it: still the uniform limit
        pass

    margin, renamed = WithMargin(0.5), Renamed(1.5)
    drive, steer, _, others = uniform_limits([margin, renamed])
    assert (drive, steer, others) == (math.inf, 1.5, (margin,))


@pytest.mark.parametrize("seed", range(3))
def test_commanded_speed_is_the_min_over_every_bound(seed):
    """The follower's own speed choice (peak rates for the uniform bounds, max_base_speed for
    the others) equals min over all bounds of max_base_speed at the first command's state."""
    from steerpath import PathFollower
    from steerpath.bounds import BaseSpeedBound

    rng = np.random.default_rng(100 + seed)
    robot = Robot(WHEELS, 0.1, 0.05, 0.4)
    gains = Gains(1.0, 0.5, 1.0, 0.05)
    for _ in range(20):
        limits = rng.uniform(0.01, 0.08, size=4).tolist()
        bounds = [DriveSpeedBound(float(rng.uniform(0.03, 0.08))), SteerRateBound(float(rng.uniform(0.1, 0.6))),
                  PerWheelDriveBound(limits), BaseSpeedBound(float(rng.uniform(0.02, 0.1)))]
        follower = PathFollower(robot, PATH, HEADING, gains, bounds=bounds, look_ahead=False, catch_up=False)
        f = PATH.frame(0.0)
        pose = Pose2d(f.x + rng.uniform(-0.1, 0.1), f.y + rng.uniform(-0.1, 0.1), float(rng.uniform(-1, 1)))
        cmd = follower.update(pose, 0.01)
        tm = control_terms(pose, f, HEADING.evaluate(math.nextafter(0.0, 1.0), f), gains)
        wr = wheel_rates(WHEELS, tm, pose.theta)
        expected = min(b.max_base_speed(UnitRates(wr.drive, wr.steer)) for b in bounds)
        assert cmd.base_speed == pytest.approx(expected, rel=1e-12)
        assert all(abs(sp) <= lim * (1 + 1e-12) for sp, lim in zip(cmd.speeds, limits))
