"""Steering-angle limits (issue 10, item 7): every commanded steering angle, at the start and
at the end of each period, stays inside [min, max]; each wheel's branch is chosen ahead, so
the wheels unwind (stop and steer the other way round) only where they must, and with
acceleration bounds at stops planned ahead and braked for; every other bound holds, and the
end is reached."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from steerpath import InvalidParameter, Robot, simulate
from steerpath.analysis import measured_bound_ratios
from steerpath.scenario import ScenarioError, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name, limits", [("imoro_demo", (-math.pi, math.pi)), ("corner", (-math.pi, math.pi)),
                                          ("bezier_spin", (-1.0, 3.0)), ("straight_spin", (-2.0, 2.0))])
def test_the_examples_keep_their_wheels_inside_the_limits(name, limits):
    sc = load_scenario(ROOT / "examples" / f"{name}.toml")
    free = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    robot = dataclasses.replace(sc.robot, steer_angle_limits=limits)
    res = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    phi, rates = res.wheel_columns("phi"), res.wheel_columns("steer_rate")
    lo, hi = limits
    assert phi.min() >= lo - 1e-9 and phi.max() <= hi + 1e-9
    ends = phi + rates * res.dt
    assert ends.min() >= lo - 1e-9 and ends.max() <= hi + 1e-9
    free_phi = free.wheel_columns("phi")
    assert free_phi.min() < lo or free_phi.max() > hi  # unlimited, they would leave the range
    s = res.summary()
    assert res.reached_end and s["max_drive_ratio"] <= 1 + 1e-9 and s["max_steer_ratio"] <= 1 + 1e-9
    assert measured_bound_ratios(res)["drive"] <= 1.01
    assert res.traversal_time >= free.traversal_time - 1e-9  # (the cost: a few unwinding stops)


def test_limits_are_checked():
    wheels = [(0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2)]
    assert Robot(wheels, 0.05, 1.0, 5.0, steer_angle_limits=(-3.2, 3.2)).steer_angle_limits == ((-3.2, 3.2),) * 4
    per_wheel = [(-4.0, 4.0), (-3.2, 3.2), (0.0, 6.3), (-6.3, 0.0)]
    assert Robot(wheels, 0.05, 1.0, 5.0, steer_angle_limits=per_wheel).steer_angle_limits == tuple(per_wheel)
    for bad in ((-1.0, 1.0), (1.0, -1.0), (math.nan, 4.0), [(-4.0, 4.0)] * 3, "x"):
        with pytest.raises(InvalidParameter) as err:
            Robot(wheels, 0.05, 1.0, 5.0, steer_angle_limits=bad)
        assert err.value.key.startswith("steer_angle_limits")
    with pytest.raises(InvalidParameter):  # a full turn is needed without reversal
        Robot(wheels, 0.05, 1.0, 5.0, wheel_reversal=False, steer_angle_limits=(-3.0, 3.0))
    both = Robot(wheels, 0.05, 1.0, 5.0, max_drive_accel=1.0, steer_angle_limits=(-3.2, 3.2))  # (item 7 done)
    assert both.has_acceleration_bounds and both.steer_angle_limits == ((-3.2, 3.2),) * 4


def test_the_scenario_key_reads_back_and_names_bad_values():
    text = (ROOT / "examples" / "corner.toml").read_text().replace("[robot]", "[robot]\nsteer_angle_limits = [-3.2, 3.2]", 1)
    sc = parse_scenario(text)
    assert sc.robot.steer_angle_limits == ((-3.2, 3.2),) * sc.robot.n_wheels
    assert parse_scenario(sc.to_toml()) == sc
    assert "steer_angle_limits" not in parse_scenario((ROOT / "examples" / "corner.toml").read_text()).spec["robot"]
    for bad in ("[-1.0, 1.0]", "[-1e9, 4.0]", '"x"', "[1.0]"):
        with pytest.raises(ScenarioError) as err:
            parse_scenario(text.replace("[-3.2, 3.2]", bad))
        assert "robot.steer_angle_limits" in str(err.value)


def _fewest_unwinding_stops(robot, path, heading, halts, lo, hi, ds=1e-3):
    """An independent count of the unwinding stops a path needs: each wheel's zero-error
    angle from finite differences of its contact point track (the desired poses), unwrapped by
    half turns; between two stops where the robot halts anyway, a stretch is driven without
    one while every wheel's angle span fits [lo, hi] at some half-turn shift; greedily the
    longest such stretches (the fewest cuts)."""
    from steerpath.analysis import contact_points
    from steerpath.sim import desired_poses

    count = 0
    for a, b in zip(halts[:-1], halts[1:]):
        s = np.linspace(a, b, max(3, int((b - a) / ds)))
        h = 1e-6
        d = [desired_poses(path, heading, np.clip(s + e, a + 1e-12, b - 1e-12)) for e in (-h, h)]
        r0, r1 = (contact_points(robot, q[:, 0], q[:, 1], q[:, 2]) for q in d)
        step = r1 - r0
        theta = 0.5 * (d[0][:, 2] + d[1][:, 2])
        phi = np.unwrap(np.arctan2(step[..., 1], step[..., 0]) - theta[:, None], axis=0, period=math.pi)
        start = 0
        for k in range(1, len(s)):
            span = phi[start:k + 1]
            width = span.max(axis=0) - span.min(axis=0)
            # fits at a half-turn shift: lo <= min + j pi and max + j pi <= hi for an integer j
            fits = np.floor((hi - span.max(axis=0)) / math.pi) >= np.ceil((lo - span.min(axis=0)) / math.pi)
            if not (fits.all() and (width <= hi - lo).all()):
                count += 1
                start = k - 1
    return count


@pytest.mark.parametrize("name, expected", [("imoro_demo", 2), ("corner", 0)])
def test_branches_chosen_ahead_need_the_fewest_unwinding_stops(name, expected):
    """Item 7, the branch chosen ahead: at the start and at every stop each wheel takes the
    equivalent that lasts the longest, so the run stops to unwind exactly as often as the
    fewest stops of an independent count (a greedy cover of spans that fit the limits). Before,
    each wheel took the nearest equivalent: 4 unwinding stops on the demo (T 151.6 s), 1 on
    corner (80.2 s); now 135.9 and 73.1 s (72.3 and 120.2 s without limits)."""
    sc = load_scenario(ROOT / "examples" / f"{name}.toml")
    robot = dataclasses.replace(sc.robot, steer_angle_limits=(-math.pi, math.pi))
    res = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    assert res.reached_end
    s, modes = res.column("s"), res.modes
    junctions = {round(j.s, 9) for j in sc.path.junctions if abs(j.turn) > 1e-9}
    entries = [k for k in range(1, len(modes)) if modes[k] == "reorient" and modes[k - 1] != "reorient"]
    unwinding = [k for k in entries if round(float(s[k]), 9) not in junctions]
    halts = [0.0] + sorted(junctions) + [sc.path.length]
    assert _fewest_unwinding_stops(robot, sc.path, sc.heading, halts, -math.pi, math.pi) == expected
    assert len(unwinding) == expected


@pytest.mark.parametrize("name, limits", [("straight_spin", (-2.0, 2.0)), ("corner", (-math.pi, math.pi)),
                                          ("bezier_spin", (-1.0, 3.0))])
def test_acceleration_bounds_beside_the_limits(name, limits):
    """Item 7 with acceleration bounds (0.05 m/s^2, 0.5 rad/s^2): the unwinding stops are
    planned ahead at zero error (steerpath.branches.unwinding_stops) and braked for like any
    other stop, so the commands keep every acceleration bound (from the logged commands, start
    and stops included) with the angles inside the limits; the robot unwinds only there, as
    often as the independent count of the fewest stops (the limits narrowed by the margin)."""
    from steerpath.branches import UNWIND_MARGIN, unwinding_stops

    sc = load_scenario(ROOT / "examples" / f"{name}.toml")
    robot = dataclasses.replace(sc.robot, steer_angle_limits=limits, max_drive_accel=0.05, max_steer_accel=0.5)
    res = simulate(robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    s = res.summary()
    assert res.reached_end and s["max_drive_ratio"] <= 1 + 1e-9 and s["max_steer_ratio"] <= 1 + 1e-9
    assert s["max_drive_accel_ratio"] <= 1.01 and s["max_steer_accel_ratio"] <= 1.01
    phi, rates = res.wheel_columns("phi"), res.wheel_columns("steer_rate")
    lo, hi = limits
    assert phi.min() >= lo - 1e-9 and phi.max() <= hi + 1e-9
    assert (phi + rates * res.dt).min() >= lo - 1e-9 and (phi + rates * res.dt).max() <= hi + 1e-9
    junctions = sorted(j.s for j in sc.path.junctions if abs(j.turn) > 1e-9)
    planned = unwinding_stops(robot, sc.path, sc.heading, junctions + [sc.path.length])
    modes, ss = res.modes, res.column("s")
    entries = [float(ss[k]) for k in range(1, len(modes)) if modes[k] == "reorient" and modes[k - 1] != "reorient"]
    unwinding = [x for x in entries if all(abs(x - j) > 1e-9 for j in junctions)]
    assert len(unwinding) == len(planned) and all(min(abs(x - p) for p in planned) <= 1e-9 for x in unwinding)
    fewest = _fewest_unwinding_stops(robot, sc.path, sc.heading, [0.0] + junctions + [sc.path.length],
                                     lo + UNWIND_MARGIN, hi - UNWIND_MARGIN)
    assert len(planned) == fewest


# ------------------------------------------------- the adversarial review's cases

_FAST = ('[robot]\nwheels = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]\n'
         'wheel_radius = 0.1\nmax_drive_speed = 0.5\nmax_steer_rate = 4.0\n{robot}\n')


def _check_inside(res, limits):
    phi, rates = res.wheel_columns("phi"), res.wheel_columns("steer_rate")
    lo = np.array([lim[0] for lim in limits])
    hi = np.array([lim[1] for lim in limits])
    for angles in (phi, phi + rates * res.dt):
        assert (angles >= lo - 1e-9).all() and (angles <= hi + 1e-9).all()


@pytest.mark.parametrize("robot, path, heading", [
    # limits 0.05 rad wider than a flip, the heading turning a full circle along a line
    ("steer_angle_limits = [-1.5957963267948966, 1.5957963267948966]\nmax_drive_accel = 1.0\nmax_steer_accel = 10.0",
     '[[path]]\ntype = "line"\nto = [2.0, 0.0]', 'type = "linear"\nfrom = 0.0\nto = 6.283185307179586'),
    # a wheel starting within the margin of its limit (the plan used to give up at once)
    ("steer_angle_limits = [-1.920, 2.222]\nmax_drive_accel = 1.0\nmax_steer_accel = 10.0\nmax_base_accel = 0.4",
     '[[path]]\ntype = "spline"\npoints = [[0.0, 0.0], [0.8, 0.59], [1.6, -0.04], [2.4, -0.02], [3.2, -0.5], [4.0, -0.48]]',
     'type = "linear"\nfrom = -0.9538085579095037\nto = 3.569480473289275'),
    # a branch chosen at the edge of the margin (the plan stopped planning after its first stop)
    ("steer_angle_limits = [0.0, 3.3]\nmax_drive_accel = 1.0\nmax_steer_accel = 10.0",
     '[[path]]\ntype = "line"\nto = [2.0, 0.0]', 'type = "linear"\nfrom = 0.0\nto = 5.0'),
    # near a cusp a wheel sweeps past its limit at ~680 rad/m: two stops 0.6 mm apart, closer
    # than the plan's 1 mm samples (it planned the first only: steering acceleration 44x)
    ("steer_angle_limits = [-1.2072, 2.1014]\nmax_drive_accel = 0.2\nmax_steer_accel = 2.0",
     '[[path]]\ntype = "bezier"\npoints = [[0.0, 0.0], [2.973, -0.107], [2.409, -1.368], [2.438, -0.732]]',
     'type = "linear"\nfrom = -0.48774372945770916\nto = -9.706147535395177'),
])
def test_planned_unwinding_holds_the_acceleration_bounds(robot, path, heading):
    """The review found unplanned stops at a limit (drive acceleration 10-40x its bound, angles
    0.37 rad outside) where the plan gave up: a wheel starting or choosing a branch within the
    margin of a limit, limits barely wider than a flip. Each now stops only where planned,
    with every acceleration ratio <= 1.01 and the angles inside."""
    s = parse_scenario(_FAST.format(robot=robot) + f"\n{path}\n\n[heading]\n{heading}\n\n[sim]\nt_max = 150\n")
    res = s.run()
    summary = res.summary()
    assert res.reached_end and summary["max_drive_accel_ratio"] <= 1.01 and summary["max_steer_accel_ratio"] <= 1.01
    _check_inside(res, s.robot.steer_angle_limits)


def test_acceleration_bounds_need_room_beside_the_limits():
    """Limits a flip wide leave no room to brake before a limit and flip there (the review's
    case stalled in a flip loop): refused with the range, for robots with acceleration bounds."""
    wheels = [(0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2)]
    with pytest.raises(InvalidParameter, match=r"max - min >= pi \+ 0\.04 with acceleration bounds"):
        Robot(wheels, 0.05, 1.0, 5.0, max_steer_accel=1.0, steer_angle_limits=(-1.58, 1.58))
    assert Robot(wheels, 0.05, 1.0, 5.0, steer_angle_limits=(-1.58, 1.58)).steer_angle_limits is not None
    text = (ROOT / "examples" / "corner.toml").read_text().replace(
        "[robot]", "[robot]\nsteer_angle_limits = [-1.58, 1.58]\nmax_drive_accel = 0.05", 1)
    with pytest.raises(ScenarioError, match=r"robot\.steer_angle_limits: expected max - min >= pi \+ 0\.04"):
        parse_scenario(text)


def test_a_flip_beside_a_tracking_lag_is_still_one_flip():
    """A set-point lagging its direction by a hair made a flip of exactly a half turn count as
    more than one (an extra unwinding stop, 5 where the independent count says 4)."""
    from steerpath.branches import BUDGET_SLACK, choose_branches

    robot = Robot([(0.3275, 0.1675), (-0.3275, 0.1675), (-0.3275, -0.1675), (0.3275, -0.1675)], 0.1, 0.5, 4.0,
                  steer_angle_limits=[(-3.2, 3.2), (-2.0, 2.0), (0.0, 3.5), (-1.0, 2.5)])
    s = parse_scenario(_FAST.format(robot="steer_angle_limits = [[-3.2, 3.2], [-2.0, 2.0], [0.0, 3.5], [-1.0, 2.5]]")
                       + '\n[[path]]\ntype = "bezier"\npoints = [[0.0, 0.0], [1.2, -0.4], [1.8, 2.4], [3.0, 2.0]]\n'
                       '\n[heading]\ntype = "smoothstep"\nfrom = 0.0\nto = -9.42477796076938\n\n[sim]\nt_max = 60\n')
    res = s.run()
    entries = [k for k in range(1, len(res.modes)) if res.modes[k] == "reorient" and res.modes[k - 1] != "reorient"]
    fewest = _fewest_unwinding_stops(robot, s.path, s.heading, [0.0, s.path.length],
                                     np.array([lim[0] for lim in robot.steer_angle_limits]),
                                     np.array([lim[1] for lim in robot.steer_angle_limits]))
    assert res.reached_end and len(entries) == fewest == 4
    targets = [0.5, 0.0, 1.0, 1.0]
    for lag in (0.0, 3e-7, -3e-7, 0.5 * BUDGET_SLACK):
        current = [t + lag for t in targets]
        assert choose_branches(robot, s.path, s.heading, 0.3, s.path.length, targets, current) == \
            choose_branches(robot, s.path, s.heading, 0.3, s.path.length, targets, targets)


def test_wide_limits_keep_the_choice_small():
    """Limits of +-1e6 rad hold 636,000 equivalents of a direction; only those within the
    trajectory's span and a flip of the target can last longest (the first command took 31 s)."""
    from steerpath.branches import _candidates

    for span in (0.0, 1.0, 10.0):
        got = _candidates(0.3, -1e6, 1e6, math.pi, span)
        assert 1 <= len(got) <= 2 * math.ceil(span / math.pi) + 3
        assert all(abs(c - 0.3) <= span + math.pi + 1e-9 for c in got)
        assert any(abs(c - 0.3) < 1e-9 for c in got)
    assert _candidates(3.0, -3.2, 3.2, math.pi, 100.0) == pytest.approx([3.0 - math.pi, 3.0])


