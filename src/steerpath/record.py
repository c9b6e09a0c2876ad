"""Writers for a run's outputs: log.csv, summary.json, scenario.toml (INTERFACE.md).

Every file is written atomically: to a temporary file in the same folder, then
renamed, so a reader never sees a truncated file under the final name.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Iterator, TextIO

import numpy as np


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator[TextIO]:
    """Open a temporary sibling of ``path`` for writing; rename it to ``path`` on
    success, delete it on error. ``mode``: the :func:`open` mode, ``"w"`` (text, default)
    or ``"wb"`` (binary)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, newline="" if "b" not in mode else None) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def format_rows(rows) -> str:
    """log.csv lines of ``rows`` (a 2-D float array, or a sequence of rows of numbers): the
    values of a row joined by commas, floats as ``repr`` (exact), each line ending in a
    newline."""
    if isinstance(rows, np.ndarray):
        if rows.ndim != 2:
            raise ValueError(f"rows: expected a 2-D array, found shape {rows.shape}")
        if not len(rows):
            return ""
        # column by column (map over each column, then one join per row): the cheapest way
        # to call float.__repr__ on every value
        columns = [list(map(repr, col)) for col in rows.T.tolist()]
        return "\n".join(map(",".join, zip(*columns))) + "\n"
    return "".join([",".join(map(repr, row)) + "\n" for row in rows])


class StreamingLog:
    """log.csv written row by row while a run goes on: into a temporary sibling file,
    renamed to ``path`` by :meth:`finish` (also after an interruption, with every row
    completed so far), deleted by :meth:`discard`. Memory stays flat however long the run.

    path: the final file name.  columns: the header, written at once.
    background: format and write the rows in a separate process (the formatting of
    floats is most of a long run's logging cost; a second core does it while the run goes
    on). Rows then travel as raw floats through an unlinked spool file in the same folder;
    :meth:`finish`
    waits for the writer. Falls back to writing in this process where the ``fork`` start
    method is unavailable or the process cannot be started. Where the writer fails or dies
    (or its spool cannot grow), this process takes over: the file is cut back to its header,
    every row sent so far is written again from the spool, and the rest is written here, with
    a :class:`RuntimeWarning` naming the cause. No completed row is lost.
    """

    def __init__(self, path: str | os.PathLike, columns: list[str], background: bool = False):
        self.path = Path(path)
        self.columns = list(columns)
        self._file = atomic_open(self.path)
        self._fh = self._file.__enter__()
        header = ",".join(self.columns) + "\n"
        self._fh.write(header)
        self._header_bytes = len(header.encode())
        self.rows = 0
        self._sent = 0  # rows handed to the writer
        self._writer: _LogWriter | None = None
        self._pending: list[list[float]] = []
        if background:
            try:
                self._fh.flush()
                self._writer = _LogWriter.start(self._fh.fileno(), len(self.columns), self.path.parent)
            except OSError:
                self._writer = None  # no process to be had (e.g. EAGAIN): write here
            except BaseException:
                self.discard()
                raise

    @property
    def background(self) -> bool:
        """Whether a writer process formats the rows."""
        return self._writer is not None

    def write(self, row: list[float]) -> None:
        """Append one ``row`` of numbers (one per column), floats as ``repr`` (exact)."""
        if self._writer is None:
            self._fh.write(format_rows((row,)))
        else:
            self._pending.append(row)
            if len(self._pending) >= _LogWriter.BLOCK:
                self._send_pending()
        self.rows += 1

    def write_block(self, block) -> None:
        """Append the rows of ``block`` (a float array of shape (rows, columns)), as
        :meth:`write` does one by one."""
        block = np.asarray(block, dtype=float)
        if block.ndim != 2 or block.shape[1] != len(self.columns):
            raise ValueError(f"block: expected an array of shape (rows, {len(self.columns)}), "
                             f"found shape {block.shape}")
        if self._writer is None:
            self._fh.write(format_rows(block))
        else:
            self._send_pending()
            self._send(block)
        self.rows += len(block)

    def _send_pending(self) -> None:
        if self._pending:
            rows, self._pending = self._pending, []
            self._send(np.array(rows, dtype=float).reshape(len(rows), len(self.columns)))

    def _send(self, block: np.ndarray) -> None:
        try:
            self._writer.send(block)
        except (LogWriterError, OSError) as err:
            expected = self._sent + len(block)
            if self._take_over(err) < expected:
                self._fh.write(format_rows(block))  # not spooled: written here
        else:
            self._sent += len(block)

    def _take_over(self, error: BaseException) -> int:
        """The writer failed with ``error``: write every row it was sent, from its spool, in
        this process instead (the file cut back to its header first) and go on here.
        Returns the number of rows so written; on a failure here too, the file is discarded."""
        import warnings

        writer, self._writer = self._writer, None
        try:
            rows = writer.spooled_rows()
            self._fh.flush()
            os.ftruncate(self._fh.fileno(), self._header_bytes)
            self._fh.seek(0, os.SEEK_END)
            self._fh.write(format_rows(rows))
        except BaseException as exc:
            self.discard()
            raise exc from error
        warnings.warn(f"{self.path.name}: the writer process failed ({str(error).splitlines()[-1]}); "
                      "the log is completed in this process", RuntimeWarning, stacklevel=3)
        self._sent = len(rows)
        return len(rows)

    def finish(self) -> Path:
        """Flush, close and rename the file to its final path; returns that path."""
        if self._writer is not None:
            self._send_pending()
        if self._writer is not None:
            try:
                self._writer.finish()
                self._writer = None
            except (LogWriterError, OSError) as err:
                self._take_over(err)
            except BaseException:
                self.discard()
                raise
        self._file.__exit__(None, None, None)
        return self.path

    def discard(self) -> None:
        """Close and delete the temporary file; nothing is left under the final path."""
        if self._writer is not None:
            self._writer.abort()
            self._writer = None
        discarded = RuntimeError("log discarded")
        with contextlib.suppress(RuntimeError):
            self._file.__exit__(RuntimeError, discarded, None)  # atomic_open deletes it


