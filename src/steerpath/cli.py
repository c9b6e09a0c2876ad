"""Command line: ``steerpath run SCENARIO.toml --out DIR [--no-figures] [--trajectory]``,
``steerpath demo --out DIR [--no-figures] [--trajectory]``, ``steerpath compare SCENARIO.toml
--out DIR [--no-figures]``, ``steerpath bound SCENARIO.toml [--json] [--ds DS]`` and
``steerpath --version`` (docs/cli.md).

Exit status: 0 the path end was reached; 3 ``t_max`` ran out first (outputs still
written); 2 a usage error, an invalid scenario or an output folder that cannot take the
outputs (one line on stderr, nothing written); 4 the run ended but an output could not be
written (a figure that cannot be drawn, a full disk: one line on stderr says what is kept);
130 interrupted by SIGINT, SIGTERM or SIGHUP (the steps done are written, summary.json says
``"complete": false``); 1 an internal error (one line on stderr; a bug to report).

Nothing here imports numpy or matplotlib until a command needs them, so ``--help`` and
``--version`` answer at once.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from . import __version__, console

EXIT_OK, EXIT_INTERNAL, EXIT_INVALID, EXIT_TIMEOUT, EXIT_OUTPUT, EXIT_INTERRUPTED = 0, 1, 2, 3, 4, 130

#: rows a run keeps in memory for its figures (the log file gets every row)
MAX_ROWS_IN_MEMORY = 50_000

#: most samples ``steerpath bound`` takes for T* (path length / ds)
MAX_BOUND_SAMPLES = 10**8
#: finest grid [m] of ``steerpath bound``'s T*_acc (see accel_bound_ds)
MIN_ACCEL_DS = 1e-4
#: the files ``--trajectory`` and ``--mcap`` write
TRAJECTORY, MCAP = "trajectory.csv", "run.mcap"


class _Progress:
    """Progress of a run on ``stream`` (default: stderr), shown only once the run has taken
    over a second: redrawn in place on a terminal, else a plain line at most every
    :attr:`PLAIN_EVERY` seconds (so a log file gets whole lines)."""

    PLAIN_EVERY = 10.0

    def __init__(self, stream=None, tty: bool | None = None):
        self.stream = stream
        self.tty = _isatty(stream if stream is not None else sys.stderr) if tty is None else tty
        self.start = time.perf_counter()
        self.shown = False
        self._last = -float("inf")

    def __call__(self, s: float, length: float) -> None:
        now = time.perf_counter()
        if now - self.start < 1.0 or (not self.tty and now - self._last < self.PLAIN_EVERY):
            return
        self._last = now
        frac = s / length if length > 0 else 1.0
        text = f"steerpath: s = {s:.3f} / {length:.3f} m ({100 * frac:5.1f} %)"
        self.shown = True
        console.write(f"\r{text}" if self.tty else f"{text}\n", self.stream)

    def close(self) -> None:
        if self.shown and self.tty:
            console.write("\n", self.stream)


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, OSError, ValueError):
        return False


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="steerpath", description=(
        "Bounded-velocity path following for robots with independently steered wheels."))
    p.add_argument("--version", action="version", version=f"steerpath {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario file and write its outputs")
    run.add_argument("scenario", help="scenario file (TOML)")
    demo = sub.add_parser("demo", help="run the built-in iMoro experiment")
    for cmd in (run, demo):
        cmd.add_argument("--out", required=True, help="output folder (created if needed)")
        cmd.add_argument("--no-figures", action="store_true", help="write no PNG figures")
        cmd.add_argument("--trajectory", action="store_true",
                         help="also write trajectory.csv: t, pose, chassis speeds, module states (docs/cli.md)")
        cmd.add_argument("--mcap", action="store_true",
                         help="also write run.mcap: the run as ROS 2 messages (Foxglove, rosbags; the log extra)")
    comp = sub.add_parser("compare", help="run steerpath and today's methods on a scenario, side by side")
    comp.add_argument("scenario", help="scenario file (TOML)")
    comp.add_argument("--out", required=True, help="output folder (created if needed)")
    comp.add_argument("--no-figures", action="store_true", help="write no compare.png")
    bound = sub.add_parser("bound", help="the zero-error minimum traversal time T* of a scenario")
    bound.add_argument("scenario", help="scenario file (TOML)")
    bound.add_argument("--json", action="store_true", help="print a JSON object")
    bound.add_argument("--ds", type=_positive, default=1e-4, help="grid spacing [m] (default 1e-4)")
    for cmd in (run, comp, bound):
        cmd.add_argument("--no-unit-checks", action="store_true",
                         help="no warnings for values that look like unit slips (degrees, millimetres, ...)")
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
    import warnings

    console.guard_streams()
    signals = console.Signals()
    shown = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        signals.install()
        try:
            args = _parser().parse_args(argv)
        except SystemExit as exc:  # --help, --version or a usage error, printed by argparse
            return exc.code if isinstance(exc.code, int) else EXIT_INVALID
        return _command(args, signals)
    except console.Interrupted as exc:
        console.say(f"steerpath: interrupted ({exc.name}); nothing written", err=True)
        return EXIT_INTERRUPTED
    except Exception as exc:  # a bug: one line, not a traceback
        console.say(f"steerpath: internal error: {_where(exc)}; please report it", err=True)
        return EXIT_INTERNAL
    finally:
        warnings.showwarning = shown
        signals.restore()
        console.flush()


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one line on stderr (``steerpath: warning: Category: message``)."""
    console.say(f"steerpath: warning: {category.__name__}: {message}", err=True)