@pytest.mark.parametrize("rate, room", [(4.0, 0.034), (0.0002, 0.0), (2.0, 0.5), (0.3, 1e-6)])
def test_a_reorientation_at_a_limit_stops_inside(rate, room):
    """The start rate of a re-orientation towards a limit (an unplanned stop there): capped
    so that the ramp down, one period at a time (r - a dt, r - 2 a dt, ... as Reorient steps
    it), turns the wheel by at most the room left, counted by brute force; uncapped (a rate
    of at most a dt) nothing changes."""
    from steerpath.follower import _stoppable

    accel, dt = 10.0, 0.01
    capped = _stoppable(rate, 1.0 - room, (-1.0, 1.0), accel, dt)
    assert 0.0 <= capped <= rate

    def turned(r):
        total, k = 0.0, 1
        while r - k * accel * dt > 0.0:
            total += (r - k * accel * dt) * dt
            k += 1
        return total

    assert turned(capped) <= room + 1e-12
    if capped < rate:
        assert turned(capped * 1.05 + 1e-9) > room - 1e-12 or capped * 1.05 > rate
    if rate <= accel * dt:
        assert capped == rate
    assert _stoppable(-rate, -1.0 + room, (-1.0, 1.0), accel, dt) == -capped
    assert _stoppable(rate, 0.0, (-1.0, 1.0), math.inf, dt) == rate


