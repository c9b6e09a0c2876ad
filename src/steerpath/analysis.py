"""Measurements of a finished run from its poses alone (no controller formulas)."""

from __future__ import annotations

import numpy as np


def contact_points(robot, x, y, theta) -> np.ndarray:
    """World positions of every steering axis, shape (rows, n, 2), for pose arrays."""
    lx = np.array([w[0] for w in robot.wheels])
    ly = np.array([w[1] for w in robot.wheels])
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    return np.stack([x[:, None] + c * lx - s * ly, y[:, None] + s * lx + c * ly], axis=-1)


def pose_measured_rates(result, min_motion: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Wheel ground speeds [m/s] per period and steering rates [rad/s] between periods,
    by finite differences of the simulated poses.

    Speed: |r_i(t+dt) - r_i(t)| / dt. Steering angle over a period: direction of that
    displacement in the body frame at the mid-period heading, modulo pi (a wheel's axis;
    a reversal of the drive is not a steering motion). The rate between two periods is
    the wrapped difference over dt, NaN where a wheel moved less than
    ``min_motion * max_drive_speed * dt`` in either period (direction undefined).
    """
    d = result.data
    dt = result.dt
    x, y, th = d[:, 1], d[:, 2], d[:, 3]
    r = contact_points(result.robot, x, y, th)
    dr = np.diff(r, axis=0)
    speed = np.hypot(dr[..., 0], dr[..., 1]) / dt
    th_mid = 0.5 * (th[1:] + th[:-1])[:, None]
    phi = np.arctan2(dr[..., 1], dr[..., 0]) - th_mid
    dphi = np.diff(phi, axis=0)
    dphi = (dphi + 0.5 * np.pi) % np.pi - 0.5 * np.pi
    moving = speed > min_motion * result.robot.max_drive_speed
    ok = moving[1:] & moving[:-1]
    rate = np.where(ok, np.abs(dphi) / dt, np.nan)
    return speed, rate


def measured_bound_ratios(result) -> dict:
    """Largest pose-measured drive-speed and steering-rate ratios to the robot's bounds."""
    if len(result.data) < 3:
        return {"drive": 0.0, "steer": 0.0}
    speed, rate = pose_measured_rates(result)
    steer = np.nanmax(rate) if np.any(np.isfinite(rate)) else 0.0
    return {"drive": float(speed.max() / result.robot.max_drive_speed),
            "steer": float(steer / result.robot.max_steer_rate)}
