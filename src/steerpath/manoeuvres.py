"""Junctions and manoeuvres: where the virtual target must land, and what the robot does there.

The target lands exactly on every segment boundary and every breakpoint or kink of the
heading profile (:func:`plan_stops`) where the wheel configuration or its rates per unit v
jump (the follower drops the others), so no period straddles such a place. Where the configuration jumps the robot stops and
steers (:class:`Reorient`); where the desired heading jumps it first turns in place about Q
(:class:`SpotTurn`, after steering to the spot-turn set-up,
:func:`steerpath.kinematics.spot_turn_setup`).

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

from .heading import HeadingProfile
from .paths import Path
from .planner import ramp_rate


def plan_stops(path: Path, heading: HeadingProfile, at_junctions: bool = True) -> list[tuple[float, int | None]]:
    """The places the target may have to land on exactly, in order, each with the segment
    that follows it: every segment boundary and every breakpoint or kink of the heading
    profile (with ``at_junctions``), then the path end (segment None); the follower keeps
    those where the wheels see a jump. Where only the rates jump (a
    jump of the curvature or of theta_d''), the robot does not stop: the period that reaches
    it is just shorter."""
    stops = []
    if at_junctions:
        stops = [(path.segment_start(j), j) for j in range(1, len(path.segments))]
        for s in (*getattr(heading, "breakpoints", ()), *getattr(heading, "kinks", ())):
            if 0.0 < s < path.length and all(abs(s - t) > 1e-12 for t, _ in stops):
                stops.append((s, path.segment_index(s)))
    return sorted(stops) + [(path.length, None)]


class Reorient:
    """Stopped, steer every wheel to ``targets`` [rad], each at up to its steering-rate limit
    ``caps`` [rad/s] and, with ``accels`` [rad/s^2] (default none), ramped at its
    steering-acceleration limit from its rate ``rates`` [rad/s] at the start (from the
    constraint set): rest to rest, each wheel on its own."""

    kind = "reorient"

    def __init__(self, targets: Sequence[float], caps: Sequence[float], accels: Sequence[float] | None = None,
                 rates: Sequence[float] | None = None):
        self.targets = list(targets)
        self.caps = tuple(caps)
        self.accels = tuple(accels) if accels is not None else (math.inf,) * len(self.caps)
        self.rates = list(rates) if rates is not None else [0.0] * len(self.caps)
        self.started = False  # (whether a period of it has been commanded)

    def step(self, angles: Sequence[float], dt: float):
        """(speeds, rates, yaw rate, ends, done) of the coming period of ``dt`` [s] from the
        set-points ``angles``: the last period lands every wheel on its target exactly."""
        self.started = True
        rates, done = [], True
        for t, c, cap, acc, prev in zip(self.targets, angles, self.caps, self.accels, self.rates):
            sign = 1.0 if t >= c else -1.0
            w = ramp_rate(sign * (t - c), sign * prev, cap, acc, dt)
            done = done and w >= sign * (t - c) / dt  # (ramp_rate's landing rate exactly)
            rates.append(sign * w)
        self.rates = rates
        ends = list(self.targets) if done else [c + r * dt for c, r in zip(angles, rates)]
        return (0.0,) * len(angles), rates, 0.0, ends, done

    def resume(self, speeds: Sequence[float], rates: Sequence[float], dt: float) -> None:
        """Go on from the wheels' steering ``rates`` [rad/s] of a hold's command (a hold, a
        fault, interrupted the manoeuvre); ``speeds``: their drive speeds (at rest here),
        ``dt``: the hold's period [s] (the set-points move on by the rates, the targets stay)."""
        self.rates = list(rates)


class SpotTurn:
    """Turn in place about Q by ``remaining`` [rad] at up to the yaw rate ``rate`` [rad/s]
    (signed like the turn) and, with ``accel`` [rad/s^2] (default none), ramped from and to
    rest at that yaw acceleration, the wheels held at the spot-turn set-up
    (:func:`steerpath.kinematics.spot_turn_setup`)."""

    kind = "spot_turn"

    def __init__(self, wheels: Sequence[tuple[float, float]], remaining: float, rate: float,
                 accel: float = math.inf):
        self.wheels = wheels
        self.remaining = remaining
        self.rate = rate
        self.accel = accel
        self.omega = 0.0
        self.started = False  # (whether a period of it has been commanded)

    def step(self, angles: Sequence[float], dt: float):
        """(speeds, rates, yaw rate, ends, done) of the coming period of ``dt`` [s] from the
        set-points ``angles``; the last one ends the turn exactly, and the wheels keep their
        angles."""
        self.started = True
        sign = 1.0 if self.remaining >= 0.0 else -1.0
        if self.accel == math.inf:  # at the rate at once (the turn's last period lands it)
            omega = self.rate
            done = abs(omega * dt) >= abs(self.remaining)
        else:
            w = ramp_rate(abs(self.remaining), sign * self.omega, abs(self.rate), self.accel, dt)
            omega = sign * w
            done = w >= abs(self.remaining) / dt
        if done:
            omega = self.remaining / dt
        else:
            self.remaining -= omega * dt
        self.omega = omega
        speeds = []
        for (lx, ly), a in zip(self.wheels, angles):
            ux, uy = -omega * ly, omega * lx
            speeds.append(ux * math.cos(a) + uy * math.sin(a))  # signed along the wheel direction
        return speeds, (0.0,) * len(angles), omega, list(angles), done

    def resume(self, speeds: Sequence[float], rates: Sequence[float], dt: float) -> None:
        """Go on from the wheels' drive ``speeds`` [m/s] of a hold's command (a hold, a fault,
        interrupted the turn): the yaw rate they give, |speed_i| / |l_i| at the wheel farthest
        from Q, signed like the turn, which turns the robot over the hold's period ``dt`` [s]
        (taken off what remains); ``rates``: their steering rates (none here)."""
        far = max(range(len(self.wheels)), key=lambda i: math.hypot(*self.wheels[i]))
        reach = math.hypot(*self.wheels[far])
        self.omega = math.copysign(abs(speeds[far]) / reach, self.remaining) if reach > 0.0 else 0.0
        self.remaining -= self.omega * dt


__all__ = ["Reorient", "SpotTurn", "plan_stops"]
