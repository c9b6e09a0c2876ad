"""Benchmarks (not tests): steerpath against the exact minimum time and today's methods,
and the cost of its closed loop. Writes benchmarks/RESULTS.md.

    make bench            # installs the optional dependencies (robotpy-wpimath) itself

Per scenario (the examples plus the stress cases in benchmarks/scenarios/): the
zero-error minimum time T*, steerpath's time and T/T*, and the three baselines of
steerpath.baselines run in the same simulator. Then, in the same run: the median cost of
one PathFollower.update() beside robotpy-wpimath's toSwerveModuleStates +
desaturateWheelSpeeds, and the wall time of `steerpath run` on the 50 m path. Then the
acceleration-bounded section of benchmarks/acceleration.py (T*_acc against toppra, the closed
loop and the trapezoid baseline, robustness, cost), benchmarks/near_passes.py (near passes of
the ICR that tracking errors make) and benchmarks/short_runs.py (short runs
and `steerpath bound` on a 1 km line), benchmarks/noise.py (pose noise, with and without the
pose filter) and benchmarks/physics.py (the MuJoCo plant beside the kinematic one).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from steerpath import Bezier, Gains, KinematicPlant, PathFollower, PlantState, Pose2d, Robot
from steerpath import Path as SPath
from steerpath import Arc, Line, LinearHeading, SmoothstepHeading, TangentHeading, simulate
from steerpath.baselines import BASELINES, swerve_backend
from steerpath.lower_bound import lower_bound
from steerpath.scenario import load_scenario

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
LONG_PATH = HERE / "scenarios" / "long_path.toml"


def scenario_files() -> list[Path]:
    return sorted((ROOT / "examples").glob("*.toml")) + sorted((HERE / "scenarios").glob("*.toml"))


def run_metrics(res, robot) -> dict:
    """Time, bound ratios and tracking errors of one run. Errors are taken once the
    virtual target is past the first 10 % of the path, so that a start offset does not
    count as a deviation."""
    phi = res.wheel_columns("phi")
    setpoint_steer = np.max(np.abs(np.diff(phi, axis=0))) / res.dt / robot.max_steer_rate if len(phi) > 1 else 0.0
    s = res.summary()
    late = res.column("s") > 0.1 * res.path.length
    ye = np.abs(res.column("ye")[late]) if late.any() else np.array([0.0])
    th = np.abs(res.column("theta_e")[late]) if late.any() else np.array([0.0])
    return {"time": s["traversal_time"], "reached_end": s["reached_end"],
            "drive_ratio": s["max_drive_ratio"], "setpoint_steer_ratio": float(setpoint_steer),
            "measured_steer_ratio": s["measured_max_steer_ratio"],
            "measured_drive_ratio": s["measured_max_drive_ratio"],
            "max_cross_track": float(ye.max()), "max_heading_error": float(th.max())}


def compare(path: Path) -> dict:
    sc = load_scenario(path)
    zero_error = sc.start is None
    t0 = time.perf_counter()
    lb = lower_bound(sc.robot, sc.path, sc.heading, ds=1e-4 if sc.path.length < 10 else 1e-3)
    row = {"name": sc.name, "file": str(path.relative_to(ROOT)), "zero_error": zero_error,
           "lower_bound": lb.time, "lower_bound_ds": lb.ds}
    for name, make in [("steerpath", None)] + list(BASELINES.items()):
        ctl = None if make is None else make(sc.robot, sc.path, sc.heading, sc.gains)
        res = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, controller=ctl)
        row[name] = run_metrics(res, sc.robot)
    row["seconds"] = time.perf_counter() - t0
    return row


def update_cost(calls: int = 20_000, path: SPath | None = None, heading=None) -> dict:
    """Per-call cost [us] of update() in a closed loop (4 wheels, iMoro) on ``path`` with
    ``heading`` (default: a cubic Bezier, smoothstep heading 0 -> 2 pi), median over ``calls``."""
    robot = Robot(IMORO, 0.105, 0.05, 0.4)
    if path is None:
        path = SPath([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
        heading = SmoothstepHeading(0.0, 2 * math.pi, path.length)
    times: list[float] = []
    clock = time.perf_counter_ns
    while len(times) < calls:
        follower = PathFollower(robot, path, heading, Gains(3.0, 0.6, 3.0, 0.05))
        plant = KinematicPlant(robot)
        f0 = path.frame(0.0)
        pose = Pose2d(f0.x - 0.1, f0.y - 0.15, heading.evaluate(0.0, f0).theta + 0.2)
        state = None
        while not follower.finished and len(times) < calls:
            t0 = clock()
            cmd = follower.update(pose, 0.01)
            times.append((clock() - t0) / 1000.0)
            state = state or PlantState(pose, cmd.angles)
            state = plant.step(state, cmd, 0.01)
            pose = state.pose
    return _stats(times)


def update_cost_by_path(calls: int = 10_000) -> dict:
    """:func:`update_cost` on each path type (4 wheels), median over ``calls`` each."""
    cases = {
        "cubic Bézier, smoothstep heading 0 → 2π": (
            SPath([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])]), lambda p: SmoothstepHeading(0.0, 2 * math.pi, p.length)),
        "quintic Bézier, smoothstep heading 0 → π": (
            SPath([Bezier([[0, 0], [0.6, -0.3], [1.2, 0.8], [1.6, 1.8], [2.4, 1.6], [3, 2.4]])]),
            lambda p: SmoothstepHeading(0.0, math.pi, p.length)),
        "line, heading turning π": (SPath([Line((0, 0), (3, 0))]), lambda p: SmoothstepHeading(0.0, math.pi, p.length)),
        "arc, tangent heading": (SPath([Arc((0, 0), 0.0, 1.5, 2.0)]), lambda p: TangentHeading(p, 0.3)),
        "line–arc–line, linear heading": (
            SPath([Line((0, 0), (1, 0)), Arc((1, 0), 0.0, 1.0, math.pi / 2), Line((2, 1), (2, 2.5))]),
            lambda p: LinearHeading(0.0, 1.0, p.length)),
    }
    return {name: update_cost(calls, path, make(path)) for name, (path, make) in cases.items()}


def wpimath_cost(calls: int = 20_000) -> dict | None:
    """Per-call cost [us] of robotpy-wpimath's toSwerveModuleStates + desaturateWheelSpeeds."""
    backend = swerve_backend(IMORO)
    if backend.name != "wpimath":
        return None
    from wpimath.kinematics import ChassisSpeeds, SwerveDrive4Kinematics

    kin = backend._kin
    rng = np.random.default_rng(1)
    speeds = [ChassisSpeeds(*map(float, rng.normal(0, 0.05, 3))) for _ in range(256)]
    desat = SwerveDrive4Kinematics.desaturateWheelSpeeds
    times = []
    clock = time.perf_counter_ns
    for k in range(calls):
        cs = speeds[k & 255]
        t0 = clock()
        desat(kin.toSwerveModuleStates(cs), 0.05)
        times.append((clock() - t0) / 1000.0)
    return _stats(times)


