"""steerpath.filters.PoseFilter: its error against the alpha filter's closed form, exact
where the prediction is, and what it does to the steering under pose noise."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from steerpath import Faults, InvalidParameter, Pose2d, PoseFilter, simulate
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("gain", [0.5, 0.1, 0.02])
def test_a_still_robots_estimate_has_the_alpha_filters_error(gain):
    """White noise sigma on a robot at rest (no command): the estimate's error has standard
    deviation sigma sqrt(g / (2 - g)) (the stationary variance of e_k = (1 - g) e_k-1 + g n_k)."""
    rng = np.random.default_rng(3)
    f, sigma, errors = PoseFilter(gain, gain), 0.002, []
    for k in range(60000):
        est = f.update(Pose2d(*rng.normal(0.0, sigma, 3)), None, 0.01)
        if k > 2000:
            errors.append(est)
    e = np.array(errors)
    expected = sigma * math.sqrt(gain / (2.0 - gain))
    assert np.std(e, axis=0) == pytest.approx([expected] * 3, rel=0.08)


def test_without_noise_the_filtered_run_is_the_run():
    """The kinematic plant moves nearly by the commanded twist (its wheels also steer within
    the period), so the prediction is close and a filtered run without noise follows the
    poses of the plain run within 0.1 mm (25 um measured), with the same steps."""
    sc = load_scenario(ROOT / "examples" / "bezier_spin.toml")
    plain = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    filtered = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, pose_filter=PoseFilter(0.02, 0.02))
    assert filtered.rows == plain.rows
    assert np.max(np.abs(filtered.data[:, 1:4] - plain.data[:, 1:4])) < 1e-4
    assert filtered.reached_end


def test_under_pose_noise_the_filter_calms_the_steering():
    """The iMoro demo with 2 mm / 2 mrad of pose noise: unfiltered, most tracking periods
    steer at >= 90 % of the bound (the wheels chase the noise); with PoseFilter(0.005) the
    share is that of the clean run (3 %), the end is reached and T is within 1 % of it."""
    sc = load_scenario(ROOT / "examples" / "imoro_demo.toml")

    def share(res):
        rates = np.abs(res.wheel_columns("steer_rate")).max(axis=1) / sc.robot.max_steer_rate
        track = np.array([m == "track" for m in res.modes])
        return np.mean(rates[track] >= 0.9)

    noise = Faults(position_noise=0.002, heading_noise=0.002, seed=1)
    clean = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max)
    raw = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, faults=noise)
    calm = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, faults=noise,
                    pose_filter=PoseFilter(0.005, 0.005))
    assert share(raw) > 0.5
    assert share(calm) <= share(clean) + 0.005
    assert calm.reached_end and calm.traversal_time <= 1.01 * clean.traversal_time


@pytest.mark.parametrize("gains", [(0.0, 0.1), (0.1, 1.5), (math.nan, 0.1), ("a", 0.1)])
def test_gains_outside_zero_one_are_refused(gains):
    with pytest.raises(InvalidParameter):
        PoseFilter(*gains)


def test_a_dropout_passes_through_and_the_estimate_is_kept():
    f = PoseFilter(0.5, 0.5)
    f.update(Pose2d(1.0, 2.0, 0.3), None, 0.01)
    assert math.isnan(f.update(Pose2d(math.nan, 0.0, 0.0), None, 0.01).x)
    assert f.update(Pose2d(1.0, 2.0, 0.3), None, 0.01) == Pose2d(1.0, 2.0, 0.3)
