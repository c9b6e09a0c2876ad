"""Writers for a run's outputs: log.csv, summary.json, scenario.toml (docs/cli.md), and the
output folder that holds one run's set of them.

Every file is written atomically: to a temporary file in the same folder, then renamed,
so a reader never sees a truncated file under the final name. New files get the mode
``open()`` would give them (0o666 less the umask). :class:`OutputFolder` goes one step
further for ``steerpath run``: the whole set is written into a hidden staging folder and
moved into place when the run ends, replacing the files of an earlier run.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import Iterable, Iterator, Sequence, TextIO

import numpy as np


def file_mode() -> int:
    """The permission bits a new file gets from ``open()``: 0o666 less the umask."""
    try:  # Linux: read it without changing it (os.umask would, for a moment, for every thread)
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator[TextIO]:
    """Open a temporary sibling of ``path`` for writing; rename it to ``path`` on
    success, delete it on error. ``mode``: the :func:`open` mode, ``"w"`` (text, default)
    or ``"wb"`` (binary). The file gets the mode :func:`file_mode` (the umask's)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, file_mode())  # mkstemp makes it 0600
        with os.fdopen(fd, mode, newline="" if "b" not in mode else None) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def format_rows(rows, tail: Sequence[str] | None = None) -> str:
    """log.csv lines of ``rows`` (a 2-D float array, or a sequence of rows of numbers): the
    values of a row joined by commas, floats as ``repr`` (exact), each line ending in a
    newline. ``tail`` (with an array only): per row, a text appended after a comma (e.g. its
    mode)."""
    if isinstance(rows, np.ndarray):
        if rows.ndim != 2:
            raise ValueError(f"rows: expected a 2-D array, found shape {rows.shape}")
        if not len(rows):
            return ""
        # column by column (map over each column, then one join per row): the cheapest way
        # to call float.__repr__ on every value
        columns = [list(map(repr, col)) for col in rows.T.tolist()]
        if tail is not None:
            columns.append(list(tail))
        return "\n".join(map(",".join, zip(*columns))) + "\n"
    if tail is not None:
        raise ValueError("tail: only with rows given as a 2-D array")
    return "".join([",".join(map(repr, row)) + "\n" for row in rows])


class StreamingLog:
    """log.csv written row by row while a run goes on: into a temporary sibling file,
    renamed to ``path`` by :meth:`finish` (also after an interruption, with every row
    completed so far), deleted by :meth:`discard`. Memory stays flat however long the run.

    path: the final file name.  columns: the header, written at once.
    """

    def __init__(self, path: str | os.PathLike, columns: list[str]):
        self.path = Path(path)
        self.columns = list(columns)
        self._file = atomic_open(self.path)
        self._fh = self._file.__enter__()
        try:
            self._fh.write(",".join(self.columns) + "\n")
        except BaseException:
            self.discard()
            raise
        self.rows = 0

    def write(self, row: list[float]) -> None:
        """Append one ``row`` of numbers (one per column), floats as ``repr`` (exact)."""
        self._fh.write(format_rows((row,)))
        self.rows += 1

    def write_block(self, block) -> None:
        """Append the rows of ``block`` (a float array of shape (rows, columns)), as
        :meth:`write` does one by one."""
        block = np.asarray(block, dtype=float)
        if block.ndim != 2 or block.shape[1] != len(self.columns):
            raise ValueError(f"block: expected an array of shape (rows, {len(self.columns)}), "
                             f"found shape {block.shape}")
        self.write_text(format_rows(block), len(block))

    def write_text(self, text: str, rows: int) -> None:
        """Append ``text``: ``rows`` whole lines already formatted (e.g. by
        :func:`steerpath.sim.log_text`)."""
        self._fh.write(text)
        self.rows += rows

    def finish(self) -> Path:
        """Flush, close and rename the file to its final path; returns that path. On an
        error (e.g. a full disk) nothing is left under either name, and the error is raised."""
        self._file.__exit__(None, None, None)
        return self.path

    def discard(self) -> None:
        """Close and delete the temporary file; nothing is left under the final path."""
        discarded = RuntimeError("log discarded")
        with contextlib.suppress(RuntimeError, OSError):
            self._file.__exit__(RuntimeError, discarded, None)  # atomic_open deletes it


def write_log(result, path: str | os.PathLike) -> Path:
    """log.csv of ``result`` (a :class:`~steerpath.sim.SimulationResult`) at ``path``: header,
    then one row per row ``result`` holds (docs/cli.md), floats as ``repr`` (exact). Returns
    the path."""
    from .sim import log_header, log_text

    log = StreamingLog(path, log_header(result.robot.n_wheels))
    try:
        log.write_text(log_text(result.data, result.modes, result.path, result.heading), len(result.data))
    except BaseException:
        log.discard()
        raise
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
    needed): log.csv (unless ``log`` is False, e.g. when it was streamed), summary.json,
    scenario.toml and, with ``figures``, the four PNGs. Returns the paths written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [write_log(result, out / "log.csv")] if log else []
    written += [write_json(result.summary(), out / "summary.json"),
                write_text(scenario.to_toml(), out / "scenario.toml")]
    if figures and len(result.data) >= 2:
        written += result.plot(out)
    return written


