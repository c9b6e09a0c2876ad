"""Plausibility warnings: each unit slip is named on stderr (exit status unchanged,
silenced by --no-unit-checks), and no example triggers any."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from steerpath import plausibility
from steerpath.cli import main
from steerpath.scenario import parse_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "examples").glob("*.toml")) + sorted((ROOT / "benchmarks" / "scenarios").glob("*.toml"))

BASE = """
name = "slip"
[robot]
wheels = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]
wheel_radius = 0.1
max_drive_speed = 0.5
max_steer_rate = 2.0
[[path]]
type = "arc"
radius = 1.0
angle = 1.2
[heading]
type = "linear"
from = 0.0
to = 0.5
"""

#: (what to replace, by what, the key the warning must name, a word it must hold)
SLIPS = [
    ("angle = 1.2", "angle = 90", "path[0].angle = 90 rad", "degrees"),
    ("[[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]", "[[300, 200], [-300, 200], [-300, -200], [300, -200]]",
     "robot.wheels", "millimetres"),
    ("wheel_radius = 0.1", "wheel_radius = 100", "robot.wheel_radius", "millimetres"),
    ("max_drive_speed = 0.5", "max_drive_speed = 500", "robot.max_drive_speed", "mm/s"),
    ("max_steer_rate = 2.0", "max_steer_rate = 400", "robot.max_steer_rate", "degrees per second"),
    ("max_steer_rate = 2.0", "max_steer_rate = 2.0\nmax_drive_accel = 3000", "robot.max_drive_accel", "mm/s^2"),
    ("to = 0.5", "to = 360", "heading.to = 360 rad", "degrees"),
    ("from = 0.0\nto = 0.5", "from = -12.0\nto = 12.0", "heading: the desired heading turns 3.8 times", "turns"),
    ("to = 0.5", "to = 0.5\n[sim]\ndt = 10", "sim.dt = 10 s", "milliseconds"),
    ("max_drive_speed = 0.5", "max_drive_speed = 4.5", "sim.dt = 0.05 s: at max_drive_speed", "period",
     "[sim]\ndt = 0.05\n"),
    ("to = 0.5", "to = 0.5\n[start]\npose = [0.0, 0.0, 45.0]", "start.pose[2] = 45 rad", "degrees"),
    ("to = 0.5", "to = 0.5\n[controller]\nlatency = 0.8", "controller.latency = 0.8 s", "milliseconds"),
    ("to = 0.5", "to = 0.5\n[controller]\nsteering_delay = 0.5", "controller.steering_delay = 0.5 s", "milliseconds"),
    ('type = "arc"\nradius = 1.0\nangle = 1.2', 'type = "spline"\npoints = [[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]]\n'
     'start_direction = 45', "path[0].start_direction = 45 rad", "degrees"),
    ('type = "arc"\nradius = 1.0\nangle = 1.2', 'type = "spline"\npoints = [[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]]\n'
     'end_direction = -30', "path[0].end_direction = -30 rad", "degrees"),
]


def test_a_sane_scenario_has_no_finding():
    assert plausibility.check(parse_scenario(BASE, "s.toml")) == []


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_no_example_triggers_a_warning(path):
    from steerpath.scenario import load_scenario

    assert plausibility.check(load_scenario(path)) == []


@pytest.mark.parametrize("slip", SLIPS, ids=[s[2].split(":")[0].split(" =")[0] + str(k) for k, s in enumerate(SLIPS)])
def test_each_slip_is_named(slip, tmp_path, capsys):
    old, new, key, word, *extra = slip
    text = BASE.replace(old, new, 1) + "".join(extra)
    assert text != BASE
    found = [f for f in plausibility.check(parse_scenario(text, "s.toml")) if f.startswith(key)]
    assert len(found) == 1 and word in found[0], plausibility.check(parse_scenario(text, "s.toml"))
    f = tmp_path / "s.toml"
    f.write_text(text)
    assert main(["bound", str(f), "--ds", "0.01"]) == 0  # the exit status is unchanged
    err = capsys.readouterr().err.splitlines()
    assert [line for line in err if key in line] == [f"steerpath: warning: slip: {found[0]}"]
    assert main(["bound", str(f), "--ds", "0.01", "--no-unit-checks"]) == 0
    assert capsys.readouterr().err == ""


def test_a_run_with_a_slip_keeps_its_exit_status(tmp_path, capsys):
    """The wheels in millimetres run (the robot is then a giant); the warning changes nothing
    else: the same exit status and the same log as with --no-unit-checks."""
    f = tmp_path / "s.toml"
    f.write_text(BASE.replace("[[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]",
                              "[[300, 200], [-300, 200], [-300, -200], [300, -200]]").replace("angle = 1.2", "angle = 0.3"))
    a = main(["run", str(f), "--out", str(tmp_path / "a"), "--no-figures"])
    err = capsys.readouterr().err
    b = main(["run", str(f), "--out", str(tmp_path / "b"), "--no-figures", "--no-unit-checks"])
    assert a == b and "millimetres" in err and "millimetres" not in capsys.readouterr().err
    assert (tmp_path / "a" / "log.csv").read_text() == (tmp_path / "b" / "log.csv").read_text()


def test_physics_without_acceleration_bounds_warns_of_wheelspin():
    """On the MuJoCo plant an FRC robot (4.5 m/s: friction needs 0.46 s, 46 periods, to get
    there) without a drive-acceleration bound gets the traction warning; with one, or at
    0.5 m/s (5 periods), or on the kinematic plant, none."""
    fast = BASE.replace("max_drive_speed = 0.5", "max_drive_speed = 4.5") + '[plant]\ntype = "mujoco"\n'
    found = plausibility.check(parse_scenario(fast, "s.toml"))
    assert len(found) == 1 and found[0].startswith("plant: without robot.max_drive_accel") and "46 periods" in found[0]
    bounded = fast.replace("max_steer_rate = 2.0", "max_steer_rate = 2.0\nmax_drive_accel = 8.0")
    assert plausibility.check(parse_scenario(bounded, "s.toml")) == []
    assert plausibility.check(parse_scenario(BASE + '[plant]\ntype = "mujoco"\n', "s.toml")) == []
    assert plausibility.check(parse_scenario(fast.replace('[plant]\ntype = "mujoco"\n', ""), "s.toml")) == []


def test_thresholds_are_outside_the_examples():
    """The constants leave room: a one-turn heading profile (the demo's 2 pi) passes."""
    text = BASE.replace("to = 0.5", f"to = {2 * math.pi!r}")
    assert plausibility.check(parse_scenario(text, "s.toml")) == []