class LogWriterError(RuntimeError):
    """The background log writer failed (its traceback is in the message) or died."""


def fork_context():
    """The ``multiprocessing`` context of the ``fork`` start method, or None where there is
    none or it is unsafe: on Windows and macOS, and while this process runs other Python
    threads (a fork copies the locks they hold, e.g. the import lock of a module one of them
    is importing, and the child could wait on it for ever). Then the work is done in this
    process."""
    import multiprocessing
    import threading

    if (sys.platform == "darwin" or "fork" not in multiprocessing.get_all_start_methods()
            or threading.active_count() > 1):
        return None
    return multiprocessing.get_context("fork")


@contextlib.contextmanager
def signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM held back (delivered on exit), e.g. while a child process starts:
    it inherits the mask, ignores both signals and then unblocks them."""
    import signal

    sigs = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def start_process(ctx, target, *args, name: str, daemon: bool = False):
    """Start ``target(conn, parent_end, *args)`` in a new process of the multiprocessing
    context ``ctx``, with SIGINT and SIGTERM held back while it forks (see
    :func:`signals_blocked`); ``conn`` is the child's end of a pipe, ``parent_end`` ours (the
    child closes it). ``name``, ``daemon``: as for ``multiprocessing.Process``.
    Returns (process, our end of the pipe)."""
    conn, child = ctx.Pipe()
    proc = ctx.Process(target=target, name=name, daemon=daemon, args=(child, conn, *args))
    try:
        with signals_blocked():
            sys.stdout.flush()
            sys.stderr.flush()
            proc.start()
    except BaseException:
        conn.close()
        raise
    finally:
        child.close()
    return proc, conn


def detach_signals(niceness: int = 5) -> None:
    """In a helper process: ignore SIGINT and SIGTERM (the parent decides when the run ends,
    also on Ctrl-C, which the terminal sends to the whole process group), unblock them, and
    lower the process' priority by ``niceness`` so the parent's loop keeps its core."""
    import signal

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    with contextlib.suppress(OSError):
        os.nice(niceness)


class _LogWriter:
    """The parent's end of a log writer process: rows go as float64 bytes into an unlinked
    spool file, and a message (offset, size) per block tells the writer where they are."""

    BLOCK = 2048  # rows per block sent from write()

    def __init__(self, ctx, fd: int, ncols: int, spool_dir: str | os.PathLike | None = None):
        self._spool = tempfile.TemporaryFile(prefix=".steerpath-spool-", dir=spool_dir)
        self._offset = 0
        self._ncols = ncols
        try:
            self._proc, self._conn = start_process(ctx, _writer_main, fd, self._spool.fileno(), ncols,
                                                   name="steerpath-log-writer", daemon=True)
        except BaseException:
            self._spool.close()
            raise
        atexit.register(self._at_exit)

    def _at_exit(self) -> None:
        # a log never finished nor discarded: let the writer see the end of its input (and
        # exit) before multiprocessing waits for its children
        self._conn.close()

    @classmethod
    def start(cls, fd: int, ncols: int, spool_dir: str | os.PathLike | None = None
              ) -> "_LogWriter | None":
        """A writer appending to the open file ``fd`` rows of ``ncols`` floats, its spool in
        ``spool_dir``; None where processes cannot be forked."""
        ctx = fork_context()
        return None if ctx is None else cls(ctx, fd, ncols, spool_dir)

    def send(self, block: np.ndarray) -> None:
        """Queue ``block`` (float rows) for writing; never waits for the writer."""
        data = np.ascontiguousarray(block, dtype=float).tobytes()
        view = memoryview(data)
        fd, offset = self._spool.fileno(), self._offset
        while view:
            done = os.pwrite(fd, view, offset)
            view, offset = view[done:], offset + done
        start, self._offset = self._offset, offset  # spooled: part of spooled_rows() from now
        try:
            self._conn.send((start, len(data)))
        except OSError:  # the writer is gone
            self._fail(self._why())
        if self._conn.poll():  # the writer only speaks up early when it has failed
            self._fail(self._why())

    def finish(self) -> None:
        """Wait until every row is written and synced to disk."""
        from multiprocessing.connection import wait

        try:
            self._conn.send(None)
        except OSError:
            pass  # the writer is gone: its exit status tells why
        while not self._conn.poll() and self._proc.is_alive():
            wait([self._conn, self._proc.sentinel])
        msg = self._why()
        self._proc.join()
        if msg != ("done",):
            self._fail(msg)
        self._close()

    def _why(self):
        """The writer's message, or why there is none."""
        try:
            if self._conn.poll():
                return self._conn.recv()
        except (EOFError, OSError):
            pass
        self._proc.join()
        return ("error", f"the log writer exited with status {self._proc.exitcode}")

    def _fail(self, msg) -> None:
        detail = msg[1] if isinstance(msg, tuple) and len(msg) == 2 else repr(msg)
        raise LogWriterError(f"writing log.csv failed in the writer process:\n{detail}")

    def spooled_rows(self) -> np.ndarray:
        """Stop the writer, and return every row sent to it (read back from the spool)."""
        if self._proc.is_alive():
            self._proc.kill()
        self._proc.join()
        raw = bytearray()
        while len(raw) < self._offset:
            chunk = os.pread(self._spool.fileno(), self._offset - len(raw), len(raw))
            if not chunk:
                break
            raw += chunk
        self._close()
        return np.frombuffer(bytes(raw), dtype=float).reshape(-1, self._ncols)

    def abort(self) -> None:
        """Stop the writer at once (nothing more is written)."""
        if self._proc.is_alive():
            self._proc.kill()
        self._proc.join()
        self._close()

    def _close(self) -> None:
        atexit.unregister(self._at_exit)
        self._conn.close()
        self._spool.close()


