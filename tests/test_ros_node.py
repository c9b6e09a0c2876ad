"""The ROS 2 node against a stand-in robot (a kinematic plant in another node), in one
process on a loopback-only ROS network: it drives the robot to the end of a short route."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy", reason="rclpy (the ros extra) installs only on Linux x86_64 (unofficial kilted wheels)")

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "ros" / "short_route.toml"

SCRIPT = """
import json, sys, time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from steerpath.ros.node import make_node, make_robot_node
from steerpath.sim import end_errors

rclpy.init()
robot = make_robot_node(sys.argv[1])
node = make_node(scenario=sys.argv[1], use_joint_states=True)
ex = SingleThreadedExecutor()
ex.add_node(robot)
ex.add_node(node)
modes, t0 = set(), time.time()
while time.time() - t0 < 60 and not node.follower.finished:
    ex.spin_once(timeout_sec=0.05)
    if node.last is not None:
        modes.add(str(node.last.mode))
sc = node.scenario
pe, he = end_errors(sc.path, sc.heading, *robot.state.pose)
print(json.dumps({"finished": node.follower.finished, "position_error": pe, "heading_error": he,
                  "modes": sorted(modes), "ticks": node.ticks, "wall": time.time() - t0,
                  "tolerances": [sc.position_tolerance, sc.heading_tolerance]}))
node.destroy_node()
robot.destroy_node()
rclpy.shutdown()
"""


def _env() -> dict:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(os.getpid() % 200 + 20))
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


def test_node_drives_the_stand_in_robot_to_the_end(tmp_path):
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(SCENARIO)], capture_output=True, text=True,
                          timeout=180, env=_env(), cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    r = json.loads(done.stdout.strip().splitlines()[-1])
    assert r["finished"] and {"track", "done"} <= set(r["modes"])
    tol_p, tol_h = r["tolerances"]
    # the follower saw the pose one message late at most: the robot is within the tolerances
    assert r["position_error"] <= tol_p and r["heading_error"] <= tol_h
    assert r["ticks"] > 20


STOP_RESUME = """
import json, sys, time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_srvs.srv import Trigger
from steerpath.ros.node import make_node, make_robot_node

rclpy.init()
robot = make_robot_node(sys.argv[1])
node = make_node(scenario=sys.argv[1])
ex = SingleThreadedExecutor()
ex.add_node(robot)
ex.add_node(node)

def call(name):
    client = robot.create_client(Trigger, "/steerpath/" + name)
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(Trigger.Request())
    ex.spin_until_future_complete(future, timeout_sec=10.0)
    return future.result()

t0 = time.time()
while node.follower.path_parameter < 0.3 and time.time() - t0 < 30:
    ex.spin_once(timeout_sec=0.05)
stopped = call("stop")
t1 = time.time()
while time.time() - t1 < 1.0:  # at rest within the stop
    ex.spin_once(timeout_sec=0.05)
at_rest = {"mode": str(node.last.mode), "speeds": list(node.last.speeds), "s": node.follower.path_parameter}
ex.spin_once(timeout_sec=0.05)
resumed = call("resume")
t2 = time.time()
while time.time() - t2 < 60 and not node.follower.finished:
    ex.spin_once(timeout_sec=0.05)
print(json.dumps({"stop": [stopped.success, stopped.message], "resume": [resumed.success, resumed.message],
                  "at_rest": at_rest, "finished": node.follower.finished, "length": node.scenario.path.length}))
node.destroy_node()
robot.destroy_node()
rclpy.shutdown()
"""


def test_stop_and_resume_services(tmp_path):
    """std_srvs/Trigger ~/stop brings the robot to rest on the path, ~/resume lets it finish."""
    done = subprocess.run([sys.executable, "-c", STOP_RESUME, str(SCENARIO)], capture_output=True, text=True,
                          timeout=180, env=_env(), cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    r = json.loads(done.stdout.strip().splitlines()[-1])
    assert r["stop"][0] and r["resume"][0] and r["stop"][1].startswith("stop: done")
    rest = r["at_rest"]
    assert rest["mode"] == "stopped" and max(map(abs, rest["speeds"])) == 0.0
    assert 0.3 <= rest["s"] < r["length"]
    assert r["finished"]


LATENCY = """
import json, sys
import rclpy
from steerpath.geometry import Pose2d
from steerpath.ros.node import make_node

