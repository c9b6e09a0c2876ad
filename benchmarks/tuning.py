"""The gains' trade-offs, measured (docs/tuning.md): T/T*, the distance to converge and the
final error over k1, k2, k3 and epsilon, one varied at a time around the defaults, on two
example scenarios started off the path; and, under localisation noise, how often the
wheels' steering rates ride their limit.

    .venv/bin/python benchmarks/tuning.py        # or: make tuning
    .venv/bin/python benchmarks/tuning.py my_robot.toml --out /tmp/tuning   # your scenario

Writes docs/figures/tuning_<scenario>.png and benchmarks/TUNING.md (the numbers behind them),
or, for scenario files given, tuning_<name>.png and TUNING.md into --out (each from its own
start: give it a [start] off the path to see convergence).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import sys
from pathlib import Path

import numpy as np

from steerpath import Faults, Gains, Pose2d, simulate
from steerpath.scenario import Scenario, load_scenario, scenario_from_dict

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FIGURES = ROOT / "docs" / "figures"

#: the scenarios, each with its own start or one offset from its path start (behind it
#: dx < 0, left of it dy > 0 in the path's frame [m], dtheta [rad]): about a third of the
#: robot's size off the path. The PathPlanner route runs without its file's global
#: constraints (apply_constraints = false): this study is of the gains at velocity bounds,
#: with T* the velocity-bounded minimum time
SCENARIOS = {"imoro_demo": (ROOT / "examples" / "imoro_demo.toml", None),
             "pathplanner_route": (ROOT / "examples" / "pathplanner_route.toml", (-0.10, -0.12, 0.2))}
#: the values tried for each gain (around the scenarios' own)
SWEEPS = {"along_track": ("k1 [1/m]", [0.25, 0.5, 1.0, 2.0, 4.0]),
          "approach_sine": ("k2", [0.2, 0.35, 0.5, 0.75, 1.0]),
          "heading": ("k3 [1/m]", [0.25, 0.5, 1.0, 2.0, 4.0]),
          "boundary_layer": ("ε [m]", [0.005, 0.01, 0.02, 0.05, 0.1, 0.2])}
#: converged: |ye| below this [m] and |theta_e| below CONVERGED_HEADING [rad] (first time)
CONVERGED_POSITION, CONVERGED_HEADING = 5e-3, 5e-3
#: the localisation noise of the noisy runs, per period: position [m] and heading [rad]
NOISE = (0.002, 0.002)
#: a period "rides the limit" when a wheel's steering rate is at least this share of its bound
RIDING = 0.9


def scenario_start(sc, offset):
    """The scenario's own start, or its path start moved by ``offset`` (dx, dy in the
    path's frame there, dtheta)."""
    if offset is None:
        return sc.start
    f = sc.path.frame(0.0)
    theta = sc.heading.evaluate(0.0, f).theta
    c, s = math.cos(f.tangent_angle), math.sin(f.tangent_angle)
    return Pose2d(f.x + c * offset[0] - s * offset[1], f.y + s * offset[0] + c * offset[1], theta + offset[2])


def converged_at(res, column: str, threshold: float) -> float:
    """Distance [m] Q travelled until |``column``| first fell below ``threshold`` (inf when
    it never did)."""
    good = np.flatnonzero(np.abs(res.column(column)) < threshold)
    if not len(good):
        return math.inf
    k = int(good[0])
    x, y = res.column("x"), res.column("y")
    return float(np.sum(np.hypot(np.diff(x[:k + 1]), np.diff(y[:k + 1]))))


def measure(sc, start, gains: Gains, noise: bool) -> dict:
    faults = Faults(position_noise=NOISE[0], heading_noise=NOISE[1], seed=1) if noise else None
    res = simulate(sc.robot, sc.path, sc.heading, gains, start, sc.dt, sc.t_max, faults=faults)
    s = res.summary()
    rates = np.abs(res.wheel_columns("steer_rate")) / sc.robot.max_steer_rate
    return {"ratio": s["traversal_time"] / s["lower_bound_time"], "reached": s["reached_end"],
            "final": s["final_position_error"], "ye_converged": converged_at(res, "ye", CONVERGED_POSITION),
            "heading_converged": converged_at(res, "theta_e", CONVERGED_HEADING),
            "riding": float(np.mean(np.max(rates, axis=1) >= RIDING))}


def velocity_bounded(path) -> Scenario:
    """The scenario at ``path`` with no PathPlanner file's constraints applied."""
    data = tomllib.loads(path.read_text())
    for table in data["path"]:
        if table.get("type") == "pathplanner":
            table["apply_constraints"] = False
    return scenario_from_dict(data, str(path), default_name=path.stem, base_dir=path.parent)


def sweep(sc: Scenario, offset) -> tuple[dict, Gains]:
    name = sc.name
    start = scenario_start(sc, offset)
    out = {}
    for field, (label, values) in SWEEPS.items():
        rows = []
        for value in values:
            gains = dataclasses.replace(sc.gains, **{field: value})
            rows.append((value, measure(sc, start, gains, False), measure(sc, start, gains, True)))
        out[field] = rows
        print(f"{name}: {label} done", file=sys.stderr)
    return out, sc.gains, name