def _where(exc: BaseException) -> str:
    """``Type: message (at file:line)`` of ``exc``'s innermost frame."""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    where = f" (at {Path(tb.tb_frame.f_code.co_filename).name}:{tb.tb_lineno})" if tb is not None else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _command(args, signals: console.Signals) -> int:
    from .scenario import ScenarioError, load_scenario

    try:
        if args.command in ("run", "bound", "compare"):
            scenario = load_scenario(args.scenario)
        else:
            from .demo import imoro_demo

            scenario = imoro_demo()
    except ScenarioError as err:
        console.say(f"steerpath: error: {err}", err=True)
        return EXIT_INVALID
    warnings = list(scenario.warnings)
    if args.command != "demo" and not args.no_unit_checks:
        from .plausibility import check

        warnings += check(scenario)
    for warning in warnings:
        console.say(f"steerpath: warning: {scenario.name}: {warning}", err=True)
    if args.command == "bound":
        return _bound(scenario, args.ds, args.json)
    if scenario.plant == "mujoco":
        from .physics import PhysicsUnavailable, require_mujoco

        try:
            require_mujoco()
        except PhysicsUnavailable as exc:
            console.say(f"steerpath: error: {scenario.name}: {exc}; nothing written", err=True)
            return EXIT_INVALID
    if args.command == "compare":
        return _compare_command(scenario, args, signals)
    return _run_command(scenario, args, signals)


def _output_names() -> tuple[str, ...]:
    """Every file of an output folder, summary.json last (see OutputFolder.commit)."""
    from .plots import ACCEL_FIGURE, FIGURE_NAMES

    return ("log.csv", "scenario.toml", TRAJECTORY, MCAP, *FIGURE_NAMES, ACCEL_FIGURE, "summary.json")


def _run_command(scenario, args, signals: console.Signals) -> int:
    if args.mcap:
        from .mcaplog import McapUnavailable, require_mcap

        try:
            require_mcap()
        except McapUnavailable as exc:
            console.say(f"steerpath: error: {exc}; nothing written", err=True)
            return EXIT_INVALID
    with signals.deferred():  # from here on a signal ends the run, not the program
        status, done = _in_folder(args.out, _output_names(), getattr(args, "scenario", None),
                                  lambda folder: _run(scenario, folder, args, signals))
        if status is not None:
            return status
        return _report(scenario, *done, args.out, signals)


def _in_folder(out: str, names, protect, work):
    """``work(folder)`` with an :class:`~steerpath.record.OutputFolder` of ``names`` at ``out``
    (``protect``: the input file), then the folder committed. Returns (None, what work
    returned), or (an exit status, None) when the folder cannot take the outputs, they could
    not be written (the folder keeps its files; one line on stderr each), or work returned
    None (interrupted: nothing written)."""
    from .record import OutputError, OutputFolder

    try:
        folder = OutputFolder(out, names, protect=protect)
    except OutputError as err:
        console.say(f"steerpath: error: --out {err}", err=True)
        return EXIT_INVALID, None
    try:
        done = work(folder)
        if done is None:
            folder.discard()
            return EXIT_INTERRUPTED, None
        folder.commit()
    except (OSError, OutputError) as err:
        folder.discard()
        detail = f"{err.strerror or err} ({type(err).__name__})" if isinstance(err, OSError) else str(err)
        console.say(f"steerpath: error: {out}: the outputs could not be written: {detail}; "
                    "the folder keeps the files it had", err=True)
        return EXIT_OUTPUT, None
    except BaseException:
        folder.discard()
        raise
    return None, done


