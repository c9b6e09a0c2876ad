"""An end hook (the tangent turning by more than 30 degrees in the last 5 cm): found by the
tangent's turn (against an arc's closed form), and reported after a run with how far the
robot was off it, and whether it followed it (within the position tolerance)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from steerpath import Arc, Bezier, ConstantHeading, Faults, Gains, Line, Path, Pose2d, Robot, simulate
from steerpath.paths import HOOK_LENGTH, end_turn

ROBOT = Robot([[0.2, 0.2], [-0.2, 0.2], [-0.2, -0.2], [0.2, -0.2]], 0.05, 1.0, 10.0)
HOOK = Bezier([[0, 0], [0.3, 0], [0.42, 0.0], [0.4, 0.01]])  # the last control point behind the end


def test_end_turn_of_an_arc_is_length_over_radius():
    arc = Arc((0.0, 0.0), 0.3, 0.04, 2.0)  # 8 cm long: the last 5 cm turn by 0.05 / 0.04 rad
    turn = end_turn(arc)
    assert turn.turn == pytest.approx(HOOK_LENGTH / 0.04, rel=1e-12) and turn.hook
    assert turn.peak_curvature == pytest.approx(1 / 0.04) and turn.length == pytest.approx(HOOK_LENGTH)
    assert end_turn(arc, at_end=False).turn == pytest.approx(HOOK_LENGTH / 0.04, rel=1e-12)
    assert not end_turn(Arc((0.0, 0.0), 0.3, 1.0, 2.0)).hook  # 0.05 rad
    assert end_turn(HOOK).hook and not end_turn(HOOK, at_end=False).hook


def test_a_hook_is_reported_followed_or_not():
    path = Path([Line((-0.5, 0.0), (0.0, 0.0)), HOOK])
    clean = simulate(ROBOT, path, ConstantHeading(0.0), Gains(), Pose2d(-0.5, 0.0, 0.0), 0.01, 30)
    hook = clean.summary()["end_hook"]
    assert hook["followed"] and hook["max_cross_track_error"] < 1e-3
    assert hook["turn"] == pytest.approx(end_turn(HOOK).turn)
    lagging = simulate(ROBOT, path, ConstantHeading(0.0), Gains(), Pose2d(-0.5, 0.0, 0.0), 0.01, 30,
                       faults=Faults(actuator_lag=0.05))
    hook = lagging.summary()["end_hook"]
    ye = lagging.column("ye")[lagging.column("s") >= path.length - HOOK_LENGTH]
    assert hook["max_cross_track_error"] == pytest.approx(max(abs(ye)))
    assert lagging.reached_end and not hook["followed"] and hook["max_cross_track_error"] > 0.01
    assert "end_hook" not in simulate(ROBOT, Path([Line((0, 0), (1, 0))]), ConstantHeading(0.0)).summary()


def test_the_command_line_warns_of_a_hook_not_followed(tmp_path):
    text = (f"[robot]\nwheels = {[list(w) for w in ROBOT.wheels]}\nwheel_radius = 0.05\nmax_drive_speed = 1.0\n"
            "max_steer_rate = 10.0\n[[path]]\ntype = \"line\"\nfrom = [-0.5, 0.0]\nto = [0.0, 0.0]\n"
            f"[[path]]\ntype = \"bezier\"\npoints = {[list(p) for p in HOOK.points]}\n"
            "[heading]\ntype = \"constant\"\nvalue = 0.0\n[faults]\nactuator_lag = 0.05\n")
    (tmp_path / "hook.toml").write_text(text)
    proc = subprocess.run([sys.executable, "-m", "steerpath.cli", "run", str(tmp_path / "hook.toml"), "--out",
                           str(tmp_path / "out"), "--no-figures"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "the robot did not follow the path's end hook: up to" in proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["end_hook"]["followed"] is False and math.isfinite(summary["end_hook"]["max_cross_track_error"])


def test_a_hook_over_two_segments_and_one_never_reached():
    """An arc of radius 3 cm then 1 cm of line: the last 5 cm turn by 0.04 / 0.03 rad, over
    both; a run that ends before the target gets onto it reports neither an error nor
    'not followed' (None, JSON null)."""
    from steerpath.paths import path_end_turn

    arc = Arc((1.0, 0.0), 0.0, 0.03, 1.5)
    e = arc.end
    path = Path([Line((0.0, 0.0), (1.0, 0.0)), arc, Line(e, (e[0] + 0.01 * math.cos(1.5), e[1] + 0.01 * math.sin(1.5)))])
    turn = path_end_turn(path)
    assert turn.turn == pytest.approx(0.04 / 0.03, rel=1e-12) and turn.length == pytest.approx(HOOK_LENGTH)
    short = simulate(ROBOT, path, ConstantHeading(0.0), Gains(), Pose2d(0.0, 0.0, 0.0), 0.01, 0.5)
    hook = short.summary()["end_hook"]
    assert hook["max_cross_track_error"] is None and hook["followed"] is None
    assert json.loads(json.dumps(short.summary(), allow_nan=False))["end_hook"]["followed"] is None
