"""Benchmarks (not tests) of acceleration-bounded following; a section of benchmarks/RESULTS.md.

    .venv/bin/python benchmarks/acceleration.py          # prints the Markdown section

1. T*_acc (steerpath.lower_bound.lower_bound_accel) against toppra's optimum of the same
   problem (tests/test_planner.py::toppra_time: each wheel's contact-point arc length and
   steering angle as a joint-space path, toppra's spline and LP solver) on the same grid, at the
   iMoro-like limits (0.05 m/s^2, 0.5 rad/s^2) and at 0.1x, and with a yaw-acceleration bound.
2. The closed loop with those limits, started on the path (and the iMoro demo with its offset;
   singular_pass also without wheel reversal, two exact cusps: planned stops):
   T against T*_acc, the commanded acceleration ratios (from the log, start and stop included)
   and the pose-measured velocity ratios; beside it the trapezoid baseline (what trajectory
   generators do today).
3. Robustness: a 1 cm pose jump at 30 s on bezier_spin; 2 mm / 2 mrad pose noise (the commanded
   accelerations, and the cross-track cost against the noise-free run).
4. Cost: update() with and without acceleration bounds in the closed loop (4 wheels, cubic
   Bézier, median), beside robotpy-wpimath's toSwerveModuleStates + desaturateWheelSpeeds in
   the same run; one replan (prediction + canonical form + controllable sets) of a horizon of
   one replan period plus four braking distances.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(HERE))

from steerpath import Faults, PathFollower, simulate  # noqa: E402
from steerpath.analysis import command_accelerations, measured_bound_ratios  # noqa: E402
from steerpath.baselines import TrapezoidFollower  # noqa: E402
from steerpath.lower_bound import lower_bound_accel  # noqa: E402
from steerpath.scenario import load_scenario  # noqa: E402

SCENARIOS = ("bezier_spin", "corner", "six_wheel", "straight_spin", "tangent_corner", "singular_pass",
             "straight_crab")
TOPPRA_DS = 1e-3
#: (example, max_yaw_accel [rad/s^2]) for the yaw-acceleration rows, each binding
YAW_CASES = (("bezier_spin", 0.004), ("straight_spin", 0.002), ("bezier_spin", 0.01), ("straight_spin", 0.005),
             ("pathplanner_route", 0.05), ("pathplanner_route", 0.3), ("pathplanner_route", 3.0),
             ("pathplanner_route", 6.0), ("frc_accel", 3.0))


def limited(robot, scale: float):
    return dataclasses.replace(robot, max_drive_accel=0.05 * scale, max_steer_accel=0.5 * scale)


def accel_ratios(res) -> tuple[float, float]:
    drive, steer = command_accelerations(res)
    return (float(drive.max() / res.robot.max_drive_accel), float(steer.max() / res.robot.max_steer_accel))


def toppra_table() -> list[str]:
    from test_planner import toppra_reference

    cases = [(name, f"{scale:g}x", scale, None) for name in SCENARIOS[:-2] for scale in (1.0, 0.1)]
    # with a yaw-acceleration bound (toppra: the heading as one more joint)
    cases += [(name, f"1x, yaw {yaw:g} rad/s²", 1.0, yaw) for name, yaw in YAW_CASES[:2]]
    lines = ["| scenario | limits | T*_acc [s] | toppra [s] | relative | grid [m] | T*_acc s to compute |",
             "|---|---|---|---|---|---|---|"]
    for name, label, scale, yaw in cases:
        sc = load_scenario(ROOT / "examples" / f"{name}.toml")
        robot = dataclasses.replace(limited(sc.robot, scale), max_yaw_accel=yaw)
        t0 = time.perf_counter()
        ours = lower_bound_accel(robot, sc.path, sc.heading, TOPPRA_DS).time
        secs = time.perf_counter() - t0
        ref = toppra_reference(robot, sc.path, sc.heading, TOPPRA_DS)
        lines.append(f"| {name} | {label} | {ours:.4f} | {ref:.4f} | {ours / ref - 1:+.2e} | {TOPPRA_DS:g} | "
                     f"{secs:.2f} |")
    return lines


def yaw_table() -> list[str]:
    """The closed loop under a yaw-acceleration bound (robot.max_yaw_accel), started as the
    scenario says: T against T*_acc with and without the bound, the commands' yaw steps."""
    lines = ["| scenario | wheel limits | yaw accel. [rad/s²] | T*_acc without [s] | T*_acc [s] | T [s] | "
             "T/T*_acc | yaw accel. ratio |", "|---|---|---|---|---|---|---|---|"]
    for name, yaw_accel in YAW_CASES:
        sc = load_scenario(ROOT / "examples" / f"{name}.toml")
        base = limited(sc.robot, 1.0) if sc.robot.max_drive_accel is None and sc.robot.max_base_accel is None \
            else sc.robot
        robot = dataclasses.replace(base, max_yaw_accel=yaw_accel)
        res = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, 3 * sc.t_max)
        s = res.summary()
        plain = lower_bound_accel(base, sc.path, sc.heading, 1e-3).time
        label = "the example's" if base is sc.robot else "nominal"
        lines.append(f"| {name} | {label} | {yaw_accel:g} | {plain:.3f} | {s['lower_bound_time_accel']:.3f} | "
                     f"{res.traversal_time:.2f} | {res.traversal_time / s['lower_bound_time_accel']:.4f} | "
                     f"{s['max_yaw_accel_ratio']:.4f} |")
    return lines


