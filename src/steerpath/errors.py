"""Exceptions for invalid input, and the shared checks that raise them.

Every constructor of the library (and the scenario loader, which re-raises the same errors
under the key path of the file) refuses a bad value with an :class:`InvalidParameter`
whose message reads ``"{key}: expected {expected}, found {found}"``, e.g.
``max_drive_speed: expected a finite number > 0, found -1.0``.

The checks are strict: a boolean is not a number, a string is neither a number nor a
sequence of points, NaN and +-inf are refused wherever a number is expected. ``found``
describes the offending value in TOML-like terms (``"1.0" (a string)``, ``true (a
boolean)``, ``nan``, ``[0.0, inf]``), so a file and the Python API word the same mistake
alike.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Iterable, Mapping, Sequence, Set
from typing import Callable

import numpy as np


class InvalidParameter(ValueError):
    """A value that breaks a documented rule. ``key`` names the parameter (for a
    scenario file, its key path such as ``robot.max_drive_speed``), ``expected`` the rule.
    ``found`` is the offending value; a string is taken as its ready-made description
    (the checks below pass :func:`describe` of the value)."""

    def __init__(self, key: str, expected: str, found: object):
        self.key, self.expected, self.found = key, expected, found
        super().__init__(f"{key}: {self.detail}" if key else self.detail)

    @property
    def found_text(self) -> str:
        """``found`` as it appears in the message."""
        return self.found if isinstance(self.found, str) else describe(self.found)

    @property
    def detail(self) -> str:
        """The message without the key: ``"expected ..., found ..."``."""
        return f"expected {self.expected}, found {self.found_text}"

    def __reduce__(self):
        return (type(self), (self.key, self.expected, self.found))

    def within(self, prefix: str) -> "InvalidParameter":
        """The same error with its key placed under ``prefix`` (e.g. ``path[2]``)."""
        key = f"{prefix}.{self.key}" if self.key and not self.key.startswith("[") else f"{prefix}{self.key}"
        return InvalidParameter(key, self.expected, self.found)


# -- describing values --------------------------------------------------------------

_MAX_ITEMS = 8  # longer arrays are shortened in messages
_MAX_DEPTH = 4  # arrays nested deeper are shown as [...]


def describe(value: object) -> str:
    """A short TOML-like description of ``value`` for an error message: numbers as
    written (``repr`` of floats, ``nan``, ``inf``), ``"text" (a string)``, ``true (a
    boolean)``, ``[...]`` for arrays, ``a table`` for a mapping."""
    if isinstance(value, str):
        return f"{_quote(value)} (a string)"
    if isinstance(value, (bool, np.bool_)):
        return f"{str(bool(value)).lower()} (a boolean)"
    if isinstance(value, Mapping):
        return "a table"
    return _plain(value)


def _quote(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)


def _plain(value: object, depth: int = 0) -> str:
    if isinstance(value, str):
        return _quote(value)
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value)).lower()
    if isinstance(value, numbers.Integral):
        digits = str(int(value))
        return digits if len(digits) <= 24 else f"{digits[:6]}... (an integer of {len(digits)} digits)"
    if isinstance(value, numbers.Real):
        v = float(value)
        return repr(v) if math.isfinite(v) else str(v)
    if isinstance(value, Mapping):
        return "{...}"
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return f"{_plain(value.item())} (a 0-d array)"
    if isinstance(value, (list, tuple, np.ndarray)):
        if depth >= _MAX_DEPTH:
            return "[...]"
        items = list(value)
        shown = [_plain(v, depth + 1) for v in items[:_MAX_ITEMS]]
        if len(items) > _MAX_ITEMS:
            shown.append(f"... ({len(items)} items)")
        return "[" + ", ".join(shown) + "]"
    if value is None:
        return "None"
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} (a {type(value).__name__})"


# -- checks -------------------------------------------------------------------------

#: the range rules of :func:`check_number`: rule text -> test of the (finite) value
RULES: dict[str, Callable[[float], bool]] = {
    "": lambda v: True,
    "> 0": lambda v: v > 0.0,
    ">= 0": lambda v: v >= 0.0,
    "!= 0": lambda v: v != 0.0,
    "in (0, 1]": lambda v: 0.0 < v <= 1.0,
}


def is_number(value: object) -> bool:
    """True when ``value`` is a real number (int, float, numpy scalar); False for a bool or
    a string."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _to_float(value: numbers.Real) -> float:
    try:
        return float(value)
    except OverflowError:  # an integer beyond the float range
        return math.inf if value > 0 else -math.inf


