"""Measurements of a finished run from its poses alone (no controller formulas)."""

from __future__ import annotations

import numpy as np


def contact_points(robot, x, y, theta) -> np.ndarray:
    """World positions [m] of every steering axis, shape (rows, n, 2), for pose arrays.

    ``robot``: a :class:`~steerpath.robot.Robot` (its ``wheels``, body frame). ``x``, ``y``
    [m], ``theta`` [rad]: arrays of world poses of the reference point, one per row.
    """
    lx = np.array([w[0] for w in robot.wheels])
    ly = np.array([w[1] for w in robot.wheels])
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    return np.stack([x[:, None] + c * lx - s * ly, y[:, None] + s * lx + c * ly], axis=-1)


def measured_rates(robot, t, x, y, theta, min_motion: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Wheel ground speeds [m/s] per period and steering rates [rad/s] between periods,
    by finite differences of poses (x, y, theta) [m, m, rad] at times t [s] (arrays, one
    entry per logged row) of ``robot`` (its ``wheels`` and ``max_drive_speed``).

    Speed: |r_i(t_k+1) - r_i(t_k)| / (t_k+1 - t_k). Steering angle over a period: the
    direction of that displacement in the body frame at the mid-period heading, modulo pi
    (a wheel's axis; a reversal of the drive is not a steering motion). The rate between two
    periods is the wrapped difference over the time between their midpoints, NaN where a
    wheel moved less than ``min_motion * max_drive_speed * dt`` in either period (direction
    undefined), and with wheel reversal also where it moved less than wheels.ICR_ZONE times
    as far as the reference point did: the follower may steer such a wheel along its pass
    next to the ICR rather than after its track (docs/controller.md, "Singularities"), and
    it scrubs at most that little.
    """
    from .wheels import ICR_ZONE

    t, x, y, theta = (np.asarray(a, dtype=float) for a in (t, x, y, theta))
    r = contact_points(robot, x, y, theta)
    dr = np.diff(r, axis=0)
    dt = np.diff(t)[:, None]
    speed = np.hypot(dr[..., 0], dr[..., 1]) / dt
    th_mid = 0.5 * (theta[1:] + theta[:-1])[:, None]
    phi = np.arctan2(dr[..., 1], dr[..., 0]) - th_mid
    dphi = np.diff(phi, axis=0)
    dphi = (dphi + 0.5 * np.pi) % np.pi - 0.5 * np.pi
    moving = speed > min_motion * robot.max_drive_speed
    if robot.wheel_reversal:
        moving &= speed > ICR_ZONE * (np.hypot(np.diff(x), np.diff(y)) / np.diff(t))[:, None]
    ok = moving[1:] & moving[:-1]
    gap = 0.5 * (dt[1:] + dt[:-1])
    rate = np.where(ok, np.abs(dphi) / gap, np.nan)
    return speed, rate


def pose_measured_rates(result, min_motion: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """:func:`measured_rates` of a :class:`~steerpath.sim.SimulationResult`'s logged poses.

    ``result``: the finished run; ``min_motion``: as in :func:`measured_rates` [-].
    """
    d = result.data
    return measured_rates(result.robot, d[:, 0], d[:, 1], d[:, 2], d[:, 3], min_motion)


def peak_ratios(robot, rows: np.ndarray) -> dict:
    """Largest pose-measured drive-speed and steering-rate ratios to the robot's bounds
    over consecutive log ``rows`` (t, x, y, theta first)."""
    if len(rows) < 3:
        return {"drive": 0.0, "steer": 0.0}
    speed, rate = measured_rates(robot, rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3])
    steer = np.nanmax(rate) if np.any(np.isfinite(rate)) else 0.0
    return {"drive": float(speed.max() / robot.max_drive_speed),
            "steer": float(steer / robot.max_steer_rate)}


def command_steps(t, values, before: np.ndarray | None = None, last_period: float | None = None) -> np.ndarray:
    """|change| per second of logged commands ``values`` (rows, n), row k in force from its time
    ``t`` [s] to the next row's: |values_k - values_k-1| / (t_k+1 - t_k), every change over the
    period of the command it leads to (what the follower budgets and the kinematic plant
    executes: an actuator ramping to each command within the period it is in force; with a
    fixed period the same as over the period before, and under period jitter the one that
    tells whether the actuators could follow). The first row is compared with ``before``
    (default: at rest, zeros); the last row's period is ``last_period`` [s] (default the one
    before it; a single row without it: 0). Shape (rows, n)."""
    t = np.asarray(t, dtype=float)
    values = np.asarray(values, dtype=float)
    if not len(t):
        return np.zeros_like(values)
    start = np.zeros(values.shape[1]) if before is None else np.asarray(before, dtype=float)
    gaps = np.diff(t)
    last = last_period if last_period is not None else (gaps[-1] if len(gaps) else 0.0)
    gap = np.append(gaps, last)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.abs(np.diff(np.vstack([start[None, :], values]), axis=0)) / gap
    return np.where(gap > 0.0, out, 0.0)


#: relative excess over |rate| below which a set-point's demand is rounding, not a jump
SETPOINT_ROUNDING = 1e-9


def setpoint_steer_rates(t, angles, rates, first: bool = True) -> np.ndarray:
    """The steering rate [rad/s] each wheel's commands ask of it over each period, from
    logged rows: times ``t`` [s] (m,), angle set-points ``angles`` [rad] and steering rates
    ``rates`` [rad/s] (m, n), row k in force from t_k to t_k+1. Over period k the set-point
    goes to e_k = angles_k + rates_k (t_k+1 - t_k); the demand is |e_k - e_k-1| (wrapped to
    a turn) / (t_k+1 - t_k), which is |rates_k| where the angles continue where the last
    period ended, and more where they jump (a command that sets angles without rates, as
    WPILib's module states do). ``first``: row 0 is the run's first, whose wheels start
    aligned with it (e_-1 = angles_0); else row 0 is context only. Returns the demands of
    periods 0 (1 when not ``first``) to m - 2, shape (periods, n); a demand within
    SETPOINT_ROUNDING (relative) of |rates_k| is |rates_k| (rounding in the angles' sums)."""
    t = np.asarray(t, dtype=float)
    angles = np.asarray(angles, dtype=float)
    rates = np.asarray(rates, dtype=float)
    if len(t) < 2:
        return np.zeros((0, angles.shape[1] if angles.ndim == 2 else 0))
    period = np.diff(t)[:, None]
    ends = angles[:-1] + rates[:-1] * period
    before = np.vstack([angles[:1], ends[:-1]]) if first else ends[:-1]
    now, gap, rate = (ends, period, rates[:-1]) if first else (ends[1:], period[1:], rates[1:-1])
    step = (now - before + np.pi) % (2.0 * np.pi) - np.pi
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(gap > 0.0, np.abs(step) / gap, 0.0)
    rate = np.abs(rate)
    return np.where(out > rate * (1.0 + SETPOINT_ROUNDING) + 1e-12, out, rate)


def motion_across_wheels(result) -> tuple[np.ndarray, np.ndarray]:
    """How far [m] each steering axis of ``result`` (a
    :class:`~steerpath.sim.SimulationResult`) moved across its commanded angle in each
    period, from the logged poses and angles (rows - 1, n), and how far the reference point
    Q moved (rows - 1,): a wheel's slip, the part of its motion its heading does not take."""
    x, y, th = result.column("x"), result.column("y"), result.column("theta")
    r = contact_points(result.robot, x, y, th)
    dx, dy = np.diff(r[..., 0], axis=0), np.diff(r[..., 1], axis=0)
    c, s = np.cos(th[:-1])[:, None], np.sin(th[:-1])[:, None]
    along = np.arctan2(-s * dx + c * dy, c * dx + s * dy)  # its direction in the body frame
    across = np.hypot(dx, dy) * np.abs(np.sin(along - result.wheel_columns("phi")[:-1]))
    return across, np.hypot(np.diff(x), np.diff(y))


def command_accelerations(result) -> tuple[np.ndarray, np.ndarray]:
    """Each wheel's commanded drive acceleration [m/s^2] and steering acceleration [rad/s^2]
    at every row of ``result`` (a :class:`~steerpath.sim.SimulationResult`): the change of
    its speed and steering-rate commands from the previous row (the first from rest), per
    second of the row's own period (:func:`command_steps`), shape (rows, n) each."""
    t = result.column("t")
    last = result.dt if len(t) == 1 else None
    return (command_steps(t, result.wheel_columns("speed"), last_period=last),
            command_steps(t, result.wheel_columns("steer_rate"), last_period=last))


def measured_bound_ratios(result) -> dict:
    """Largest pose-measured drive-speed and steering-rate ratios to the bounds [-] over the
    logged poses of ``result`` (a :class:`~steerpath.sim.SimulationResult`), as
    :func:`peak_ratios`."""
    return peak_ratios(result.robot, result.data)
