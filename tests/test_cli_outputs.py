"""Nothing lost: `--out` errors are refused in one line before anything runs, the input
scenario is never overwritten, an output folder holds one run's set (a failed run leaves
the previous set as it was), files follow the umask, and a figure that cannot be drawn
ends the run cleanly with the rest written."""

from __future__ import annotations

import errno
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from steerpath.cli import main

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ["footprint.png", "steer_rates.png", "drive_speeds.png", "speed.png", "errors.png"]
SET = {"log.csv", "summary.json", "scenario.toml"}


def short(tmp_path, t_max: float = 0.5, name: str = "short.toml") -> Path:
    """straight_crab.toml cut at ``t_max`` s (exit status 3, a few dozen rows)."""
    f = tmp_path / name
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text((ROOT / "examples" / "straight_crab.toml").read_text() + f"\n[sim]\nt_max = {t_max}\n")
    return f


def run(capsys, *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()} if folder.is_dir() else {}


def refused(capsys, argv, *words):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("steerpath: error: --out "), err
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


# ------------------------------------------------------------------ --out errors

def test_out_is_an_existing_file(tmp_path, capsys):
    (tmp_path / "f").write_text("keep")
    refused(capsys, ["run", str(short(tmp_path)), "--out", str(tmp_path / "f")], "exists and is not a folder")
    assert (tmp_path / "f").read_text() == "keep"


def test_out_under_a_file(tmp_path, capsys):
    (tmp_path / "f").write_text("keep")
    refused(capsys, ["run", str(short(tmp_path)), "--out", str(tmp_path / "f" / "out")], "a parent of the folder is a file")


def test_out_is_a_dangling_symlink(tmp_path, capsys):
    (tmp_path / "link").symlink_to(tmp_path / "nowhere")
    refused(capsys, ["run", str(short(tmp_path)), "--out", str(tmp_path / "link")], "symbolic link to nothing")
    assert not (tmp_path / "nowhere").exists()


def test_out_is_a_symlink_to_a_folder(tmp_path, capsys):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    assert run(capsys, "run", str(short(tmp_path)), "--out", str(tmp_path / "link"), "--no-figures")[0] == 3
    assert {p.name for p in (tmp_path / "real").iterdir()} == SET


def _not_writable(tmp_path) -> Path:
    """A folder this process cannot create files in: a read-only one, or (as root, who
    may write anywhere) a sysfs folder."""
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        return ro
    if not Path("/sys/kernel").is_dir():
        pytest.skip("no folder a root process cannot write in")
    return Path("/sys/kernel")


def test_out_is_read_only(tmp_path, capsys):
    folder = _not_writable(tmp_path)
    refused(capsys, ["run", str(short(tmp_path)), "--out", str(folder)], "cannot write in the folder")


def test_out_cannot_be_created(tmp_path, capsys):
    folder = _not_writable(tmp_path) / "new"
    refused(capsys, ["run", str(short(tmp_path)), "--out", str(folder)], "cannot create the folder")
    assert not folder.exists()


@pytest.mark.parametrize("name", ["log.csv", "summary.json", "speed.png"])
def test_an_output_name_that_is_a_folder(tmp_path, capsys, name):
    (tmp_path / "out" / name).mkdir(parents=True)
    refused(capsys, ["run", str(short(tmp_path)), "--out", str(tmp_path / "out")], name, "is a folder")
    assert [p.name for p in (tmp_path / "out").iterdir()] == [name]  # nothing written, no staging left


def test_bad_out_names(tmp_path, capsys):
    f = str(short(tmp_path))
    refused(capsys, ["run", f, "--out", str(tmp_path / ("n" * 300))], "File name too long")
    refused(capsys, ["run", f, "--out", str(tmp_path / "a\x00b")], "not a usable path")
    refused(capsys, ["run", f, "--out", ""], "an empty path")
    forged = tmp_path / "f\nsteerpath: error: forged"
    forged.write_text("")
    line = refused(capsys, ["run", f, "--out", str(forged)], "f\\nsteerpath: error: forged")
    assert "\n" not in line