def _run(scenario, folder, args, signals: console.Signals):
    """Run ``scenario``, streaming log.csv into ``folder`` (an OutputFolder), then write
    scenario.toml, summary.json, with ``args.trajectory`` trajectory.csv, and unless
    ``args.no_figures`` the figures; ``signals`` are deferred (recorded, not raised)
    meanwhile. A signal ends the run after the period under way (the rows done so far are
    kept, the summary says incomplete; no row is ever cut in half), and a signal while
    trajectory.csv or the figures are written skips the rest of them. Returns the result,
    the first figure error's message (or None) and the names a signal left unwritten."""
    from .record import StreamingLog, write_json, write_text
    from .sim import Recorder, log_header, log_text

    log = StreamingLog(folder.path("log.csv"), log_header(scenario.robot.n_wheels))
    progress = _Progress()

    def write_rows(block, modes) -> None:
        log.write_text(log_text(block, modes, scenario.path, scenario.heading), len(block))

    try:
        recorder = Recorder(scenario.robot, log_sink=write_rows, max_rows=MAX_ROWS_IN_MEMORY)
        result = scenario.run(progress=progress, recorder=recorder, should_stop=lambda: bool(signals))
    except BaseException:
        log.discard()
        raise
    finally:
        progress.close()
    log.finish()
    write_text(scenario.to_toml(), folder.path("scenario.toml"))
    summary = result.summary()
    write_json(summary, folder.path("summary.json"))
    hook = summary.get("end_hook")
    if hook and hook["followed"] is False:
        console.say(f"steerpath: warning: {scenario.name}: the robot did not follow the path's end hook: up to "
                    f"{1000 * hook['max_cross_track_error']:.1f} mm off it over its last {100 * hook['length']:.0f} cm "
                    "(summary.json: end_hook)", err=True)
    seen = len(signals.received)
    stop = lambda: len(signals.received) > seen  # noqa: E731
    skipped = []
    if args.trajectory:
        from .trajectory import write_trajectory

        if write_trajectory(result, folder.path(TRAJECTORY), folder.path("log.csv"), should_stop=stop) is None:
            skipped.append(TRAJECTORY)
    if args.mcap:
        from .mcaplog import write_mcap

        if write_mcap(result, folder.path(MCAP), folder.path("log.csv"), should_stop=stop) is None:
            skipped.append(MCAP)
    if args.no_figures or len(result.data) < 2:
        return result, None, skipped
    from .plots import FiguresUnavailable, require_matplotlib

    try:
        require_matplotlib()
    except FiguresUnavailable as exc:
        console.say(f"steerpath: note: no figures written: {exc}; the other outputs are written "
                    "(--no-figures silences this)", err=True)
        return result, None, skipped
    failure, undrawn = _figures(result, folder, stop)
    return result, failure, skipped + undrawn


def _figures(result, folder, stop) -> tuple[str | None, list[str]]:
    """Draw the figures of ``result`` (:func:`steerpath.plots.figure_names`) into ``folder``
    one by one until ``stop()``; returns the message of the first that cannot be drawn (the
    others are drawn) or None, and the figures ``stop()`` left undrawn."""
    from .plots import figure_names, write_figures

    failures = []
    names = figure_names(result)
    for k, name in enumerate(names):
        if stop():
            return _failure(failures), names[k:]
        try:
            write_figures(result, folder.staging, [name])
        except Exception as exc:
            failures.append(f"{name}: cannot draw it ({_where(exc)})")
    return _failure(failures), []


def _failure(failures: list[str]) -> str | None:
    """One message for the figure errors ``failures`` (None when there are none)."""
    if not failures:
        return None
    more = f" (and {len(failures) - 1} other figures)" if len(failures) > 1 else ""
    return failures[0] + more


def _report(scenario, result, failure: str | None, skipped: list[str], out: str,
            signals: console.Signals) -> int:
    """The one-line result of a run on stdout (or stderr), and its exit status."""
    s = result.summary()
    if not result.complete:
        console.say(f"{scenario.name}: interrupted after {s['traversal_time']:.2f} s ({s['steps']} steps); "
                    f"the steps done are in {out}", err=True)
        return EXIT_INTERRUPTED
    if s["reached_end"]:
        outcome = "end reached"
    elif result.modes and result.modes[-1] == "done":  # the controller finished, the robot not there
        outcome = "stopped outside the end tolerances"
    else:
        outcome = "t_max reached"
    console.say(f"{scenario.name}: {outcome} after "
                f"{s['traversal_time']:.2f} s ({s['steps']} steps); final position error "
                f"{1000 * s['final_position_error']:.3f} mm; max drive ratio {s['max_drive_ratio']:.4f}, "
                f"max steer ratio {s['max_steer_ratio']:.4f}; outputs in {out}")
    if signals:
        missing = f"{', '.join(skipped)} not written" if skipped else "nothing missing"
        console.say(f"{scenario.name}: interrupted while writing the outputs; log.csv, summary.json and "
                    f"scenario.toml are in {out} ({missing})", err=True)
        return EXIT_INTERRUPTED
    if failure is not None:
        console.say(f"steerpath: error: {out}: {failure}; log.csv, summary.json, scenario.toml and the "
                    "other outputs are written", err=True)
        return EXIT_OUTPUT
    return EXIT_OK if result.reached_end else EXIT_TIMEOUT


