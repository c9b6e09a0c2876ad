"""The segment interface shared by every path piece, and the frame it answers.

A segment is a regular plane curve parametrised by its own arc length u in [0, length]
[m], in the world frame (REP-103: x forward, y left, angles counter-clockwise).
"""

from __future__ import annotations

from typing import NamedTuple

Point = tuple[float, float]

#: shortest segment [m] accepted (a shorter one is degenerate)
MIN_SEGMENT_LENGTH = 1e-9


class PathFrame(NamedTuple):
    """The path at one s: position (x, y) [m], ``tangent_angle`` psi_t [rad],
    ``curvature`` Cc [1/m] and ``curvature_rate`` dCc/ds [1/m^2]."""

    x: float
    y: float
    tangent_angle: float
    curvature: float
    curvature_rate: float


class Segment:
    """A regular curve piece. ``local(u)`` evaluates it at arc length u in [0, length],
    with the tangent angle continuous along the piece, starting at
    ``start_direction`` wrapped to [-pi, pi). ``start`` and ``end`` are the curve's own
    first and last points [m] (where ``local`` puts u = 0 and u = length)."""

    length: float
    start: Point
    end: Point
    start_direction: float
    end_direction: float

    def local(self, u: float) -> PathFrame:  # pragma: no cover - interface
        """The frame (world frame) at arc length ``u`` [m] in [0, length] from the start."""
        raise NotImplementedError


__all__ = ["MIN_SEGMENT_LENGTH", "PathFrame", "Point", "Segment"]
