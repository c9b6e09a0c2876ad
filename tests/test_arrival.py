"""Done means the robot is there (issue 10, items 1 and 2).

The follower's ``finished`` and a run's ``reached_end`` (exit 0) hold only once the target
stands on the path end and the robot is within [sim] position_tolerance / heading_tolerance
of the end pose; the target waits on every stop where the robot halts (a corner, the end)
until the robot has arrived, and between stops the s_dot law's own leash keeps it at most
cos(sigma) / k1 ahead. Checked in robot loops that hold the robot (an e-stop, a stall), from
far starts, at the t_max edge, and from the command line.
"""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from steerpath import (ConstantHeading, Gains, KinematicPlant, Line, Mode, PathFollower, PlantState, Pose2d, Robot,
                       simulate)
from steerpath import Path as SPath
from steerpath.analysis import command_accelerations, measured_bound_ratios
from steerpath.scenario import ScenarioError, load_scenario, parse_scenario

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
ROBOT = Robot(IMORO, 0.105, 0.05, 0.4)
CORNER = (1.0, 0.0)


def corner_path() -> SPath:
    """1 m along x, a 90 degree corner, 1 m along y."""
    return SPath([Line((0.0, 0.0), CORNER), Line(CORNER, (1.0, 1.0))])


def loop(follower: PathFollower, start: Pose2d, dt: float, periods: int, held=lambda k, pose: False):
    """A robot loop over the kinematic plant: ``held(k, pose)`` True freezes the robot for
    period k (an e-stop or a stall: the commands are computed, the robot does not move).
    Returns the poses at every period start, the commands and the target s per period."""
    plant, state, pose = KinematicPlant(follower.robot), None, start
    poses, commands = [], []
    for k in range(periods):
        poses.append(pose)
        cmd = follower.update(pose, dt)
        commands.append(cmd)
        if follower.finished:
            break
        state = state or PlantState(pose, cmd.angles, (0.0,) * follower.robot.n_wheels)
        if held(k, pose):
            state = PlantState(pose, cmd.angles, (0.0,) * follower.robot.n_wheels)  # the wheels at rest, held
        else:
            state = plant.step(state, cmd, dt)
            pose = state.pose
    return poses, commands


def distance_to(poses, point) -> np.ndarray:
    xy = np.array([(p.x, p.y) for p in poses])
    return np.hypot(xy[:, 0] - point[0], xy[:, 1] - point[1])


def test_a_robot_held_before_a_corner_keeps_its_target_there_and_takes_the_corner_on_release():
    """Held 0.3 m before the corner for 20 s (the issue's case): the target waits on the
    corner, the robot then drives to it, re-orients there and follows the second line; it
    finishes only at the end. With arrival off (today's rule) the target runs round the
    corner without the robot, and the robot cuts it by several centimetres."""
    dt = 0.01
    window = {}

    def held(k, pose):
        if "from" not in window and pose.x >= 0.7:
            window["from"] = k
        return "from" in window and k < window["from"] + 2000

    results = {}
    for arrival in (True, False):
        window.clear()
        f = PathFollower(ROBOT, corner_path(), ConstantHeading(0.0), arrival=arrival)
        poses, commands = loop(f, Pose2d(0.0, 0.0, 0.0), dt, 20000, held)
        results[arrival] = (f, poses, commands, window["from"])
    f, poses, commands, k0 = results[True]
    s = np.array([c.path_parameter for c in commands])
    assert s[k0:k0 + 2000].max() <= 1.0 + 1e-12              # the target waited on the corner
    assert distance_to(poses, CORNER).min() <= f.position_tolerance  # the robot went there
    assert f.finished and distance_to(poses[-1:], (1.0, 1.0))[0] <= f.position_tolerance
    assert any(c.mode == Mode.REORIENT for c in commands)
    assert all(np.all(np.isfinite(c.speeds)) for c in commands)
    _, old_poses, _, _ = results[False]
    assert distance_to(old_poses, CORNER).min() > 0.05      # the old rule cut the corner


