"""Writers for a run's outputs: log.csv, summary.json, scenario.toml (INTERFACE.md).

Every file is written atomically: to a temporary file in the same folder, then
renamed, so a reader never sees a truncated file under the final name.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Iterator, TextIO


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


class StreamingLog:
    """log.csv written row by row while a run goes on: into a temporary sibling file,
    renamed to ``path`` by :meth:`finish` (also after an interruption, with every row
    completed so far), deleted by :meth:`discard`. Memory stays flat however long the run.

    path: the final file name.  columns: the header, written at once.
    """

    def __init__(self, path: str | os.PathLike, columns: list[str]):
        self.path = Path(path)
        self._file = atomic_open(self.path)
        self._fh = self._file.__enter__()
        self._fh.write(",".join(columns) + "\n")
        self.rows = 0

    def write(self, row: list[float]) -> None:
        """Append one ``row`` of numbers (one per column), floats as ``repr`` (exact)."""
        self._fh.write(",".join(map(repr, row)) + "\n")
        self.rows += 1

    def finish(self) -> Path:
        """Flush, close and rename the file to its final path; returns that path."""
        self._file.__exit__(None, None, None)
        return self.path

    def discard(self) -> None:
        """Close and delete the temporary file; nothing is left under the final path."""
        discarded = RuntimeError("log discarded")
        self._file.__exit__(RuntimeError, discarded, None)  # atomic_open deletes it


def write_log(result, path: str | os.PathLike) -> Path:
    """log.csv of ``result`` (a :class:`~steerpath.sim.SimulationResult`) at ``path``: header,
    then one row per control period, floats as ``repr`` (exact). Returns the path."""
    log = StreamingLog(path, result.columns)
    for row in result.data.tolist():
        log.write(row)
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
