"""The exported trajectory and the WPILib-style module states.

The chassis speeds are checked against the commanded body twists of the same closed loop
written out step by step here (WheelCommands.body_twist, not the log); the module states
against robotpy-wpimath itself (SwerveModuleState, Rotation2d, SwerveDrive4Kinematics) when
installed: WPILib's forward kinematics of the states must give the commanded body twist.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path as FilePath

import numpy as np
import pytest

from steerpath import (Bezier, KinematicPlant, Path, PathFollower, PlantState, Pose2d, Robot, SmoothstepHeading,
                       simulate)
from steerpath.kinematics import ForwardKinematics
from steerpath.cli import main
from steerpath.record import StreamingLog
from steerpath.sim import Recorder, log_header, log_text
from steerpath import trajectory
from steerpath.trajectory import module_states, trajectory_columns, wrap_pi, write_trajectory

ROBOT = Robot(wheels=[(0.2794, 0.2794), (-0.2794, 0.2794), (-0.2794, -0.2794), (0.2794, -0.2794)],
              wheel_radius=0.0508, max_drive_speed=4.5, max_steer_rate=12.0)
PATH = Path([Bezier([[0.0, 0.0], [1.0, 0.0], [1.5, 1.0], [2.5, 1.0]])])
HEADING = SmoothstepHeading(0.0, 2.0, PATH.length)


@pytest.fixture(scope="module")
def run():
    return simulate(ROBOT, PATH, HEADING, dt=0.01)


def test_wrap_pi_is_in_minus_pi_to_pi():
    a = np.array([-7.0, -math.pi, -3.0, 0.0, 3.0, math.pi, 4.0, 10.0])
    w = wrap_pi(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    assert np.allclose(np.remainder(w - a + math.pi, 2 * math.pi) - math.pi, 0.0, atol=1e-15)
    assert w[1] == math.pi and w[5] == math.pi


def commanded_twists():
    """The closed loop of simulate written out (follower, kinematic plant), keeping each
    period's commanded body twist (WheelCommands.body_twist at the measured heading)."""
    follower = PathFollower(ROBOT, PATH, HEADING)
    plant = KinematicPlant(ROBOT)
    f0 = PATH.frame(0.0)
    pose = Pose2d(f0.x, f0.y, HEADING.evaluate(0.0).theta)
    state, twists = None, []
    while True:
        cmd = follower.update(pose, 0.01)
        state = state or PlantState(pose, cmd.angles, (0.0,) * 4)
        twists.append(tuple(cmd.body_twist(pose.theta)))
        if cmd.mode == "done":
            return np.array(twists)
        state = plant.step(state, cmd, 0.01)
        pose = state.pose


def test_trajectory_rows_replay_the_run(run, tmp_path):
    """Every row of the run, in order; pose as logged; chassis speeds the commanded body
    twists of the same loop run here step by step; module states the logged wheel commands,
    angles wrapped to (-pi, pi]."""
    out = write_trajectory(run, tmp_path / "trajectory.csv")
    with open(out) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == trajectory_columns(4)
    data = np.array(rows[1:], dtype=float)
    assert len(data) == len(run.data)
    np.testing.assert_array_equal(data[:, :4], run.data[:, :4])
    twists = commanded_twists()
    assert len(twists) == len(data)
    np.testing.assert_allclose(data[:, 4:7], twists, atol=1e-12)
    assert np.abs(data[:-1, 4:6]).max() > 1.0  # at speed
    np.testing.assert_array_equal(data[:, 7::2], run.wheel_columns("speed"))
    np.testing.assert_allclose(np.cos(data[:, 8::2]), np.cos(run.wheel_columns("phi")), atol=1e-12)
    np.testing.assert_allclose(np.sin(data[:, 8::2]), np.sin(run.wheel_columns("phi")), atol=1e-12)
    assert np.all(np.abs(data[:, 8::2]) <= math.pi)


def _streamed(path):
    """A log.csv at ``path`` written as steerpath run writes it, and a Recorder of about 20
    rows in memory feeding it."""
    log = StreamingLog(path, log_header(4))
    rec = Recorder(ROBOT, log_sink=lambda block, modes: log.write_text(log_text(block, modes, PATH, HEADING),
                                                                       len(block)), max_rows=20)
    return log, rec


def test_a_thinned_result_takes_every_row_from_its_log(tmp_path):
    log, rec = _streamed(tmp_path / "log.csv")
    r = simulate(ROBOT, PATH, HEADING, dt=0.01, recorder=rec)
    log.finish()
    assert r.stride > 1
    with pytest.raises(ValueError, match="log"):
        write_trajectory(r, tmp_path / "t.csv")
    out = write_trajectory(r, tmp_path / "t.csv", tmp_path / "log.csv")
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert len(data) == r.rows and data[-1, 0] == r.traversal_time


