"""Plausibility checks: values that run but look like a unit slip (degrees for radians,
millimetres for metres, milliseconds for seconds) or an unusual setting for the robot's size.

:func:`check` returns one sentence per finding, naming the scenario key; the command line
prints them on stderr as warnings (the exit status is unchanged; ``--no-unit-checks``
silences them). Every threshold is a named constant here (SI units), far outside what
the examples and ordinary robots use, so the checks stay quiet on a sane scenario.
"""

from __future__ import annotations

import math

import numpy as np

#: an angle [rad] beyond this magnitude (a full turn) looks like degrees: an arc's turning
#: angle or start direction, a spline's start or end direction, a start heading
MAX_ANGLE = 2.0 * math.pi
#: a heading profile value [rad] beyond this magnitude (two turns) looks like degrees
MAX_HEADING_VALUE = 4.0 * math.pi
#: a heading profile that turns more than this many times over the path spins
MAX_HEADING_TURNS = 2.0
#: a steering-angle limit [rad] beyond this magnitude (two turns) looks like degrees
MAX_STEER_LIMIT = 4.0 * math.pi
#: a wheel farther than this [m] from the reference point looks like millimetres
MAX_WHEEL_DISTANCE = 5.0
#: a wheel radius [m] above this looks like millimetres
MAX_WHEEL_RADIUS = 1.0
#: a drive-speed bound [m/s] above this looks like mm/s
MAX_DRIVE_SPEED = 15.0
#: a steering-rate bound [rad/s] above this looks like degrees per second
MAX_STEER_RATE = 100.0
#: a drive-acceleration bound [m/s^2] above this (5 g) looks like mm/s^2
MAX_DRIVE_ACCEL = 50.0
#: a steering-acceleration bound [rad/s^2] above this looks like degrees per second^2
MAX_STEER_ACCEL = 5000.0
#: usual control periods [s]: 0.1 ms to 100 ms
PERIOD_RANGE = (1e-4, 0.1)
#: [m/s^2] gravity, for the physics plant's traction check
GRAVITY = 9.81
#: a controller latency or steering delay [s] above this (a quarter second: more than a
#: camera's and a bus's delays together) looks like milliseconds
MAX_LATENCY = 0.25
#: on the physics plant without a drive-acceleration bound: a speed step from rest that
#: friction needs more than this many control periods to transmit spins the wheels too long
MAX_SPIN_PERIODS = 10
#: a robot that moves more than this fraction of its size (largest wheel distance) in one
#: control period at its drive-speed bound is sampled too coarsely
MAX_STEP_FRACTION = 0.5

_HINT = "; --no-unit-checks silences this"


def check(scenario) -> list[str]:
    """The plausibility findings of ``scenario`` (a :class:`~steerpath.scenario.Scenario`),
    one sentence each, naming the key; empty when everything looks usual."""
    out = _robot(scenario.robot) + _path(scenario.spec.get("path", [])) + _heading(scenario)
    out += _timing(scenario) + _traction(scenario)
    if scenario.start is not None and abs(scenario.start.theta) > MAX_ANGLE:
        out.append(_degrees("start.pose[2]", scenario.start.theta))
    return [f"{text}{_HINT}" for text in out]


def _degrees(key: str, value: float) -> str:
    return (f"{key} = {value:g} rad is {abs(value) / (2 * math.pi):.1f} turns: degrees? "
            f"(radians are expected; a _deg key takes degrees where there is one)")


def _robot(robot) -> list[str]:
    out = []
    far = robot.max_wheel_distance
    if far > MAX_WHEEL_DISTANCE:
        out.append(f"robot.wheels: a wheel is {far:g} m from the reference point: millimetres? (metres are expected)")
    if robot.wheel_radius > MAX_WHEEL_RADIUS:
        out.append(f"robot.wheel_radius = {robot.wheel_radius:g} m: millimetres? (metres are expected)")
    for key, limit, unit, slip in (("max_drive_speed", MAX_DRIVE_SPEED, "m/s", "mm/s"),
                                   ("max_steer_rate", MAX_STEER_RATE, "rad/s", "degrees per second"),
                                   ("max_drive_accel", MAX_DRIVE_ACCEL, "m/s^2", "mm/s^2"),
                                   ("max_steer_accel", MAX_STEER_ACCEL, "rad/s^2", "degrees per second^2")):
        value = getattr(robot, key)
        if value is not None and value > limit:
            out.append(f"robot.{key} = {value:g} {unit}, above {limit:g} {unit}: {slip}? ({unit} are expected)")
    if robot.steer_angle_limits is not None:
        worst = max(abs(v) for pair in robot.steer_angle_limits for v in pair)
        if worst > MAX_STEER_LIMIT:
            out.append(_degrees("robot.steer_angle_limits", worst))
    return out


