"""The segment interface shared by every path piece, and the frame it answers.

A segment is a regular plane curve parametrised by its own arc length u in [0, length]
[m], in the world frame (REP-103: x forward, y left, angles counter-clockwise).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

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
    #: the curvature Cc [1/m] when it is the same all along the piece (a line, an arc), else None
    curvature: float | None = None

    def local(self, u: float) -> PathFrame:  # pragma: no cover - interface
        """The frame (world frame) at arc length ``u`` [m] in [0, length] from the start."""
        raise NotImplementedError

    def local_array(self, u: np.ndarray) -> np.ndarray:
        """:meth:`local` at every arc length of the 1-D array ``u`` [m]: shape (len(u), 5)
        of (x, y, psi_t, Cc, dCc/ds). A segment with a closed form overrides this with array
        arithmetic (the minimum-time grids sample millions of points)."""
        return np.array([self.local(v) for v in np.asarray(u, dtype=float).tolist()], dtype=float).reshape(-1, 5)


__all__ = ["MIN_SEGMENT_LENGTH", "PathFrame", "Point", "Segment"]
