"""Benchmarks (not tests): controller update cost and end-to-end run time.

    make bench            # or: .venv/bin/python benchmarks/run.py

Prints the median cost of one ``PathFollower.update`` (4 wheels, Bezier path, inside
a real closed loop, >= 10,000 calls) and the wall time of ``steerpath run`` on the
50 m path of ``benchmarks/long_path.toml`` (log and figures written).
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from steerpath import Bezier, Gains, KinematicPlant, Path as SPath, PathFollower, PlantState, Pose2d, Robot
from steerpath import SmoothstepHeading

HERE = Path(__file__).resolve().parent
IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]


def update_cost(calls: int = 20_000) -> dict:
    """Median and quartiles [us] of one update() in a closed loop on a cubic Bezier."""
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    path = SPath([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
    heading = SmoothstepHeading(0.0, 2 * math.pi, path.length)
    times: list[float] = []
    clock = time.perf_counter_ns
    while len(times) < calls:
        follower = PathFollower(robot, path, heading, Gains(3.0, 0.6, 3.0, 0.05))
        plant = KinematicPlant(robot)
        pose = Pose2d(-0.1, -0.15, 0.2)
        state = None
        while not follower.finished and len(times) < calls:
            t0 = clock()
            cmd = follower.update(pose, 0.01)
            times.append((clock() - t0) / 1000.0)
            state = state or PlantState(pose, cmd.angles)
            state = plant.step(state, cmd, 0.01)
            pose = state.pose
    q = statistics.quantiles(times, n=4)
    return {"calls": len(times), "median_us": statistics.median(times), "q1_us": q[0], "q3_us": q[2]}


def run_wall_time() -> dict:
    """Wall time [s] of `steerpath run benchmarks/long_path.toml` in a subprocess."""
    exe = Path(sys.executable).with_name("steerpath")
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        proc = subprocess.run([str(exe), "run", str(HERE / "long_path.toml"), "--out", out],
                              capture_output=True, text=True)
        wall = time.perf_counter() - t0
        import json

        summary = json.loads((Path(out) / "summary.json").read_text())
    return {"exit": proc.returncode, "wall_s": wall, "steps": summary["steps"],
            "path_length": summary["path_length"], "sim_wall_s": summary["wall_time"],
            "steps_per_s": summary["steps"] / wall}


def main() -> None:
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    u = update_cost()
    print(f"update(): median {u['median_us']:.2f} us (quartiles {u['q1_us']:.2f} .. {u['q3_us']:.2f}) "
          f"over {u['calls']} calls, 4 wheels, cubic Bezier")
    r = run_wall_time()
    print(f"steerpath run long_path.toml: {r['wall_s']:.2f} s wall ({r['path_length']:.1f} m, "
          f"{r['steps']} steps, {r['steps_per_s']:.0f} steps/s; closed loop alone {r['sim_wall_s']:.2f} s), "
          f"exit {r['exit']}")


if __name__ == "__main__":
    main()
