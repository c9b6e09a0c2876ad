"""The MuJoCo plant (the `sim` extra): the model generated from the robot, a short scenario
beside the kinematic plant (time, tracking, joint-measured bounds), odometry feedback, the
plant's lag and the controller told of it, the [plant] table and the command line without
the extra."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="the sim extra (mujoco-core) is not installed")

from steerpath import Robot  # noqa: E402
from steerpath.cli import main  # noqa: E402
from steerpath.commands import Mode, TrackingErrors, WheelCommands  # noqa: E402
from steerpath.geometry import Pose2d  # noqa: E402
from steerpath.physics import MujocoPlant, robot_mjcf  # noqa: E402
from steerpath.plant import PlantState  # noqa: E402
from steerpath.scenario import ScenarioError, parse_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ROUTE = """
name = "physics-route"
[robot]
wheels = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
wheel_radius = 0.105
max_drive_speed = 0.2
max_steer_rate = 1.0
[[path]]
type = "line"
to = [1.5, 0.0]
[[path]]
type = "arc"
radius = 0.8
angle = 1.2
[[path]]
type = "arc"
radius = 0.6
angle = -1.0
[heading]
type = "smoothstep"
from = 0.0
to = 1.0
[start]
pose = [-0.05, 0.04, 0.1]
"""
PLANT = '\n[plant]\ntype = "mujoco"\n'


def _late_cross_track(result, after: float = 1.0) -> float:
    """Largest |ye| [m] once Q has travelled ``after`` metres."""
    x, y = result.column("x"), result.column("y")
    d = np.r_[0.0, np.cumsum(np.hypot(np.diff(x), np.diff(y)))]
    return float(np.nanmax(np.abs(result.column("ye")[d > after])))


@pytest.fixture(scope="module")
def runs():
    kin = parse_scenario(ROUTE, "route.toml").run()
    phys = parse_scenario(ROUTE + PLANT, "route.toml").run()
    return kin, phys


def test_model_has_a_steering_and_a_drive_joint_per_wheel():
    """A three-wheeled robot: 3 steering hinges about z at the wheel positions, 3 drive hinges
    about the axle, 6 velocity servos clipped at the robot's limits (drive in rad/s)."""
    robot = Robot([(0.4, 0.0), (-0.2, 0.3), (-0.2, -0.3)], 0.08, 1.5, 3.0)
    m = mujoco.MjModel.from_xml_string(robot_mjcf(robot))
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    assert names == ["x", "y", "z", "yaw", "steer_1", "drive_1", "steer_2", "drive_2", "steer_3", "drive_3"]
    for i, (x, y) in enumerate(robot.wheels):
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"steer_{i + 1}")
        assert tuple(m.body_pos[body][:2]) == (x, y)
        assert tuple(m.jnt_axis[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"drive_{i + 1}")]) == (0, 1, 0)
        geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"wheel_{i + 1}")
        assert m.geom_size[geom][0] == 0.08 and m.geom_condim[geom] == 3
    assert m.nu == 6
    np.testing.assert_allclose(m.actuator_ctrlrange[0::2], [[-3.0, 3.0]] * 3)
    np.testing.assert_allclose(m.actuator_ctrlrange[1::2], [[-1.5 / 0.08, 1.5 / 0.08]] * 3)


def test_held_still_it_stays_put():
    """Zero commands for a second: the robot rests on the floor where it was placed."""
    robot = Robot([(0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2)], 0.1, 0.5, 2.0)
    plant = MujocoPlant(robot)
    rest = WheelCommands((0.3,) * 4, (0.0,) * 4, (0.0,) * 4, 0.0, 0.0, 0.0, 0.0, TrackingErrors(0, 0, 0, 0), Mode.DONE)
    state = PlantState(Pose2d(1.0, -2.0, 0.5), (0.3,) * 4, (0.0,) * 4)
    for _ in range(100):
        state = plant.step(state, rest, 0.01)
    assert abs(state.pose.x - 1.0) < 1e-6 and abs(state.pose.y + 2.0) < 1e-6 and abs(state.pose.theta - 0.5) < 1e-6
    assert max(abs(a - 0.3) for a in state.wheel_angles) < 1e-6


