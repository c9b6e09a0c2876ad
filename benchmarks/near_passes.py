"""Benchmark (not a test): near passes of the ICR that tracking errors make; a section of
benchmarks/RESULTS.md.

    .venv/bin/python benchmarks/near_passes.py          # prints the Markdown section

examples/singular_pass.toml (wheel reversal on) passes its front wheels exactly through
their ICR at zero error. A heading jump just before the first pass (0.02 m of Q's travel
before it) makes the ICR miss the wheel by about the error, and the wheel's direction then
turns half a turn within about that much travel. The table gives T with the wheel taken
along dw_i/dd there (steerpath.wheels.ICR_ZONE, ICR_RATE) and, in the same run, with that
made unreachable (ICR_RATE = inf: the wheel steered after its direction at the bound, as
before), without acceleration bounds and with 0.05 m/s^2 / 0.5 rad/s^2 and 0.1x that; and
for each the largest motion of a steering axis across its commanded angle per period, over
Q's, from the poses (the jump's own periods left out).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from steerpath import Faults, simulate
from steerpath.analysis import motion_across_wheels
import steerpath.wheels as wheels
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
JUMPS = (0.0, 1e-5, 6e-4, 1e-3, 1e-2)


def slip(res, skip: float) -> float:
    """Largest |motion of a steering axis across its commanded angle| / |Q's motion| per
    period (steerpath.analysis.motion_across_wheels), periods within 1.5 dt of the time
    ``skip`` [s] left out."""
    across, q = motion_across_wheels(res)
    keep = (np.abs(res.column("t")[:-1] - skip) > 1.5 * res.dt) & (q > 0.0)
    return float(np.max(across[keep] / q[keep, None], initial=0.0))


def table() -> list[str]:
    sc = load_scenario(ROOT / "examples" / "singular_pass.toml")
    plain = simulate(sc.robot, sc.path, sc.heading, sc.gains, None, sc.dt, sc.t_max)
    s_pass = 0.5 * math.atan2(0.4, 0.3)  # the front-left wheel's: theta = 2 s reaches atan2(lx, ly)
    t_jump = float(plain.column("t")[np.searchsorted(plain.column("s"), s_pass - 0.02)])
    lines = ["| acceleration bounds | heading jump [rad] | T [s] | slip across the wheel / Q's motion | "
             "steered after its direction: T [s] | slip |", "|---|---|---|---|---|---|"]
    for label, scale in (("none", None), ("0.05 m/s², 0.5 rad/s²", 1.0), ("0.1x", 0.1)):
        robot = sc.robot if scale is None else dataclasses.replace(
            sc.robot, max_drive_accel=0.05 * scale, max_steer_accel=0.5 * scale)
        for jump in JUMPS:
            faults = Faults(pose_jumps=((t_jump, 0.0, 0.0, jump),) if jump else ())
            res = simulate(robot, sc.path, sc.heading, sc.gains, None, sc.dt, 3 * sc.t_max, faults=faults)
            rate = wheels.ICR_RATE
            wheels.ICR_RATE = math.inf
            try:
                before = simulate(robot, sc.path, sc.heading, sc.gains, None, sc.dt, 3 * sc.t_max, faults=faults)
            finally:
                wheels.ICR_RATE = rate
            mark = "" if res.reached_end else " (not reached)"
            lines.append(f"| {label} | {jump:g} | {res.traversal_time:.2f}{mark} | {slip(res, t_jump):.4f} | "
                         f"{before.traversal_time:.2f} | {slip(before, t_jump):.4f} |")
    return lines


def section() -> str:
    return "\n".join(["## Near passes of the ICR made by tracking errors", "",
                      "singular_pass (wheel reversal), a heading jump 0.02 m of travel before the first pass; "
                      "benchmarks/near_passes.py.", "", *table()]) + "\n"


if __name__ == "__main__":
    print(section())