def _stats(times: list[float]) -> dict:
    q = statistics.quantiles(times, n=4)
    return {"calls": len(times), "median_us": statistics.median(times), "q1_us": q[0], "q3_us": q[2]}


def run_wall_time(repeats: int = 3) -> dict:
    """Wall time [s] of `steerpath run scenarios/long_path.toml` (a subprocess, outputs
    written), median of ``repeats``."""
    exe = Path(sys.executable).with_name("steerpath")
    walls, summary, rc = [], None, None
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            proc = subprocess.run([str(exe), "run", str(LONG_PATH), "--out", out],
                                  capture_output=True, text=True)
            walls.append(time.perf_counter() - t0)
            rc = proc.returncode
            summary = json.loads((Path(out) / "summary.json").read_text())
    wall = statistics.median(walls)
    return {"exit": rc, "wall_s": wall, "steps": summary["steps"], "path_length": summary["path_length"],
            "loop_s": summary["wall_time"], "steps_per_s": summary["steps"] / wall,
            "measured_steer": summary["measured_max_steer_ratio"],
            "measured_drive": summary["measured_max_drive_ratio"]}


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()} "
            f"({platform.python_implementation()}), numpy {np.__version__}, {platform.system()} {platform.machine()}")


def _f(x: float, digits: int = 2) -> str:
    return f"{x:.{digits}f}"