def test_a_period_is_simulated_whole():
    """Driving straight at 0.2 m/s for 1 s in periods of 10 ms and of 12.5 ms (no whole number
    of 1 ms steps; simulating 12 of them would lose 4 %): both cover the same 0.2 m, less the
    same spin-up of the servos (under 2 %)."""
    robot = Robot([(0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2)], 0.1, 0.5, 2.0)
    go = WheelCommands((0.0,) * 4, (0.2,) * 4, (0.0,) * 4, 0.2, 0.0, 0.0, 0.0, TrackingErrors(0, 0, 0, 0), Mode.TRACK)
    covered = []
    for dt in (0.01, 0.0125):
        plant = MujocoPlant(robot)
        state = PlantState(Pose2d(0.0, 0.0, 0.0), (0.0,) * 4, (0.0,) * 4)
        for _ in range(round(1.0 / dt)):
            state = plant.step(state, go, dt)
        covered.append(state.pose.x)
        assert 0.196 <= state.pose.x <= 0.2 and abs(state.pose.y) < 1e-4
    assert abs(covered[0] - covered[1]) < 5e-4


def test_beside_the_kinematic_plant(runs):
    """Time within 1 %, cross-track error after the first metre within 1.2x the kinematic
    one + 0.5 mm, the joints' own rates within 1.01x their bounds, and the end reached."""
    kin, phys = runs
    k, p = kin.summary(), phys.summary()
    assert p["reached_end"] and k["reached_end"]
    assert abs(p["traversal_time"] / k["traversal_time"] - 1.0) <= 0.01
    assert _late_cross_track(phys) <= 1.2 * _late_cross_track(kin) + 5e-4
    assert p["plant"] == "mujoco" and 0.9 < p["joint_max_drive_ratio"] <= 1.01
    assert p["joint_max_steer_ratio"] <= 1.01
    assert 0.0 < p["rms_slip_speed"] < 0.01 and p["max_slip_speed"] < 0.2


def test_joint_ratios_are_measured_not_copied(runs):
    """The summary's joint ratios come from the physics steps: recomputed from the plant's
    per-period trace they agree, and they differ from the commanded ratios."""
    sc = parse_scenario(ROUTE + PLANT, "route.toml")
    from steerpath.sim import simulate

    plant = MujocoPlant(sc.robot)
    res = simulate(sc.robot, sc.path, sc.heading, sc.gains, sc.start, sc.dt, sc.t_max, plant=plant)
    s = plant.summary()
    assert s["joint_max_steer_ratio"] == max(tr[1] for tr in plant.trace)
    assert s["joint_max_drive_ratio"] == max(tr[2] for tr in plant.trace)
    assert len(plant.trace) == res.steps
    assert s["joint_max_drive_ratio"] != res.summary()["max_drive_ratio"]


def test_odometry_feedback_drifts_and_says_so(tmp_path):
    text = ROUTE + PLANT + 'feedback = "odometry"\n'
    res = parse_scenario(text, "route.toml").run()
    s = res.summary()
    assert s["feedback"] == "odometry" and 0.0 < s["odometry_drift"] < 0.05
    # the controller followed the odometry: the true final pose is off by about the drift
    assert s["final_position_error"] <= s["odometry_drift"] + 0.011


def test_acceleration_bounds_hold_at_the_joints():
    """With drive and steering acceleration bounds the servos ramp: the joints' per-period
    rate changes stay within 1.02x the bounds (the FRC example on MuJoCo)."""
    text = (ROOT / "examples" / "frc_accel.toml").read_text().replace(
        'file = "paths/', f'file = "{ROOT / "examples" / "paths"}/') + PLANT
    s = parse_scenario(text, "frc.toml").run().summary()
    assert s["reached_end"]
    for key in ("joint_max_drive_ratio", "joint_max_steer_ratio", "joint_max_drive_accel_ratio",
                "joint_max_steer_accel_ratio"):
        assert s[key] <= 1.02, (key, s[key])