rclpy.init()
node = make_node(scenario=sys.argv[1])
seen = []
update = node.follower.update
node.follower.update = lambda pose, dt, wheels=None: seen.append(pose) or update(pose, dt, wheels)
node.pose = Pose2d(0.1, 0.02, 0.05)
node._tick()  # no command yet: the pose as it is
node._tick()  # then taken forward along the last command
print(json.dumps({"latency": node.loop.pose_filter.latency, "seen": [list(p) for p in seen]}))
node.destroy_node()
rclpy.shutdown()
"""


def _run_with_controller(tmp_path, script: str, keys: str):
    """``script`` run against the node's scenario with ``keys`` in its [controller] table:
    the scenario file and the JSON the script printed last."""
    f = tmp_path / "controlled.toml"
    f.write_text(SCENARIO.read_text().replace("[sim]", f"[controller]\n{keys}\n[sim]"))
    done = subprocess.run([sys.executable, "-c", script, str(f)], capture_output=True, text=True,
                          timeout=180, env=_env(), cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    return f, json.loads(done.stdout.strip().splitlines()[-1])


def test_the_node_takes_the_odometry_forward_by_the_latency(tmp_path):
    """[controller] latency in the node's scenario: the first odometry pose reaches the
    follower as it is; the next, taken forward by the latency along the last command (the
    pose the filter gives, computed here again)."""
    from steerpath.filters import LatencyCompensation
    from steerpath.geometry import Pose2d
    from steerpath.scenario import load_scenario

    f, r = _run_with_controller(tmp_path, LATENCY, "latency = 0.05")
    assert r["latency"] == 0.05
    first, second = (Pose2d(*p) for p in r["seen"])
    assert first == Pose2d(0.1, 0.02, 0.05) and second != first
    sc = load_scenario(f)
    from steerpath.follower import PathFollower

    command = PathFollower(sc.robot, sc.path, sc.heading, sc.gains, position_tolerance=sc.position_tolerance,
                           heading_tolerance=sc.heading_tolerance).update(first, sc.dt)
    assert second == LatencyCompensation(0.05, robot=sc.robot).update(first, command, sc.dt)


DELAY = """
import json, sys
import rclpy
from steerpath.geometry import Pose2d
from steerpath.ros.node import make_node

rclpy.init()
node = make_node(scenario=sys.argv[1], use_joint_states=True)
planned, given = [], []
update = node.follower.update
node.follower.update = lambda pose, dt, wheels=None: given.append(wheels) or planned.append(update(pose, dt, wheels)) \
    or planned[-1]
node.pose = Pose2d(0.1, 0.02, 0.05)
sent = []
for k in range(3):
    node._tick()
    sent.append(node.last)
    node.wheels = tuple(a + r * node.dt for a, r in zip(node.last.angles, node.last.steer_rates))  # followed
print(json.dumps({"delay": node.loop.command_filter.delay, "dt": node.dt, "given": [None if w is None else list(w) for w in given],
                  "planned": [[list(c.angles), list(c.steer_rates)] for c in planned],
                  "sent": [[list(c.angles), list(c.steer_rates)] for c in sent]}))
node.destroy_node()
rclpy.shutdown()
"""


def test_the_node_delays_its_steering_and_continues_from_the_plan(tmp_path):
    """[controller] steering_delay in the node's scenario: the steering set-points published
    are the follower's a delay later (the first as planned, then behind by the plan's rate
    times the delay); the measured wheels that followed them reach the follower taken forward
    to where the plan is."""
    _, r = _run_with_controller(tmp_path, DELAY, "steering_delay = 0.004")
    assert r["delay"] == 0.004
    (a0, r0), (a1, r1), _ = r["planned"]
    assert max(map(abs, r0)) > 0.0  # (the wheels steer at the start)
    assert r["sent"][0][0] == pytest.approx(a0, abs=1e-12)
    assert r["sent"][1][0] == pytest.approx([a - 0.004 * w for a, w in zip(a1, r0)], abs=1e-12)
    assert r["given"][0] is None
    assert r["given"][1] == pytest.approx([a + w * r["dt"] for a, w in zip(a0, r0)], abs=1e-12)


def test_steerpath_ros_without_a_scenario_says_so(tmp_path):
    done = subprocess.run([sys.executable, "-m", "steerpath.ros.node"], capture_output=True, text=True,
                          timeout=120, env=_env(), cwd=tmp_path)
    assert done.returncode == 2 and "parameter scenario: expected a scenario file" in done.stderr