def test_the_branches_are_chosen_at_every_corner():
    """A zigzag of 12 lines under a heading turning 4 times: every stretch between corners
    fits [-pi, pi] at some branch (the independent count: no unwinding stop), so with the
    choice made at every corner none is planned or made. A corner whose small turn the angle
    rule tracks through used to skip the choice (2 planned unwinding stops here)."""
    from steerpath.branches import unwinding_stops

    points = [(2.0 * k, 0.6 * (-1) ** k) for k in range(1, 13)]
    path = "".join(f'[[path]]\ntype = "line"\n{"from = [0.0, 0.0]" if k == 0 else ""}\nto = [{x!r}, {y!r}]\n'
                   for k, (x, y) in enumerate(points))
    s = parse_scenario(_FAST.format(robot="steer_angle_limits = [-3.141592653589793, 3.141592653589793]\n"
                                          "max_drive_accel = 1.0\nmax_steer_accel = 10.0")
                       + f"\n{path}\n[heading]\ntype = \"linear\"\nfrom = 0.0\nto = {8 * math.pi!r}\n\n[sim]\nt_max = 600\n")
    corners = sorted(j.s for j in s.path.junctions if abs(j.turn) > 1e-9)
    assert len(corners) == 11
    assert _fewest_unwinding_stops(s.robot, s.path, s.heading, [0.0] + corners + [s.path.length],
                                   -math.pi, math.pi) == 0
    assert unwinding_stops(s.robot, s.path, s.heading, corners + [s.path.length]) == []
    res = s.run()
    summary = res.summary()
    assert res.reached_end and summary["max_drive_accel_ratio"] <= 1.01 and summary["max_steer_accel_ratio"] <= 1.01
    _check_inside(res, s.robot.steer_angle_limits)
    ss, modes = res.column("s"), res.modes
    entries = [float(ss[k]) for k in range(1, len(modes)) if modes[k] == "reorient" and modes[k - 1] != "reorient"]
    assert all(min(abs(x - c) for c in corners) <= 1e-9 for x in entries)


