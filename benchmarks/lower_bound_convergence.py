"""Report (not a test): T* of every example at ds = 1e-3 and 1e-4 m, and the controller's
closed forms (12a, 12b, 13) integrated along the zero-error path, for paths without stops.

    .venv/bin/python benchmarks/lower_bound_convergence.py
"""

from __future__ import annotations

from pathlib import Path

from steerpath.lower_bound import closed_form_time, lower_bound
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    print("| scenario | T*(1e-3) [s] | T*(1e-4) [s] | rel. change | closed forms [s] | rel. diff |")
    print("|---|---|---|---|---|---|")
    for f in sorted((ROOT / "examples").glob("*.toml")) + [ROOT / "benchmarks" / "scenarios" / "tight_s.toml"]:
        sc = load_scenario(f)
        coarse = lower_bound(sc.robot, sc.path, sc.heading, 1e-3).time
        fine = lower_bound(sc.robot, sc.path, sc.heading, 1e-4)
        if fine.junction_time == 0.0:
            closed = closed_form_time(sc.robot, sc.path, sc.heading, 1e-4)
            tail = f"{closed:.6f} | {(closed - fine.time) / fine.time:.1e}"
        else:
            tail = "(junction stops) | "
        print(f"| {sc.name} | {coarse:.6f} | {fine.time:.6f} | {(coarse - fine.time) / fine.time:.1e} | {tail} |")


if __name__ == "__main__":
    main()
