"""Command line: ``steerpath run SCENARIO.toml --out DIR [--trajectory]``, ``steerpath demo --out DIR``
and ``steerpath bound SCENARIO.toml [--json] [--ds DS]``.

Exit status: 0 the path end was reached; 3 ``t_max`` ran out first (outputs still
written); 2 a usage error or an invalid scenario (one line on stderr, no outputs);
130 interrupted by Ctrl-C or SIGTERM (the steps done are written, summary.json says
``"complete": false``).
"""

from __future__ import annotations

import argparse
import contextlib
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
    run.add_argument("--trajectory", action="store_true",
                     help="also write trajectory.csv: t, pose, chassis speeds, module states (docs/cli.md)")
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
    for warning in scenario.warnings:
        print(f"steerpath: warning: {scenario.name}: {warning}", file=sys.stderr)

    if args.command == "bound":
        return _bound(scenario, args.ds, args.json)

    result = _run(scenario, Path(args.out))
    if getattr(args, "trajectory", False):
        from .trajectory import write_trajectory

        write_trajectory(result, Path(args.out) / "trajectory.csv", Path(args.out) / "log.csv")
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
    summary says incomplete (no row is ever cut in half); until the outputs are written,
    further signals are ignored.

    Where processes can be forked, the second core works alongside the loop: a writer
    process formats log.csv, and a helper process computes the lower bound T* and imports
    matplotlib, then draws the figures after the run, two at a time (itself and a child).
    A writer or helper that dies is replaced by this process (with a warning); an error
    inside the helper (a figure that cannot be drawn) raises :class:`HelperError` with its
    traceback, after log.csv and summary.json are written."""
    from .record import StreamingLog, fork_context, write_outputs
    from .sim import Recorder, log_columns

    out.mkdir(parents=True, exist_ok=True)
    progress = _Progress()
    stop = []

    def request_stop(signum, frame):
        stop.append(signum)

    previous = {sig: signal.signal(sig, request_stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    ctx = fork_context()
    helper = log = None
    try:
        try:
            if ctx is not None:
                with contextlib.suppress(OSError):  # no process to be had: all done here
                    helper = _Helper(ctx, scenario)
            log = StreamingLog(out / "log.csv", log_columns(scenario.robot.n_wheels), background=True)
            recorder = Recorder(scenario.robot, block_sink=log.write_block, max_rows=MAX_ROWS_IN_MEMORY)
            result = scenario.run(progress=progress, recorder=recorder, should_stop=lambda: bool(stop))
        except BaseException:
            if log is not None:
                log.discard()
            raise
        finally:
            progress.close()
        if helper is None:
            log.finish()
            write_outputs(result, scenario, out, log=False)
            return result
        figures = len(result.data) >= 2
        here = False  # the helper died: T* and the figures are done in this process
        try:
            try:
                if figures:
                    helper.start_figures(result, out)  # drawn while the log is completed
                result.lower_bound = helper.lower_bound()  # the summary's T* (read at once:
                # the helper waits for it to be taken before it draws)
            except HelperDied as err:
                _warn_died(err)
                here = True
        finally:
            log.finish()  # every completed row is kept, whatever else fails
        write_outputs(result, scenario, out, figures=here, log=False)
        if figures and not here:
            try:
                helper.figures()
            except HelperDied as err:
                _warn_died(err)
                result.plot(out)
        return result
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if helper is not None:
            helper.close()


class HelperError(RuntimeError):
    """A helper process of ``steerpath run`` failed (its traceback is in the message) or died."""


def _warn_died(err: HelperError) -> None:
    import warnings

    warnings.warn(f"{err}; done in this process instead", RuntimeWarning, stacklevel=3)


class HelperDied(HelperError):
    """The helper process ended without an answer (killed, or crashed): :func:`_run` then
    computes T* and draws the figures in this process instead."""


class _Helper:
    """The parent's end of the helper process of :func:`_run`. It computes T* and loads
    matplotlib as soon as it starts, then waits for one request: ``("figures", fields, out)``
    (answered with T*, then with the figures' paths) or ``("bound",)`` (answered with T*)."""

    def __init__(self, ctx, scenario):
        from .record import start_process

        self._proc, self._conn = start_process(ctx, _helper_main, ctx, scenario, name="steerpath-helper")
        self._asked = False
        self._bound = None

    def _recv(self, what: str):
        from multiprocessing.connection import wait

        while not self._conn.poll():
            if not self._proc.is_alive() and not self._conn.poll():
                break
            wait([self._conn, self._proc.sentinel])
        try:
            kind, value = self._conn.recv()
        except (EOFError, OSError):  # the helper died (a reset connection, on a socket pair)
            self._proc.join()
            raise HelperDied(f"{what}: the helper process exited with status {self._proc.exitcode}") from None
        if kind == "error":
            raise HelperError(f"{what} failed in the helper process:\n{value}")
        return value

    def _ask(self, request: tuple) -> None:
        if self._asked:
            raise RuntimeError("the helper takes one request")
        self._asked = True
        try:
            self._conn.send(request)
        except OSError:
            pass  # the helper is gone: _recv reports how it ended

    def start_figures(self, result, out: Path) -> None:
        """Hand ``result`` over for its figures, to be written into ``out``."""
        import dataclasses

        fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(result)
                  if f.name not in ("robot", "path", "heading")}
        self._ask(("figures", fields, str(out)))

    def lower_bound(self):
        """The run's :class:`~steerpath.lower_bound.LowerBound` (waits for it)."""
        if self._bound is None:
            if not self._asked:
                self._ask(("bound",))
            self._bound = self._recv("the lower bound T*")
        return self._bound

    def figures(self) -> list[str]:
        """Wait for the figures asked for by :meth:`start_figures`; returns their paths."""
        self.lower_bound()
        return self._recv("the figures")

    def close(self) -> None:
        """End the helper (at once, if it is still working)."""
        if self._proc.is_alive():
            self._proc.kill()
        self._proc.join()
        self._conn.close()


