"""Nothing lost: a one-hour run streams its log with flat memory and no drift, and an
interrupted run keeps every step it completed, marked incomplete."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

HOUR_RUN = textwrap.dedent("""
    import json, math, os, sys
    from steerpath import Arc, Line, Path, Robot, SmoothstepHeading, simulate
    from steerpath.record import StreamingLog
    from steerpath.sim import Recorder, log_columns

    robot = Robot([[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]],
                  0.105, 0.05, 0.4)
    oval = [Line((0, 0), (35, 0)), Arc((35, 0), 0, 5, math.pi), Line((35, 10), (0, 10)),
            Arc((0, 10), math.pi, 5, math.pi)]
    oval.append(Line((0, 0), (150 - Path(oval).length, 0)))
    path = Path(oval)                                     # 150 m: two laps' worth of straights
    heading = SmoothstepHeading(0.0, 4 * math.pi, path.length)
    keep = None if sys.argv[2] == "all" else 5000
    log = StreamingLog(sys.argv[1], log_columns(4))
    rec = Recorder(robot, sink=log.write, max_rows=keep)
    peaks = []
    page_kib = os.sysconf("SC_PAGE_SIZE") / 1024
    def progress(s, length):  # resident memory now [KiB] (the peak, ru_maxrss, is inherited from the parent)
        with open("/proc/self/statm") as fh:
            peaks.append((s / length, int(fh.read().split()[1]) * page_kib))
    res = simulate(robot, path, heading, t_max=float(sys.argv[3]), recorder=rec, progress=progress)
    log.finish()
    s = res.summary()
    s["peaks"] = peaks
    s["kept_rows"] = len(res.data)
    s["final_s_error"] = path.length - s["final_s"]
    print(json.dumps(s))
""")


def _hour(tmp_path, keep: str, t_max: float) -> dict:
    script = tmp_path / "hour.py"
    script.write_text(HOUR_RUN)
    proc = subprocess.run([sys.executable, str(script), str(tmp_path / "log.csv"), keep, str(t_max)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def _peak_growth(summary: dict, a: float) -> float:
    """Growth [MB] of the largest resident memory seen from the fraction ``a`` of the run's
    progress reports on, over the resident memory at that point."""
    rss = [m for _, m in summary["peaks"]]
    start = int(a * len(rss))
    return (max(rss[start:]) - rss[start]) / 1024.0


def test_one_hour_run_no_drift_flat_memory(tmp_path):
    """150 m at 50 mm/s (about 3,080 s, 308,000 periods): final errors < 1 mm and < 1e-3
    rad, the whole log on disk, and the memory flat from 10 % of the run to its end."""
    s = _hour(tmp_path, "5000", 4000.0)
    assert s["reached_end"] and s["complete"]
    assert s["traversal_time"] > 3000.0
    assert s["final_position_error"] < 1e-3 and s["final_heading_error"] < 1e-3
    assert s["final_s_error"] == 0.0
    assert s["max_drive_ratio"] <= 1 + 1e-9 and s["measured_max_drive_ratio"] <= 1.001
    assert s["kept_rows"] <= 5001
    with open(tmp_path / "log.csv", newline="") as fh:
        rows = sum(1 for _ in fh) - 1
    assert rows == s["steps"] + 1
    assert _peak_growth(s, 0.1) < 10.0


def test_memory_check_sees_an_unbounded_store(tmp_path):
    """Test of the test: keeping every row in memory makes the peak grow, over a run a
    quarter as long."""
    s = _hour(tmp_path, "all", 800.0)
    assert _peak_growth(s, 0.1) > 10.0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_keeps_the_steps_done(tmp_path, sig):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "steerpath.cli", "run",
                             str(ROOT / "benchmarks" / "scenarios" / "long_path.toml"), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not list(out.glob(".log.csv.*.tmp")) and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1.5)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["reached_end"] is False
    with open(out / "log.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert len(rows) - 1 == summary["steps"] + 1 > 100
    assert all(len(r) == len(rows[0]) for r in rows)  # no truncated row
    assert float(rows[-1][0]) == pytest.approx(summary["traversal_time"])
    assert not list(out.glob(".*.tmp"))
