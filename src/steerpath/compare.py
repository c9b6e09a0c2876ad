"""Comparison of steerpath with today's methods on one scenario (``steerpath compare``).

Every method runs in the same simulator, plant, start, period and tolerances as the
scenario's own run; only the choice of speed and wheel set-points differs
(:mod:`steerpath.baselines`). Each row of the table reports the bound ratios two ways:
commanded (what the method asked of the actuators, angle set-point jumps included) and
measured from the logged poses, so a method that breaks a bound shows it in both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .baselines import SlewLimitedFollower, DesaturateFollower, TrapezoidFollower, constant_speed
from .sim import robot_limits

#: the methods compared, in table order: name -> (how to build its controller from a
#: scenario, or None for steerpath itself; one-line description)
METHODS: dict[str, tuple[Callable | None, str]] = {
    "steerpath": (None, "this library: the largest admissible speed, steering rates as feed-forward"),
    "constant_speed": (lambda sc: constant_speed(sc.robot, sc.path, sc.heading, sc.gains),
                       "steerpath's law at the largest constant speed that keeps every bound, min v*(s)"),
    "desaturate": (lambda sc: DesaturateFollower(sc.robot, sc.path, sc.heading, sc.gains),
                   "WPILib: module states at top speed, wheel speeds desaturated, angles optimised"),
    "slew_limit": (lambda sc: SlewLimitedFollower(sc.robot, sc.path, sc.heading, sc.gains),
                   "PathPlanner-style: as desaturate, each angle set-point slewed at max_steer_rate"),
    "trapezoid": (lambda sc: TrapezoidFollower(sc.robot, sc.path, sc.heading, sc.gains),
                  "WPILib TrajectoryGenerator: a trapezoid in the drive (or chassis) speed and acceleration "
                  "limits, desaturated"),
}


def methods_for(robot) -> list[str]:
    """The methods compared for ``robot``: all of METHODS, the trapezoid only for a robot
    with a drive or base acceleration bound (without one it is the desaturation baseline)."""
    return [m for m in METHODS if m != "trapezoid" or robot.max_drive_accel is not None
            or robot.max_base_accel is not None]


def max_cross_track_error(result) -> float:
    """Largest |ye| [m] over the rows of ``result`` (rows without a pose skipped)."""
    ye = np.abs(result.column("ye"))
    return float(np.nanmax(ye)) if np.any(np.isfinite(ye)) else math.nan


@dataclass
class MethodRun:
    """One method's run on the scenario: its ``name``, the ``result``
    (:class:`~steerpath.sim.SimulationResult`) and the figures of its table row (``row``)."""

    name: str
    result: object
    row: dict = field(default_factory=dict)


@dataclass
class Comparison:
    """Every method's run on one ``scenario``. ``lower_bound_time``: T* [s];
    ``lower_bound_time_accel``: T*_acc [s] with acceleration bounds, else None;
    ``runs``: the :class:`MethodRun` of each method, in table order; ``complete``: False when
    a stop request ended it before every method ran."""

    scenario: object
    lower_bound_time: float
    lower_bound_time_accel: float | None
    runs: list[MethodRun]
    complete: bool = True

    def to_dict(self) -> dict:
        """The compare.json content (docs/cli.md)."""
        sc = self.scenario
        out = {"name": sc.name, "complete": self.complete, "path_length": float(sc.path.length),
               "lower_bound_time": self.lower_bound_time}
        if self.lower_bound_time_accel is not None:
            out["lower_bound_time_accel"] = self.lower_bound_time_accel
        out["limits"] = robot_limits(sc.robot)
        out["methods"] = [{"method": r.name, "description": METHODS[r.name][1], **r.row} for r in self.runs]
        return out

    def table(self) -> str:
        """The comparison as a fixed-width text table (one line per method)."""
        accel = self.lower_bound_time_accel is not None
        robot = self.scenario.robot
        extra = [(key, label) for key, label, limit in
                 (("max_drive_accel_ratio", "drive acc cmd", robot.max_drive_accel),
                  ("max_steer_accel_ratio", "steer acc cmd", robot.max_steer_accel),
                  ("max_base_speed_ratio", "base cmd", robot.max_base_speed),
                  ("max_yaw_rate_ratio", "yaw cmd", robot.max_yaw_rate),
                  ("max_base_accel_ratio", "base acc cmd", robot.max_base_accel),
                  ("max_yaw_accel_ratio", "yaw acc cmd", robot.max_yaw_accel)) if limit is not None]
        head = ["method", "end", "T [s]", "T/T*"] + (["T/T*acc"] if accel else []) + [
            "drive cmd", "steer cmd", "drive meas", "steer meas"] + [label for _, label in extra] + ["max |ye| [mm]"]
        lines = [head]
        for r in self.runs:
            w = r.row
            lines.append([r.name, "yes" if w["reached_end"] else "NO", f"{w['traversal_time']:.3f}",
                          f"{w['time_ratio']:.4f}"] + ([f"{w['time_ratio_accel']:.4f}"] if accel else []) + [
                f"{w['max_drive_ratio']:.3f}", f"{w['max_steer_ratio']:.3f}",
                f"{w['measured_max_drive_ratio']:.3f}", f"{w['measured_max_steer_ratio']:.3f}"]
                + [f"{w[key]:.3f}" for key, _ in extra] + [f"{1000 * w['max_cross_track_error']:.2f}"])
        widths = [max(len(line[k]) for line in lines) for k in range(len(head))]
        text = ["  ".join(c.ljust(wd) if k == 0 else c.rjust(wd) for k, (c, wd) in enumerate(zip(line, widths)))
                for line in lines]
        note = ("ratios: largest |speed_i| / max_drive_speed and steering rate / max_steer_rate, "
                "commanded (set-point jumps included) and measured from the poses"
                + (", and the commands' accelerations and chassis rates over their bounds" if extra else "")
                + "; > 1 breaks the bound")
        return "\n".join([f"{self.scenario.name}: T* = {self.lower_bound_time:.3f} s"
                          + (f", T*_acc = {self.lower_bound_time_accel:.3f} s" if accel else ""), *text, note])

    def plot(self, target):
        """Write compare.png (speeds over time, footprints) to ``target``; returns its path."""
        from .plots import plot_comparison, save_png

        return save_png(plot_comparison(self), target)


def _row(result, lower: float, lower_accel: float | None) -> dict:
    s = result.summary()
    keys = ("reached_end", "traversal_time", "steps", "max_drive_ratio", "max_steer_ratio",
            "measured_max_drive_ratio", "measured_max_steer_ratio", "final_position_error",
            "final_heading_error", "max_drive_accel_ratio", "max_steer_accel_ratio", "max_base_speed_ratio",
            "max_yaw_rate_ratio", "max_base_accel_ratio", "max_yaw_accel_ratio")
    row = {k: s[k] for k in keys if k in s}
    row["time_ratio"] = s["traversal_time"] / lower if lower > 0 else math.nan
    if lower_accel is not None:
        row["time_ratio_accel"] = s["traversal_time"] / lower_accel if lower_accel > 0 else math.nan
    row["max_cross_track_error"] = max_cross_track_error(result)
    return row


def compare(scenario, methods: list[str] | None = None, should_stop: Callable[[], bool] | None = None,
            progress: Callable[[str], None] | None = None) -> Comparison:
    """Run ``scenario`` (a :class:`~steerpath.scenario.Scenario`) with each of ``methods``
    (names of METHODS; default :func:`methods_for` its robot) -> :class:`Comparison`.
    ``should_stop``: polled every period and between methods; True ends the comparison
    there (the methods done are kept, ``complete`` False). ``progress(name)``: called as
    each method starts."""
    names = methods_for(scenario.robot) if methods is None else list(methods)
    unknown = [m for m in names if m not in METHODS]
    if unknown:
        raise ValueError(f"methods: expected some of {', '.join(METHODS)}, found {unknown[0]!r}")
    runs: list[MethodRun] = []
    complete = True
    for name in names:
        if should_stop is not None and should_stop():
            complete = False
            break
        if progress is not None:
            progress(name)
        build = METHODS[name][0]
        result = scenario.run(should_stop=should_stop, controller=None if build is None else build(scenario),
                              name=name)
        if not result.complete:
            complete = False
            break
        runs.append(MethodRun(name, result))
    accel = scenario.robot.has_acceleration_bounds
    if runs:  # one T* (and T*_acc) for every run: the same robot, path and heading
        first = runs[0].result
        for r in runs[1:]:
            r.result.lower_bound = first.lower_bound
            if accel:
                r.result.lower_bound_accel = first.lower_bound_accel
    lower = runs[0].result.lower_bound.time if runs else math.nan
    lower_accel = runs[0].result.lower_bound_accel.time if runs and accel else None
    for r in runs:
        r.row = _row(r.result, lower, lower_accel)
    return Comparison(scenario, lower, lower_accel, runs, complete)


__all__ = ["Comparison", "METHODS", "MethodRun", "compare", "max_cross_track_error", "methods_for"]