@pytest.mark.parametrize("wanted", [0.4, 3.0])
def test_a_set_point_nearing_a_limit_ramps_down_inside_it(wanted):
    """A steering set-point driven at ``wanted`` rad/s towards its limit, period after period
    (each rate within one period's change of the last, as the tracking window keeps it, then
    follower._braked): it stops inside the limit, never changing its rate by more than a dt
    (brute force over the periods); without the cap it would reach the limit at full rate."""
    from steerpath.follower import _braked

    accel, dt, lo, hi = 0.5, 0.01, -2.0, 2.0
    angle, last, rates = 1.0, 0.0, []
    for _ in range(5000):
        r = min(max(wanted, last - accel * dt), last + accel * dt)  # the window
        r = _braked(r, angle, (lo, hi), accel, dt)
        r = min(max(r, (lo - angle) / dt), (hi - angle) / dt)  # the hard clamp after it
        rates.append(r)
        assert abs(r - last) <= accel * dt * (1 + 1e-9)
        angle += r * dt
        last = r
    assert lo <= angle <= hi and rates[-1] == 0.0
    assert hi - angle < 0.01  # it got close: the cap only ramps, it does not stop early
    # from rest: up and down at the acceleration over the room (a triangle), or the rate wanted
    assert max(rates) == pytest.approx(min(wanted, math.sqrt(accel * (hi - 1.0))), rel=0.02)