#: the figures the helper draws itself; its child draws the others
_HELPER_FIGURES = ("footprint.png", "drive_speeds.png")


def _helper_main(conn, parent_end, ctx, scenario) -> None:
    """The helper process (see :class:`_Helper`)."""
    import traceback

    from .record import detach_signals

    detach_signals()
    parent_end.close()
    try:
        from .lower_bound import lower_bound
        from .sim import LOWER_BOUND_DS

        bound = ("bound", lower_bound(scenario.robot, scenario.path, scenario.heading, LOWER_BOUND_DS))
    except Exception:
        bound = ("error", traceback.format_exc())
    try:
        from . import plots

        plots.preload()
        loaded = None
    except Exception:
        loaded = traceback.format_exc()
    try:
        msg = conn.recv()
    except (EOFError, OSError):  # the parent is gone
        return
    if not msg:
        return
    with contextlib.suppress(OSError):  # the parent may be gone
        conn.send(bound)
    if msg[0] != "figures" or bound[0] == "error":
        return
    try:
        if loaded is not None:
            raise RuntimeError(f"loading matplotlib failed:\n{loaded}")
        from .sim import SimulationResult

        _, fields, out = msg
        result = SimulationResult(scenario.robot, scenario.path, scenario.heading, **fields)
        result.lower_bound = bound[1]
        from .record import start_process

        theirs = [n for n in plots.figure_names(result) if n not in _HELPER_FIGURES]
        child, inbox = start_process(ctx, _render_main, conn, result, theirs, out,
                                     name="steerpath-figures", daemon=True)
        try:
            plots.write_figures(result, out, _HELPER_FIGURES)
        finally:
            try:
                kind, value = inbox.recv()
            except EOFError:
                kind, value = "error", "the figure process ended without answering"
            child.join()
        if kind == "error" or child.exitcode != 0:
            raise RuntimeError(f"{', '.join(theirs)} (process exit status {child.exitcode}):\n{value}")
        answer = ("figures", [str(Path(out) / n) for n in plots.figure_names(result)])
    except Exception:
        answer = ("error", traceback.format_exc())
    with contextlib.suppress(OSError):
        conn.send(answer)


def _render_main(outbox, inbox, helper_conn, result, names, out) -> None:
    """The helper's child: draw ``names`` of ``result`` into ``out``; answer ("ok", None) or
    ("error", traceback) through ``outbox`` (``inbox``: the helper's end; ``helper_conn``:
    the helper's pipe to the parent, which only the helper answers)."""
    import traceback

    inbox.close()
    helper_conn.close()
    try:
        from .plots import write_figures

        write_figures(result, out, names)
        answer = ("ok", None)
    except Exception:
        answer = ("error", traceback.format_exc())
    with contextlib.suppress(OSError):  # the helper may be gone (killed by the parent)
        outbox.send(answer)
    if answer[0] == "error":
        raise SystemExit(1)


def _bound(scenario, ds: float, as_json: bool) -> int:
    import json

    from .lower_bound import lower_bound

    lb = lower_bound(scenario.robot, scenario.path, scenario.heading, ds)
    extra = {}
    if scenario.robot.has_acceleration_bounds:
        from .lower_bound import lower_bound_accel

        # the planner's grid: no finer than 1e-4 m (its cost grows with the node count)
        extra["lower_bound_time_accel"] = lower_bound_accel(scenario.robot, scenario.path, scenario.heading,
                                                            max(ds, 1e-4)).time
    if as_json:
        print(json.dumps({"name": scenario.name, **lb.to_dict(), **extra}))
    else:
        accel = (f"; with acceleration bounds T*_acc = {extra['lower_bound_time_accel']:.6f} s"
                 if extra else "")
        print(f"{scenario.name}: T* = {lb.time:.6f} s over {lb.length:.6f} m (min v* = "
              f"{lb.min_speed:.6g} m/s, junction stops {lb.junction_time:.3f} s, ds = {ds:g} m){accel}")
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
