"""Nothing lost: a one-hour run streams its log with flat memory and no drift, and an
interrupted run keeps every step it completed, marked incomplete."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from steerpath import Mode, Robot
from steerpath.analysis import peak_ratios
from steerpath.record import StreamingLog
from steerpath.sim import Recorder, log_columns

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


def _slow_long_path(tmp_path) -> Path:
    """long_path.toml at a fifth of the drive speed: ~520,000 periods, a run that is still
    going when the signal comes, however fast the loop."""
    text = (ROOT / "benchmarks" / "scenarios" / "long_path.toml").read_text()
    f = tmp_path / "slow.toml"
    f.write_text(text.replace("max_drive_speed = 0.05", "max_drive_speed = 0.01").replace("t_max = 3000.0", "t_max = 9000.0"))
    return f


@pytest.mark.parametrize("sig, group", [(signal.SIGINT, False), (signal.SIGTERM, False), (signal.SIGHUP, False),
                                        (signal.SIGINT, True)])
def test_interrupted_run_keeps_the_steps_done(tmp_path, sig, group):
    """A signal to the process, or Ctrl-C as a terminal sends it (to the whole process
    group): the steps done are written, marked incomplete."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "steerpath.cli", "run", str(_slow_long_path(tmp_path)),
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=group)
    deadline = time.time() + 60
    while not list(out.glob(".steerpath-run-*/.log.csv.*.tmp")) and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1.5)
    if group:
        os.killpg(proc.pid, sig)
    else:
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
    assert not list(out.glob(".*"))  # no temporary file, no staging folder
    assert {p.name for p in out.iterdir()} == {"log.csv", "summary.json", "scenario.toml", "footprint.png",
                                               "steer_rates.png", "drive_speeds.png", "speed.png", "errors.png"}


# ----------------------------------------------------------------- recorder and log

ROBOT = Robot([[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]], 0.105, 0.05, 0.4)


def _rows(n: int, seed: int = 3) -> tuple[np.ndarray, list[str]]:
    """n log rows of a robot driving a wiggly curve (4 wheels), with stop and spot-turn spans."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    data = rng.normal(0.0, 0.02, (n, len(log_columns(4))))
    data[:, 0] = t
    data[:, 1] = 0.04 * t + 0.01 * np.sin(t)
    data[:, 2] = 0.01 * np.cos(0.7 * t)
    data[:, 3] = 0.1 * np.sin(0.3 * t)
    modes = np.full(n, Mode.TRACK, dtype=object)
    modes[100:350] = Mode.REORIENT
    modes[900:905] = Mode.SPOT_TURN
    modes[-1] = Mode.DONE
    return data, list(modes)


@pytest.mark.parametrize("n, max_rows", [(5000, 700), (4097, None), (3, 2), (2048, 2048)])
def test_recorder_blocks_memory_and_statistics(n, max_rows):
    """Every row reaches both sinks once, in order; memory keeps every stride-th row and
    the last; the statistics equal a one-shot computation over all rows."""
    data, modes = _rows(n)
    rows, blocks = [], []
    rec = Recorder(ROBOT, sink=rows.append, max_rows=max_rows, block_sink=blocks.append)
    for row, mode in zip(data.tolist(), modes):
        rec.add(row, mode)
    rec.close()
    assert np.array_equal(np.array(rows), data)
    assert all(len(b) <= Recorder.CHUNK for b in blocks)
    assert np.array_equal(np.concatenate(blocks), data)
    stride = 1
    while max_rows is not None and math.ceil(n / stride) > max_rows:
        stride *= 2
    assert rec.stride == stride
    kept = list(range(0, n, stride)) + ([n - 1] if (n - 1) % stride else [])
    assert np.array_equal(rec.data, data[kept])
    assert rec.modes == [modes[k] for k in kept]
    assert rec.rows == data[kept].tolist()
    st = rec.stats
    assert st["max_speed"] == np.abs(data[:, 15:19]).max()
    assert st["max_steer_rate"] == np.abs(data[:, 19:23]).max()
    dt = np.diff(data[:, 0])
    previous = np.array(modes[:-1])
    assert st["reorientation_time"] == pytest.approx(dt[previous == Mode.REORIENT].sum(), abs=1e-12)
    assert st["spot_turn_time"] == pytest.approx(dt[previous == Mode.SPOT_TURN].sum(), abs=1e-12)
    peaks = peak_ratios(ROBOT, data)
    assert (st["measured_drive"], st["measured_steer"]) == (peaks["drive"], peaks["steer"])


def test_recorder_refuses_a_row_of_the_wrong_length():
    rec = Recorder(ROBOT)
    with pytest.raises(ValueError, match="expected 23 numbers"):
        rec.add([0.0] * 22, Mode.TRACK)


def test_streaming_log_rows_and_blocks(tmp_path):
    """Rows and blocks in any mix come out in order, floats as repr; nothing is under the
    final name before finish()."""
    data, _ = _rows(5000)
    data[7, 3], data[8, 4], data[9, 5] = -0.0, 1e-300, 12345678.9
    log = StreamingLog(tmp_path / "log.csv", log_columns(4))
    for row in data[:10].tolist():
        log.write(row)
    log.write_block(data[10:3000])
    log.write(data[3000].tolist())
    log.write_block(data[3001:])
    assert not (tmp_path / "log.csv").exists()
    assert log.finish() == tmp_path / "log.csv"
    assert log.rows == len(data)
    lines = (tmp_path / "log.csv").read_text().splitlines()
    assert lines[0] == ",".join(log_columns(4))
    assert lines[1:] == [",".join(repr(v) for v in row) for row in data.tolist()]
    assert os.listdir(tmp_path) == ["log.csv"]
    with pytest.raises(ValueError, match="shape"):
        StreamingLog(tmp_path / "other.csv", log_columns(4)).write_block(data[:, :5])


def test_discarded_log_leaves_nothing(tmp_path):
    log = StreamingLog(tmp_path / "log.csv", log_columns(4))
    log.write_block(_rows(100)[0])
    log.discard()
    assert os.listdir(tmp_path) == []


def test_a_log_that_cannot_be_written_is_an_error(tmp_path, monkeypatch):
    """A write that fails (a full disk) surfaces, and nothing is left behind."""
    from steerpath import record

    def broken(rows):
        raise OSError("disk full (simulated)")

    log = StreamingLog(tmp_path / "log.csv", log_columns(4))
    monkeypatch.setattr(record, "format_rows", broken)
    with pytest.raises(OSError, match="disk full"):
        log.write_block(_rows(50)[0])
    log.discard()
    assert os.listdir(tmp_path) == []
