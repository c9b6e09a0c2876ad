"""Steering-angle limits (issue 10, item 7, without acceleration bounds): every commanded
steering angle, at the start and at the end of each period, stays inside [min, max]; the
wheels unwind (stop and steer the other way round) where they must; every other bound
holds, and the end is reached."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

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
    with pytest.raises(InvalidParameter, match="acceleration"):
        Robot(wheels, 0.05, 1.0, 5.0, max_drive_accel=1.0, steer_angle_limits=(-3.2, 3.2))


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
