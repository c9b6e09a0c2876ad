"""Junctions and manoeuvres: where the virtual target must land, and what the robot does there.

The target lands exactly on every segment boundary and every breakpoint or kink of the
heading profile (:func:`plan_stops`), so no period straddles a place where the wheel
configuration or its rates can jump. Where the configuration jumps the robot stops and
steers (:class:`Reorient`); where the desired heading jumps it first turns in place about Q
(:class:`SpotTurn`, after steering to the spot-turn set-up, :func:`spot_turn_setup`).

A manoeuvre is a small object with ``step(angles, dt) -> (speeds, rates, yaw rate, ends,
done)``: the wheels' commanded speeds [m/s] and steering rates [rad/s] for the coming period
from the set-points ``angles`` [rad] at its start, the body yaw rate [rad/s], where the
set-points end the period, and whether the manoeuvre ends with it. Its limits
come from the follower's constraint set (steering rate per wheel, drive speed per wheel and
the yaw rate for a spot turn).
"""

from __future__ import annotations

import math
from typing import Sequence

from .constraints import ConstraintSet
from .heading import HeadingProfile
from .paths import Path


def plan_stops(path: Path, heading: HeadingProfile, at_junctions: bool = True) -> list[tuple[float, int | None]]:
    """The places the target must land on exactly, in order, each with the segment that
    follows it: every segment boundary and every breakpoint or kink of the heading profile
    (with ``at_junctions``), then the path end (segment None). Where only the rates jump (a
    jump of the curvature or of theta_d''), the robot does not stop: the period that reaches
    it is just shorter."""
    stops = []
    if at_junctions:
        stops = [(path.segment_start(j), j) for j in range(1, len(path.segments))]
        for s in (*getattr(heading, "breakpoints", ()), *getattr(heading, "kinks", ())):
            if 0.0 < s < path.length and all(abs(s - t) > 1e-12 for t, _ in stops):
                stops.append((s, path.segment_index(s)))
    return sorted(stops) + [(path.length, None)]


def spot_turn_setup(wheels: Sequence[tuple[float, float]], turn: float, current: Sequence[float]) -> list[float]:
    """The wheel angles [rad] of a spot turn about Q by ``turn`` [rad] (sign only): each wheel
    at ``wheels`` (l_i [m], body frame) along sign(turn) J l_i; a wheel at Q keeps its angle
    from ``current``."""
    sign = 1.0 if turn > 0 else -1.0
    return [math.atan2(sign * lx, -sign * ly) if lx or ly else c for (lx, ly), c in zip(wheels, current)]


def spot_turn_rate(wheels: Sequence[tuple[float, float]], constraints: ConstraintSet) -> float:
    """The largest yaw rate [rad/s] of a spot turn about Q for wheels at ``wheels`` (l_i [m],
    body frame): every wheel's ground speed |omega| |l_i| within its drive limit in
    ``constraints`` (a :class:`~steerpath.constraints.ConstraintSet`), and its yaw-rate limit."""
    rate = constraints.limit("yaw")
    for (lx, ly), vmax in zip(wheels, constraints.limits("drive")):
        r = math.hypot(lx, ly)
        if r > 0.0:
            rate = min(rate, vmax / r)
    return rate


class Reorient:
    """Stopped, steer every wheel to ``targets`` [rad], each at up to its steering-rate limit
    ``caps`` [rad/s] (from the constraint set)."""

    kind = "reorient"

    def __init__(self, targets: Sequence[float], caps: Sequence[float]):
        self.targets = list(targets)
        self.caps = tuple(caps)

    def step(self, angles: Sequence[float], dt: float):
        """(speeds, rates, yaw rate, ends, done) of the coming period of ``dt`` [s] from the
        set-points ``angles``: the last period lands every wheel on its target exactly."""
        rates = [max(-cap, min(cap, (t - c) / dt)) for t, c, cap in zip(self.targets, angles, self.caps)]
        done = all(abs(t - c) <= cap * dt for t, c, cap in zip(self.targets, angles, self.caps))
        ends = list(self.targets) if done else [c + r * dt for c, r in zip(angles, rates)]
        return (0.0,) * len(angles), rates, 0.0, ends, done


class SpotTurn:
    """Turn in place about Q by ``remaining`` [rad] at the yaw rate ``rate`` [rad/s] (signed
    like the turn), the wheels held at the spot-turn set-up (:func:`spot_turn_setup`)."""

    kind = "spot_turn"

    def __init__(self, wheels: Sequence[tuple[float, float]], remaining: float, rate: float):
        self.wheels = wheels
        self.remaining = remaining
        self.rate = rate

    def step(self, angles: Sequence[float], dt: float):
        """(speeds, rates, yaw rate, ends, done) of the coming period of ``dt`` [s] from the
        set-points ``angles``; the last one ends the turn exactly, and the wheels keep their
        angles."""
        omega = self.rate
        step = omega * dt
        done = abs(step) >= abs(self.remaining)
        if done:
            omega = self.remaining / dt
        else:
            self.remaining -= step
        speeds = []
        for (lx, ly), a in zip(self.wheels, angles):
            ux, uy = -omega * ly, omega * lx
            speeds.append(ux * math.cos(a) + uy * math.sin(a))  # signed along the wheel direction
        return speeds, (0.0,) * len(angles), omega, list(angles), done


__all__ = ["Reorient", "SpotTurn", "plan_stops", "spot_turn_rate", "spot_turn_setup"]
