"""steerpath compare: every method on the user's scenario, with the ratios that matter."""

from __future__ import annotations

import json

import numpy as np
import pytest

from steerpath.analysis import setpoint_steer_rates
from steerpath.baselines import DesaturateFollower
from steerpath.cli import main
from steerpath.compare import METHODS, compare, methods_for
from steerpath.scenario import parse_scenario
from steerpath.sim import simulate

CORNER = """
name = "square-corner"
[robot]
wheels = [[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]]
wheel_radius = 0.05
max_drive_speed = 1.0
max_steer_rate = 4.0
[[path]]
type = "line"
to = [1.0, 0.0]
[[path]]
type = "line"
to = [1.0, 0.8]
[heading]
type = "linear"
from = 0.0
to = 1.5
"""


@pytest.fixture(scope="module")
def corner():
    sc = parse_scenario(CORNER, "corner.toml")
    return sc, compare(sc)


def test_a_baseline_that_breaks_the_steering_bound_shows_it(corner):
    """At the corner the desaturation baseline sets the wheels' new angles in one period:
    its commanded steering ratio is far above 1 (it was reported as 0 before), and so is the
    one measured from the poses; steerpath keeps both at or below 1."""
    _, cmp = corner
    rows = {r.name: r.row for r in cmp.runs}
    assert [r.name for r in cmp.runs] == methods_for(cmp.scenario.robot) == ["steerpath", "constant_speed",
                                                                             "desaturate", "slew_limit"]
    assert rows["desaturate"]["max_steer_ratio"] > 5.0
    assert rows["desaturate"]["measured_max_steer_ratio"] > 1.5
    assert rows["slew_limit"]["max_steer_ratio"] <= 1.0 + 1e-9  # it slews its set-points...
    assert rows["slew_limit"]["measured_max_steer_ratio"] > 1.5  # ...but drives on: the body skids
    for name in ("steerpath", "constant_speed"):
        assert rows[name]["max_steer_ratio"] <= 1.0 + 1e-9 and rows[name]["max_drive_ratio"] <= 1.0 + 1e-9
        assert rows[name]["measured_max_steer_ratio"] <= 1.01 and rows[name]["reached_end"]
    # the baseline "beats" the minimum time only by breaking the bound
    assert rows["desaturate"]["time_ratio"] < 1.0 <= rows["steerpath"]["time_ratio"]


def test_rows_are_the_methods_own_runs(corner):
    """A row is the summary of the same method run on its own (simulate with the baseline)."""
    sc, cmp = corner
    alone = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max,
                     controller=DesaturateFollower(sc.robot, sc.path, sc.heading, sc.gains))
    row = next(r.row for r in cmp.runs if r.name == "desaturate")
    s = alone.summary()
    for key in ("traversal_time", "max_drive_ratio", "max_steer_ratio", "measured_max_steer_ratio"):
        assert row[key] == s[key]
    assert row["time_ratio"] == pytest.approx(s["traversal_time"] / s["lower_bound_time"], rel=1e-12)
    assert row["max_cross_track_error"] == pytest.approx(float(np.nanmax(np.abs(alone.column("ye")))), rel=1e-12)
    own = sc.run().summary()
    assert cmp.lower_bound_time == own["lower_bound_time"]


def test_setpoint_demand_by_brute_force():
    """setpoint_steer_rates against a loop over the periods: the end-of-period set-point's
    wrapped change over the period; a run of angles continued by their rates gives |rate|."""
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.005, 0.02, 40))
    angles = rng.uniform(-7.0, 7.0, (40, 3))
    rates = rng.normal(0.0, 2.0, (40, 3))
    got = setpoint_steer_rates(t, angles, rates)
    e_prev = angles[0].copy()
    for k in range(39):
        h = t[k + 1] - t[k]
        e = angles[k] + rates[k] * h
        d = np.array([np.angle(np.exp(1j * (a - b))) for a, b in zip(e, e_prev)])
        np.testing.assert_allclose(got[k], np.maximum(np.abs(d) / h, 0.0), rtol=1e-9, atol=1e-9)
        e_prev = e
    # continuous set-points: the demand is the rate itself
    cont = np.vstack([angles[:1], angles[:1] + np.cumsum(rates[:-1] * np.diff(t)[:, None], axis=0)])
    np.testing.assert_allclose(setpoint_steer_rates(t, cont, rates), np.abs(rates[:-1]), rtol=0, atol=0)
    # not first: row 0 is context, so the periods from 1 on
    np.testing.assert_allclose(setpoint_steer_rates(t, angles, rates, first=False), got[1:], rtol=1e-12)


