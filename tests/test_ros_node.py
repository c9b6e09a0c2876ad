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


def test_steerpath_ros_without_a_scenario_says_so(tmp_path):
    done = subprocess.run([sys.executable, "-m", "steerpath.ros.node"], capture_output=True, text=True,
                          timeout=120, env=_env(), cwd=tmp_path)
    assert done.returncode == 2 and "parameter scenario: expected a scenario file" in done.stderr
