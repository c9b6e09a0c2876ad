"""Reading the files a user names (scenario files, PathPlanner ``.path`` files) without being
stalled or flooded by them.

:func:`read_regular_file` opens a file without blocking (a FIFO with no writer would
otherwise wait forever), refuses anything but a regular file (a FIFO, a device such as
``/dev/zero``, a socket, a directory) before reading a byte, and reads at most
``max_bytes`` + 1 bytes, so a huge file is refused without being read whole. The only
error it raises is :class:`FileRefused`, whose message says what was wrong in a few words.
"""

from __future__ import annotations

import os
import stat

#: largest file [bytes] read by default (a scenario file, a PathPlanner file)
MAX_FILE_BYTES = 1 << 20

_KINDS = ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


class FileRefused(Exception):
    """A file that :func:`read_regular_file` would not read; ``str()`` is the reason, e.g.
    ``not a regular file (a FIFO)``."""


def read_regular_file(path, what: str, max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of the regular file at ``path`` (a path-like); ``what`` names the kind of
    file in the messages (e.g. ``"scenario file"``). Raises :class:`FileRefused` when the
    file is missing, unreadable, a directory, not a regular file or larger than
    ``max_bytes``."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        raise FileRefused("no such file") from None
    except IsADirectoryError:
        raise FileRefused(f"is a directory, not a {what}") from None
    except OSError as exc:
        raise FileRefused(f"cannot read ({exc.strerror or exc})") from None
    except ValueError as exc:  # an embedded NUL character
        raise FileRefused(f"not a usable file name ({exc})") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise FileRefused(f"is a directory, not a {what}")
        for kind, name in _KINDS:
            if kind(mode):
                raise FileRefused(f"not a regular file ({name})")
        chunks, size = [], 0
        while size <= max_bytes:
            chunk = os.read(fd, max_bytes + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise FileRefused(f"cannot read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if size > max_bytes:
        raise FileRefused(f"too large (a {what} has at most {max_bytes} bytes)")
    return b"".join(chunks)


__all__ = ["FileRefused", "MAX_FILE_BYTES", "read_regular_file"]
