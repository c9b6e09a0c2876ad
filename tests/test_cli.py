"""The command line as docs/cli.md describes it: outputs, exit statuses, error messages."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from steerpath.cli import main
from steerpath.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
FIGURES = ["footprint.png", "steer_rates.png", "drive_speeds.png", "speed.png", "errors.png"]
SUMMARY_KEYS = ["reached_end", "traversal_time", "steps", "max_drive_ratio", "max_steer_ratio",
                "final_position_error", "final_heading_error", "lower_bound_time"]


@pytest.fixture(scope="module")
def demo_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    assert main(["demo", "--out", str(out)]) == 0
    return out


def test_demo_writes_every_output(demo_out):
    names = {p.name for p in demo_out.iterdir()}
    assert names == {"log.csv", "summary.json", "scenario.toml", *FIGURES}
    for fig in FIGURES:
        assert (demo_out / fig).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demo_summary(demo_out):
    s = json.loads((demo_out / "summary.json").read_text())
    for key in SUMMARY_KEYS:
        assert key in s
    assert s["reached_end"] is True
    assert s["max_drive_ratio"] <= 1.01 and s["max_steer_ratio"] <= 1.01
    assert s["measured_max_drive_ratio"] <= 1.01 and s["measured_max_steer_ratio"] <= 1.01
    assert s["final_position_error"] < 2e-3
    assert s["lower_bound_time"] <= s["traversal_time"] * 1.05


def test_log_columns_and_precision(demo_out):
    with open(demo_out / "log.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    n = 4
    header = ["t", "x", "y", "theta", "s", "v", "omega", "xe", "ye", "theta_e", "psi_e"]
    header += [f"phi_{i}" for i in range(1, n + 1)] + [f"speed_{i}" for i in range(1, n + 1)]
    header += [f"steer_rate_{i}" for i in range(1, n + 1)]
    assert rows[0] == header + ["mode", "x_d", "y_d", "theta_d"]  # the old columns first, unchanged
    summary = json.loads((demo_out / "summary.json").read_text())
    assert len(rows) - 1 == summary["steps"] + 1  # one row per period, plus the final pose
    mode = len(header)
    assert {r[mode] for r in rows[1:]} <= {"track", "reorient", "spot_turn", "done", "stopped", "fault"}
    assert rows[-1][mode] == "done" and rows[1][mode] == "track"
    values = [[float(v) for k, v in enumerate(r) if k != mode] for r in rows[1:]]
    assert all(math.isfinite(v) for r in values for v in r)
    # full precision: the times are exact multiples of dt as floats (repr round-trips)
    assert values[-1][0] == pytest.approx(summary["traversal_time"], abs=0)
    assert any(len(c) >= 15 for c in rows[len(rows) // 2][1:4])


def test_scenario_as_run_repeats_the_run(demo_out, tmp_path):
    again = tmp_path / "again"
    assert main(["run", str(demo_out / "scenario.toml"), "--out", str(again)]) == 0
    assert (again / "log.csv").read_text() == (demo_out / "log.csv").read_text()


def test_t_max_exit_status_3(tmp_path):
    text = (EXAMPLES / "bezier_spin.toml").read_text() + "\n[sim]\nt_max = 2.0\n"
    f = tmp_path / "short.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out)]) == 3
    s = json.loads((out / "summary.json").read_text())
    assert s["reached_end"] is False and s["traversal_time"] == pytest.approx(2.0)
    assert (out / "log.csv").exists() and (out / "speed.png").exists()


def test_stopped_off_the_end_is_said_so(tmp_path, capsys):
    """A latency larger than the robot's lag (the kinematic plant has none) makes the
    controller finish short of the end: exit status 3, and the line says where the run
    ended, not t_max."""
    f = tmp_path / "late.toml"
    f.write_text(SHORT_LINE + "[controller]\nlatency = 0.2\n")
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--no-figures"]) == 3
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["reached_end"] is False and s["final_position_error"] > 0.01 and s["traversal_time"] < 10.0
    assert "stopped outside the end tolerances after" in capsys.readouterr().out


SHORT_LINE = """
name = "short-line"
[robot]
wheels = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]
wheel_radius = 0.1
max_drive_speed = 0.2
max_steer_rate = 2.0
[[path]]
type = "line"
to = [0.5, 0.0]
[heading]
type = "constant"
value = 0.0
"""


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "steerpath.cli", *args], capture_output=True,
                          text=True, cwd=cwd)


@pytest.mark.parametrize("body, key", [
    ("max_steer_rat = 0.4", "robot.max_steer_rat"),
    ("max_steer_rate = -0.4", "robot.max_steer_rate"),
    ("max_steer_rate = \"fast\"", "robot.max_steer_rate"),
])
def test_invalid_scenario_exit_2_one_line_no_outputs(tmp_path, body, key):
    text = (EXAMPLES / "bezier_spin.toml").read_text().replace("max_steer_rate = 0.4", body)
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out"
    proc = _cli("run", str(f), "--out", str(out))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert "bad.toml" in lines[0] and key in lines[0]
    assert not out.exists()


def test_toml_syntax_error_names_the_line(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("name = 'x'\n[robot\n")
    proc = _cli("run", str(f), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2 and "line 2" in proc.stderr and "broken.toml" in proc.stderr


def test_usage_errors_exit_2(tmp_path):
    assert _cli("run").returncode == 2
    assert _cli("fly", "--out", "x").returncode == 2
    proc = _cli("run", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2 and "missing.toml" in proc.stderr and not (tmp_path / "o").exists()


def test_bound_command(tmp_path):
    proc = _cli("bound", str(EXAMPLES / "singular_pass.toml"), "--json")
    assert proc.returncode == 0
    data = json.loads(proc.stdout)
    sc = load_scenario(EXAMPLES / "singular_pass.toml")
    expected = 15.268827 if sc.robot.wheel_reversal else 21.549813  # docs/controller.md, Reference values
    assert data["lower_bound_time"] == pytest.approx(expected, rel=1e-6)
    assert data["length"] == pytest.approx(math.pi / 2)
    assert data["min_speed"] > 0
    text = _cli("bound", str(EXAMPLES / "singular_pass.toml")).stdout
    assert "T* =" in text and len(text.strip().splitlines()) == 1


def test_progress_line_only_after_a_second():
    import io

    from steerpath.cli import _Progress

    quiet = _Progress(io.StringIO())
    quiet(1.0, 2.0)
    quiet.close()
    assert quiet.stream.getvalue() == ""
    slow = _Progress(io.StringIO())
    slow.start -= 2.0  # as if the run had started two seconds ago
    slow(1.0, 2.0)
    slow.close()
    text = slow.stream.getvalue()
    assert "1.000 / 2.000 m" in text and "50.0 %" in text and text.endswith("\n")