def check_number(value: object, key: str, rule: str = "") -> float:
    """``value`` as a float, refused unless it is a finite real number satisfying
    ``rule`` (a key of :data:`RULES`: ``""``, ``"> 0"``, ``">= 0"``, ``"!= 0"``,
    ``"in (0, 1]"``). The message is the same for every failure:
    ``"{key}: expected a finite number {rule}, found {value}"``."""
    test = RULES[rule]
    expected = f"a finite number {rule}".rstrip()
    if not is_number(value):
        raise InvalidParameter(key, expected, describe(value))
    v = _to_float(value)
    if not (math.isfinite(v) and test(v)):
        raise InvalidParameter(key, expected, describe(value))
    return v


def check_integer(value: object, key: str) -> int:
    """``value`` as an int, refused unless it is an integer (not a bool, not a float);
    ``key`` names it in the error."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InvalidParameter(key, "an integer", describe(value))
    return int(value)


def check_bool(value: object, key: str) -> bool:
    """``value`` as a bool, refused unless it is True or False (not 0 / 1, not a string);
    ``key`` names it in the error."""
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidParameter(key, "a boolean (true or false)", describe(value))
    return bool(value)


def _is_array(value: object) -> bool:
    """An ordered collection of items: not a string, bytes or a mapping."""
    if isinstance(value, np.ndarray):
        return value.ndim >= 1
    return isinstance(value, Sequence) and not isinstance(value, (str, bytes, bytearray))


def check_array(value: object, key: str, expected: str) -> list:
    """``value`` as a list of its items, refused unless it is an array (a list, tuple,
    numpy array or other non-string iterable that is not a mapping or a set). The error
    names ``key`` and reads ``expected`` as its rule (e.g. ``"an array of [x, y] pairs"``)."""
    if _is_array(value):
        return list(value)
    if (isinstance(value, Iterable) and not isinstance(value, (str, bytes, bytearray, Mapping, Set))
            and not isinstance(value, np.ndarray)):
        return list(value)  # a generator or iterator
    raise InvalidParameter(key, expected, describe(value))


def check_numbers(value: object, key: str, count: int, expected: str) -> list[float]:
    """``value`` as a list of ``count`` floats, refused unless it is an array of exactly
    ``count`` finite numbers. The error names ``key``; ``expected`` describes the rule, e.g. ``"[x, y, theta] (three
    finite numbers)"``."""
    if not _is_array(value):
        raise InvalidParameter(key, expected, describe(value))
    items = list(value)
    if len(items) != count or not all(is_number(c) for c in items):
        raise InvalidParameter(key, expected, describe(value))
    out = [_to_float(c) for c in items]
    if not all(math.isfinite(c) for c in out):
        raise InvalidParameter(key, expected, describe(value))
    return out


#: the rule text of :func:`check_point`
POINT = "a pair of finite numbers [x, y]"


def check_point(value: object, key: str) -> tuple[float, float]:
    """``value`` as an (x, y) tuple of floats, refused unless it is an array of two
    finite numbers; ``key`` names it in the error."""
    x, y = check_numbers(value, key, 2, POINT)
    return (x, y)


def check_points(value: object, key: str) -> list[tuple[float, float]]:
    """``value`` as a list of (x, y) tuples, refused unless it is an array of points. The
    error names ``key`` for the array itself, ``key[i]`` for point i."""
    items = check_array(value, key, "an array of [x, y] pairs")
    return [check_point(p, f"{key}[{i}]") for i, p in enumerate(items)]


def check_filter(value: object, key: str, expected: str) -> None:
    """Refuse ``value`` unless it is an object (not a class) with a callable ``update``: a
    pose or command filter, or a controller; ``key`` names it and ``expected`` describes it
    in the error."""
    if isinstance(value, type) or not callable(getattr(value, "update", None)):
        raise InvalidParameter(key, expected, getattr(value, "__name__", type(value).__name__))


__all__ = ["InvalidParameter", "POINT", "RULES", "check_array", "check_bool", "check_filter", "check_integer",
           "check_number", "check_numbers", "check_point", "check_points", "describe", "is_number"]