@pytest.mark.parametrize("dt", [0.01, 0.02])
def test_the_plants_lag_is_the_measured_one(dt):
    """With acceleration bounds the drives ramp over the period: driven straight through a
    4 m/s^2 ramp to 2 m/s, the robot trails the integral of the commanded speed (the
    kinematic plant's motion) by v lag(dt), lag(dt) = dt / 2, up to the servos' own lag
    (1.8 ms measured; at most the drive servo's time constant, armature / gain = 2.5 ms);
    without such bounds lag() is 0, and the trail that of the servos behind the speed's steps
    (2.6 ms measured at 10 ms periods, under the half period a ramp would take; at 20 ms
    each 0.08 m/s step slips the wheels and the trail is 4.0 ms: not a lag of the plant's
    own). The steering delay is the lag."""
    for accel in (9.0, None):
        robot = Robot([(0.28, 0.28), (-0.28, 0.28), (-0.28, -0.28), (0.28, -0.28)], 0.0508, 4.5, 10.0,
                      max_drive_accel=accel)
        plant = MujocoPlant(robot)
        state, commanded, v = PlantState(Pose2d(0.0, 0.0, 0.0), (0.0,) * 4, (0.0,) * 4), 0.0, 0.0
        for k in range(round(0.8 / dt)):
            v = min(v + 4.0 * dt, 2.0)
            go = WheelCommands((0.0,) * 4, (v,) * 4, (0.0,) * 4, v, 0.0, 0.0, 0.0, TrackingErrors(0, 0, 0, 0),
                               Mode.TRACK)
            state = plant.step(state, go, dt)
            commanded += v * dt
        trail = (commanded - state.pose.x) / v
        assert plant.lag(dt) == plant.steering_delay(dt) == (0.5 * dt if accel else 0.0)
        servo = plant.params.drive_armature / plant.params.drive_gain
        if accel:
            assert 0.0 < trail - plant.lag(dt) < servo, trail
        elif dt == 0.01:
            assert 0.0 < trail < 0.5 * dt, trail


def test_told_its_lag_the_robot_is_on_time_and_on_the_path():
    """The FRC example (20 ms periods, 9 m/s^2 drives, 4 m/s) on MuJoCo, on carpet (friction
    1.2, FRC treads): told the plant's lag (the defaults: latency and steering delay half a
    period), T is the kinematic plant's within 1 % and the robot lands on the end, 0.68 mm off
    the path at most after the first metre (measured; 0.19 mm on the kinematic plant). Not
    told (``latency = 0``, the steering still delayed), it runs past the end by the half
    period's 4 cm and comes back (T 18 % longer measured, 45 mm off the path); with its
    steering not delayed (``steering_delay = 0``) each wheel points where its ramping speed is
    to be half a period later and slips sideways: 10 mm off the path (and T 18 % longer). Told
    neither: 2.5 mm, T 14 % longer (benchmarks/RESULTS.md). At friction 1.0 the ground cannot push the chassis at the
    10.6 m/s^2 (1.08 g) its S-curve asks for two periods: the wheels slide, 1.85 mm off."""
    text = (ROOT / "examples" / "frc_accel.toml").read_text()
    carpet = PLANT + "friction = 1.2\n"
    with_keys = lambda keys: text.replace("[robot]", f"[controller]\n{keys}\n\n[robot]") + carpet  # noqa: E731
    kin = parse_scenario(text, "frc.toml").run()
    told = parse_scenario(text + carpet, "frc.toml").run()
    untold = parse_scenario(with_keys("latency = 0.0"), "frc.toml").run()
    undelayed = parse_scenario(with_keys("steering_delay = 0.0"), "frc.toml").run()
    slippery = parse_scenario(text + PLANT + "friction = 1.0\n", "frc.toml").run()
    s = told.summary()
    assert s["latency"] == s["steering_delay"] == 0.01
    assert "latency" not in untold.summary() and "steering_delay" not in undelayed.summary()
    assert told.reached_end and abs(told.traversal_time / kin.traversal_time - 1.0) <= 0.01
    # 0.683 mm measured, issue 13 allows 1.2 x 0.187 + 0.5 = 0.724 mm (benchmarks/RESULTS.md); the
    # test keeps room for another machine's MuJoCo arithmetic, and fails at friction 1.0's 1.85 mm
    assert _late_cross_track(told) < 1e-3
    assert untold.traversal_time >= 1.05 * kin.traversal_time
    assert _late_cross_track(undelayed) > 2.0 * _late_cross_track(told) + 2e-3
    assert slippery.reached_end and _late_cross_track(slippery) > 2.0 * _late_cross_track(told)