def _path(specs: list) -> list[str]:
    out = []
    for i, spec in enumerate(specs):
        keys = {"arc": ("angle", "direction"), "spline": ("start_direction", "end_direction")}.get(spec.get("type"), ())
        for key in keys:
            value = spec.get(key)
            if isinstance(value, (int, float)) and not isinstance(value, bool) and abs(value) > MAX_ANGLE:
                out.append(_degrees(f"path[{i}].{key}", float(value)))
    return out


def _heading(scenario) -> list[str]:
    out = []
    spec = scenario.spec.get("heading", {})
    for key in ("value", "from", "to", "offset"):
        value = spec.get(key)
        if isinstance(value, (int, float)) and not isinstance(value, bool) and abs(value) > MAX_HEADING_VALUE:
            out.append(_degrees(f"heading.{key}", float(value)))
    for k, frame in enumerate(spec.get("keyframes", []) or []):
        value = frame.get("angle") if isinstance(frame, dict) else None
        if isinstance(value, (int, float)) and abs(value) > MAX_HEADING_VALUE:
            out.append(_degrees(f"heading.keyframes[{k}].angle", float(value)))
    if not out:
        length = scenario.path.length
        theta = scenario.heading.samples(np.linspace(0.0, length, 4001))[:, 0]
        turns = float(np.sum(np.abs(np.diff(theta)))) / (2.0 * math.pi)
        if turns > MAX_HEADING_TURNS:
            out.append(f"heading: the desired heading turns {turns:.1f} times over the path's {length:g} m: "
                       "intended? (angles in radians)")
    return out


def _timing(scenario) -> list[str]:
    out = []
    dt, robot = scenario.dt, scenario.robot
    lo, hi = PERIOD_RANGE
    if not lo <= dt <= hi:
        out.append(f"sim.dt = {dt:g} s, outside the usual control periods {lo:g}-{hi:g} s: "
                   f"{'milliseconds' if dt > hi else 'intended'}? (seconds are expected)")
    step = dt * robot.max_drive_speed
    size = robot.max_wheel_distance
    if not out and step > MAX_STEP_FRACTION * size:  # (a period out of range says enough)
        out.append(f"sim.dt = {dt:g} s: at max_drive_speed the robot moves {step:g} m per period, more than "
                   f"{MAX_STEP_FRACTION:g} of its size ({size:g} m, the farthest wheel): a shorter period tracks better")
    for key, effect in (("latency", "a latency larger than the robot's lag stops it short of the end"),
                        ("steering_delay", "a delay larger than the drives' lag makes the wheels slip")):
        value = getattr(scenario, key, None)
        if value is not None and value > MAX_LATENCY:
            out.append(f"controller.{key} = {value:g} s, above {MAX_LATENCY:g} s: milliseconds? (seconds are "
                       f"expected; {effect})")
    return out


def _traction(scenario) -> list[str]:
    """On the physics plant without a drive-acceleration bound: a speed step from rest to
    max_drive_speed in one period that friction takes more than MAX_SPIN_PERIODS to transmit
    (the wheels spin)."""
    robot = scenario.robot
    if getattr(scenario, "plant", "kinematic") != "mujoco" or robot.max_drive_accel is not None:
        return []
    if scenario.physics is not None:
        friction = scenario.physics.friction
    else:
        from .physics import PhysicsParameters

        friction = PhysicsParameters.friction  # the default
    grip = friction * GRAVITY
    spin = robot.max_drive_speed / grip  # [s] friction needs to bring the robot to full speed
    if spin <= MAX_SPIN_PERIODS * scenario.dt:
        return []
    return [f"plant: without robot.max_drive_accel the commands may step a wheel from rest to max_drive_speed in "
            f"one period; friction ({grip:g} m/s^2) needs {spin:.2g} s ({spin / scenario.dt:.0f} periods) to follow, "
            f"and the wheels spin meanwhile; give robot.max_drive_accel"]


__all__ = ["check"]
