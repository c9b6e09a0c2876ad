"""The command line as a process: closed and broken standard streams, signals (also while
the scenario loads), no process left behind (SIGKILL included), scenario inputs that are
not regular files, messages that stay one line, plain progress lines, and what `--help`
and `--version` import."""

from __future__ import annotations

import importlib.metadata
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINUX = sys.platform.startswith("linux")
CLI = [sys.executable, "-m", "steerpath.cli"]


def short(tmp_path, t_max: float = 0.5) -> Path:
    f = tmp_path / "short.toml"
    f.write_text((ROOT / "examples" / "straight_crab.toml").read_text() + f"\n[sim]\nt_max = {t_max}\n")
    return f


def slow(tmp_path) -> Path:
    """long_path.toml at a fifth of the drive speed: a run still going after many seconds."""
    text = (ROOT / "benchmarks" / "scenarios" / "long_path.toml").read_text()
    f = tmp_path / "slow.toml"
    f.write_text(text.replace("max_drive_speed = 0.05", "max_drive_speed = 0.01").replace("t_max = 3000.0", "t_max = 9000.0"))
    return f


def shell(command: str, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """``command`` run by sh with the arguments $1... and the CLI as "$0"."""
    return subprocess.run(["sh", "-c", command, sys.executable, *args], capture_output=True, text=True,
                          timeout=timeout)


def no_traceback(text: str) -> None:
    assert "Traceback" not in text and "Exception ignored" not in text, text


# ------------------------------------------------------------------ closed and broken streams

def test_closed_stdout(tmp_path):
    """`>&-`: the run still writes its outputs and ends with its own status."""
    out = tmp_path / "out"
    proc = shell('"$0" -m steerpath.cli run "$1" --out "$2" --no-figures >&-', str(short(tmp_path)), str(out))
    assert proc.returncode == 3, proc.stderr
    no_traceback(proc.stderr)
    assert {p.name for p in out.iterdir()} == {"log.csv", "summary.json", "scenario.toml"}
    assert json.loads((out / "summary.json").read_text())["steps"] == 50


def test_closed_stderr(tmp_path):
    """`2>&-`: the same; a refusal still exits 2 (its message has nowhere to go)."""
    out = tmp_path / "out"
    proc = shell('"$0" -m steerpath.cli run "$1" --out "$2" 2>&-', str(short(tmp_path)), str(out))
    assert proc.returncode == 3 and "t_max reached" in proc.stdout
    assert (out / "speed.png").exists()
    (tmp_path / "bad.toml").write_text("[robot\n")
    proc = shell('"$0" -m steerpath.cli run "$1" --out "$2" 2>&-', str(tmp_path / "bad.toml"), str(out))
    assert proc.returncode == 2 and proc.stdout == ""


def test_both_closed(tmp_path):
    proc = shell('"$0" -m steerpath.cli run "$1" --out "$2" --no-figures >&- 2>&-', str(short(tmp_path)),
                 str(tmp_path / "out"))
    assert proc.returncode == 3
    assert (tmp_path / "out" / "summary.json").exists()


def test_broken_pipe(tmp_path):
    """`| head -c0`: stdout's reader is gone before the result line is written; the status
    is the run's, with no BrokenPipeError."""
    for argv, status in ((["run", str(short(tmp_path)), "--out", str(tmp_path / "out"), "--no-figures"], 3),
                         (["bound", str(ROOT / "examples" / "singular_pass.toml"), "--ds", "1e-3"], 0),
                         (["--help"], 0), (["--version"], 0)):
        read, write = os.pipe()
        os.close(read)  # the reader has gone: any write to stdout fails with EPIPE
        try:
            proc = subprocess.run(CLI + argv, stdout=write, stderr=subprocess.PIPE, text=True, timeout=120)
        finally:
            os.close(write)
        assert proc.returncode == status, (argv, proc.stderr)
        no_traceback(proc.stderr)


def test_pipe_into_head(tmp_path):
    proc = shell('"$0" -m steerpath.cli bound "$1" --ds 1e-3 | head -c 5',
                 str(ROOT / "examples" / "singular_pass.toml"))
    assert proc.stdout == "singu"
    no_traceback(proc.stderr)


# ------------------------------------------------------------------ signals

def _children(pid: int) -> list[int]:
    kids = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        kids += [int(k) for k in (task / "children").read_text().split()]
    return kids


def _in_session(sid: int) -> list[int]:
    """Processes whose session id is ``sid`` (the fields after the command's closing ')')."""
    found = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                fields = (p / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == sid and fields[0] != "Z":
                found.append(int(p.name))
    return found


def _wait_for(predicate, timeout: float = 60.0) -> None:
    deadline = time.time() + timeout
    while not predicate():
        if time.time() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.05)


@pytest.mark.skipif(not LINUX, reason="reads /proc")
def test_no_helper_process_and_nothing_survives_sigkill(tmp_path):
    """A run starts no other process, so a SIGKILL (or an OOM kill) leaves none behind."""
    out = tmp_path / "out"
    proc = subprocess.Popen(CLI + ["run", str(slow(tmp_path)), "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait_for(lambda: list(out.glob(".steerpath-run-*/.log.csv.*.tmp")))
        time.sleep(1.0)
        assert proc.poll() is None and _children(proc.pid) == []
    finally:
        proc.kill()
        proc.wait(30)
    _wait_for(lambda: _in_session(proc.pid) == [], 10)
    assert not (out / "log.csv").exists()  # an unfinished run is never mistaken for a finished one


def _when_loading(tmp_path) -> Path:
    """A scenario that takes seconds to load: 1,000 cubic Bezier segments (the most a path may
    have, MAX_CURVE_POINTS / 4; about 7 ms each to tabulate)."""
    text = (ROOT / "examples" / "straight_crab.toml").read_text().split("[[path]]")[0]
    segs = [f"[[path]]\ntype = \"bezier\"\npoints = [[{x}.0, 0.0], [{x}.3, 0.2], [{x}.6, -0.2], [{x + 1}.0, 0.0]]\n"
            for x in range(1000)]
    f = tmp_path / "slow_load.toml"
    f.write_text(text + "".join(segs) + "[heading]\ntype = \"constant\"\nvalue = 0.0\n")
    return f


@pytest.mark.skipif(not LINUX, reason="reads /proc")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_while_loading(tmp_path, sig):
    """Exit status 130 and one line, no traceback, nothing written (not 143 for SIGTERM)."""
    out = tmp_path / "out"
    proc = subprocess.Popen(CLI + ["run", str(_when_loading(tmp_path)), "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    # numpy is imported after the handlers are in place, and before the scenario is loaded
    _wait_for(lambda: "_multiarray_umath" in Path(f"/proc/{proc.pid}/maps").read_text())
    time.sleep(0.3)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    no_traceback(stderr)
    assert stderr.splitlines() == [f"steerpath: interrupted ({signal.Signals(sig).name}); nothing written"]
    assert not out.exists()


def test_sigint_ends_bound(tmp_path):
    """`steerpath bound` on a long grid honours Ctrl-C at once."""
    f = tmp_path / "long.toml"  # 10 km at 1e-4 m: 1e8 samples, the most accepted; a turning
    text = (ROOT / "examples" / "straight_crab.toml").read_text()  # heading: every node evaluated
    text = text.replace("to = [2.0, 0.0]", "to = [10000.0, 0.0]")
    f.write_text(text.replace('type = "constant"\nvalue = 1.0', 'type = "linear"\nfrom = 0.0\nto = 1.0'))
    assert 'type = "linear"' in f.read_text()
    proc = subprocess.Popen(CLI + ["bound", str(f), "--ds", "1e-4"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    time.sleep(2.0)
    assert proc.poll() is None
    t0 = time.time()
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130 and time.time() - t0 < 10
    no_traceback(stderr)
    assert "interrupted (SIGINT)" in stderr


def _crab(tmp_path, length: float, accel: bool) -> Path:
    """straight_crab.toml ``length`` m long, with a drive acceleration bound of 0.1 m/s^2."""
    text = (ROOT / "examples" / "straight_crab.toml").read_text().replace("to = [2.0, 0.0]", f"to = [{length}, 0.0]")
    f = tmp_path / "crab.toml"
    f.write_text(text.replace("[robot]", "[robot]\nmax_drive_accel = 0.1") if accel else text)
    return f


def test_bound_with_acceleration_bounds_keeps_to_the_sample_limit(tmp_path):
    """10 km at --ds 0.02: T* on 500,000 samples, T*_acc on the run's grid of at most
    200,000 nodes (ds_accel = 0.05 m; it holds its whole grid in memory). All wheels drive
    along the line at 0.05 m/s: T*_acc = L / v + v / a exactly (trapezoid, rest to rest);
    the coarse grid can only add to it, by at most two intervals' time."""
    f = _crab(tmp_path, 10_000.0, True)
    proc = subprocess.run(CLI + ["bound", str(f), "--json", "--ds", "0.02"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["ds_accel"] == 0.05 and out["lower_bound_time"] == pytest.approx(10_000 / 0.05, rel=1e-12)
    exact = 10_000 / 0.05 + 0.05 / 0.1
    assert exact - 1e-6 <= out["lower_bound_time_accel"] <= exact + 2 * 0.05 / 0.05
    from steerpath.cli import accel_bound_ds

    assert accel_bound_ds(10_000.0, 1e-4) == 0.05 and accel_bound_ds(2.0, 1e-5) == 1e-4


ACCEL_PROBE = """import sys
from steerpath import cli, lower_bound
inner = lower_bound.lower_bound_accel
def announced(*args, **kwargs):
    sys.stderr.write("T*_acc started\\n"); sys.stderr.flush()
    return inner(*args, **kwargs)
lower_bound.lower_bound_accel = announced
sys.exit(cli.main(sys.argv[1:]))
"""


def test_sigint_ends_bound_in_the_acceleration_bound(tmp_path):
    """SIGINT while T*_acc is computed (announced by the probe wrapped around it): exit
    status 130 within seconds, one line, no traceback."""
    f = _crab(tmp_path, 10_000.0, True)
    proc = subprocess.Popen([sys.executable, "-c", ACCEL_PROBE, "bound", str(f), "--ds", "0.05"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr.readline() == "T*_acc started\n"
    time.sleep(0.5)
    assert proc.poll() is None  # about 4 s of work on 200,000 nodes
    t0 = time.time()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130 and time.time() - t0 < 10
    no_traceback(stderr)
    assert stdout == "" and stderr.splitlines() == ["steerpath: interrupted (SIGINT); nothing written"]


def test_an_ignored_sighup_stays_ignored(tmp_path):
    """Under nohup (SIGHUP ignored when the process starts) a hangup does not end the run;
    a SIGTERM then does."""
    out = tmp_path / "out"
    proc = subprocess.Popen(CLI + ["run", str(slow(tmp_path)), "--out", str(out), "--no-figures"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    _wait_for(lambda: list(out.glob(".steerpath-run-*/.log.csv.*.tmp")))
    proc.send_signal(signal.SIGHUP)
    time.sleep(1.0)
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert json.loads((out / "summary.json").read_text())["complete"] is False


# ------------------------------------------------------------------ inputs

@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs")
def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "s.toml"
    os.mkfifo(fifo)
    proc = subprocess.run(CLI + ["run", str(fifo), "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert proc.stderr == f"steerpath: error: {fifo}: not a regular file (a FIFO)\n"


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_dev_zero_is_refused(tmp_path):
    proc = subprocess.run(CLI + ["bound", "/dev/zero"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr == "steerpath: error: /dev/zero: not a regular file (a character device)\n"


def test_a_huge_file_is_refused(tmp_path, capsys):
    from steerpath.cli import main
    from steerpath.scenario import MAX_FILE_BYTES

    f = tmp_path / "big.toml"
    f.write_bytes(b"# " + b"x" * MAX_FILE_BYTES + b"\n")
    assert main(["run", str(f), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err == f"steerpath: error: {f}: too large (a scenario file has at most {MAX_FILE_BYTES} bytes)\n"
    f.write_bytes(b"# " + b"x" * (MAX_FILE_BYTES - 3) + b"\n")  # the largest file read: a comment
    assert main(["run", str(f), "--out", str(tmp_path / "out")]) == 2
    assert "robot: expected a table [robot], found no value" in capsys.readouterr().err


PATHPLANNER_SCENARIO = (ROOT / "examples" / "pathplanner_route.toml").read_text()
BAD_UTF8 = b'{"version": "2025.0", "x": "\xff"}'


@pytest.mark.skipif(not (hasattr(os, "mkfifo") and os.path.exists("/dev/zero")), reason="no FIFOs or /dev/zero")
@pytest.mark.parametrize("kind", ["fifo", "dev zero", "huge", "directory", "nested", "long integer", "not UTF-8"])
def test_pathplanner_files_get_the_same_checks(tmp_path, kind):
    """A scenario's PathPlanner file that is a FIFO without a writer, /dev/zero, over 1 MiB,
    a folder, JSON nested 100,000 deep, an integer of 5,000 digits or not UTF-8: exit status
    2 at once, one line naming the scenario, its key and the file."""
    from steerpath.files import MAX_FILE_BYTES

    target = tmp_path / "paths" / "ExampleRoute.path"
    target.parent.mkdir()
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "dev zero":
        target.symlink_to("/dev/zero")
    elif kind == "huge":
        target.write_bytes(b" " * (MAX_FILE_BYTES + 1))
    elif kind == "directory":
        target.mkdir()
    elif kind == "nested":
        target.write_text("[" * 100_000 + "]" * 100_000)
    elif kind == "long integer":
        target.write_text('{"version": ' + "1" * 5000 + "}")
    else:
        target.write_bytes(BAD_UTF8)
    scenario = tmp_path / "s.toml"
    scenario.write_text(PATHPLANNER_SCENARIO)
    expected = {"fifo": "found not a regular file (a FIFO)", "dev zero": "found not a regular file (a character device)",
                "huge": f"found too large (a PathPlanner .path file has at most {MAX_FILE_BYTES} bytes)",
                "directory": "found is a directory, not a PathPlanner .path file",
                "nested": "expected JSON, found arrays or objects nested too deeply",
                "long integer": "expected JSON, found an integer too long to read (more than 4300 digits)",
                "not UTF-8": f"expected UTF-8 text, found an undecodable byte at offset {BAD_UTF8.index(0xFF)}"}[kind]
    t0 = time.perf_counter()
    proc = subprocess.run(CLI + ["run", str(scenario), "--out", str(tmp_path / "out")], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and time.perf_counter() - t0 < 30
    assert proc.stderr.startswith(f"steerpath: error: {scenario}: path[0].file: paths/ExampleRoute.path: ")
    assert proc.stderr.endswith(expected + "\n") and proc.stderr.count("\n") == 1, proc.stderr
    assert not (tmp_path / "out").exists()


def test_control_characters_cannot_forge_a_line(tmp_path, capsys):
    """A key, a file name and a scenario name with a newline (and an escape sequence): each
    message stays one line, the characters shown escaped."""
    from steerpath.cli import main

    f = tmp_path / "a\nsteerpath: error: forged.toml"
    f.write_text('"x\\nsteerpath: error: forged\\u001b[2J" = 1\n')
    assert main(["run", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "\x1b" not in err
    assert "a\\nsteerpath: error: forged.toml: x\\nsteerpath: error: forged\\x1b[2J: unknown key" in err
    g = short(tmp_path)
    g.write_text(g.read_text().replace('name = "straight_crab"', 'name = "crab\\nsteerpath: error: forged"'))
    assert main(["run", str(g), "--out", str(tmp_path / "out"), "--no-figures"]) == 3
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and out.startswith("crab\\nsteerpath: error: forged: t_max reached")


# ------------------------------------------------------------------ progress, --help, --version

def test_progress_is_plain_lines_when_stderr_is_not_a_terminal(tmp_path):
    """A run of a few seconds with stderr a pipe: whole progress lines, no carriage return."""
    proc = subprocess.run(CLI + ["run", str(ROOT / "benchmarks" / "scenarios" / "long_path.toml"), "--out",
                                 str(tmp_path / "out"), "--no-figures"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "\r" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert lines and all(line.startswith("steerpath: s = ") and line.endswith("%)") for line in lines)


def test_progress_redraws_on_a_terminal():
    import io

    from steerpath.cli import _Progress

    p = _Progress(io.StringIO(), tty=True)
    p.start -= 2.0
    p(1.0, 2.0)
    p(1.5, 2.0)
    p.close()
    assert p.stream.getvalue().count("\r") == 2 and p.stream.getvalue().endswith("%)\n")
    plain = _Progress(io.StringIO(), tty=False)
    plain.start -= 2.0
    plain(1.0, 2.0)
    plain(1.5, 2.0)  # within PLAIN_EVERY of the first: not shown
    plain.close()
    assert plain.stream.getvalue() == "steerpath: s = 1.000 / 2.000 m ( 50.0 %)\n"


@pytest.mark.parametrize("flag", ["--help", "--version"])
def test_help_and_version_import_no_numpy(flag):
    script = Path(sys.executable).parent / "steerpath"  # the installed entry point
    proc = subprocess.run([sys.executable, "-X", "importtime", str(script), flag], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0
    imported = [line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines() if line.startswith("import time:")]
    assert "steerpath.cli" in imported and not any(m.split(".")[0] in ("numpy", "matplotlib") for m in imported)
    if flag == "--version":
        assert proc.stdout == f"steerpath {importlib.metadata.version('steerpath')}\n"


def test_a_warning_is_one_line(tmp_path):
    """A scenario name with a glyph the font lacks: matplotlib's warning is one line."""
    f = short(tmp_path)
    f.write_text(f.read_text().replace('name = "straight_crab"', 'name = "crab \\U000ea7f2"'))
    proc = subprocess.run(CLI + ["run", str(f), "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 3
    lines = proc.stderr.splitlines()
    assert lines and all(line.startswith("steerpath: warning: UserWarning: Glyph 960498") for line in lines), lines
