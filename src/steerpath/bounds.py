"""Actuator bounds. Each bound turns the actuator rates per unit base speed into
the largest base speed v [m/s] it admits; the command is the minimum over all
bounds (MATH.md eq. 13). A new bound is a new object here, never a change to the
controller.

All first-order actuator rates are proportional to v at a given state, so each
bound's candidate is its limit over the largest rate per unit v.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol, Sequence


class UnitRates(NamedTuple):
    """Actuator rates per unit base speed at one state.

    drive: |v_i| / v = sqrt(D_i) for each wheel [-].
    steer: phi_dot_i / v = N_i / D_i for each wheel [rad/m].
    """

    drive: Sequence[float]
    steer: Sequence[float]


class ActuatorBound(Protocol):
    """One actuator bound: ``max_base_speed(rates)`` -> the largest admissible v [m/s]
    (``math.inf`` when this bound sets no limit). ``rates`` is a :class:`UnitRates` or any
    object with the same ``drive`` and ``steer`` sequences."""

    def max_base_speed(self, rates: UnitRates) -> float:
        """The largest base speed v [m/s] this bound admits at the state whose actuator
        rates per unit v are ``rates`` (``math.inf``: no limit)."""
        ...


class DriveSpeedBound:
    """|v_i| <= limit [m/s] for every wheel (eq. 12a: v = limit / sqrt(D_i))."""

    uniform = "drive"  # one limit on every wheel's drive rate (see uniform_limits)

    def __init__(self, limit: float):
        self.limit = float(limit)

    def max_base_speed(self, rates: UnitRates) -> float:
        """limit / max_i sqrt(D_i) [m/s] over ``rates.drive`` (inf when no wheel rolls)."""
        worst = max(rates.drive)
        return self.limit / worst if worst > 0.0 else math.inf

    def __repr__(self) -> str:
        return f"DriveSpeedBound({self.limit})"


class SteerRateBound:
    """|phi_dot_i| <= limit [rad/s] for every wheel (eq. 12b: v = limit D_i / |N_i|)."""

    uniform = "steer"  # one limit on every wheel's steering rate (see uniform_limits)

    def __init__(self, limit: float):
        self.limit = float(limit)

    def max_base_speed(self, rates: UnitRates) -> float:
        """limit / max_i |N_i / D_i| [m/s] over ``rates.steer`` (inf when no wheel steers)."""
        worst = max(map(abs, rates.steer))
        return self.limit / worst if worst > 0.0 else math.inf

    def __repr__(self) -> str:
        return f"SteerRateBound({self.limit})"


class BaseSpeedBound:
    """v <= limit [m/s]: a cap on the speed of the reference point Q itself."""

    uniform = "base"  # a limit on v itself (see uniform_limits)

    def __init__(self, limit: float):
        self.limit = float(limit)

    def max_base_speed(self, rates: UnitRates) -> float:
        """The limit [m/s], whatever the ``rates``."""
        return self.limit

    def __repr__(self) -> str:
        return f"BaseSpeedBound({self.limit})"


def robot_bounds(robot) -> tuple[ActuatorBound, ...]:
    """The drive-speed and steering-rate bounds of a :class:`~steerpath.robot.Robot`."""
    return (DriveSpeedBound(robot.max_drive_speed), SteerRateBound(robot.max_steer_rate))


def admissible_speed(bounds: Sequence[ActuatorBound], rates: UnitRates) -> float:
    """min over ``bounds`` of their candidate speeds [m/s] at the state whose actuator rates
    per unit base speed are ``rates`` (a :class:`UnitRates`)."""
    return min(b.max_base_speed(rates) for b in bounds)


def uniform_limits(bounds: Sequence[ActuatorBound]) -> tuple[float, float, float, tuple[ActuatorBound, ...]]:
    """Split ``bounds`` into the tightest uniform limits and the rest, for a control loop.

    A bound whose class declares ``uniform = "drive"``, ``"steer"`` or ``"base"`` is one
    ``limit`` on every wheel's drive speed [m/s], every steering rate [rad/s] or on v
    itself: its candidate is that limit over the largest rate per unit v, so a loop that
    tracks the peak rates needs no call per bound. Returns (drive limit, steer limit, base
    limit, other bounds), ``math.inf`` where no such bound is given; the other bounds are
    asked through ``max_base_speed`` as usual (so is a subclass that overrides it)."""
    limits = {"drive": math.inf, "steer": math.inf, "base": math.inf}
    others = []
    for b in bounds:
        kind = _uniform_kind(type(b))
        if kind in limits:
            limits[kind] = min(limits[kind], b.limit)
        else:
            others.append(b)
    return limits["drive"], limits["steer"], limits["base"], tuple(others)


def _uniform_kind(cls: type) -> str | None:
    """The ``uniform`` kind ``cls`` declares, or None: also None for a subclass that
    overrides ``max_base_speed`` (its bound is no longer that uniform limit)."""
    for base in cls.__mro__:
        if "uniform" in base.__dict__:
            return base.__dict__["uniform"] if cls.max_base_speed is base.max_base_speed else None
    return None
