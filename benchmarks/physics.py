"""The MuJoCo plant beside the kinematic plant on the same scenarios (the examples but the long
spline route): T and its ratio, the largest cross-track error once Q has travelled a metre,
the joints' own rates over their bounds in steady tracking (track-mode periods at least 0.5 s
from a junction or a mode change) and in the transients (the other periods: corners,
arc-to-arc joints, manoeuvres, arrival), with acceleration bounds the joints' per-period rate
changes, and the wheels' slip (centre velocity against the commanded wheel velocity); T and
the cross-track error also without the latency compensation and steering delay. make
bench appends the table to benchmarks/RESULTS.md (:func:`section`).

    .venv/bin/python benchmarks/physics.py
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from report import intro
from steerpath.physics import MujocoPlant, PhysicsParameters
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SKIP = {"spline_route.toml"}  # 166 s of path: long, and like the others
#: the FRC examples' robots on their ground: treaded wheels on carpet, friction 1.2 (the wheelCOF
#: FRC teams' PathPlanner robot configs usually give); the others on the default (1.0). The FRC
#: S-curve asks up to 10.6 m/s^2 (1.08 g) of the chassis: at friction 1.0 it slides (a row of its own)
FRC = {"frc_accel", "pathplanner_route"}
FRC_FRICTION = 1.2
#: steady: this long [s] after a junction or a mode change
SETTLE = 0.5


def late_cross_track(res, after: float = 1.0) -> float:
    """Largest |ye| [m] once Q has travelled ``after`` metres (nan if it never does)."""
    x, y = res.column("x"), res.column("y")
    d = np.r_[0.0, np.cumsum(np.hypot(np.diff(x), np.diff(y)))]
    late = d > after
    return float(np.nanmax(np.abs(res.column("ye")[late]))) if late.any() else float("nan")


def steady_mask(res) -> np.ndarray:
    """Per period (rows but the last): tracking, and SETTLE seconds from a junction or a mode change."""
    t, s = res.column("t")[:-1], res.column("s")[:-1]
    modes = res.modes[:-1]
    events = [float(t[k]) for k in range(1, len(modes)) if modes[k] != modes[k - 1]]
    for j in res.path.junctions:
        hit = np.flatnonzero(s >= j.s - 1e-12)
        if len(hit):
            events.append(float(t[hit[0]]))
    events.append(float(t[-1]))  # the arrival at the end
    near = np.zeros(len(t), dtype=bool)
    for e in events:
        near |= np.abs(t - e) < SETTLE
    return np.array([m == "track" for m in modes]) & ~near


def row(path: Path, friction: float | None = None) -> str:
    """The table's row of the example at ``path``, on the ground ``friction`` (None: the
    scenario's physics or the default)."""
    sc = load_scenario(path)
    if friction is not None:
        sc = dataclasses.replace(sc, physics=dataclasses.replace(sc.physics or PhysicsParameters(), friction=friction))
    kin = sc.run()
    raw = dataclasses.replace(sc, latency=0.0, steering_delay=0.0).run(  # not told its lag
        plant=MujocoPlant(sc.robot, sc.physics))
    plant = MujocoPlant(sc.robot, sc.physics)
    latency, delay = sc.run_latency(plant), sc.run_steering_delay(plant)
    t0 = time.perf_counter()
    res = sc.run(plant=plant)
    wall = time.perf_counter() - t0
    s = plant.summary()
    trace = np.array([(a, b) for _, a, b in plant.trace])
    steady = steady_mask(res)[:len(trace)]
    pick = lambda mask, col: f"{trace[mask, col].max():.4f}" if mask.any() else "–"  # noqa: E731
    accel = "–"
    if sc.robot.has_acceleration_bounds:
        accel = " / ".join(f"{s[k]:.3f}" for k in ("joint_max_drive_accel_ratio", "joint_max_steer_accel_ratio")
                           if k in s) or "–"  # (a chassis bound only: no joint ratio)
    return (f"| {path.stem} | {(sc.physics or PhysicsParameters()).friction:.1f} | {kin.traversal_time:.2f} | {1000 * latency:.2f} / {1000 * delay:.2f} | "
            f"{res.traversal_time:.2f} | {res.traversal_time / kin.traversal_time:.4f} | "
            f"{'yes' if res.reached_end else 'NO'} | {raw.traversal_time / kin.traversal_time:.4f} / "
            f"{1000 * late_cross_track(raw):.3f} | "
            f"{1000 * late_cross_track(kin):.3f} | {1000 * late_cross_track(res):.3f} | "
            f"{pick(steady, 1)} / {pick(steady, 0)} | {pick(~steady, 1)} / {pick(~steady, 0)} | {accel} | "
            f"{1000 * s['rms_slip_speed']:.2f} / {1000 * s['max_slip_speed']:.1f} | {wall:.1f} |")


def table() -> list[str]:
    files = [p for p in sorted((ROOT / "examples").glob("*.toml")) if p.name not in SKIP]
    lines = ["| scenario | friction | T kinematic [s] | latency / steering delay [ms] | T MuJoCo [s] | ratio | reached | "
             "without them: ratio / max \\|ye\\| [mm] | max \\|ye\\| after 1 m, kinematic [mm] | "
             "MuJoCo [mm] | joints, steady: drive / steer ratio | transients: drive / steer | "
             "joint accel. ratios drive / steer | slip rms / max [mm/s] | MuJoCo wall time [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = [row(p, FRC_FRICTION if p.stem in FRC else None) for p in files]
    return lines + rows + [row(ROOT / "examples" / "frc_accel.toml", PhysicsParameters().friction)]


def section() -> str:
    note = ("Default physics (steerpath.physics.PhysicsParameters): 20 kg chassis, 0.5 kg wheels, friction 1.0, "
            "1 ms steps; ground-truth feedback. The FRC examples (frc_accel, pathplanner_route) run on an FRC "
            "ground, treaded wheels on carpet at friction 1.2 (the wheelCOF FRC teams' PathPlanner configs usually "
            "give); the last row is frc_accel at 1.0, where its S-curve, which asks up to 10.6 m/s² (1.08 g) of the "
            "chassis, slides. The controller is told the plant's lag as a scenario run "
            "does (steerpath.filters.LatencyCompensation, MujocoPlant.lag: half a period where the drives "
            "ramp under acceleration bounds, else none) and delays its steering set-points by as much "
            "(steerpath.filters.SteeringDelay, MujocoPlant.steering_delay), so that each wheel points where "
            "its ramping speed goes; 'without them' is the run with neither: its T against the kinematic T, "
            "and its cross-track error after the first metre.")
    return "\n".join(["## Physics plant (MuJoCo)", "", intro(__doc__), "", note, "", *table()]) + "\n"


if __name__ == "__main__":
    print("\n".join(table()))
