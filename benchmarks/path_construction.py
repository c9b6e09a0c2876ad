"""Path construction and query costs, and `steerpath run` on short FRC-like paths.

    .venv/bin/python benchmarks/path_construction.py            # every table
    PYTHONPATH=OTHER/src .venv/bin/python benchmarks/path_construction.py --frame-only

Tables (best of a few repeats, wall clock, this machine):

1. construction time of cubic Béziers without and with hooks (the last control point beside
   or behind the end anchor), a near-cusp (refused) and a 10 km cubic, high-degree Béziers
   (20 to 1,100 control points), splines through 5 and 50 waypoints, and PathPlanner files
   (the test fixtures and the example), with the table's interval count;
2. the cost of one ``Path.frame`` query (``--frame-only`` prints only this table, using
   nothing but Bezier, Line and Path, so it runs on an older steerpath too: put its ``src`` on
   PYTHONPATH to get a reference measured on the same machine);
3. ``steerpath run`` on FRC-size swerve robots with 4.5 m/s modules along PathPlanner paths
   of about a second: the process's wall time (start-up, loading, loop, T*, figures) and the
   loop's own ``wall_time`` from summary.json.

Timings move 2-3x on a shared host: compare rows measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path as FilePath

ROOT = FilePath(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures" / "pathplanner"

CUBICS = {
    "cubic (reference S)": [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 2.0]],
    "cubic, end hook (turn in last 2 cm)": [[0.0, 0.0], [1.5, 0.0], [3.0, 0.28], [3.0, 0.3]],
    "cubic, end hook (overshoot 2 cm)": [[0.0, 0.0], [1.5, 0.0], [3.0, 0.3], [2.98, 0.31]],
    "cubic, hook 1 cm (radius 26 um)": [[0.0, 0.0], [1.0, 0.0], [2.0, 0.5], [1.99, 0.5]],
    "near-cusp [[0,0],[1,0],[0,1e-5],[1,1e-5]]": [[0.0, 0.0], [1.0, 0.0], [0.0, 1e-5], [1.0, 1e-5]],
    "10 km cubic": [[0.0, 0.0], [5000.0, 0.0], [5000.0, 10000.0], [10000.0, 10000.0]],
    "cubic at x = 1e300": [[1e300, 0.0], [1e300, 1e290], [2e300, 1e290], [2e300, 0.0]],
}


def best(fn, repeat: int = 3) -> float:
    """Best wall time [s] of ``repeat`` calls of ``fn``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def wavy(n: int) -> list[list[float]]:
    """n control points along 10 m, each up to 1 m off the x axis (seeded)."""
    import numpy as np

    rng = np.random.default_rng(3)
    return [[i * 10.0 / (n - 1), float(rng.uniform(-1.0, 1.0))] for i in range(n)]


def build(make) -> tuple[float, str]:
    """(seconds, what came of it) for the constructor call ``make``."""
    from steerpath.errors import InvalidParameter

    try:
        seg = make()
    except InvalidParameter as err:
        return best(lambda: _refused(make)), f"refused: {str(err)[:70]}..."
    nodes = getattr(seg, "table_nodes", None)
    return best(make), f"{len(nodes) - 1} intervals" if nodes is not None else "built"


def _refused(make) -> None:
    from steerpath.errors import InvalidParameter

    try:
        make()
    except InvalidParameter:
        pass


def construction_table() -> list[tuple[str, float, str]]:
    from steerpath.paths import Bezier, Spline
    from steerpath.pathplanner import load_pathplanner

    rows = []
    for name, pts in CUBICS.items():
        rows.append((name, *build(lambda pts=pts: Bezier(pts))))
    for n in (20, 40, 60, 100, 200, 1100):
        rows.append((f"Bezier of {n} control points", *build(lambda n=n: Bezier(wavy(n)))))
    for n in (5, 50):
        rows.append((f"spline through {n} waypoints", *build(lambda n=n: Spline(wavy(n)))))
    for file in (FIXTURES / "Hooked2025.path", FIXTURES / "Pickup2024.path", ROOT / "examples/paths/ExampleRoute.path"):
        t = best(lambda file=file: load_pathplanner(file))
        pp = load_pathplanner(file)
        rows.append((f"PathPlanner {file.name}", t, f"{len(pp.segments)} cubics, "
                     f"{sum(len(s.table_nodes) - 1 for s in pp.segments)} intervals"))
    return rows


def frame_table() -> list[tuple[str, float]]:
    """Cost [s] of one Path.frame(s) call, s spread over the path."""
    from steerpath import Bezier, Line, Path

    paths = {"line": Path([Line((0, 0), (3, 0))]),
             "cubic (reference S)": Path([Bezier(CUBICS["cubic (reference S)"])]),
             "cubic + line": Path([Bezier(CUBICS["cubic (reference S)"]), Line((2, 2), (3, 2))]),
             "cubic, end hook (turn in last 2 cm)": Path([Bezier(CUBICS["cubic, end hook (turn in last 2 cm)"])])}
    out = []
    for name, p in paths.items():
        ss = [p.length * (i + 0.5) / 1000 for i in range(1000)]
        frame = p.frame

        def sweep():
            for s in ss:
                frame(s)

        out.append((name, min(timeit.repeat(sweep, number=20, repeat=7)) / 20 / 1000))
    return out


def run_table() -> list[tuple[str, float, dict]]:
    out = []
    exe = FilePath(sys.executable).with_name("steerpath")
    example = (ROOT / "examples" / "pathplanner_route.toml").read_text()  # its FRC robot
    with tempfile.TemporaryDirectory() as tmp:
        for file in (ROOT / "examples/paths/ExampleRoute.path", FIXTURES / "Hooked2025.path"):
            scenario = FilePath(tmp) / f"{file.stem}.toml"
            scenario.write_text(example.replace('"paths/ExampleRoute.path"', json.dumps(str(file))))
            times = []
            for k in range(3):
                t0 = time.perf_counter()
                subprocess.run([str(exe), "run", str(scenario), "--out", f"{tmp}/out{k}"], check=True,
                               capture_output=True)
                times.append(time.perf_counter() - t0)
            summary = json.loads((FilePath(tmp) / "out0" / "summary.json").read_text())
            out.append((file.name, min(times), summary))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frame-only", action="store_true", help="only the Path.frame table")
    args = parser.parse_args()
    import steerpath

    print(f"steerpath from {FilePath(steerpath.__file__).parent}")
    print("\n| Path.frame query | us per call |\n|---|---:|")
    for name, t in frame_table():
        print(f"| {name} | {1e6 * t:.3f} |")
    if args.frame_only:
        return
    print("\n| construction | ms | result |\n|---|---:|---|")
    for name, t, what in construction_table():
        print(f"| {name} | {1e3 * t:.1f} | {what} |")
    print("\n| steerpath run (FRC robot, 4.5 m/s modules) | process wall s | loop wall s | T s | T* s | "
          "T / T* | final error mm |\n|---|---:|---:|---:|---:|---:|---:|")
    for name, t, s in run_table():
        print(f"| {name} | {t:.2f} | {s['wall_time']:.3f} | {s['traversal_time']:.2f} | "
              f"{s['lower_bound_time']:.3f} | {s['traversal_time'] / s['lower_bound_time']:.4f} | "
              f"{1e3 * s['final_position_error']:.3f} |")


if __name__ == "__main__":
    main()