def render(rows: list[dict], upd: dict, by_path: dict, wpi: dict | None, wall: dict) -> str:
    lines = ["# steerpath benchmark results", "",
             f"Generated by `make bench` (benchmarks/run.py) on {time.strftime('%Y-%m-%d')}.", "",
             f"Machine: {machine()}; 1-minute load average after the timings "
             f"{os.getloadavg()[0]:.2f} (the host is shared: timings vary by 10-30 % between runs).", "",
             "## Time against the exact minimum, and today's methods", "",
             "T* is the zero-error minimum traversal time from geometry alone (steerpath.lower_bound; "
             "ds = 1e-4 m, 1e-3 m for the 50 m path). All controllers run in the same simulator "
             "(kinematic plant, steering rate-limited and drives saturated at the bounds, dt from the "
             "scenario). Steer ratio = largest steering rate the wheel angle set-points demand "
             "(difference of consecutive set-points / dt) over the bound; the value measured from the "
             "poses follows in brackets (> 1 means the wheels slip: the plant's least-squares motion "
             "turns a wheel's ground track faster than the wheel can steer). Cross-track error: max |ye| "
             "once the target is past the first 10 % of the path. Scenarios marked * start with an offset "
             "(T < T* is then possible: T* is from the path start). \"(not arrived)\": the run ended "
             "(t_max, or a baseline's target at the end) with the robot outside the end tolerances "
             "(0.01 m, 0.02 rad); the baselines end when their target does.", "",
             "| scenario | T* [s] | steerpath T [s] | T/T* | constant-speed T [s] | desaturate T [s] | "
             "desat. steer ratio | desat. max ye [mm] | slew-limit T [s] | slew max ye [mm] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        sp, cs, de, sl = r["steerpath"], r["constant_speed"], r["desaturate"], r["slew_limit"]
        end = lambda m: "" if m["reached_end"] else " (not arrived)"  # noqa: E731
        lines.append(
            f"| {r['name']}{'' if r['zero_error'] else ' *'} | {_f(r['lower_bound'], 3)} | {_f(sp['time'])}{end(sp)} | "
            f"{sp['time'] / r['lower_bound']:.4f} | {_f(cs['time'])}{end(cs)} | {_f(de['time'])}{end(de)} | "
            f"{de['setpoint_steer_ratio']:.2f} ({de['measured_steer_ratio']:.2f}) | {1000 * de['max_cross_track']:.2f} | "
            f"{_f(sl['time'])}{end(sl)} | {1000 * sl['max_cross_track']:.2f} |")
    lines += ["", "steerpath's own bound ratios in the same runs (commanded drive / set-point steer, "
              "and measured from poses):", "",
              "| scenario | drive | steer | measured drive | measured steer | max ye [mm] |", "|---|---|---|---|---|---|"]
    for r in rows:
        sp = r["steerpath"]
        lines.append(f"| {r['name']} | {sp['drive_ratio']:.4f} | {sp['setpoint_steer_ratio']:.4f} | "
                     f"{sp['measured_drive_ratio']:.5f} | {sp['measured_steer_ratio']:.5f} | "
                     f"{1000 * sp['max_cross_track']:.3f} |")
    lines += ["", "## Cost of the closed loop", "",
              f"- `PathFollower.update()`, 4 wheels, cubic Bézier, inside a closed loop: median "
              f"**{upd['median_us']:.2f} µs** (quartiles {upd['q1_us']:.2f} – {upd['q3_us']:.2f}) over "
              f"{upd['calls']} calls."]
    lines += ["", "  Per path type (same loop, 4 wheels, median over 10,000 calls each):", "",
              "  | path | median µs | quartiles µs |", "  |---|---|---|"]
    lines += [f"  | {name} | {c['median_us']:.2f} | {c['q1_us']:.2f} – {c['q3_us']:.2f} |"
              for name, c in by_path.items()]
    lines.append("")
    if wpi is not None:
        lines.append(f"- robotpy-wpimath `toSwerveModuleStates` + `desaturateWheelSpeeds` (4 wheels, "
                     f"C++ behind pybind11), same run: median **{wpi['median_us']:.2f} µs** (quartiles "
                     f"{wpi['q1_us']:.2f} – {wpi['q3_us']:.2f}); ratio update / wpimath = "
                     f"{upd['median_us'] / wpi['median_us']:.2f}.")
    else:
        lines.append("- robotpy-wpimath not installed: no comparison.")
    lines += [f"- `steerpath run benchmarks/scenarios/long_path.toml` ({wall['path_length']:.1f} m, "
              f"{wall['steps']} steps at dt = 10 ms, log, summary and figures written): "
              f"**{wall['wall_s']:.2f} s** wall, median of 3 ({wall['steps_per_s']:.0f} steps/s end to end; "
              f"the closed loop alone {wall['loop_s']:.2f} s), exit status {wall['exit']}; measured bound "
              f"ratios drive {wall['measured_drive']:.5f}, steer {wall['measured_steer']:.5f}.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(HERE / "RESULTS.md"), help="results file (default benchmarks/RESULTS.md)")
    args = ap.parse_args(argv)
    rows = []
    for f in scenario_files():
        r = compare(f)
        print(f"{r['name']}: T* {r['lower_bound']:.3f} s, steerpath {r['steerpath']['time']:.2f} s "
              f"({r['seconds']:.1f} s to compute)", flush=True)
        rows.append(r)
    upd = update_cost()
    by_path = update_cost_by_path()
    wpi = wpimath_cost()
    wall = run_wall_time()
    import acceleration
    import angle_limits
    import near_passes
    import noise
    import physics
    import short_runs

    text = "\n".join([render(rows, upd, by_path, wpi, wall), acceleration.section(), near_passes.section(),
                      angle_limits.section(), noise.section(), short_runs.section(), physics.section()])
    Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
