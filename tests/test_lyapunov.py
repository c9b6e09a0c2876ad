"""Lyapunov function V = (xe^2 + ye^2 + theta_e^2) / 2 along closed loops (docs/controller.md, Control laws).

A continuous-time closed loop is integrated here with RK4 from the controller's laws
(``control_terms``); the errors are recomputed from pose and path frame by the test.
The printed (4c), psi_v = psi_t - sigma, is run as a test of the test: it must break
monotonicity. Finally the real discrete simulator must converge from an offset start.
SI units; world frame x, y, CCW angles.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from steerpath import Arc, Bezier, LinearHeading, Path, Pose2d, Robot, SmoothstepHeading, simulate
from steerpath.follower import Gains, control_terms

K1, K2, K3, EPS = 1.3, 0.6, 0.8, 0.07
GAINS = Gains(along_track=K1, approach_sine=K2, heading=K3, boundary_layer=EPS)
# tight arc-length table, so that Cc = dpsi_t/ds to ~1e-10 (see test_closed_forms.py)
BEZIER = Path([Bezier([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 2.0]], tolerance=1e-12)])
ARC = Path([Arc((0.0, 0.0), 0.4, 1.0, 2.6)])
CASES = {
    "bezier": (BEZIER, SmoothstepHeading(0.0, 2.0 * math.pi, BEZIER.length)),
    "arc": (ARC, LinearHeading(0.5, -1.0, ARC.length)),
}
DT = 2e-3  # [s]; v ~ 0.5 m/s: about 1 mm of travel per step


def base_speed(t: float) -> float:
    """v(t) [m/s], varying so that v_dot != 0 (the state curve does not depend on v)."""
    return 0.5 * (1.0 + 0.4 * math.sin(1.7 * t))


def errors(path, heading, z) -> tuple[float, float, float]:
    """(xe, ye, theta_e) of state z = (x, y, theta, s), computed from (1a)-(1b)."""
    f = path.frame(z[3])
    c, s = math.cos(f.tangent_angle), math.sin(f.tangent_angle)
    dx, dy = z[0] - f.x, z[1] - f.y
    te = (heading.evaluate(z[3], f).theta - z[2] + math.pi) % (2 * math.pi) - math.pi
    return c * dx + s * dy, -s * dx + c * dy, te


def closed_loop(path, heading, z0, t_end: float, printed_sign: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """RK4 of q_dot = v (cos psi_v, sin psi_v), theta_dot = kb v, s_dot = ks v.

    psi_v = psi_t + sigma (corrected 4c), or psi_t - sigma with ``printed_sign``.
    Stops early when the target comes within 5 cm of the path end."""
    def rhs(t, z):
        f = path.frame(z[3])
        tm = control_terms(Pose2d(z[0], z[1], z[2]), f, heading.evaluate(z[3], f), GAINS)
        psi_v = f.tangent_angle - tm.approach_angle if printed_sign else tm.velocity_direction
        v = base_speed(t)
        return np.array([v * math.cos(psi_v), v * math.sin(psi_v), tm.yaw * v, tm.progress * v])

    z = np.array(z0, dtype=float)
    out, ts = [z], [0.0]
    t = 0.0
    while t < t_end and 0.0 <= z[3] < path.length - 0.05:
        k1 = rhs(t, z)
        k2 = rhs(t + 0.5 * DT, z + 0.5 * DT * k1)
        k3 = rhs(t + 0.5 * DT, z + 0.5 * DT * k2)
        k4 = rhs(t + DT, z + DT * k3)
        z = z + DT / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += DT
        out.append(z)
        ts.append(t)
    return np.array(ts), np.array(out)


def start_state(path, heading, s0, xe0, ye0, te0) -> list[float]:
    f = path.frame(s0)
    c, s = math.cos(f.tangent_angle), math.sin(f.tangent_angle)
    return [f.x + c * xe0 - s * ye0, f.y + s * xe0 + c * ye0, heading.evaluate(s0, f).theta - te0, s0]


def lyapunov(path, heading, z) -> tuple[np.ndarray, np.ndarray]:
    e = np.array([errors(path, heading, zk) for zk in z])
    return 0.5 * np.sum(e**2, axis=1), e


def random_starts(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (float(rng.uniform(0.0, 0.4)), float(rng.uniform(-0.3, 0.3)),
               float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-1.0, 1.0)))


@pytest.mark.parametrize("case,seed", [("bezier", 11), ("arc", 12)])
def test_lyapunov_non_increasing_and_its_rate(case, seed):
    path, heading = CASES[case]
    for start in random_starts(seed, 3):
        t, z = closed_loop(path, heading, start_state(path, heading, *start), t_end=6.0)
        assert len(t) > 1000
        V, e = lyapunov(path, heading, z)
        assert np.max(np.diff(V)) <= 1e-13  # V never increases (integration error aside)
        assert V[-1] < 0.2 * V[0]
        # Vdot = -(k1 xe^2 + k2 ye^2 / (|ye| + eps) + k3 theta_e^2) v, by 4th-order differences
        vdot_fd = (V[:-4] - 8 * V[1:-3] + 8 * V[3:-1] - V[4:]) / (12 * DT)
        ei = e[2:-2]
        v = np.array([base_speed(x) for x in t[2:-2]])
        vdot = -(K1 * ei[:, 0] ** 2 + K2 * ei[:, 1] ** 2 / (np.abs(ei[:, 1]) + EPS) + K3 * ei[:, 2] ** 2) * v
        scale = np.max(np.abs(vdot))
        assert np.max(np.abs(vdot_fd - vdot)) < 1e-7 * scale
        # the heading error decays exactly like exp(-k3 d), d = distance travelled
        d = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(z[:, 0]), np.diff(z[:, 1])))])
        np.testing.assert_allclose(e[:, 2], e[0, 2] * np.exp(-K3 * d), rtol=0, atol=1e-6 * abs(e[0, 2]))


def test_printed_sign_of_4c_breaks_monotonicity():
    """psi_v = psi_t - sigma as printed: V rises and ye is pushed away from the path,
    while the corrected law from the same start converges (docs/controller.md, Control laws: the printed sign)."""
    path, heading = CASES["bezier"]
    for ye0 in (0.047, -0.03):
        z0 = start_state(path, heading, 0.0, 0.0, ye0, 0.0)
        _, z_bad = closed_loop(path, heading, z0, t_end=4.0, printed_sign=True)
        _, z_good = closed_loop(path, heading, z0, t_end=4.0)
        V_bad, e_bad = lyapunov(path, heading, z_bad)
        V_good, e_good = lyapunov(path, heading, z_good)
        assert np.max(np.diff(V_good)) <= 1e-13
        assert np.max(np.diff(V_bad)) > 1e-5          # the monotonicity check fails ...
        assert np.max(V_bad) > 10.0 * V_bad[0]        # ... by far
        assert np.max(np.abs(e_bad[:, 1])) > 3.0 * abs(ye0)
        assert abs(e_good[-1, 1]) < 0.01 * abs(ye0)
    # and with random starts, the printed sign fails the check every time
    for start in random_starts(5, 3):
        _, z_bad = closed_loop(path, heading, start_state(path, heading, *start), t_end=4.0, printed_sign=True)
        V_bad, _ = lyapunov(path, heading, z_bad)
        assert np.max(np.diff(V_bad)) > 1e-5


def test_discrete_simulator_converges():
    """steerpath.sim.simulate from an offset start: the errors shrink by far."""
    robot = Robot(((0.3275, 0.1675), (-0.3275, 0.1675), (-0.3275, -0.1675), (0.3275, -0.1675)),
                  wheel_radius=0.105, max_drive_speed=0.2, max_steer_rate=1.0)
    path = Path([Bezier([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 2.0]])])
    heading = SmoothstepHeading(0.0, math.pi, path.length)
    gains = Gains(along_track=2.0, approach_sine=0.7, heading=2.0, boundary_layer=0.05)
    res = simulate(robot, path, heading, gains, start=Pose2d(-0.10, -0.15, 0.2), dt=0.01, t_max=200.0)
    assert res.reached_end
    xe, ye, te = res.column("xe"), res.column("ye"), res.column("theta_e")
    e0 = np.array([xe[0], ye[0], te[0]])
    np.testing.assert_allclose(e0[:2], errors(path, heading, [-0.10, -0.15, 0.2, 0.0])[:2], atol=1e-12)
    assert np.linalg.norm(e0) > 0.2
    last = np.array([xe[-2], ye[-2], te[-2]])  # the last tracking row before the stop
    assert np.linalg.norm(last) < 0.02 * np.linalg.norm(e0)
    V = 0.5 * (xe**2 + ye**2 + te**2)
    assert np.max(V[len(V) // 2:]) < 0.01 * V[0]
    assert np.max(np.diff(V)) < 1e-6 * V[0]  # monotone up to the zero-order-hold effect
    summ = res.summary()
    assert summ["final_position_error"] < 0.01
    assert summ["final_heading_error"] < 0.01
