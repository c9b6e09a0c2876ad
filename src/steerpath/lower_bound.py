"""The exact minimum traversal time T* at zero tracking error, from geometry alone.

At zero error the whole robot configuration is a function of s (MATH.md section 11).
Wheel i's contact point is r_i(s) = P(s) + R(theta_d(s)) l_i and its steering angle is
phi_i(s) = atan2(dr_i/ds) - theta_d(s). For any motion s(t) the wheel's ground speed is
|dr_i/ds| |s_dot| and its steering rate |dphi_i/ds| |s_dot|, so the bounds hold iff
|s_dot| <= v*(s) = min_i min(Vmax / |dr_i/ds|, phidot_max / |dphi_i/ds|), and
T* = integral ds / v*(s).

The discrete form used here needs none of the controller's closed forms: on a grid of
spacing ``ds`` each interval costs max_i max(|delta r_i| / Vmax, |delta phi_i| / phidot_max),
with delta r_i the chord of the contact point and delta phi_i the change of the wheel
direction between the grid nodes, taken modulo pi when wheels may reverse (modulo 2 pi
otherwise, so that an exact cusp of a wheel path costs the half turn pi / phidot_max).
Junctions add the stop-and-steer time, and spot turns, of the follower's state machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .analysis import contact_points
from .errors import check_number
from .heading import HeadingProfile
from .paths import Path
from .robot import Robot


@dataclass(frozen=True)
class LowerBound:
    """T* and its speed profile.

    time: T* [s], junction stops included.  length: L [m].  ds: grid spacing [m].
    s, speed: interval midpoints [m] and v*(s) there [m/s].
    junction_time: stop, re-orientation and spot-turn time at junctions [s].
    """

    time: float
    length: float
    ds: float
    s: np.ndarray
    speed: np.ndarray
    junction_time: float

    @property
    def min_speed(self) -> float:
        """Smallest v*(s) [m/s] over the path (junction stops not included)."""
        return float(self.speed.min())

    def to_dict(self) -> dict:
        """The scalar results as JSON-ready numbers (lower_bound_time, length, ds, min_speed,
        junction_time); the profile arrays are left out."""
        return {"lower_bound_time": self.time, "length": self.length, "ds": self.ds,
                "min_speed": self.min_speed, "junction_time": self.junction_time}


def _segment_samples(path: Path, heading: HeadingProfile, index: int, ds: float):
    """Grid s, heading theta_d and contact-point geometry on one segment."""
    seg = path.segments[index]
    start = path.segment_start(index)
    n = max(2, int(math.ceil(seg.length / ds)))
    s = start + np.linspace(0.0, seg.length, n + 1)
    nodes = s.tolist()  # Python floats: cheaper than numpy scalars in the scalar code below
    frame, evaluate = path.frame, heading.evaluate
    frames = [frame(v, index) for v in nodes]
    head = np.array([evaluate(v, f) for v, f in zip(nodes, frames)])
    return s, np.array(frames), head


def _wheel_geometry(robot: Robot, frames: np.ndarray, head: np.ndarray):
    """Contact points (m, n, 2) and wheel directions dr_i/ds (m, n, 2) at the grid nodes."""
    th, dth = head[:, 0:1], head[:, 1:2]
    r = contact_points(robot, frames[:, 0], frames[:, 1], head[:, 0])   # P + R(theta_d) l_i
    bx, by = r[..., 0] - frames[:, 0:1], r[..., 1] - frames[:, 1:2]     # R(theta_d) l_i
    psi = frames[:, 2:3]
    d = np.stack([np.cos(psi) - dth * by, np.sin(psi) + dth * bx], axis=-1)  # t_hat + theta_d' R J l_i
    return r, d, th


def _node_angles(d: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Body-frame wheel angles at the nodes; NaN where the wheel is exactly singular."""
    norm = np.hypot(d[..., 0], d[..., 1])
    phi = np.arctan2(d[..., 1], d[..., 0]) - theta
    return np.where(norm > 1e-12, phi, np.nan)


def _angle_steps(phi: np.ndarray, period: float) -> np.ndarray:
    """|change| of each wheel angle over each interval (m - 1, n), modulo ``period``.
    A singular node (NaN) is bridged: its neighbours' difference is put on the interval
    after it."""
    m, n = phi.shape
    steps = np.zeros((m - 1, n))
    for i in range(n):
        col = phi[:, i]
        ok = np.flatnonzero(~np.isnan(col))  # the regular nodes, in order
        if len(ok) < 2:
            continue
        diff = (col[ok[1:]] - col[ok[:-1]] + 0.5 * period) % period - 0.5 * period
        steps[ok[1:] - 1, i] = np.abs(diff)
    return steps


