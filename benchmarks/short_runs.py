"""Wall time of `steerpath run` on a short path, end to end (interpreter start included).

A run on a path of about 1 s (benchmarks/scenarios/short_frc.toml: an FRC-style swerve, a
4 m S-curve at 4.5 m/s, 50 Hz) is mostly fixed cost: the interpreter, numpy, T*, and the
figures. This script times, in fresh processes and interleaved so that a load on the host
affects every case alike,

- `steerpath --version` (the interpreter and the command line alone: the reference),
- `steerpath run ... --no-figures` (target <= 0.5 s on the bench machine),
- `steerpath run ...` with the four figures (target <= 1.5 s),

and prints the median and the fastest of each, and the medians over the reference's.

    .venv/bin/python benchmarks/short_runs.py [--repeat N] [--scenario FILE]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
STEERPATH = Path(sys.executable).parent / "steerpath"


def timed(argv: list[str], ok: tuple[int, ...]) -> float:
    """Wall time [s] of the command ``argv``, which must end with a status in ``ok``."""
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in ok:
        raise SystemExit(f"{' '.join(argv)}: exit status {proc.returncode}\n{proc.stderr}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs of each case (default 7)")
    parser.add_argument("--scenario", default=str(HERE / "scenarios" / "short_frc.toml"))
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp(prefix="steerpath-short-"))
    cases = {
        "steerpath --version (reference)": ([str(STEERPATH), "--version"], (0,)),
        "run --no-figures": ([str(STEERPATH), "run", args.scenario, "--out", str(out / "a"), "--no-figures"], (0, 3)),
        "run with figures": ([str(STEERPATH), "run", args.scenario, "--out", str(out / "b")], (0, 3)),
    }
    times: dict[str, list[float]] = {name: [] for name in cases}
    try:
        for name, (argv, ok) in cases.items():  # warm the file cache once
            timed(argv, ok)
        for _ in range(args.repeat):
            for name, (argv, ok) in cases.items():
                times[name].append(timed(argv, ok))
    finally:
        shutil.rmtree(out, ignore_errors=True)
    ref = statistics.median(times["steerpath --version (reference)"])
    print(f"{Path(args.scenario).name}, {args.repeat} runs each, interleaved\n")
    print("| command | median [s] | fastest [s] | median / reference |")
    print("|---|---|---|---|")
    for name, ts in times.items():
        print(f"| {name} | {statistics.median(ts):.3f} | {min(ts):.3f} | {statistics.median(ts) / ref:.1f} |")


if __name__ == "__main__":
    main()
