"""Every example scenario runs to the end within its bounds; the built-in demo."""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path as FilePath

import numpy as np
import pytest

from steerpath.demo import imoro_demo
from steerpath.scenario import load_scenario

EXAMPLES = sorted((FilePath(__file__).resolve().parents[1] / "examples").glob("*.toml"))
REQUIRED = {"imoro_demo", "straight_spin", "corner", "tangent_corner", "six_wheel", "singular_pass"}


@lru_cache(maxsize=None)
def run(stem: str):
    return load_scenario(FilePath(EXAMPLES[0]).with_name(f"{stem}.toml")).run()


def test_required_examples_exist():
    assert REQUIRED <= {p.stem for p in EXAMPLES}


@pytest.mark.parametrize("stem", [p.stem for p in EXAMPLES])
def test_example_runs_to_the_end_within_bounds(stem):
    s = load_scenario(FilePath(EXAMPLES[0]).with_name(f"{stem}.toml"))
    r = run(stem)
    assert r.reached_end
    assert r.data[-1, 0] < s.t_max
    # commanded wheel speeds and steering rates, from the logged columns
    speed = np.abs(r.wheel_columns("speed")).max() / s.robot.max_drive_speed
    steer = np.abs(r.wheel_columns("steer_rate")).max() / s.robot.max_steer_rate
    assert speed <= 1.0 + 1e-9 and steer <= 1.0 + 1e-9
    # some bound binds (the speed is the largest admissible): a wheel's speed or steering
    # rate, or a chassis or acceleration limit the robot has (summary ratios, from the commands)
    summary = r.summary()
    limits = [summary[k] for k in ("max_base_speed_ratio", "max_yaw_rate_ratio", "max_base_accel_ratio",
                                   "max_drive_accel_ratio", "max_steer_accel_ratio") if k in summary]
    assert all(x <= 1.01 for x in limits)
    assert max(speed, steer, *limits) > 1.0 - 1e-9
    # the run ends at the path end with the desired heading
    end = s.path.frame(s.path.length)
    x, y, theta = r.data[-1, 1:4]
    assert math.hypot(x - end.x, y - end.y) < 2e-3
    theta_d = s.heading.evaluate(s.path.length, end).theta
    assert abs(math.remainder(theta - theta_d, 2 * math.pi)) < 2e-3
    assert r.column("s")[-1] == pytest.approx(s.path.length, abs=1e-12)


# reference traversal times (docs/controller.md, Reference values: zero-error minimum times; the closed loop
# from the path start is within a few dt of them)
@pytest.mark.parametrize("stem,t_star", [("bezier_spin", 104.080264), ("singular_pass", 15.268827),
                                         ("straight_crab", 40.0)])
def test_reference_traversal_times(stem, t_star):
    assert run(stem).traversal_time == pytest.approx(t_star, abs=0.05)


def test_straight_crab_drives_every_wheel_at_the_bound():
    r = run("straight_crab")
    speeds = r.wheel_columns("speed")[:-2]
    assert np.allclose(np.abs(speeds), 0.05, atol=1e-12)


def test_tangent_corner_time_by_hand():
    # 1 m at 0.05 m/s; wheels steer from 0 to tangential about Q (|angle| = atan2(0.1675, 0.3275)
    # off the body y axis, taken modulo pi with reversal) at 0.4 rad/s; a pi/2 spot turn at
    # 0.05 / |l| rad/s; the wheels steer back to 0; 0.8 m at 0.05 m/s.
    lx, ly = 0.3275, 0.1675
    steer = abs(math.remainder(math.atan2(lx, -ly), math.pi))
    steer_time = math.ceil(steer / 0.4 / 0.01 - 1e-9) * 0.01  # whole periods at the steering bound
    turn_time = (math.pi / 2) / (0.05 / math.hypot(lx, ly))
    expected = 1.0 / 0.05 + 2 * steer_time + turn_time + 0.8 / 0.05
    r = run("tangent_corner")
    assert r.traversal_time == pytest.approx(expected, abs=0.03)
    assert r.data[-1, 3] == pytest.approx(math.pi / 2, abs=1e-9)


def test_corner_stops_and_reorients_at_the_corner():
    r = run("corner")
    s, v = r.column("s"), r.column("v")
    stopped = (np.abs(s - 1.0) < 1e-9) & (v == 0.0)
    rows = np.flatnonzero(stopped)
    assert len(rows) > 100 and np.all(np.diff(rows) == 1)  # one stop, at s = 1 (the corner)
    # the robot stands at the corner [1, 0] while its wheels turn at the steering bound
    xy = r.data[rows, 1:3]
    assert np.abs(xy - xy[0]).max() < 1e-12 and np.hypot(*(xy[0] - [1.0, 0.0])) < 2e-3
    phi = r.wheel_columns("phi")
    turned = np.abs(phi[rows[-1] + 1] - phi[rows[0]]).max()
    assert turned > 1.0
    assert len(rows) * r.dt == pytest.approx(turned / 0.4, abs=r.dt + 1e-9)


def test_straight_spin_icr_passes_near_the_front_wheels():
    # at zero error the ICR is 1 / theta_d' = 1.2 / pi m from Q, 14 mm outside the front axes
    r = run("straight_spin")
    assert 1.2 / math.pi - math.hypot(0.3275, 0.1675) == pytest.approx(0.0141, abs=5e-4)
    # the speed drops where the ICR is close to a wheel (steering-rate bound) and is
    # highest in between: a clear dip
    v = r.column("v")[:-1]
    assert v.min() < 0.5 * v.max()


def test_demo_matches_the_example_file():
    demo = imoro_demo()
    assert demo.spec == load_scenario(FilePath(EXAMPLES[0]).with_name("imoro_demo.toml")).spec


def test_demo_reaches_the_end_accurately():
    demo = imoro_demo()
    assert demo.robot.wheels == ((0.3275, 0.1675), (-0.3275, 0.1675), (-0.3275, -0.1675), (0.3275, -0.1675))
    assert 3.8 < demo.path.length < 4.0
    assert tuple(demo.start) == (-0.10, -0.15, 0.2)
    r = run("imoro_demo")
    assert r.reached_end
    x, y, theta = r.data[-1, 1:4]
    assert math.hypot(x - 3.0, y - 2.0) < 0.5e-3  # the Bezier's last control point
    assert abs(math.remainder(theta - 2 * math.pi, 2 * math.pi)) < 2e-3
    # the start error is corrected within the first metre of path
    s, ye = r.column("s"), r.column("ye")
    assert abs(ye[0]) > 0.1 and np.abs(ye[s > 1.0]).max() < 5e-3