def test_the_target_keeps_a_held_robot_on_a_leash_of_cos_sigma_over_k1():
    """A robot held at the start of a 5 m line while update() runs on: the target stops where
    ks = k1 xe + cos(sigma) reaches 0, i.e. xe = -1 / k1 on the path (sigma = 0), never
    beyond; finished stays False and every command is finite."""
    for k1 in (1.0, 3.0):
        f = PathFollower(ROBOT, SPath([Line((0.0, 0.0), (5.0, 0.0))]), ConstantHeading(0.0), Gains(k1, 0.6, 3.0, 0.05))
        s = []
        for _ in range(20000):
            c = f.update(Pose2d(0.0, 0.0, 0.0), 0.01)
            s.append(c.path_parameter)
            assert np.all(np.isfinite(c.speeds)) and np.all(np.isfinite(c.steer_rates))
        assert max(s) <= 1.0 / k1 + 1e-12
        assert s[-1] == pytest.approx(1.0 / k1, rel=1e-3)
        assert not f.finished


def test_a_robot_held_short_of_the_end_never_finishes():
    """Held 0.2 m before the end of a 1 m line: the target waits on the end, ``finished``
    stays False for as long as the robot is held, and turns True once it is released and
    has arrived."""
    f = PathFollower(ROBOT, SPath([Line((0.0, 0.0), (1.0, 0.0))]), ConstantHeading(0.0))
    poses, commands = loop(f, Pose2d(0.0, 0.0, 0.0), 0.01, 6000, lambda k, pose: pose.x >= 0.8 and k < 5000)
    held_commands = [c for k, c in enumerate(commands) if k < 5000 and poses[k].x >= 0.8]
    assert len(held_commands) > 1000 and all(c.mode != Mode.DONE for c in held_commands)
    assert f.finished
    assert distance_to(poses[-1:], (1.0, 0.0))[0] <= f.position_tolerance


@pytest.mark.parametrize("accel", [False, True])
def test_a_far_start_converges_to_the_end_pose(accel):
    """A start at (20, 20) for a 10 m line (the issue's case: it used to end 22 m off with
    exit 0): the robot drives there, every command within the bounds, and ends within the
    tolerances, with and without acceleration bounds."""
    robot = dataclasses.replace(ROBOT, max_drive_accel=0.05, max_steer_accel=0.5) if accel else ROBOT
    path = SPath([Line((0.0, 0.0), (10.0, 0.0))])
    res = simulate(robot, path, ConstantHeading(0.0), start=Pose2d(20.0, 20.0, 0.0), t_max=3000.0)
    summary = res.summary()
    assert res.reached_end and res.modes[-1] == Mode.DONE
    assert summary["final_position_error"] <= 0.01 and summary["final_heading_error"] <= 0.02
    assert np.abs(res.wheel_columns("speed")).max() <= robot.max_drive_speed * (1 + 1e-9)
    assert np.abs(res.wheel_columns("steer_rate")).max() <= robot.max_steer_rate * (1 + 1e-9)
    assert measured_bound_ratios(res)["drive"] <= 1.01
    if accel:
        drive, steer = command_accelerations(res)
        assert drive.max() <= robot.max_drive_accel * (1 + 1e-9)
        assert steer.max() <= robot.max_steer_accel * (1 + 1e-9)


def test_only_the_heading_off_at_the_end_is_turned_on_the_spot():
    """A 0.3 m line started 6 cm to the side and 0.3 rad off: at the end the position is
    within the tolerance but the heading is not; the robot turns on the spot there (and only
    there) and ends within both tolerances."""
    path = SPath([Line((0.0, 0.0), (0.3, 0.0))])
    res = simulate(ROBOT, path, ConstantHeading(0.0), start=Pose2d(0.0, 0.06, 0.3), t_max=100.0)
    s = res.column("s")
    spot = np.array([m == Mode.SPOT_TURN for m in res.modes])
    assert spot.any() and np.all(s[spot] == path.length)
    summary = res.summary()
    assert res.reached_end and summary["final_heading_error"] <= 0.02 and summary["final_position_error"] <= 0.01