def test_cli_compare_writes_the_table_json_and_figure(tmp_path, capsys):
    f = tmp_path / "corner.toml"
    f.write_text(CORNER)
    assert main(["compare", str(f), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("square-corner: T* = ")
    for name in ("steerpath", "constant_speed", "desaturate", "slew_limit"):
        assert any(line.startswith(name + " ") for line in out)
    data = json.loads((tmp_path / "o" / "compare.json").read_text())
    assert [m["method"] for m in data["methods"]] == ["steerpath", "constant_speed", "desaturate", "slew_limit"]
    assert data["limits"] == {"max_drive_speed": 1.0, "max_steer_rate": 4.0}
    assert data["methods"][0]["reached_end"] is True and data["methods"][2]["reached_end"] is False
    assert all(m["description"] == METHODS[m["method"]][1] for m in data["methods"])
    assert (tmp_path / "o" / "compare.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "o" / "scenario.toml").exists()


def test_compare_with_acceleration_bounds_adds_the_trapezoid_and_the_accel_ratios(tmp_path, capsys):
    f = tmp_path / "a.toml"
    f.write_text(CORNER.replace("max_steer_rate = 4.0", "max_steer_rate = 4.0\nmax_drive_accel = 2.0"))
    assert main(["compare", str(f), "--out", str(tmp_path / "o"), "--no-figures"]) == 0
    data = json.loads((tmp_path / "o" / "compare.json").read_text())
    rows = {m["method"]: m for m in data["methods"]}
    assert "trapezoid" in rows and "lower_bound_time_accel" in data
    assert rows["desaturate"]["max_drive_accel_ratio"] > 2.0  # starts at top speed in one period
    assert rows["steerpath"]["max_drive_accel_ratio"] <= 1.0 + 1e-9
    assert not (tmp_path / "o" / "compare.png").exists()
    assert "drive acc cmd" in capsys.readouterr().out


def test_compare_refuses_an_unknown_method(corner):
    with pytest.raises(ValueError, match="methods: expected some of"):
        compare(corner[0], methods=["steerpath", "magic"])


def test_compare_reports_the_chassis_limits_it_has(tmp_path, capsys):
    """A robot with base and yaw limits (speed and acceleration): every method's row carries
    the four chassis ratios of its own run's summary, and the table their columns (a baseline
    breaking the base-acceleration bound showed it nowhere)."""
    f = tmp_path / "c.toml"
    f.write_text(CORNER.replace("max_steer_rate = 4.0", "max_steer_rate = 4.0\nmax_drive_accel = 2.0\n"
                                "max_base_speed = 0.8\nmax_yaw_rate = 1.0\nmax_base_accel = 1.0\nmax_yaw_accel = 2.0"))
    assert main(["compare", str(f), "--out", str(tmp_path / "o"), "--no-figures"]) == 0
    data = json.loads((tmp_path / "o" / "compare.json").read_text())
    rows = {m["method"]: m for m in data["methods"]}
    keys = ("max_base_speed_ratio", "max_yaw_rate_ratio", "max_base_accel_ratio", "max_yaw_accel_ratio")
    sc = parse_scenario(f.read_text(), str(f))
    alone = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max,
                     controller=DesaturateFollower(sc.robot, sc.path, sc.heading, sc.gains)).summary()
    for key in keys:
        assert rows["desaturate"][key] == alone[key]
        assert rows["steerpath"][key] <= 1.0 + 1e-9
    assert rows["desaturate"]["max_base_accel_ratio"] > 1.5
    out = capsys.readouterr().out
    assert all(label in out for label in ("base cmd", "yaw cmd", "base acc cmd", "yaw acc cmd"))
