"""Command line: ``steerpath run SCENARIO.toml --out DIR``, ``steerpath demo --out DIR``
and ``steerpath bound SCENARIO.toml [--json] [--ds DS]``.

Exit status: 0 the path end was reached; 3 ``t_max`` ran out first (outputs still
written); 2 a usage error or an invalid scenario (one line on stderr, no outputs);
130 interrupted by Ctrl-C or SIGTERM (the steps done are written, summary.json says
``"complete": false``).
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path
from typing import Sequence

EXIT_OK, EXIT_INVALID, EXIT_TIMEOUT, EXIT_INTERRUPTED = 0, 2, 3, 130

#: rows a run keeps in memory for its figures (the log file gets every row)
MAX_ROWS_IN_MEMORY = 50_000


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
    bound = sub.add_parser("bound", help="the zero-error minimum traversal time T* of a scenario")
    bound.add_argument("scenario", help="scenario file (TOML)")
    bound.add_argument("--json", action="store_true", help="print a JSON object")
    bound.add_argument("--ds", type=_positive, default=1e-4, help="grid spacing [m] (default 1e-4)")
    return p


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, found {text!r}") from None
    if not (value > 0.0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a number > 0, found {text!r}")
    return value


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status. ``argv``: the command-line arguments without the
    program name (default ``sys.argv[1:]``)."""
    args = _parser().parse_args(argv)
    from .scenario import ScenarioError, load_scenario

    try:
        if args.command in ("run", "bound"):
            scenario = load_scenario(args.scenario)
        else:
            from .demo import imoro_demo

            scenario = imoro_demo()
    except ScenarioError as err:
        print(f"steerpath: error: {err}", file=sys.stderr)
        return EXIT_INVALID

    if args.command == "bound":
        return _bound(scenario, args.ds, args.json)

    result = _run(scenario, Path(args.out))
    s = result.summary()
    if not result.complete:
        print(f"{scenario.name}: interrupted after {s['traversal_time']:.2f} s ({s['steps']} steps); "
              f"the steps done are in {args.out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"{scenario.name}: {'end reached' if s['reached_end'] else 't_max reached'} after "
          f"{s['traversal_time']:.2f} s ({s['steps']} steps); final position error "
          f"{1000 * s['final_position_error']:.3f} mm; max drive ratio {s['max_drive_ratio']:.4f}, "
          f"max steer ratio {s['max_steer_ratio']:.4f}; outputs in {args.out}")
    return EXIT_OK if result.reached_end else EXIT_TIMEOUT


def _run(scenario, out: Path):
    """Run ``scenario``, streaming log.csv into ``out``, then write the other outputs. Ctrl-C
    or SIGTERM ends the run after the period under way: the rows done so far are kept and the
    summary says incomplete (no row is ever cut in half)."""
    from .record import StreamingLog, write_outputs
    from .sim import Recorder, log_columns

    out.mkdir(parents=True, exist_ok=True)
    log = StreamingLog(out / "log.csv", log_columns(scenario.robot.n_wheels))
    recorder = Recorder(scenario.robot, sink=log.write, max_rows=MAX_ROWS_IN_MEMORY)
    progress = _Progress()
    stop = []

    def request_stop(signum, frame):
        stop.append(signum)

    previous = {sig: signal.signal(sig, request_stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        result = scenario.run(progress=progress, recorder=recorder, should_stop=lambda: bool(stop))
    except BaseException:
        log.discard()
        raise
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        progress.close()
    log.finish()
    write_outputs(result, scenario, out, log=False)
    return result


def _bound(scenario, ds: float, as_json: bool) -> int:
    import json

    from .lower_bound import lower_bound

    lb = lower_bound(scenario.robot, scenario.path, scenario.heading, ds)
    if as_json:
        print(json.dumps({"name": scenario.name, **lb.to_dict()}))
    else:
        print(f"{scenario.name}: T* = {lb.time:.6f} s over {lb.length:.6f} m (min v* = "
              f"{lb.min_speed:.6g} m/s, junction stops {lb.junction_time:.3f} s, ds = {ds:g} m)")
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