def _gains(g: Gains) -> str:
    return f"k1 = {g.along_track:g}, k2 = {g.approach_sine:g}, k3 = {g.heading:g}, ε = {g.boundary_layer:g}"


def figure(name: str, data: dict, gains: Gains, out: Path) -> Path:
    from matplotlib.ticker import FuncFormatter, NullFormatter

    from steerpath.plots import new_figure, save_png

    fig, _ = new_figure(1, layout="constrained")
    fig.clear()
    fig.set_size_inches(11.0, 10.0)
    grid = fig.subplots(4, 4, squeeze=False)
    noise = f"noise {1000 * NOISE[0]:g} mm / {1000 * NOISE[1]:g} mrad"
    for col, (field, rows) in enumerate(data.items()):
        label, _ = SWEEPS[field]
        x = [r[0] for r in rows]
        panels = ((0, "T / T*", (("ratio", 1, "o-", "C0", "exact pose"), ("ratio", 2, "s--", "C3", noise))),
                  (1, "converged after [m]", (("ye_converged", 1, "o-", "C0", f"|ye| < {1000 * CONVERGED_POSITION:g} mm"),
                                               ("heading_converged", 1, "^-", "C2",
                                                f"|θe| < {1000 * CONVERGED_HEADING:g} mrad"))),
                  (2, "final error [mm]", (("final", 1, "o-", "C0", "exact pose"), ("final", 2, "s--", "C3", noise))),
                  (3, f"periods steering ≥ {RIDING:g} limit", (("riding", 2, "s--", "C3", noise),)))
        for row, ylabel, lines in panels:
            ax = grid[row][col]
            for key, which, style, colour, text in lines:
                scale = 1000.0 if key == "final" else 1.0
                ax.plot(x, [scale * r[which][key] for r in rows], style, color=colour, label=text)
            ax.set_xscale("log")
            ax.set_xticks(x, [f"{v:g}" for v in x])
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.tick_params(axis="x", labelsize="x-small")
            if row == 2:
                ax.set_yscale("log")
                ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
                ax.yaxis.set_minor_formatter(NullFormatter())
            ax.grid(True, alpha=0.3)
            if col == 0:
                ax.set_ylabel(ylabel)
                ax.legend(fontsize="x-small")
            if row == 3:
                ax.set_xlabel(label)
        grid[0][col].set_title(f"varying {label.split()[0]}")
    fig.suptitle(f"{name}: one gain at a time, the others at the scenario's ({_gains(gains)})")
    out.mkdir(parents=True, exist_ok=True)
    return save_png(fig, out / f"tuning_{name}.png")


def table(name: str, data: dict, gains: Gains) -> list[str]:
    lines = [f"### {name}", "", f"The others at the scenario's gains: {_gains(gains)}.", "",
             "| gain | value | T/T* | ye converged after [m] | θe converged after [m] | final error [mm] | "
             f"with noise: T/T* | steering ≥ {RIDING:g} of limit | final error [mm] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for field, rows in data.items():
        label, _ = SWEEPS[field]
        for value, clean, noisy in rows:
            lines.append(f"| {label} | {value:g} | {clean['ratio']:.4f} | {clean['ye_converged']:.3f} | "
                         f"{clean['heading_converged']:.3f} | "
                         f"{1000 * clean['final']:.3f} | {noisy['ratio']:.4f} | {100 * noisy['riding']:.1f} % | "
                         f"{1000 * noisy['final']:.2f}{'' if noisy['reached'] else ' (not arrived)'} |")
    return lines + [""]


def main(argv: list[str] | None = None) -> None:
    import argparse

    p = argparse.ArgumentParser(description="the gains' trade-offs on scenarios (docs/tuning.md)")
    p.add_argument("scenarios", nargs="*", help="scenario files (default: the two of the guide)")
    p.add_argument("--out", help="folder for the figures and TUNING.md (default: docs/figures, benchmarks)")
    args = p.parse_args(argv)
    if args.scenarios:
        runs = [(load_scenario(f), None) for f in args.scenarios]
        figures = table_dir = Path(args.out or ".")
    else:
        runs = [(velocity_bounded(path), offset) for path, offset in SCENARIOS.values()]
        figures, table_dir = (Path(args.out), Path(args.out)) if args.out else (FIGURES, HERE)
    lines = ["# Tuning measurements", "", "Generated by `benchmarks/tuning.py` (`make tuning`); read with "
             "docs/tuning.md. Each row varies one gain, the others at the scenario's. 'converged after': "
             f"the distance Q travelled until |ye| < {1000 * CONVERGED_POSITION:g} mm, or |θe| < "
             f"{1000 * CONVERGED_HEADING:g} mrad, the first time. Noise: Gaussian, {1000 * NOISE[0]:g} mm and "
             f"{1000 * NOISE[1]:g} mrad per period, seed 1, no filter.", ""]
    for sc, offset in runs:
        data, gains, name = sweep(sc, offset)
        figure(name, data, gains, figures)
        lines += table(name, data, gains)
    table_dir.mkdir(parents=True, exist_ok=True)
    (table_dir / "TUNING.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