def closed_loop_table() -> list[str]:
    lines = ["| scenario | limits | T [s] | T*_acc [s] | T/T*_acc | drive accel | steer accel | "
             "measured drive | measured steer | trapezoid T [s] | trapezoid drive accel | "
             "trapezoid measured steer |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, reversal in (*((n, True) for n in (*SCENARIOS, "imoro_demo")), ("singular_pass", False)):
        sc = load_scenario(ROOT / "examples" / f"{name}.toml")
        for scale in (1.0, 0.1):
            robot = dataclasses.replace(limited(sc.robot, scale), wheel_reversal=reversal)
            res = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, 3 * sc.t_max)
            t_acc = res.summary()["lower_bound_time_accel"]
            drive, steer = accel_ratios(res)
            meas = measured_bound_ratios(res)
            trap = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, 3 * sc.t_max,
                            controller=TrapezoidFollower(robot, sc.path, sc.heading, sc.gains))
            td, _ = accel_ratios(trap)
            tm = measured_bound_ratios(trap)
            mark = (" *" if sc.start is not None else "") + ("" if reversal else ", no reversal")
            lines.append(f"| {name}{mark} | {scale:g}x | {res.traversal_time:.2f} | {t_acc:.3f} | "
                         f"{res.traversal_time / t_acc:.4f} | {drive:.4f} | {steer:.4f} | {meas['drive']:.4f} | "
                         f"{meas['steer']:.4f} | {trap.traversal_time:.2f} | {td:.2f} | {tm['steer']:.2f} |")
    return lines


def robustness() -> list[str]:
    sc = load_scenario(ROOT / "examples" / "bezier_spin.toml")
    lines = []
    for scale in (1.0, 0.1):
        robot = limited(sc.robot, scale)
        runs = {}
        for label, faults in (("none", Faults()), ("pose jump 1 cm at 30 s", Faults(pose_jumps=((30.0, 0.0, 0.01, 0.0),))),
                              ("noise 2 mm, 2 mrad", Faults(position_noise=0.002, heading_noise=0.002, seed=5))):
            f = PathFollower(robot, sc.path, sc.heading, sc.gains)
            res = simulate(robot, sc.path, sc.heading, sc.gains, controller=f, faults=faults, t_max=600)
            late = res.column("s") > 0.2 * sc.path.length
            ye = float(np.nanmax(np.abs(res.column("ye")[late])))
            runs[label] = (res, f, ye)
        base_ye = runs["none"][2]
        for label, (res, f, ye) in runs.items():
            drive, steer = accel_ratios(res)
            lines.append(f"| {scale:g}x | {label} | {res.traversal_time:.2f} | {drive:.4f} | {steer:.4f} | "
                         f"{1000 * ye:.2f} | {1000 * (ye - base_ye):+.2f} | {f.horizon.plans} |")
    return ["| limits | fault | T [s] | drive accel | steer accel | max \\|ye\\| past 20 % [mm] | "
            "vs no fault [mm] | plans |", "|---|---|---|---|---|---|---|---|"] + lines