#: the files ``steerpath compare`` writes, compare.json last
COMPARE_NAMES = ("scenario.toml", "compare.png", "compare.json")


def _compare_command(scenario, args, signals: console.Signals) -> int:
    """``steerpath compare``: every method of :mod:`steerpath.compare` on ``scenario``; the
    table on stdout, compare.json, scenario.toml and compare.png into ``args.out``."""
    from .compare import compare
    from .record import write_json, write_text

    def work(folder):
        result = compare(scenario, should_stop=lambda: bool(signals),
                         progress=lambda name: console.say(f"steerpath: running {name}", err=True))
        if not result.complete:
            console.say(f"{scenario.name}: interrupted; nothing written", err=True)
            return None
        write_text(scenario.to_toml(), folder.path("scenario.toml"))
        write_json(result.to_dict(), folder.path("compare.json"))
        return result, None if args.no_figures else _compare_figure(result, folder)

    with signals.deferred():
        status, done = _in_folder(args.out, COMPARE_NAMES, args.scenario, work)
    if status is not None:
        return status
    result, failure = done
    for line in result.table().splitlines():
        console.say(line)
    console.say(f"outputs in {args.out}")
    if failure is not None:
        console.say(f"steerpath: error: {args.out}: {failure}; compare.json and scenario.toml are written", err=True)
        return EXIT_OUTPUT
    return EXIT_OK


def _compare_figure(result, folder) -> str | None:
    """Draw compare.png into ``folder``; returns why it could not be drawn, or None."""
    from .plots import FiguresUnavailable, require_matplotlib

    try:
        require_matplotlib()
    except FiguresUnavailable as exc:
        console.say(f"steerpath: note: no figure written: {exc} (--no-figures silences this)", err=True)
        return None
    try:
        result.plot(folder.path("compare.png"))
    except Exception as exc:
        return f"compare.png: cannot draw it ({_where(exc)})"
    return None


def accel_bound_ds(length: float, ds: float) -> float:
    """The grid spacing [m] of ``steerpath bound``'s T*_acc on a path of ``length`` [m] for
    ``--ds`` = ``ds``: ``ds``, but no finer than MIN_ACCEL_DS and than length /
    sim.MAX_LOWER_BOUND_SAMPLES, as a run's (the planner holds its whole grid in memory,
    about 2 kB per node: 200,000 nodes take about 360 MB and 3 s)."""
    from .sim import MAX_LOWER_BOUND_SAMPLES

    return max(ds, MIN_ACCEL_DS, length / MAX_LOWER_BOUND_SAMPLES)


def _bound(scenario, ds: float, as_json: bool) -> int:
    import json

    samples = scenario.path.length / ds
    if not samples <= MAX_BOUND_SAMPLES:
        console.say(f"steerpath: error: --ds: expected a grid of at most {MAX_BOUND_SAMPLES:.0e} samples over the "
                    f"path's {scenario.path.length:.6g} m, i.e. ds >= {scenario.path.length / MAX_BOUND_SAMPLES:.3g} m, "
                    f"found {ds!r}", err=True)
        return EXIT_INVALID
    from .lower_bound import lower_bound

    lb = lower_bound(scenario.robot, scenario.path, scenario.heading, ds)
    extra = {}
    if scenario.robot.has_acceleration_bounds:
        from .lower_bound import lower_bound_accel

        ds_accel = accel_bound_ds(scenario.path.length, ds)
        extra = {"lower_bound_time_accel": lower_bound_accel(scenario.robot, scenario.path, scenario.heading,
                                                             ds_accel).time, "ds_accel": ds_accel}
    if as_json:
        console.say(json.dumps({"name": scenario.name, **lb.to_dict(), **extra}))
    else:
        accel = (f"; with acceleration bounds T*_acc = {extra['lower_bound_time_accel']:.6f} s "
                 f"(ds = {extra['ds_accel']:g} m)" if extra else "")
        console.say(f"{scenario.name}: T* = {lb.time:.6f} s over {lb.length:.6f} m (min v* = "
                    f"{lb.min_speed:.6g} m/s, junction stops {lb.junction_time:.3f} s, ds = {ds:g} m){accel}")
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
