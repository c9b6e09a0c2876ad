"""Exceptions for invalid input. All are ``ValueError`` subclasses."""

from __future__ import annotations


class InvalidParameter(ValueError):
    """A value that breaks a documented rule. ``key`` names the parameter (for a
    scenario file, its key path such as ``robot.max_drive_speed``)."""

    def __init__(self, key: str, expected: str, found: object):
        self.key, self.expected, self.found = key, expected, found
        super().__init__(f"{key}: expected {expected}, found {found!r}"
                         if not isinstance(found, str) else f"{key}: expected {expected}, found {found}")

    def within(self, prefix: str) -> "InvalidParameter":
        """The same error with its key placed under ``prefix`` (e.g. ``path[2]``)."""
        key = f"{prefix}.{self.key}" if self.key and not self.key.startswith("[") else f"{prefix}{self.key}"
        return InvalidParameter(key, self.expected, self.found)
