"""Steering-angle limits on the examples: T without limits, with them, and the unwinding stops
(re-orientations away from the path's corners), with velocity bounds only and with
acceleration bounds (0.05 m/s^2 and 0.5 rad/s^2 per wheel), each wheel's branch chosen ahead
(steerpath.branches). make bench appends the table to benchmarks/RESULTS.md (:func:`section`).

    .venv/bin/python benchmarks/angle_limits.py
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from report import intro
from steerpath import simulate
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
CASES = (("imoro_demo", (-math.pi, math.pi)), ("corner", (-math.pi, math.pi)),
         ("straight_spin", (-2.0, 2.0)), ("bezier_spin", (-1.0, 3.0)))
ACCEL = {"max_drive_accel": 0.05, "max_steer_accel": 0.5}


def _run(sc, robot):
    res = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    corners = [j.s for j in sc.path.junctions if abs(j.turn) > 1e-9]
    s, modes = res.column("s"), res.modes
    unwinding = sum(1 for k in range(1, len(modes)) if modes[k] == "reorient" and modes[k - 1] != "reorient"
                    and all(abs(float(s[k]) - c) > 1e-9 for c in corners))
    phi = res.wheel_columns("phi")
    return res, unwinding, float(phi.min()), float(phi.max())


def table() -> list[str]:
    lines = ["| example | limits [rad] | bounds | T, no limits [s] | T, limits [s] | unwinding stops | "
             "angles [rad] | accel. ratios drive / steer | reached |", "|---|---|---|---|---|---|---|---|---|"]
    for name, limits in CASES:
        sc = load_scenario(ROOT / "examples" / f"{name}.toml")
        for label, extra in (("velocity", {}), ("acceleration", ACCEL)):
            free = dataclasses.replace(sc.robot, **extra)
            res0, _, _, _ = _run(sc, free)
            res, unwinding, lo, hi = _run(sc, dataclasses.replace(free, steer_angle_limits=limits))
            s = res.summary()
            accel = (f"{s['max_drive_accel_ratio']:.4f} / {s['max_steer_accel_ratio']:.4f}" if extra else "–")
            lines.append(f"| {name} | [{limits[0]:.3g}, {limits[1]:.3g}] | {label} | {res0.traversal_time:.2f} | "
                         f"{res.traversal_time:.2f} | {unwinding} | {lo:.3f} … {hi:.3f} | {accel} | "
                         f"{'yes' if res.reached_end else 'no'} |")
    return lines


def section() -> str:
    return "\n".join(["## Steering-angle limits", "", intro(__doc__), "", *table()]) + "\n"


if __name__ == "__main__":
    print("\n".join(table()))