def _writer_main(conn, parent_end, fd: int, spool: int, ncols: int) -> None:
    """The writer process: format each block the parent announces and append it to ``fd``;
    on None, sync the file and answer ("done",); on a failure answer ("error", traceback)."""
    import traceback

    detach_signals()
    parent_end.close()
    try:
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):  # the parent is gone: nothing to finish
                return
            if msg is None:
                break
            offset, size = msg
            raw = bytearray()
            while len(raw) < size:
                chunk = os.pread(spool, size - len(raw), offset + len(raw))
                if not chunk:
                    raise OSError(f"spool file ends at {offset + len(raw)}, expected {offset + size}")
                raw += chunk
            text = memoryview(format_rows(np.frombuffer(raw, dtype=float).reshape(-1, ncols)).encode())
            while text:
                text = text[os.write(fd, text):]
        os.fsync(fd)
        conn.send(("done",))
    except BaseException:
        with contextlib.suppress(Exception):
            conn.send(("error", traceback.format_exc()))
        raise SystemExit(1)


def write_log(result, path: str | os.PathLike) -> Path:
    """log.csv of ``result`` (a :class:`~steerpath.sim.SimulationResult`) at ``path``: header,
    then one row per control period, floats as ``repr`` (exact). Returns the path."""
    log = StreamingLog(path, result.columns)
    log.write_block(result.data)
    return log.finish()


def write_json(data: dict, path: str | os.PathLike) -> Path:
    """``data`` as a JSON file at ``path``, indented, keys in insertion order (NaN and inf
    written as JavaScript's ``NaN``/``Infinity``). Returns the path."""
    path = Path(path)
    with atomic_open(path) as fh:
        json.dump(data, fh, indent=2, allow_nan=True)
        fh.write("\n")
    return path


def write_text(text: str, path: str | os.PathLike) -> Path:
    """``text`` as a file at ``path`` (atomically, newlines unchanged). Returns the path."""
    path = Path(path)
    with atomic_open(path) as fh:
        fh.write(text)
    return path


def write_outputs(result, scenario, out_dir: str | os.PathLike, figures: bool = True,
                  log: bool = True) -> list[Path]:
    """The outputs of a run (``result``, a :class:`~steerpath.sim.SimulationResult`, of
    ``scenario``, a :class:`~steerpath.scenario.Scenario`) into ``out_dir`` (created if
    needed): log.csv (unless ``log`` is
    False, e.g. when it was streamed), summary.json, scenario.toml and, with ``figures``, the
    four PNGs. Returns the paths written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [write_log(result, out / "log.csv")] if log else []
    written += [write_json(result.summary(), out / "summary.json"),
                write_text(scenario.to_toml(), out / "scenario.toml")]
    if figures and len(result.data) >= 2:
        written += result.plot(out)
    return written
