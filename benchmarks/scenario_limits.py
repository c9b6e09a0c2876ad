"""What the scenario limits on curves rest on (steerpath.ranges, docs/scenario.md "Accepted
ranges"): build times of Béziers by degree, of near-cusps and hooks, of a path at the
path-wide point limit, and the memory of the arc-length tables.

    .venv/bin/python benchmarks/scenario_limits.py [--seeds N] [--cap S]

Tables (wall clock, this machine; every case in this process, one at a time):

1. Béziers of 300 to 800 control points, random in the unit box (N seeds each) and
   alternating ±A across a line (A = 10, 1e3, 1e5): the slowest and the median build (or
   refusal) and how many cases hit the cap of S seconds (a SIGALRM ends them);
2. near-cusps and hooks of cubics: built or refused, and how fast;
3. loading a path at MAX_CURVE_POINTS: 1,000 cubics, a spline through 4,000 points;
4. bytes per arc-length table interval (tracemalloc over 200 random cubics).

Timings move 2-3x on a shared host: compare rows measured in the same run.
"""

from __future__ import annotations

import argparse
import math
import signal
import statistics
import time
import tracemalloc

import numpy as np


class _Capped(Exception):
    pass


def _alarm(signum, frame):
    raise _Capped()


def timed(make, cap: float) -> tuple[float, str]:
    """(seconds, "built" / "refused" / "capped") of ``make()``, ended after ``cap`` s."""
    from steerpath.errors import InvalidParameter

    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, cap)
    t0 = time.perf_counter()
    try:
        make()
        what = "built"
    except InvalidParameter:
        what = "refused"
    except _Capped:
        what = "capped"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
    return time.perf_counter() - t0, what


def degree_table(seeds: int, cap: float) -> None:
    from steerpath.paths import Bezier

    print("\n| control points | family | slowest s | median s | built / refused / capped |\n|---:|---|---:|---:|---|")
    for n in (300, 400, 600, 700, 800):
        families = {"random box": [np.random.default_rng(k).uniform(-1, 1, (n, 2)).tolist() for k in range(seeds)],
                    "alternating": [[[i / (n - 1) + a * (-1) ** i, 0.5 * a * (-1) ** i] for i in range(n)]
                                    for a in (10.0, 1e3, 1e5)]}
        for name, cases in families.items():
            runs = [timed(lambda pts=pts: Bezier(pts), cap) for pts in cases]
            times = [t for t, _ in runs]
            counts = "/".join(str(sum(w == k for _, w in runs)) for k in ("built", "refused", "capped"))
            print(f"| {n} | {name} | {max(times):.2f} | {statistics.median(times):.2f} | {counts} |", flush=True)


def cusp_table(cap: float) -> None:
    from steerpath.paths import Bezier

    print("\n| cubic | s | result |\n|---|---:|---|")
    for eps in (1e-3, 1e-5, 1e-6, 1e-7):
        t, what = timed(lambda e=eps: Bezier([[0, 0], [1, 0], [0, e], [1, e]]), cap)
        print(f"| near-cusp [[0,0],[1,0],[0,{eps:g}],[1,{eps:g}]] | {t:.3f} | {what} |")
    for d in (1e-2, 1e-3, 1e-4, 1e-6):
        t, what = timed(lambda d=d: Bezier([[0, 0], [1, 0], [2, 0.5], [2 - d, 0.5]]), cap)
        print(f"| hook [[0,0],[1,0],[2,0.5],[{2 - d:g},0.5]] | {t:.3f} | {what} |")


def _scenario(path_tables: str) -> str:
    return ("[robot]\nwheels = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]\nwheel_radius = 0.1\n"
            "max_drive_speed = 1.0\nmax_steer_rate = 2.0\n" + path_tables + "[heading]\ntype = \"tangent\"\n")


def load_table(cap: float) -> None:
    from steerpath import ranges
    from steerpath.scenario import parse_scenario

    n = ranges.MAX_CURVE_POINTS
    cubics = "".join(f'[[path]]\ntype = "bezier"\npoints = [[{x}.0, 0.0], [{x}.3, 0.2], [{x}.6, -0.2], [{x + 1}.0, 0.0]]\n'
                     for x in range(n // 4))
    spline = "[[path]]\ntype = \"spline\"\npoints = [" + ", ".join(
        f"[{k}.0, {0.1 * math.sin(k / 7):.6f}]" for k in range(n)) + "]\n"
    print("\n| path at MAX_CURVE_POINTS | file bytes | load s | result |\n|---|---:|---:|---|")
    for name, tables in ((f"{n // 4} cubics", cubics), (f"a spline through {n} points", spline)):
        text = _scenario(tables)
        t, what = timed(lambda text=text: parse_scenario(text), cap)
        print(f"| {name} | {len(text)} | {t:.2f} | {what} |")


def memory_row() -> None:
    from steerpath.paths import Bezier

    rng = np.random.default_rng(0)
    tracemalloc.start()
    keep, intervals = [], 0
    for _ in range(200):
        b = Bezier((np.array([[0, 0], [1, 0], [1, 1], [2, 1]]) + rng.uniform(-0.3, 0.3, (4, 2))).tolist())
        keep.append(b)
        intervals += len(b.table_nodes) - 1
    used = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    print(f"\n200 random cubics: {intervals} table intervals, {used / 1e6:.1f} MB: {used / intervals:.0f} B per interval")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8, help="random Béziers per degree (default 8)")
    parser.add_argument("--cap", type=float, default=60.0, help="seconds after which a case is ended (default 60)")
    args = parser.parse_args()
    degree_table(args.seeds, args.cap)
    cusp_table(args.cap)
    load_table(args.cap)
    memory_row()


if __name__ == "__main__":
    main()