# ------------------------------------------------------------------ the input is never overwritten

def test_out_in_the_scenarios_folder_is_refused(tmp_path, capsys):
    """`steerpath run DIR/scenario.toml --out DIR` would replace the user's file with the
    normalised one: refused, the file unchanged (comments and all)."""
    f = short(tmp_path / "work", name="scenario.toml")
    f.write_text("# my comments\n" + f.read_text())
    before = f.read_bytes()
    refused(capsys, ["run", str(f), "--out", str(f.parent)], "is the scenario file being run")
    assert f.read_bytes() == before and sorted(p.name for p in f.parent.iterdir()) == ["scenario.toml"]


def test_a_hard_link_to_the_input_is_protected_too(tmp_path, capsys):
    f = short(tmp_path / "in")
    (tmp_path / "out").mkdir()
    os.link(f, tmp_path / "out" / "scenario.toml")
    refused(capsys, ["run", str(f), "--out", str(tmp_path / "out")], "is the scenario file being run")


def test_another_scenario_in_the_out_folder_is_kept(tmp_path, capsys):
    f = short(tmp_path / "work", name="crab.toml")
    before = f.read_bytes()
    assert run(capsys, "run", str(f), "--out", str(f.parent), "--no-figures")[0] == 3
    assert f.read_bytes() == before
    assert {p.name for p in f.parent.iterdir()} == SET | {"crab.toml"}


def test_the_scenario_as_run_of_a_folder_reruns_elsewhere(tmp_path, capsys):
    out = tmp_path / "out"
    assert run(capsys, "run", str(short(tmp_path)), "--out", str(out), "--no-figures")[0] == 3
    refused(capsys, ["run", str(out / "scenario.toml"), "--out", str(out)], "is the scenario file being run")
    assert run(capsys, "run", str(out / "scenario.toml"), "--out", str(tmp_path / "again"), "--no-figures")[0] == 3
    assert (tmp_path / "again" / "log.csv").read_bytes() == (out / "log.csv").read_bytes()


# ------------------------------------------------------------------ one run's set

def test_a_failed_run_leaves_the_previous_set(tmp_path, capsys, monkeypatch):
    """A second run whose log cannot be written (a full disk, simulated after the first
    block): exit status 4, one line, and the folder holds the first run's files exactly."""
    from steerpath import record

    out = tmp_path / "out"
    assert run(capsys, "run", str(short(tmp_path, 0.5)), "--out", str(out))[0] == 3
    first = snapshot(out)
    assert set(first) == SET | set(FIGURES)

    real = record.StreamingLog.write_text
    calls = []

    def full_disk(self, text, rows):
        calls.append(rows)
        if len(calls) > 1:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(self, text, rows)

    monkeypatch.setattr(record.StreamingLog, "write_text", full_disk)
    status, out_text, err = run(capsys, "run", str(short(tmp_path, 60.0)), "--out", str(out))
    assert len(calls) > 1
    assert status == 4 and out_text == ""
    assert len(err.splitlines()) == 1 and "No space left on device" in err and "keeps the files" in err
    assert snapshot(out) == first  # no new file, no mixed set, no staging folder


def test_a_run_without_figures_removes_the_stale_ones(tmp_path, capsys):
    out = tmp_path / "out"
    assert run(capsys, "run", str(short(tmp_path, 0.5)), "--out", str(out))[0] == 3
    (out / "notes.txt").write_text("mine")
    assert run(capsys, "run", str(short(tmp_path, 1.0)), "--out", str(out), "--no-figures")[0] == 3
    assert {p.name for p in out.iterdir()} == SET | {"notes.txt"}  # others' files are left alone
    assert json.loads((out / "summary.json").read_text())["traversal_time"] == pytest.approx(1.0)