def test_the_t_max_edge_is_not_reported_as_the_end():
    """A 1 s path (0.05 m at 0.05 m/s) with t_max = 0.99 s: the last period is planned but
    never run, so the end is not reached (it used to say so, 10 mm short); with t_max = 2 s
    it is."""
    path = SPath([Line((0.0, 0.0), (0.05, 0.0))])
    short = simulate(ROBOT, path, ConstantHeading(0.0), dt=0.01, t_max=0.99)
    assert not short.reached_end
    assert short.summary()["final_position_error"] > 0.0
    assert simulate(ROBOT, path, ConstantHeading(0.0), dt=0.01, t_max=2.0).reached_end


def test_reached_end_checks_the_true_pose_against_the_tolerances():
    """A controller that finishes with the robot off the end (a baseline that stops when its
    target does): ``reached_end`` is False; with tolerances loose enough it is True."""
    from steerpath.baselines import ConstantSpeedFollower

    path = SPath([Line((0.0, 0.0), (0.3, 0.0))])
    start = Pose2d(0.0, 0.06, 0.3)
    runs = {}
    for tol in (0.01, 1.0):
        ctrl = ConstantSpeedFollower(ROBOT, path, ConstantHeading(0.0), speed=0.05)
        runs[tol] = simulate(ROBOT, path, ConstantHeading(0.0), start=start, t_max=100.0, controller=ctrl,
                             position_tolerance=tol, heading_tolerance=tol)
        assert runs[tol].modes[-1] == Mode.DONE
    assert runs[0.01].summary()["final_heading_error"] > 0.02
    assert not runs[0.01].reached_end and runs[1.0].reached_end


SCENARIO = """name = "t"
[robot]
wheels = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
wheel_radius = 0.105
max_drive_speed = 0.05
max_steer_rate = 0.4
[[path]]
type = "line"
to = [0.05, 0.0]
[heading]
type = "constant"
value = 0.0
[sim]
dt = 0.01
t_max = T_MAX
"""


def test_scenario_tolerances_are_read_checked_and_kept_only_when_given():
    base = parse_scenario(SCENARIO.replace("T_MAX", "2.0"))
    assert (base.position_tolerance, base.heading_tolerance) == (0.01, 0.02)
    assert "position_tolerance" not in base.spec["sim"]
    given = parse_scenario(SCENARIO.replace("T_MAX", "2.0") + "position_tolerance = 0.05\nheading_tolerance = 0.1\n")
    assert (given.position_tolerance, given.heading_tolerance) == (0.05, 0.1)
    assert parse_scenario(given.to_toml()) == given
    for bad in ("position_tolerance = -1.0", "heading_tolerance = 0.0", "position_tolerance = nan",
                'heading_tolerance = "x"', "position_tolerance = 1e9"):
        with pytest.raises(ScenarioError) as err:
            parse_scenario(SCENARIO.replace("T_MAX", "2.0") + bad + "\n")
        assert "sim." + bad.split(" ")[0] in str(err.value)


def test_the_command_line_exits_3_at_the_t_max_edge_and_0_with_time_enough(tmp_path):
    codes = {}
    for t_max in ("0.99", "2.0"):
        f = tmp_path / f"edge_{t_max}.toml"
        f.write_text(SCENARIO.replace("T_MAX", t_max))
        out = tmp_path / f"out_{t_max}"
        proc = subprocess.run([sys.executable, "-m", "steerpath.cli", "run", str(f), "--out", str(out), "--no-figures"],
                              capture_output=True, text=True)
        codes[t_max] = proc.returncode
        summary = json.loads((out / "summary.json").read_text())
        assert summary["reached_end"] is (proc.returncode == 0)
        assert "Traceback" not in proc.stderr
    assert codes == {"0.99": 3, "2.0": 0}


def test_far_start_on_the_command_line_is_honest(tmp_path):
    """A start 28 m off a 10 m line with too little time: exit 3, the real final error in
    summary.json (it used to exit 0 'end reached' with a 22 m error)."""
    text = (SCENARIO.replace("to = [0.05, 0.0]", "to = [10.0, 0.0]").replace("T_MAX", "5.0")
            + "\n[start]\npose = [20.0, 20.0, 0.0]\n")
    f = tmp_path / "far.toml"
    f.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "steerpath.cli", "run", str(f), "--out", str(tmp_path / "o"),
                           "--no-figures"], capture_output=True, text=True)
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert proc.returncode == 3 and summary["reached_end"] is False
    assert summary["final_position_error"] > 10.0
    assert math.isfinite(summary["final_position_error"])


