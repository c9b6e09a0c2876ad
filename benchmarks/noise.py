"""Pose noise on the iMoro demo (examples/imoro_demo.toml): 2 mm / 2 mrad of white noise on
the measured pose, without and with steerpath.filters.PoseFilter at a few gains, against the
clean run. Share: tracking periods whose largest steering-rate command is >= 90 % of its
bound. Max |ye|: the true cross-track error (the logged true pose against the path frame at
the target's s), once the target is past 10 % of the path. make bench appends the table to benchmarks/RESULTS.md (:func:`section`).

    .venv/bin/python benchmarks/noise.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from report import intro
from steerpath import Faults, PoseFilter, simulate
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
GAINS = (None, 0.05, 0.02, 0.01, 0.005)


def true_cross_track(path, x: float, y: float, s: float) -> float:
    """The cross-track error [m] of the point (x, y) against the path frame at s."""
    f = path.frame(s)
    return -math.sin(f.tangent_angle) * (x - f.x) + math.cos(f.tangent_angle) * (y - f.y)


def row(sc, label: str, faults, pose_filter) -> str:
    res = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, faults=faults,
                   pose_filter=pose_filter)
    rates = np.abs(res.wheel_columns("steer_rate")).max(axis=1) / sc.robot.max_steer_rate
    track = np.array([m == "track" for m in res.modes])
    late = res.column("s") > 0.1 * sc.path.length
    ye = [true_cross_track(sc.path, *r) for r in res.data[late][:, [1, 2, 4]]]
    s = res.summary()
    return (f"| {label} | {res.traversal_time:.2f} | {'yes' if res.reached_end else 'no'} | "
            f"{np.mean(rates[track] >= 0.9):.1%} | {1000 * max(map(abs, ye)):.1f} | "
            f"{1000 * s['final_position_error']:.2f} |")


def table() -> list[str]:
    sc = load_scenario(ROOT / "examples" / "imoro_demo.toml")
    noise = Faults(position_noise=0.002, heading_noise=0.002, seed=1)
    lines = ["| run | T [s] | reached | share of periods steering >= 0.9 of the bound | max \\|ye\\| past 10 % [mm] | "
             "final position error [mm] |", "|---|---|---|---|---|---|", row(sc, "clean", None, None)]
    for g in GAINS:
        lines.append(row(sc, "noise, no filter" if g is None else f"noise, PoseFilter({g})", noise,
                         None if g is None else PoseFilter(g, g)))
    return lines


def section() -> str:
    return "\n".join(["## Pose noise", "", intro(__doc__), "", *table()]) + "\n"


if __name__ == "__main__":
    print("\n".join(table()))