def test_the_set_replaces_symlinks_not_their_targets(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (tmp_path / "elsewhere.csv").write_text("keep")
    (out / "log.csv").symlink_to(tmp_path / "elsewhere.csv")
    assert run(capsys, "run", str(short(tmp_path)), "--out", str(out), "--no-figures")[0] == 3
    assert (tmp_path / "elsewhere.csv").read_text() == "keep"
    assert not (out / "log.csv").is_symlink() and (out / "log.csv").read_text().startswith("t,x,y")


# ------------------------------------------------------------------ modes

@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_files_follow_the_umask(tmp_path, umask):
    """Every output (and the folder) has the mode a plain open() / mkdir() gives under the
    umask, compared with a file and a folder the child makes itself."""
    code = ("import os, sys; os.umask(int(sys.argv[1], 8)); from steerpath.cli import main\n"
            "open(os.path.join(sys.argv[3], 'ref'), 'w').close(); os.mkdir(os.path.join(sys.argv[3], 'refdir'))\n"
            "sys.exit(main(['run', sys.argv[2], '--out', os.path.join(sys.argv[3], 'out')]))")
    proc = subprocess.run([sys.executable, "-c", code, oct(umask), str(short(tmp_path)), str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stderr
    ref = stat.S_IMODE((tmp_path / "ref").stat().st_mode)
    assert ref == 0o666 & ~umask
    out = tmp_path / "out"
    assert stat.S_IMODE(out.stat().st_mode) == stat.S_IMODE((tmp_path / "refdir").stat().st_mode)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in out.iterdir()}
    assert set(modes) == SET | set(FIGURES) and set(modes.values()) == {ref}


def test_file_mode_matches_open(tmp_path):
    from steerpath.record import file_mode

    (tmp_path / "x").touch()
    assert file_mode() == stat.S_IMODE((tmp_path / "x").stat().st_mode)


# ------------------------------------------------------------------ a figure error

def test_a_figure_error_ends_the_run_cleanly(tmp_path, capsys, monkeypatch):
    """A figure that cannot be drawn: exit status 4, one line naming it and the cause; the
    log, summary, scenario and the other figures are written; stale copies removed."""
    from steerpath import plots

    out = tmp_path / "out"
    assert run(capsys, "run", str(short(tmp_path, 0.5)), "--out", str(out))[0] == 3
    draw = plots.write_figures

    def write_figures(result, out_dir, names=None):
        if "speed.png" in (names or plots.FIGURE_NAMES):
            raise ValueError("Axis limits cannot be NaN or Inf (simulated)")
        return draw(result, out_dir, names)

    monkeypatch.setattr(plots, "write_figures", write_figures)
    status, stdout, err = run(capsys, "run", str(short(tmp_path, 1.0)), "--out", str(out))
    assert status == 4
    assert len(stdout.splitlines()) == 1 and "t_max reached" in stdout
    lines = err.splitlines()
    assert len(lines) == 1 and "speed.png" in lines[0] and "ValueError" in lines[0] and "simulated" in lines[0]
    assert {p.name for p in out.iterdir()} == SET | set(FIGURES) - {"speed.png"}
    assert json.loads((out / "summary.json").read_text())["traversal_time"] == pytest.approx(1.0)


def test_no_figures_writes_no_png_and_imports_no_matplotlib(tmp_path):
    code = ("import sys; from steerpath.cli import main; status = main(sys.argv[1:]);"
            "print('matplotlib' in sys.modules); sys.exit(status)")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-c", code, "run", str(short(tmp_path)), "--out", str(out),
                           "--no-figures"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stderr
    assert proc.stdout.splitlines()[-1] == "False"
    assert {p.name for p in out.iterdir()} == SET


def test_an_internal_error_is_one_line_and_leaves_the_folder(tmp_path, capsys, monkeypatch):
    """A bug in the run (simulated): exit status 1, one line naming the exception and where
    it was raised, no traceback; the output folder keeps its earlier set, no staging left."""
    from steerpath import scenario

    out = tmp_path / "out"
    assert run(capsys, "run", str(short(tmp_path)), "--out", str(out), "--no-figures")[0] == 3
    first = snapshot(out)

    def broken(self, *args, **kwargs):
        return 1 / 0

    monkeypatch.setattr(scenario.Scenario, "run", broken)
    status, stdout, err = run(capsys, "run", str(short(tmp_path)), "--out", str(out))
    assert status == 1 and stdout == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("steerpath: internal error: ZeroDivisionError: division by zero (at test_cli_outputs.py:")
    assert snapshot(out) == first


def accel_short(tmp_path, t_max: float = 0.4) -> Path:
    """examples/frc_accel.toml (a robot with acceleration bounds) cut at ``t_max`` s."""
    f = tmp_path / "accel.toml"
    f.write_text((ROOT / "examples" / "frc_accel.toml").read_text().replace("t_max = 20.0", f"t_max = {t_max}"))
    return f


def test_trajectory_and_accelerations_belong_to_the_set(tmp_path, capsys):
    """trajectory.csv (--trajectory) and accelerations.png (a robot with acceleration bounds)
    come with their run's set and go with the next run that does not write them."""
    out = tmp_path / "out"
    assert run(capsys, "run", str(accel_short(tmp_path)), "--out", str(out), "--trajectory")[0] == 3
    assert {p.name for p in out.iterdir()} == SET | set(FIGURES) | {"accelerations.png", "trajectory.csv"}
    log = (out / "log.csv").read_text().splitlines()
    traj = (out / "trajectory.csv").read_text().splitlines()
    assert len(traj) == len(log) and [r.split(",")[:4] for r in traj[1:]] == [r.split(",")[:4] for r in log[1:]]
    assert run(capsys, "run", str(short(tmp_path)), "--out", str(out))[0] == 3  # no bounds, no --trajectory
    assert {p.name for p in out.iterdir()} == SET | set(FIGURES)
    assert run(capsys, "run", str(accel_short(tmp_path)), "--out", str(out), "--no-figures", "--trajectory")[0] == 3
    assert {p.name for p in out.iterdir()} == SET | {"trajectory.csv"}  # no PNG, accelerations.png neither


def test_a_failed_run_keeps_the_previous_trajectory(tmp_path, capsys, monkeypatch):
    """A disk that fills while trajectory.csv is written: exit status 4, the earlier set
    (its trajectory.csv too) exactly as it was, no staging folder."""
    out = tmp_path / "out"
    assert run(capsys, "run", str(short(tmp_path)), "--out", str(out), "--trajectory", "--no-figures")[0] == 3
    first = snapshot(out)
    from steerpath import trajectory

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(trajectory, "trajectory_rows", full)
    status, _, err = run(capsys, "run", str(short(tmp_path, 1.0)), "--out", str(out), "--trajectory", "--no-figures")
    assert status == 4 and "No space left on device" in err and len(err.splitlines()) == 1
    assert snapshot(out) == first


def test_a_signal_while_the_trajectory_is_written(tmp_path, capsys, monkeypatch):
    """SIGINT after the first block of trajectory.csv: the file is skipped (and an older one
    removed with the rest of the earlier set), exit status 130, one line saying what is
    missing; log.csv, summary.json and scenario.toml are written."""
    import signal

    from steerpath import trajectory

    out = tmp_path / "out"
    assert run(capsys, "run", str(short(tmp_path)), "--out", str(out), "--trajectory", "--no-figures")[0] == 3
    monkeypatch.setattr(trajectory, "BLOCK", 8)
    rows = trajectory.trajectory_rows

    def interrupted(*args):
        os.kill(os.getpid(), signal.SIGINT)  # deferred by the run: recorded, not raised
        return rows(*args)

    monkeypatch.setattr(trajectory, "trajectory_rows", interrupted)
    status, stdout, err = run(capsys, "run", str(short(tmp_path, 1.0)), "--out", str(out), "--trajectory",
                              "--no-figures")
    assert status == 130 and len(stdout.splitlines()) == 1
    assert err.splitlines() == [f"straight_crab: interrupted while writing the outputs; log.csv, summary.json and "
                                f"scenario.toml are in {out} (trajectory.csv not written)"]
    assert {p.name for p in out.iterdir()} == SET
    assert json.loads((out / "summary.json").read_text())["traversal_time"] == pytest.approx(1.0)
