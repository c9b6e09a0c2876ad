"""The command line process' standard streams and signals (no numpy, no steerpath imports).

- :func:`guard_streams`: standard file descriptors that are closed when the process starts
  (``>&-``, ``2>&-``) are opened on the null device, so no file the run opens takes their
  number and their output is lost rather than an error.
- :func:`say` writes one line to stdout or stderr with every control character escaped
  (a name or key holding a newline cannot forge a second line); :func:`write` writes raw
  text (a progress line). A closed stream or a broken pipe (``| head``) is ignored: that
  stream's output goes to the null device from then on.
- :class:`Signals`: SIGINT, SIGTERM and SIGHUP handled alike, by raising
  :class:`Interrupted` or, while deferred, by being counted for the run loop to poll.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
from typing import Iterator, TextIO

_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029\ud800-\udfff]")
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escape(match: re.Match) -> str:
    ch = match.group()
    return _NAMED.get(ch) or (f"\\x{ord(ch):02x}" if ord(ch) < 0x100 else f"\\u{ord(ch):04x}")


def one_line(text: str) -> str:
    """``text`` with its control characters (C0, DEL, C1, the Unicode line and paragraph
    separators) and lone surrogates (undecodable bytes of a file name) escaped as ``\\n``,
    ``\\r``, ``\\t``, ``\\xNN`` or ``\\uNNNN``: one printable line."""
    return _CONTROL.sub(_escape, text)


def guard_streams() -> None:
    """Open the null device on each of the file descriptors 0, 1, 2 that is closed, and
    give ``sys.stdout`` / ``sys.stderr`` a null stream where Python left None."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
    for name in ("stdout", "stderr"):
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w", encoding="utf-8"))


def _silence(stream: TextIO) -> None:
    """Send the rest of ``stream``'s output, and what its buffer still holds, to the null
    device (so the interpreter's last flush does not fail on a broken pipe either)."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, stream.fileno())
        os.close(null)


def write(text: str, stream: TextIO | None = None) -> None:
    """Write ``text`` as it is to ``stream`` (default: stderr) and flush; a closed or broken
    stream is silenced (:func:`_silence`), a character it cannot encode is escaped."""
    stream = sys.stderr if stream is None else stream
    if stream is None:
        return
    try:
        try:
            stream.write(text)
        except UnicodeEncodeError:
            enc = stream.encoding or "ascii"
            stream.write(text.encode(enc, "backslashreplace").decode(enc))
        stream.flush()
    except (OSError, ValueError):
        _silence(stream)


def say(text: str, err: bool = False) -> None:
    """``text`` as one line (:func:`one_line`) on stdout, or on stderr with ``err``."""
    write(one_line(text) + "\n", sys.stderr if err else sys.stdout)


def flush() -> None:
    """Flush stdout and stderr, silencing either where it fails (see :func:`write`)."""
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            try:
                stream.flush()
            except (OSError, ValueError):
                _silence(stream)


class Interrupted(KeyboardInterrupt):
    """A signal (SIGINT, SIGTERM or SIGHUP) ended what the program was doing;
    ``signum`` is its number."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum

    @property
    def name(self) -> str:
        """The signal's name, e.g. ``"SIGTERM"``."""
        return signal.Signals(self.signum).name


class Signals:
    """SIGINT (Ctrl-C), SIGTERM and SIGHUP (a closed terminal), handled alike once
    :meth:`install`\\ ed: a signal raises :class:`Interrupted` where the program is, or, in
    a :meth:`deferred` block, is only recorded in :attr:`received` (a run loop polls it and
    ends after the period under way). A signal the process ignored when it started (e.g.
    SIGHUP under ``nohup``, SIGINT in a background job) stays ignored."""

    NAMES = ("SIGINT", "SIGTERM", "SIGHUP")

    def __init__(self) -> None:
        self.received: list[int] = []
        self._deferred = 0
        self._previous: dict[int, object] = {}

    def install(self) -> None:
        """Take over the signals (in the main thread)."""
        for name in self.NAMES:
            sig = getattr(signal, name, None)
            if sig is None or signal.getsignal(sig) == signal.SIG_IGN:
                continue
            self._previous[sig] = signal.signal(sig, self._handle)

    def restore(self) -> None:
        """Give the signals back their handlers from before :meth:`install`."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _handle(self, signum: int, frame) -> None:
        self.received.append(signum)
        if not self._deferred:
            raise Interrupted(signum)

    @contextlib.contextmanager
    def deferred(self) -> Iterator[None]:
        """Within the block signals are only recorded, never raised."""
        self._deferred += 1
        try:
            yield
        finally:
            self._deferred -= 1

    def __bool__(self) -> bool:
        return bool(self.received)


__all__ = ["Interrupted", "Signals", "flush", "guard_streams", "one_line", "say", "write"]
