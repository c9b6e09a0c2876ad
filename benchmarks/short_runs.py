"""Wall time of `steerpath run` on a short path, end to end (interpreter start included).

A run on a path of about 1 s (benchmarks/scenarios/short_frc.toml: an FRC-style swerve, a
4 m S-curve at 4.5 m/s, 50 Hz) is mostly fixed cost: the interpreter, numpy, T*, and the
figures. This script times, in fresh processes and interleaved so that a load on the host
affects every case alike,

- `steerpath --version` (the interpreter and the command line alone: the reference),
- `steerpath run ... --no-figures` (target <= 0.5 s on the bench machine),
- `steerpath run ...` with the four figures (target <= 1.5 s),
- `steerpath bound --json` on a 1 km line (examples/straight_crab.toml made 1 km long;
  target <= 2 s and <= 200 MB, peak resident memory from the child's rusage),

and prints the median and the fastest of each, the medians over the reference's, and the peak resident memory of the bound.
`make bench` appends the same table to benchmarks/RESULTS.md (:func:`section`).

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
KM_LINE = HERE.parent / "examples" / "straight_crab.toml"
STEERPATH = Path(sys.executable).parent / "steerpath"


def timed(argv: list[str], ok: tuple[int, ...]) -> float:
    """Wall time [s] of the command ``argv``, which must end with a status in ``ok``."""
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in ok:
        raise SystemExit(f"{' '.join(argv)}: exit status {proc.returncode}\n{proc.stderr}")
    return wall


def measure(scenario: str, repeat: int) -> tuple[dict[str, list[float]], float]:
    """Wall times [s] of each case, ``repeat`` runs interleaved after one warm-up, and the
    peak resident memory [MB] of the 1 km bound."""
    out = Path(tempfile.mkdtemp(prefix="steerpath-short-"))
    km = out / "km.toml"
    km.write_text(KM_LINE.read_text().replace("to = [2.0, 0.0]", "to = [1000.0, 0.0]"))
    cases = {
        "steerpath --version (reference)": ([str(STEERPATH), "--version"], (0,)),
        "run --no-figures": ([str(STEERPATH), "run", scenario, "--out", str(out / "a"), "--no-figures"], (0, 3)),
        "run with figures": ([str(STEERPATH), "run", scenario, "--out", str(out / "b")], (0, 3)),
        "bound --json, 1 km line": ([str(STEERPATH), "bound", str(km), "--json"], (0,)),
    }
    times: dict[str, list[float]] = {name: [] for name in cases}
    try:
        for name, (argv, ok) in cases.items():  # warm the file cache once
            timed(argv, ok)
        for _ in range(repeat):
            for name, (argv, ok) in cases.items():
                times[name].append(timed(argv, ok))
        return times, peak_memory(cases["bound --json, 1 km line"][0])
    finally:
        shutil.rmtree(out, ignore_errors=True)


def peak_memory(argv: list[str]) -> float:
    """Peak resident memory [MB] of the command ``argv``, run alone in a fresh process."""
    probe = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], capture_output=True); "
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    out = subprocess.run([sys.executable, "-c", probe, *argv], capture_output=True, text=True, check=True)
    return int(out.stdout) / 1024.0


def table(scenario: str, repeat: int) -> list[str]:
    """The Markdown table of :func:`measure`."""
    times, peak_mb = measure(scenario, repeat)
    ref = statistics.median(times["steerpath --version (reference)"])
    lines = [f"{Path(scenario).name} and a 1 km line, {repeat} runs each, interleaved (`benchmarks/short_runs.py`); "
             f"peak resident memory of the 1 km bound {peak_mb:.0f} MB", "",
             "| command | median [s] | fastest [s] | median / reference |", "|---|---|---|---|"]
    for name, ts in times.items():
        lines.append(f"| {name} | {statistics.median(ts):.3f} | {min(ts):.3f} | {statistics.median(ts) / ref:.1f} |")
    return lines


def section(repeat: int = 5) -> str:
    """The RESULTS.md section: short runs and the 1 km bound."""
    return "\n".join(["## Short runs and a long bound", "",
                      *table(str(HERE / "scenarios" / "short_frc.toml"), repeat)]) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs of each case (default 7)")
    parser.add_argument("--scenario", default=str(HERE / "scenarios" / "short_frc.toml"))
    args = parser.parse_args()
    print("\n".join(table(args.scenario, args.repeat)))


if __name__ == "__main__":
    main()
