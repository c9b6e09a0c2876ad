"""The plan's pieces against direct computations: the period minimum of the first-order
bound (a sparse-table range minimum) against a loop, and the prediction's refinement (no
accepted step over which the speed bound changes by more than REFINE, unless it is as short
as allowed or lands on a stop)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import steerpath.prediction as prediction
from steerpath import PathFollower, Robot
from steerpath.horizon import period_minimum
from steerpath.pathplanner import load_pathplanner

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "pathplanner"


def _brute_period_minimum(d, x_max, x, dt):
    out = np.empty(len(d))
    for k in range(len(d)):
        reach = d[k] + math.sqrt(max(x[k], 0.0)) * dt
        out[k] = min(x_max[j] for j in range(k, len(d)) if j == k or d[j] < reach)
    return out


def test_period_minimum_is_the_least_bound_a_period_reaches():
    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(1, 80))
        d = np.cumsum(rng.choice([1e-4, 1e-3, 1e-2, 0.1], n) * rng.uniform(0.1, 1.0, n)) - 1e-4
        x_max = rng.uniform(0.0, 20.0, n) * rng.choice([1e-3, 1.0], n)
        x = x_max * rng.uniform(0.0, 1.0, n)
        dt = float(rng.choice([0.001, 0.01, 0.02, 0.1]))
        np.testing.assert_array_equal(period_minimum(d, x_max, x, dt), _brute_period_minimum(d, x_max, x, dt))


def test_no_prediction_step_jumps_the_speed_bound(monkeypatch):
    """Every prediction of the PathPlanner route with the steering spike (its bound dips from
    2.3 to 0.067 m/s within 5 cm): between two nodes of a stretch the speed bound at the nodes
    changes by at most REFINE, or the step is step / 64 (to rounding), and some node lies in
    the dip (below 0.2 m/s)."""
    pp = load_pathplanner(FIXTURES / "RotateThrough2025.path")
    w = 0.2794
    robot = Robot([[w, w], [-w, w], [-w, -w], [w, -w]], 0.0508, 4.5, 12.0, max_drive_accel=8.0,
                  **pp.chassis_limits())
    follower = PathFollower(robot, pp.path(), pp.heading())
    seen = []
    run = prediction.Predictor.run

    def recorded(self, *args, **kw):
        out = run(self, *args, **kw)
        seen.append((args[7], out))
        return out

    monkeypatch.setattr(prediction.Predictor, "run", recorded)
    from steerpath.sim import simulate

    res = simulate(robot, pp.path(), pp.heading(), dt=0.02, t_max=30.0, controller=follower)
    assert res.reached_end and len(seen) >= 2
    speed = follower.constraints.speed_from_peaks
    lowest = math.inf
    for step, pred in seen:
        p = pred.profile
        v = np.array([speed(list(np.abs(dr)), list(st), float(np.abs(dr).max()), float(np.abs(st).max()))
                      for dr, st in zip(p.drive, p.steer)])
        stops = {k for k, _ in pred.stops}
        for k in range(len(v) - 1):
            if k + 1 in stops:
                continue
            h = p.d[k + 1] - p.d[k]
            assert abs(v[k + 1] - v[k]) <= prediction.REFINE * max(v[k], v[k + 1]) or h <= step / 64 * (1 + 1e-9)
        lowest = min(lowest, v.min())
    assert lowest < 0.2
