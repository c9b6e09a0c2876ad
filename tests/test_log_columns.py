"""log.csv's trailing columns (mode, x_d, y_d, theta_d) against the path's closed form, and
summary.json's limits."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from steerpath.cli import main

R, ANGLE, CORNER_TO = 1.2, 1.0, (2.5, 2.0)

SCENARIO = f"""
name = "arc-corner"
[robot]
wheels = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]
wheel_radius = 0.1
max_drive_speed = 0.5
max_steer_rate = 2.0
[[path]]
type = "arc"
radius = {R}
angle = {ANGLE}
[[path]]
type = "line"
to = [{CORNER_TO[0]}, {CORNER_TO[1]}]
[heading]
type = "linear"
from = 0.3
to = 1.1
[start]
pose = [0.02, -0.03, 0.25]
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("cols")
    (d / "s.toml").write_text(SCENARIO)
    assert main(["run", str(d / "s.toml"), "--out", str(d / "o"), "--no-figures"]) == 0
    with open(d / "o" / "log.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    col = {name: k for k, name in enumerate(header)}
    num = np.array([[float(v) for k, v in enumerate(r) if k != col["mode"]] for r in body])
    names = [h for h in header if h != "mode"]
    return {n: num[:, k] for k, n in enumerate(names)}, [r[col["mode"]] for r in body], \
        json.loads((d / "o" / "summary.json").read_text())


def closed_form(s):
    """P(s), psi_t(s) and theta_d(s) of SCENARIO written out by hand."""
    l1 = R * ANGLE
    end = np.array([R * math.sin(ANGLE), R - R * math.cos(ANGLE)])
    d = np.array(CORNER_TO) - end
    l2 = float(np.hypot(*d))
    on_arc = s < l1
    u = np.clip(s - l1, 0.0, None)
    x = np.where(on_arc, R * np.sin(s / R), end[0] + u * d[0] / l2)
    y = np.where(on_arc, R - R * np.cos(s / R), end[1] + u * d[1] / l2)
    psi = np.where(on_arc, s / R, math.atan2(d[1], d[0]))
    theta = 0.3 + 0.8 * s / (l1 + l2)
    return x, y, psi, theta


def test_desired_pose_is_the_path_at_s(run):
    c, _, _ = run
    x, y, psi, theta = closed_form(c["s"])
    assert np.max(np.abs(c["x_d"] - x)) < 1e-9 and np.max(np.abs(c["y_d"] - y)) < 1e-9
    assert np.max(np.abs(c["theta_d"] - theta)) < 1e-12


def test_desired_pose_agrees_with_the_logged_errors(run):
    """The errors are the robot's pose in the target's Serret-Frenet frame: rotating
    (x - x_d, y - y_d) by -psi_t gives (xe, ye); theta_e = theta_d - theta, wrapped."""
    c, modes, _ = run
    _, _, psi, _ = closed_form(c["s"])
    dx, dy = c["x"] - c["x_d"], c["y"] - c["y_d"]
    track = np.array([m == "track" for m in modes])
    xe = np.cos(psi) * dx + np.sin(psi) * dy
    ye = -np.sin(psi) * dx + np.cos(psi) * dy
    assert track.sum() > 100
    assert np.max(np.abs(xe - c["xe"])[track]) < 1e-9 and np.max(np.abs(ye - c["ye"])[track]) < 1e-9
    th_e = np.remainder(c["theta_d"] - c["theta"] + math.pi, 2 * math.pi) - math.pi
    assert np.max(np.abs(th_e - c["theta_e"])[track]) < 1e-9


def test_modes_mark_the_corner_stop(run):
    c, modes, summary = run
    assert set(modes) <= {"track", "reorient", "spot_turn", "done", "stopped", "fault"}
    assert modes[-1] == "done" and "reorient" in modes
    re = np.array([m == "reorient" for m in modes])
    assert np.all(c["v"][re] == 0.0)  # stopped while the wheels re-orient
    # the reorientation time of the summary is the rows in that mode times their periods
    t = c["t"]
    spent = float(np.sum(np.diff(t)[re[:-1]]))
    assert spent == pytest.approx(summary["reorientation_time"], abs=1e-9)
    # and they sit at the corner: s there is the arc's length
    assert np.allclose(c["s"][re], R * ANGLE, atol=1e-9)


def test_summary_records_the_limits(run):
    _, _, summary = run
    assert summary["limits"] == {"max_drive_speed": 0.5, "max_steer_rate": 2.0}
    assert summary["max_drive_ratio"] <= 1.0 + 1e-9


def test_limits_name_every_bound_given():
    from steerpath import Robot
    from steerpath.sim import robot_limits

    robot = Robot([(0.3, 0.2), (-0.3, -0.2)], 0.1, 1.0, 3.0, max_drive_accel=2.0, max_steer_accel=9.0)
    assert robot_limits(robot) == {"max_drive_speed": 1.0, "max_steer_rate": 3.0, "max_drive_accel": 2.0,
                                   "max_steer_accel": 9.0}
    limited = Robot([(0.3, 0.2), (-0.3, -0.2)], 0.1, 1.0, 3.0, steer_angle_limits=[-2.0, 2.0])
    assert robot_limits(limited)["steer_angle_limits"] == [[-2.0, 2.0], [-2.0, 2.0]]
