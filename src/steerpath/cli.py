"""Command line: ``steerpath run SCENARIO.toml --out DIR`` and ``steerpath demo --out DIR``.

Exit status: 0 the path end was reached; 3 ``t_max`` ran out first (outputs still
written); 2 a usage error or an invalid scenario (one line on stderr, no outputs).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Sequence

EXIT_OK, EXIT_INVALID, EXIT_TIMEOUT = 0, 2, 3


class _Progress:
    """A progress line on stderr, shown only once a run has taken over a second."""

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.start = time.perf_counter()
        self.shown = False

    def __call__(self, s: float, length: float) -> None:
        if time.perf_counter() - self.start < 1.0:
            return
        self.shown = True
        frac = s / length if length > 0 else 1.0
        self.stream.write(f"\rsteerpath: s = {s:.3f} / {length:.3f} m ({100 * frac:5.1f} %)")
        self.stream.flush()

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="steerpath", description=(
        "Bounded-velocity path following for robots with independently steered wheels."))
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario file and write its outputs")
    run.add_argument("scenario", help="scenario file (TOML)")
    run.add_argument("--out", required=True, help="output folder (created if needed)")
    demo = sub.add_parser("demo", help="run the built-in iMoro experiment")
    demo.add_argument("--out", required=True, help="output folder (created if needed)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    args = _parser().parse_args(argv)
    from .scenario import ScenarioError, load_scenario

    try:
        if args.command == "run":
            scenario = load_scenario(args.scenario)
        else:
            from .demo import imoro_demo

            scenario = imoro_demo()
    except ScenarioError as err:
        print(f"steerpath: error: {err}", file=sys.stderr)
        return EXIT_INVALID

    from .record import write_outputs

    progress = _Progress()
    try:
        result = scenario.run(progress=progress)
    finally:
        progress.close()
    write_outputs(result, scenario, args.out)
    s = result.summary()
    print(f"{scenario.name}: {'end reached' if s['reached_end'] else 't_max reached'} after "
          f"{s['traversal_time']:.2f} s ({s['steps']} steps); final position error "
          f"{1000 * s['final_position_error']:.3f} mm; max drive ratio {s['max_drive_ratio']:.4f}, "
          f"max steer ratio {s['max_steer_ratio']:.4f}; outputs in {args.out}")
    return EXIT_OK if result.reached_end else EXIT_TIMEOUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