def test_module_states_are_wpilibs():
    """For commands of a run: WPILib's SwerveModuleState angle (Rotation2d radians) and
    speed; SwerveDrive4Kinematics.toChassisSpeeds of the states is steerpath's least-squares
    body twist of the same wheels (the conventions agree) and, up to the steering set-points'
    lag, the commanded body twist."""
    pytest.importorskip("wpimath")
    from wpimath.geometry import Rotation2d, Translation2d
    from wpimath.kinematics import SwerveDrive4Kinematics, SwerveModuleState

    kin = SwerveDrive4Kinematics(*(Translation2d(x, y) for x, y in ROBOT.wheels))
    follower = PathFollower(ROBOT, PATH, HEADING)
    pose = Pose2d(0.05, -0.03, 0.1)
    for _ in range(60):
        cmd = follower.update(pose, 0.01)
        states = module_states(cmd)
        wp = [SwerveModuleState(s.speed, Rotation2d(s.angle)) for s in states]
        for s, w, a in zip(states, wp, cmd.angles):
            assert -math.pi < s.angle <= math.pi
            assert math.remainder(s.angle - w.angle.radians(), 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
            assert w.speed == s.speed
            assert math.cos(s.angle - a) == pytest.approx(1.0, abs=1e-12)
        twist = cmd.body_twist(pose.theta)
        speeds = kin.toChassisSpeeds(tuple(wp))
        fk = ForwardKinematics(ROBOT.wheels).twist(cmd.wheels)
        assert (speeds.vx, speeds.vy, speeds.omega) == pytest.approx(tuple(fk), abs=1e-9)
        assert (speeds.vx, speeds.vy, speeds.omega) == pytest.approx(tuple(twist), abs=0.1)
        pose = pose.exp(twist, 0.01)


def test_streamed_from_the_log_it_is_the_in_memory_file(run, tmp_path, monkeypatch):
    """A thinned run's trajectory.csv, streamed block by block from its log.csv, is byte for
    byte the one written from the unthinned result of the same loop (every row in memory)."""
    monkeypatch.setattr(trajectory, "BLOCK", 16)
    log, rec = _streamed(tmp_path / "log.csv")
    thinned = simulate(ROBOT, PATH, HEADING, dt=0.01, recorder=rec)
    log.finish()
    assert thinned.stride > 1 and thinned.rows == run.rows > 4 * trajectory.BLOCK
    full = write_trajectory(run, tmp_path / "full.csv")
    streamed = write_trajectory(thinned, tmp_path / "streamed.csv", tmp_path / "log.csv")
    assert streamed.read_bytes() == full.read_bytes()


def _long_log(folder, rows: int, source) -> FilePath:
    """A log.csv of ``rows`` rows: the rows of the run ``source`` repeated."""
    f = folder / f"log{rows}.csv"
    body = log_text(source.data, source.modes, source.path, source.heading)
    reps, extra = divmod(rows, len(source.data))
    f.write_text(",".join(log_header(4)) + "\n" + body * reps + "".join(body.splitlines(True)[:extra]))
    return f


def test_streaming_memory_stays_flat(run, tmp_path, monkeypatch):
    """Peak memory (tracemalloc) writing 40,000 rows from a log is within 1.5 times that of
    4,000 rows: the log is read BLOCK (here 256) rows at a time, not whole."""
    import tracemalloc
    from types import SimpleNamespace

    monkeypatch.setattr(trajectory, "BLOCK", 256)
    peaks = {}
    for rows in (4_000, 40_000):
        log = _long_log(tmp_path, rows, run)
        thinned = SimpleNamespace(robot=ROBOT, path=PATH, stride=2, data=run.data[::2])
        tracemalloc.start()
        out = write_trajectory(thinned, tmp_path / f"t{rows}.csv", log)
        peaks[rows] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        with open(out) as fh:
            assert sum(1 for _ in fh) == rows + 1
    assert peaks[40_000] < 1.5 * peaks[4_000], peaks


def test_a_stop_abandons_the_file(run, tmp_path, monkeypatch):
    """should_stop() true before the second block: None, and nothing left in the folder."""
    monkeypatch.setattr(trajectory, "BLOCK", 16)
    asked = []
    assert write_trajectory(run, tmp_path / "t.csv", should_stop=lambda: asked.append(1) or len(asked) > 1) is None
    assert len(asked) == 2 and list(tmp_path.iterdir()) == []


def test_cli_writes_the_trajectory(tmp_path):
    """The PathPlanner example with --trajectory: every log row's t and pose; without the
    flag no trajectory.csv."""
    example = str(FilePath(__file__).resolve().parents[1] / "examples" / "pathplanner_route.toml")
    assert main(["run", example, "--out", str(tmp_path / "o"), "--trajectory"]) == 0
    log = np.loadtxt(tmp_path / "o" / "log.csv", delimiter=",", skiprows=1, usecols=range(4))
    traj = np.loadtxt(tmp_path / "o" / "trajectory.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(traj[:, :4], log[:, :4])
    assert main(["run", example, "--out", str(tmp_path / "p")]) == 0
    assert not (tmp_path / "p" / "trajectory.csv").exists()