def costs(calls: int = 10_000) -> list[str]:
    import run as bench
    import steerpath.horizon as horizon
    from steerpath import Bezier, Gains, KinematicPlant, PlantState, Pose2d, Robot, SmoothstepHeading
    from steerpath import Path as SPath

    path = SPath([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
    heading = SmoothstepHeading(0.0, 2 * math.pi, path.length)
    clock = time.perf_counter_ns
    out = {}
    for label, acc in (("without acceleration bounds", False), ("with acceleration bounds", True)):
        robot = Robot(bench.IMORO, 0.105, 0.05, 0.4, max_drive_accel=0.05 if acc else None,
                      max_steer_accel=0.5 if acc else None)
        times, plans = [], []
        original = horizon.HorizonPlan._replan

        def timed(self, *args, _orig=original):
            t0 = clock()
            _orig(self, *args)
            plans.append((clock() - t0) / 1e6)

        horizon.HorizonPlan._replan = timed
        try:
            while len(times) < calls:
                f = PathFollower(robot, path, heading, Gains(3.0, 0.6, 3.0, 0.05))
                plant = KinematicPlant(robot)
                f0 = path.frame(0.0)
                pose, state = Pose2d(f0.x - 0.1, f0.y - 0.15, heading.evaluate(0.0, f0).theta + 0.2), None
                while not f.finished and len(times) < calls:
                    t0 = clock()
                    cmd = f.update(pose, 0.01)
                    times.append((clock() - t0) / 1000.0)
                    state = state or PlantState(pose, cmd.angles, (0.0,) * 4)
                    state = plant.step(state, cmd, 0.01)
                    pose = state.pose
        finally:
            horizon.HorizonPlan._replan = original
        out[label] = (statistics.median(times), statistics.median(plans) if plans else None, len(plans))
    wpi = bench.wpimath_cost(calls)
    lines = ["| measure | median |", "|---|---|"]
    for label, (upd, plan_ms, n) in out.items():
        lines.append(f"| update(), {label} | {upd:.2f} µs" + (f" ({upd / wpi['median_us']:.1f}x wpimath)" if wpi else "")
                     + " |")
        if plan_ms is not None:
            lines.append(f"| one replan ({n} in the run) | {plan_ms:.2f} ms |")
    if wpi:
        lines.append(f"| robotpy-wpimath toSwerveModuleStates + desaturate, same run | {wpi['median_us']:.2f} µs |")
    return lines


def section() -> str:
    parts = ["## Acceleration bounds", "",
             "Generated by benchmarks/acceleration.py. Limits: 0.05 m/s² and 0.5 rad/s² per wheel "
             "(nominal) or 0.1x that, on the examples' robots.", "",
             "### T*_acc against toppra", "",
             "toppra solves the same zero-error problem as a joint-space path (each wheel's contact-point "
             "arc length and steering angle, fitted by toppra's spline, under joint velocity and "
             "acceleration limits, collocation, its LP solver) on the same grid; the stops and "
             "re-orientations between stretches are steerpath's.", "", *toppra_table(), "",
             "### Closed loop", "",
             "Started on the path (* the iMoro demo, 18 cm and 0.2 rad off). Accelerations: the largest "
             "change of a command per second over its bound, from the log (first row from rest, last to "
             "rest). Measured: velocity ratios from the poses. The trapezoid baseline ignores steering "
             "rates (the module servos chase their set-points), so its steering shows only in the poses.",
             "", *closed_loop_table(), "",
             "### Yaw-acceleration bound", "",
             "robot.max_yaw_accel (a YawAccel) on top of the wheel limits (nominal, or the FRC examples' "
             "own). The yaw accel. ratio is the largest change of the commanded yaw rate per second over "
             "the bound (first row from rest). Where a velocity bound falls faster than the yaw may slow "
             "(a steering-rate bound near a wheel's ICR at the tightest bounds), the velocity bound wins.",
             "", *yaw_table(), "",
             "### Robustness (bezier_spin)", "", *robustness(), "",
             "### Cost", "", *costs(), ""]
    return "\n".join(parts)


if __name__ == "__main__":
    print(section())