def test_a_pose_jump_moves_the_physical_robot():
    """A pose-jump fault moves the robot (docs/scenario.md, [faults]): on MuJoCo as on the
    kinematic plant the chassis stays where it was put, 2 cm to the side, and the follower
    steers it back from there (the physics keeps its own state: it is moved, not reset)."""
    text = ROUTE.replace("[start]\npose = [-0.05, 0.04, 0.1]\n", "") + "[faults]\npose_jumps = [[1.0, 0.0, 0.02, 0.0]]\n"
    ys = []
    for extra in ("", PLANT):
        res = parse_scenario(text + extra, "jump.toml").run()
        k = int(np.searchsorted(res.column("t"), 1.0 - 1e-9))
        ys.append(res.column("y")[k - 1:k + 4])
        assert res.summary()["reached_end"]
    kinematic, physics = ys
    assert kinematic[1] - kinematic[0] == pytest.approx(0.02, abs=1e-3)
    assert np.max(np.abs(physics - kinematic)) < 1e-3, (kinematic, physics)


@pytest.mark.parametrize("table, key, expected", [
    ('[plant]\ntype = "physx"\n', "plant.type", 'one of "kinematic", "mujoco"'),
    ('[plant]\nmass = 10.0\n', "plant.mass", 'type = "mujoco" beside it'),
    ('[plant]\ntype = "mujoco"\nfeedback = "gps"\n', "plant.feedback", 'one of "truth", "odometry"'),
    ('[plant]\ntype = "mujoco"\ntimestep = 0.05\n', "plant.timestep", "[1e-05, 0.01]"),
    ('[plant]\ntype = "mujoco"\nmass = -1.0\n', "plant.mass", "> 0"),
    ('[plant]\ntype = "mujoco"\ntimestep = 0.008\n[sim]\ndt = 0.005\n', "plant.timestep", "at most sim.dt"),
])
def test_plant_table_is_checked(table, key, expected):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(ROUTE + table, "route.toml")
    assert info.value.key == key and expected in str(info.value)


def test_plant_table_round_trips():
    sc = parse_scenario(ROUTE + PLANT + "mass = 35.0\nfriction = 0.9\n", "route.toml")
    again = parse_scenario(sc.to_toml(), "again.toml")
    assert again == sc and again.physics.mass == 35.0 and again.physics.friction == 0.9
    assert parse_scenario(ROUTE, "r.toml").spec.get("plant") is None  # absent: as before


def test_cli_runs_it_and_refuses_it_without_the_extra(tmp_path):
    f = tmp_path / "route.toml"
    f.write_text(ROUTE.replace('to = [1.5, 0.0]', 'to = [0.3, 0.0]') + PLANT)
    assert main(["run", str(f), "--out", str(tmp_path / "o"), "--no-figures"]) == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["plant"] == "mujoco" and "joint_max_steer_ratio" in s and "max_slip_speed" in s
    code = f"""
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "mujoco":
            raise ModuleNotFoundError(name, name=name)
sys.meta_path.insert(0, Block())
from steerpath.cli import main
sys.exit(main(["run", {str(f)!r}, "--out", "p"]))
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "pip install 'steerpath[sim]'" in done.stderr and not (tmp_path / "p").exists()
    assert math.isfinite(s["traversal_time"])
