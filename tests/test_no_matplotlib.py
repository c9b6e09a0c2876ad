"""The core without matplotlib (the `plot` extra): imports, simulates and runs from the
command line with matplotlib blocked in a fresh interpreter; figures are skipped with a note."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

BLOCK = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)", name=name)
        return None
sys.meta_path.insert(0, Block())
"""


def _python(code: str, tmp_path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", BLOCK + code], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)


def test_controller_and_simulation_import_and_run_without_matplotlib(tmp_path):
    code = """
import steerpath
from steerpath import PathFollower, simulate
from steerpath.scenario import load_scenario
sc = load_scenario(%r)
f = PathFollower(sc.robot, sc.path, sc.heading)
cmd = f.update(sc.start or steerpath.Pose2d(0.0, 0.0, 0.0), 0.01)
r = sc.run()
assert r.reached_end
assert not any(m == "matplotlib" or m.startswith("matplotlib.") for m in sys.modules)
try:
    r.plot(".")
except ImportError as exc:
    print("PLOT:", exc)
""" % str(ROOT / "examples" / "straight_crab.toml")
    done = _python(code, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "PLOT: the figures need matplotlib" in done.stdout and "steerpath[plot]" in done.stdout


def test_cli_run_writes_everything_but_the_figures_and_says_how_to_get_them(tmp_path):
    code = """
from steerpath.cli import main
sys.exit(main(["run", %r, "--out", "out"]))
""" % str(ROOT / "examples" / "pathplanner_route.toml")
    done = _python(code, tmp_path)
    assert done.returncode == 0, done.stderr
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert names == {"log.csv", "summary.json", "scenario.toml"}
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["reached_end"] is True
    note = [line for line in done.stderr.splitlines() if "no figures written" in line]
    assert len(note) == 1 and "pip install 'steerpath[plot]'" in note[0]
    quiet = _python(code.replace('"out"])', '"out2", "--no-figures"])'), tmp_path)
    others = [line for line in done.stderr.splitlines() if line not in note]  # (the file's own warnings)
    assert quiet.returncode == 0 and quiet.stderr.splitlines() == others