def _reorientation(a: np.ndarray, b: np.ndarray, period: float, rate: float) -> float:
    ok = ~(np.isnan(a) | np.isnan(b))
    if not ok.any():
        return 0.0
    diff = (b[ok] - a[ok] + 0.5 * period) % period - 0.5 * period
    return float(np.max(np.abs(diff)) / rate)


def lower_bound(robot: Robot, path: Path, heading: HeadingProfile, ds: float = 1e-4) -> LowerBound:
    """T* for ``robot`` on ``path`` with ``heading`` (grid spacing ``ds`` [m])."""
    ds = check_number(ds, "ds", "> 0")
    period = math.pi if robot.wheel_reversal else 2.0 * math.pi
    vmax, wmax = robot.max_drive_speed, robot.max_steer_rate
    total = 0.0
    junction_time = 0.0
    mids, speeds = [], []
    prev_end = None  # (angles, theta_d) at the end of the previous segment
    for index in range(len(path.segments)):
        s, frames, head = _segment_samples(path, heading, index, ds)
        r, d, th = _wheel_geometry(robot, frames, head)
        phi = _node_angles(d, th)
        dr = np.hypot(*np.moveaxis(np.diff(r, axis=0), -1, 0))
        dphi = _angle_steps(phi, period)
        cost = np.maximum(dr / vmax, dphi / wmax).max(axis=1)
        total += float(cost.sum())
        mids.append(0.5 * (s[1:] + s[:-1]))
        speeds.append(np.diff(s) / cost)
        start = (phi[0], float(head[0, 0]))
        if prev_end is not None:
            junction_time += _junction_time(robot, prev_end, start, period)
        prev_end = (phi[-1], float(head[-1, 0]))
    total += junction_time
    return LowerBound(total, path.length, ds, np.concatenate(mids), np.concatenate(speeds), junction_time)


def _junction_time(robot: Robot, left, right, period: float) -> float:
    """Stop-and-steer (and spot-turn) time between two segments' wheel configurations."""
    (phi_l, th_l), (phi_r, th_r) = left, right
    wmax = robot.max_steer_rate
    jump = th_r - th_l
    if abs(jump) <= 1e-9:
        return _reorientation(phi_l, phi_r, period, wmax)
    sign = 1.0 if jump > 0 else -1.0
    setup = np.array([math.atan2(sign * lx, -sign * ly) for lx, ly in robot.wheels])
    setup = np.where(np.hypot(*np.array(robot.wheels).T) > 0, setup, np.nan)
    turn = abs(jump) / (robot.max_drive_speed / robot.max_wheel_distance)
    return (_reorientation(phi_l, setup, period, wmax) + turn
            + _reorientation(setup, phi_r, period, wmax))


def closed_form_time(robot: Robot, path: Path, heading: HeadingProfile, ds: float = 1e-4) -> float:
    """The controller's speed selection (eqs. 12a, 12b, 13) integrated along the zero-error
    path, T = integral ds / v(s) by the midpoint rule, junction stops excluded. A second,
    independent derivation of T* on smooth paths (see :func:`lower_bound`).

    ``robot``: wheel layout and bounds; ``heading``: the desired heading profile; ``ds``: the
    largest midpoint step [m]. Returns T [s].
    """
    from .bounds import UnitRates, admissible_speed, robot_bounds
    from .commands import Gains
    from .feedback import control_terms
    from .geometry import Pose2d
    from .wheels import wheel_rates

    bounds = robot_bounds(robot)
    gains = Gains()
    total = 0.0
    for index, seg in enumerate(path.segments):
        start = path.segment_start(index)
        n = max(2, int(math.ceil(seg.length / ds)))
        h = seg.length / n
        for k in range(n):
            s = start + (k + 0.5) * h
            f = path.frame(s, index)
            hd = heading.evaluate(s, f)
            pose = Pose2d(f.x, f.y, hd.theta)
            terms = control_terms(pose, f, hd, gains)
            rates = wheel_rates(robot.wheels, terms, pose.theta)
            v = admissible_speed(bounds, UnitRates(rates.drive, rates.steer))
            total += h / v
    return total


__all__ = ["LowerBound", "closed_form_time", "lower_bound"]