@pytest.mark.parametrize("name, limit, offset", [("straight_spin", 2.0, (0.3, -0.2, 0.5)),
                                                ("bezier_spin", 3.2, (-0.2, 0.3, -0.8)),
                                                ("imoro_demo", math.pi, (0.0, 0.4, 1.2))])
def test_a_start_far_off_the_path_keeps_the_acceleration_bounds_beside_the_limits(name, limit, offset):
    """Started 0.3-0.4 m and 0.5-1.2 rad off the path with acceleration bounds and steering-
    angle limits: the wheels meet their limits where no plan foresaw it (the plan is made at
    zero error). Every command keeps both acceleration bounds (the set-points ramp down before
    a limit, an unplanned stop brakes first; these starts reached 12-49x the drive bound and
    14-74x the steering one before), and every angle stays inside."""
    from steerpath import Pose2d

    sc = load_scenario(ROOT / "examples" / f"{name}.toml")
    robot = dataclasses.replace(sc.robot, max_drive_accel=0.05, max_steer_accel=0.5,
                                steer_angle_limits=(-limit, limit))
    f0 = sc.path.frame(0.0)
    dx, dy, dth = offset
    start = Pose2d(f0.x + dx, f0.y + dy, sc.heading.evaluate(0.0, f0).theta + dth)
    res = simulate(robot, sc.path, sc.heading, sc.gains, start, sc.dt, 3 * sc.t_max)
    assert res.reached_end
    s = res.summary()
    assert s["max_drive_accel_ratio"] <= 1 + 1e-9 and s["max_steer_accel_ratio"] <= 1 + 1e-9
    angles = res.wheel_columns("phi")
    assert angles.min() >= -limit - 1e-9 and angles.max() <= limit + 1e-9