def test_an_arrival_under_pose_noise_keeps_the_acceleration_bounds():
    """bezier_spin with acceleration bounds and 2 mm / 2 mrad of pose noise: the target lands
    on the end with the robot 36 mm and 0.11 rad off and the wheels still rolling; they come
    to rest at their bounds before the approach starts (it had stopped them in a period,
    5.9x the drive bound), and the robot arrives."""
    from steerpath import Faults
    from steerpath.scenario import load_scenario

    sc = load_scenario(Path(__file__).resolve().parents[1] / "examples" / "bezier_spin.toml")
    robot = dataclasses.replace(sc.robot, max_drive_accel=0.05, max_steer_accel=0.5)
    res = simulate(robot, sc.path, sc.heading, sc.gains, faults=Faults(position_noise=0.002, heading_noise=0.002, seed=5),
                   t_max=600.0)
    drive, steer = command_accelerations(res)
    assert drive.max() <= robot.max_drive_accel * (1 + 1e-9)
    assert steer.max() <= robot.max_steer_accel * (1 + 1e-9)
    landed = int(np.argmax(res.column("s") >= sc.path.length))
    assert np.hypot(*res.data[landed, 7:9]) > 0.02            # it landed with the robot off
    assert res.reached_end and res.summary()["final_position_error"] <= 0.01


def test_simulate_drives_a_plant_of_ones_own():
    """simulate(plant=...): a plant whose wheels roll 20 % slower than commanded (worn
    tyres): the log's poses are its steps (recomputed here from the logged commands), the
    run takes longer than on the kinematic plant, and the robot still arrives."""

    class Slipping:
        def __init__(self, robot):
            self.inner = KinematicPlant(robot)

        def step(self, state, command, dt):
            return self.inner.step(state, command._replace(speeds=tuple(0.8 * v for v in command.speeds)), dt)

    path = SPath([Line((0.0, 0.0), (0.5, 0.0))])
    plant = Slipping(ROBOT)
    res = simulate(ROBOT, path, ConstantHeading(0.0), t_max=200.0, plant=plant)
    clean = simulate(ROBOT, path, ConstantHeading(0.0), t_max=200.0)
    assert res.reached_end and res.traversal_time > 1.1 * clean.traversal_time
    d, n = res.data, ROBOT.n_wheels
    state = PlantState(Pose2d(*d[0, 1:4]), tuple(d[0, 11:11 + n]), (0.0,) * n)
    from steerpath import WheelCommands
    for k in range(5):
        row = d[k]
        cmd = WheelCommands(tuple(row[11:11 + n]), tuple(row[11 + n:11 + 2 * n]), tuple(row[11 + 2 * n:]), row[5],
                            0.0, row[6], row[4], None, res.modes[k])
        state = plant.step(state, cmd, res.dt)
        assert tuple(state.pose) == pytest.approx(tuple(d[k + 1, 1:4]), abs=1e-12)
    with pytest.raises(Exception, match="plant"):
        simulate(ROBOT, path, ConstantHeading(0.0), plant=object())


def run_with_stop(robot, stop_at: float, resume_at: float, immediate: bool, dt: float = 0.01):
    """A loop on a 2 m line with a corner: stop() at ``stop_at`` s, resume() at ``resume_at``."""
    path = SPath([Line((0.0, 0.0), (1.0, 0.0)), Line((1.0, 0.0), (1.0, 1.0))])
    f = PathFollower(robot, path, ConstantHeading(0.0))
    plant, state, pose = KinematicPlant(robot), None, Pose2d(0.0, 0.0, 0.0)
    poses, commands = [], []
    for k in range(40000):
        t = k * dt
        if abs(t - stop_at) < dt / 2:
            f.stop(immediate)
        if abs(t - resume_at) < dt / 2:
            f.resume()
        poses.append(pose)
        commands.append(f.update(pose, dt))
        if f.finished:
            break
        state = plant.step(state or PlantState(pose, commands[-1].angles, (0.0,) * robot.n_wheels), commands[-1], dt)
        pose = state.pose
    return f, poses, commands