# -- the output folder of a run ---------------------------------------------------------------

class OutputError(Exception):
    """An output folder that cannot take a run's outputs, or outputs that could not be
    written there; ``str()`` is one line naming the path and the problem."""


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


class OutputFolder:
    """The output folder ``out`` of one run, holding one run's set of ``names`` (files).

    The folder is created if needed (with its parents). Every file of the run is written
    into a hidden staging folder inside it (:meth:`path`); :meth:`commit` then deletes the
    ``names`` that this run did not write (files of an earlier run) and moves the new files
    into place, ``names``' last one last. :meth:`discard` deletes the staging folder and
    leaves ``out`` as it was. ``protect``: a file that must not be replaced (the scenario
    file being run).

    Raises :class:`OutputError` at once where ``out`` cannot take the outputs: it is
    empty, a file, a symbolic link to nothing, under a file, cannot be created or written
    in, or one of ``names`` there is a folder or the file ``protect``.
    """

    PREFIX = ".steerpath-run-"

    def __init__(self, out: str | os.PathLike, names: Iterable[str], protect: str | os.PathLike | None = None):
        if not str(out):
            raise OutputError("'': an empty path, not a folder name")
        self.out = Path(out)
        self.names = tuple(names)
        try:
            self._check_folder()
            self.out.mkdir(parents=True, exist_ok=True)
        except OutputError:
            raise
        except ValueError as exc:  # e.g. an embedded NUL character
            raise OutputError(f"{out}: not a usable path ({exc})") from None
        except OSError as exc:
            raise OutputError(f"{out}: cannot create the folder ({_reason(exc)})") from None
        kept = _identity(protect)
        for name in self.names:
            self._check_replaceable(name, kept)
        try:
            self.staging = Path(tempfile.mkdtemp(prefix=self.PREFIX, dir=self.out))
        except OSError as exc:
            raise OutputError(f"{out}: cannot write in the folder ({_reason(exc)})") from None

    def _check_folder(self) -> None:
        try:
            st = os.lstat(self.out)
        except FileNotFoundError:
            return  # created below (a missing parent too)
        except NotADirectoryError:
            raise OutputError(f"{self.out}: a parent of the folder is a file") from None
        if stat.S_ISLNK(st.st_mode):
            try:
                st = os.stat(self.out)
            except FileNotFoundError:
                raise OutputError(f"{self.out}: a symbolic link to nothing "
                                  f"({os.readlink(self.out)} does not exist)") from None
        if not stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{self.out}: exists and is not a folder")

    def _check_replaceable(self, name: str, protect: tuple[int, int] | None) -> None:
        target = self.out / name
        try:
            st = os.lstat(target)
        except FileNotFoundError:
            return
        except OSError as exc:
            raise OutputError(f"{target}: cannot be replaced ({_reason(exc)})") from None
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{target}: is a folder, which an output file cannot replace")
        if protect is not None and (st.st_dev, st.st_ino) == protect:
            raise OutputError(f"{target}: is the scenario file being run, which the outputs "
                              "would overwrite; choose another output folder")

    def path(self, name: str) -> Path:
        """Where this run writes the file ``name`` (inside the staging folder)."""
        return self.staging / name

    def commit(self) -> list[Path]:
        """Replace the set in ``out`` by the files written: returns their final paths.
        Raises :class:`OutputError` when a file cannot be moved or deleted."""
        written = [n for n in self.names if os.path.lexists(self.staging / n)]
        try:
            for name in self.names:
                if name not in written:
                    with contextlib.suppress(FileNotFoundError):
                        os.unlink(self.out / name)
            for name in written:
                os.replace(self.staging / name, self.out / name)
        except OSError as exc:
            raise OutputError(f"{self.out / name}: cannot be replaced ({_reason(exc)})") from None
        finally:
            self.discard()
        return [self.out / n for n in written]

    def discard(self) -> None:
        """Delete the staging folder with whatever it holds; ``out`` keeps its files."""
        shutil.rmtree(self.staging, ignore_errors=True)


def _identity(path: str | os.PathLike | None) -> tuple[int, int] | None:
    """(device, inode) of the file at ``path``, or None (no path, or none there)."""
    if path is None:
        return None
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return st.st_dev, st.st_ino


__all__ = ["OutputError", "OutputFolder", "StreamingLog", "atomic_open", "file_mode", "format_rows",
           "write_json", "write_log", "write_outputs", "write_text"]