@pytest.mark.parametrize("accel, immediate", [(True, False), (True, True), (False, False)])
def test_stop_holds_the_robot_and_resume_goes_on_to_the_end(accel, immediate):
    """stop() at 8 s (0.4 m along), resume() at 14 s. With acceleration bounds the robot
    brakes at them (every command within the drive and steering accelerations), else at
    once; stop(immediate=True), an e-stop, zeroes every speed and rate in the next command
    (the plant's wheels, bounded like the robot's, then run down). Held, the robot does not
    move and stays on the path; after resume() it arrives."""
    from steerpath.analysis import command_steps

    robot = dataclasses.replace(ROBOT, max_drive_accel=0.05, max_steer_accel=0.5) if accel else ROBOT
    f, poses, commands = run_with_stop(robot, 8.0, 14.0, immediate)
    modes = [c.mode for c in commands]
    first = modes.index(Mode.STOPPED)
    if immediate or not accel:
        assert first == 800 and commands[800].speeds == (0.0,) * 4 and commands[800].steer_rates == (0.0,) * 4
    else:
        assert 800 < first < 800 + 200  # braked within 2 s (0.05 m/s at 0.05 m/s^2: about 1 s)
    held = [k for k, m in enumerate(modes) if m == Mode.STOPPED]
    assert held[-1] == 1399 and held == list(range(first, 1400))
    xy = np.array([(p.x, p.y) for p in poses])
    # at rest: at once without acceleration bounds; with them the plant's wheels (which keep
    # the same bounds) run down after the last moving command, within 1.5 s
    settle = first + 1 if not accel else first + 150
    assert np.ptp(xy[settle:1400], axis=0).max() < 1e-12
    assert np.abs(xy[800:1400, 1]).max() < 1e-3  # on the path (y = 0) while braking and held
    assert f.finished and math.hypot(poses[-1].x - 1.0, poses[-1].y - 1.0) <= f.position_tolerance
    if accel:
        t = 0.01 * np.arange(len(commands))
        speeds = np.array([c.speeds for c in commands])
        rates = np.array([c.steer_rates for c in commands])
        steps_drive, steps_steer = command_steps(t, speeds), command_steps(t, rates)
        skip = np.zeros(len(t), dtype=bool)
        if immediate:
            skip[800] = True  # the e-stop period itself ignores the bounds, by design
        assert steps_drive[~skip].max() <= robot.max_drive_accel * (1 + 1e-9)
        assert steps_steer[~skip].max() <= robot.max_steer_accel * (1 + 1e-9)


def test_stop_during_a_corner_manoeuvre_holds_after_the_one_under_way():
    """tangent_corner with acceleration bounds: stop() in the first period of the corner's
    re-orientation (the set-up for its spot turn). The re-orientation is finished and the
    robot held at rest, mode stopped, with the spot turn still to come (it used to run the
    spot turn and the re-orientation after it, 16 s more, before stopping); after resume()
    the rest of the sequence runs and the robot arrives."""
    sc = load_scenario(EXAMPLES / "tangent_corner.toml")
    robot = dataclasses.replace(sc.robot, max_drive_accel=0.05, max_steer_accel=0.5)
    f = PathFollower(robot, sc.path, sc.heading, sc.gains)
    plant, state = KinematicPlant(robot), None
    f0 = sc.path.frame(0.0)
    pose = Pose2d(f0.x, f0.y, sc.heading.evaluate(0.0, f0).theta)
    modes, asked, held = [], None, None
    for k in range(40000):
        c = f.update(pose, 0.01)
        modes.append(c.mode)
        if asked is None and c.mode == Mode.REORIENT:
            f.stop()
            asked = k
        if held is None and f.stopped:
            held = k
            assert [m.kind for m in f.state.manoeuvres] == ["spot_turn"]
        if held is not None and k == held + 100:
            f.resume()
        if f.finished:
            break
        state = plant.step(state or PlantState(pose, c.angles, (0.0,) * robot.n_wheels), c, 0.01)
        pose = state.pose
    assert asked is not None and held is not None
    assert set(modes[asked:held]) == {Mode.REORIENT} and Mode.SPOT_TURN not in modes[:held + 1]
    assert modes[held + 1:held + 100] == [Mode.STOPPED] * 99
    assert Mode.SPOT_TURN in modes[held + 100:] and f.finished
