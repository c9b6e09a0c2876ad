"""A ROS 2 node that drives a robot along a scenario's path (the ``ros`` extra: rclpy and the
message packages; rclpy is imported only when a node is made).

    steerpath-ros --ros-args -p scenario:=robot.toml -p odom_topic:=/odom

Subscribes to the robot's odometry (nav_msgs/Odometry, the pose of ``base_link`` in the
world frame) and, with ``use_joint_states``, its measured joints (sensor_msgs/JointState: the
steering joints' positions, the drive joints' velocities); takes a new path as a nav_msgs/Path
on ``path_topic`` (a smooth spline through its poses, followed from where the robot is).
Every control period (the scenario's ``sim.dt``) it publishes, as ros2_control's forward
command controllers take them (std_msgs/Float64MultiArray, in the order of the joint-name
parameters): the steering joints' positions [rad] on ``steering_topic`` and the drive joints'
velocities [rad/s] on ``drive_topic``, and all of it as a sensor_msgs/JointState on
``~/wheel_commands``, the mode (std_msgs/String) on ``~/mode``. The std_srvs/Trigger services
``~/stop``, ``~/e_stop`` and ``~/resume`` (and std_msgs/Empty on the topics of those names)
bring the robot to rest along the path, at once, or let it go on. The scenario's
``[controller] latency`` (the robot's lag behind its commands, or the odometry's age) takes
each odometry pose forward along the last command by that time
(:class:`steerpath.filters.LatencyCompensation`); its ``[controller] steering_delay`` delays
the steering set-points published by that time (:class:`steerpath.filters.SteeringDelay`;
with ``use_joint_states`` the measured steering angles are taken forward by the plan's
steering over the delay before the follower continues from them).
Launch example: docs/ros.md.
"""

from __future__ import annotations

import sys
from typing import Sequence

from . import (MessageTypes, float64_multi_array, forward_commands, joint_names, joint_state_msg, path_from_msg,
               pose_from_odometry, wheel_states_from_joint_state)

#: the node's parameters and their defaults ("" for the scenario: required)
PARAMETERS = {
    "scenario": "",                                   # the scenario file: robot, path, heading, gains, dt
    "odom_topic": "/odom",
    "joint_states_topic": "/joint_states",
    "use_joint_states": False,                        # continue from the measured steering angles
    "path_topic": "~/path",
    "steering_topic": "/steering_controller/commands",
    "drive_topic": "/drive_controller/commands",
    "steer_joints": [""],                             # default: wheel_<i>_steer
    "drive_joints": [""],                             # default: wheel_<i>_drive
    "frame_id": "base_link",
}


def joint_defaults(n: int) -> tuple[list[str], list[str]]:
    """The default steering and drive joint names of a robot of ``n`` wheels
    (:func:`steerpath.ros.joint_names`, as run.mcap's)."""
    names = joint_names(n)
    return names[:n], names[n:]


def make_node(name: str = "steerpath", **overrides):
    """A rclpy node named ``name`` (rclpy must be initialised) following a scenario;
    ``overrides``: parameter values instead of PARAMETERS' defaults (the ROS parameters still
    override them)."""
    from rclpy.node import Node
    from nav_msgs.msg import Odometry, Path as PathMsg
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Empty, Float64MultiArray, String
    from std_srvs.srv import Trigger

    from ..follower import PathFollower
    from ..loop import ControlLoop
    from ..scenario import load_scenario

    class FollowerNode(Node):
        """The follower as a node (see the module docstring)."""

        def __init__(self):
            super().__init__(name)
            values = {**PARAMETERS, **overrides}
            for key, default in values.items():
                self.declare_parameter(key, default)
            p = {key: self.get_parameter(key).value for key in PARAMETERS}
            if not p["scenario"]:
                raise ValueError("parameter scenario: expected a scenario file (TOML), found none")
            sc = load_scenario(p["scenario"])
            self.scenario, self.robot, self.dt = sc, sc.robot, sc.dt
            steer, drive = joint_defaults(sc.robot.n_wheels)
            self.steer_joints = [j for j in p["steer_joints"] if j] or steer
            self.drive_joints = [j for j in p["drive_joints"] if j] or drive
            for key, joints in (("steer_joints", self.steer_joints), ("drive_joints", self.drive_joints)):
                if len(joints) != sc.robot.n_wheels:
                    raise ValueError(f"parameter {key}: expected {sc.robot.n_wheels} names, found {joints}")
            self.frame_id = p["frame_id"]
            self.follower = PathFollower(sc.robot, sc.path, sc.heading, sc.gains,
                                         position_tolerance=sc.position_tolerance,
                                         heading_tolerance=sc.heading_tolerance)
            # ([controller] latency and steering_delay: the robot's lags, none if not given)
            self.loop = ControlLoop(self.follower, *sc.timing_filters())
            self.types = MessageTypes.from_rclpy()
            self.pose = None
            self.wheels = None
            self.last = None
            self.ticks = 0
            self.use_joints = bool(p["use_joint_states"])
            self.create_subscription(Odometry, p["odom_topic"], self._odometry, 10)
            if self.use_joints:
                self.create_subscription(JointState, p["joint_states_topic"], self._joints, 10)
            self.create_subscription(PathMsg, p["path_topic"], self._path, 1)
            actions = {"stop": lambda: self.follower.stop(), "e_stop": lambda: self.follower.stop(immediate=True),
                       "resume": lambda: self.follower.resume()}
            for key, act in actions.items():
                self.create_subscription(Empty, f"~/{key}", lambda _, act=act: act(), 1)
                self.create_service(Trigger, f"~/{key}", lambda request, response, key=key, act=act:
                                    self._trigger(key, act, response))
            self.steering_pub = self.create_publisher(Float64MultiArray, p["steering_topic"], 10)
            self.drive_pub = self.create_publisher(Float64MultiArray, p["drive_topic"], 10)
            self.joints_pub = self.create_publisher(JointState, "~/wheel_commands", 10)
            self.mode_pub = self.create_publisher(String, "~/mode", 10)
            self._String = String
            self.timer = self.create_timer(self.dt, self._tick)

        def _trigger(self, key, act, response):
            act()
            response.success = True
            response.message = f"{key}: done; mode {self.last.mode if self.last else 'none yet'}"
            return response

        def _odometry(self, msg) -> None:
            self.pose = pose_from_odometry(msg)

        def _joints(self, msg) -> None:
            try:
                self.wheels = wheel_states_from_joint_state(msg, self.steer_joints)
            except ValueError as exc:
                self.get_logger().warning(str(exc), throttle_duration_sec=5.0)

        def _path(self, msg) -> None:
            try:
                path, heading = path_from_msg(msg)
            except ValueError as exc:
                self.get_logger().error(f"path refused: {exc}")
                return
            if self.pose is None:
                self.get_logger().error("path refused: no odometry yet")
                return
            self.follower.set_path(path, heading, pose=self.pose)
            self.get_logger().info(f"new path: {path.length:.3f} m")

        def _tick(self) -> None:
            if self.pose is None:
                self.get_logger().warning("waiting for odometry", throttle_duration_sec=5.0)
                return
            cmd = self.loop.update(self.pose, self.dt, wheels=self.wheels if self.use_joints else None)
            self.last = cmd
            self.ticks += 1
            steer, drive = forward_commands(cmd, self.dt, self.robot.wheel_radius)
            self.steering_pub.publish(float64_multi_array(steer, self.types))
            self.drive_pub.publish(float64_multi_array(drive, self.types))
            now = self.get_clock().now().nanoseconds * 1e-9
            self.joints_pub.publish(joint_state_msg(cmd, self.dt, self.robot.wheel_radius, self.steer_joints,
                                                    self.drive_joints, now, self.types, self.frame_id))
            self.mode_pub.publish(self._String(data=str(cmd.mode)))

    return FollowerNode()


def make_robot_node(scenario_file: str, name: str = "steerpath_robot", steering_topic: str = PARAMETERS[
        "steering_topic"], drive_topic: str = PARAMETERS["drive_topic"], odom_topic: str = PARAMETERS["odom_topic"],
                    joint_states_topic: str = PARAMETERS["joint_states_topic"]):
    """A stand-in robot, a node named ``name`` (rclpy must be initialised): the robot of the
    scenario in ``scenario_file`` as a :class:`~steerpath.plant.KinematicPlant` from the
    scenario's start, driven by the forward controllers' arrays on ``steering_topic``
    (steering positions [rad]) and ``drive_topic`` (drive velocities [rad/s]), in the default
    joint order, and publishing nav_msgs/Odometry on ``odom_topic`` (frame ``odom``, child
    ``base_link``) and sensor_msgs/JointState on ``joint_states_topic`` every ``sim.dt`` of
    wall time. For trying the node without a robot."""
    from rclpy.node import Node
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from ..commands import TrackingErrors, WheelCommands, Mode
    from ..geometry import Pose2d
    from ..plant import KinematicPlant, PlantState
    from ..scenario import load_scenario
    from . import quaternion_from_yaw, time_msg

    class RobotNode(Node):
        """The stand-in robot (see :func:`make_robot_node`)."""

        def __init__(self):
            super().__init__(name)
            sc = load_scenario(scenario_file)
            self.robot, self.dt = sc.robot, sc.dt
            f0 = sc.path.frame(0.0)
            start = sc.start or Pose2d(f0.x, f0.y, sc.heading.evaluate(0.0, f0).theta)
            self.plant = KinematicPlant(sc.robot)
            self.state = None
            self.start = start
            self.steer = None
            self.drive = [0.0] * sc.robot.n_wheels
            self.steer_joints, self.drive_joints = joint_defaults(sc.robot.n_wheels)
            self.types = MessageTypes.from_rclpy()
            self._Odometry = Odometry
            self.create_subscription(Float64MultiArray, steering_topic, self._steering, 10)
            self.create_subscription(Float64MultiArray, drive_topic, self._drive, 10)
            self.odom_pub = self.create_publisher(Odometry, odom_topic, 10)
            self.joints_pub = self.create_publisher(JointState, joint_states_topic, 10)
            self.timer = self.create_timer(self.dt, self._tick)
            self._stopped = WheelCommands((), (), (), 0.0, 0.0, 0.0, 0.0, TrackingErrors(0.0, 0.0, 0.0, 0.0), Mode.DONE)

        def _steering(self, msg) -> None:
            self.steer = list(msg.data)

        def _drive(self, msg) -> None:
            self.drive = list(msg.data)

        def _tick(self) -> None:
            n = self.robot.n_wheels
            if self.state is None:
                if self.steer is None:  # the wheels start aligned with the first command
                    self._publish(PlantState(self.start, (0.0,) * n))
                    return
                self.state = PlantState(self.start, tuple(self.steer), (0.0,) * n)
            r = self.robot.wheel_radius
            cmd = self._stopped._replace(angles=tuple(self.steer), speeds=tuple(v * r for v in self.drive),
                                         steer_rates=(0.0,) * n)
            self.state = self.plant.step(self.state, cmd, self.dt)
            self._publish(self.state)

        def _publish(self, state) -> None:
            now = time_msg(self.get_clock().now().nanoseconds * 1e-9, self.types)
            odom = self._Odometry()
            odom.header.stamp, odom.header.frame_id, odom.child_frame_id = now, "odom", "base_link"
            q = quaternion_from_yaw(state.pose.theta)
            odom.pose.pose.position.x, odom.pose.pose.position.y = state.pose.x, state.pose.y
            (odom.pose.pose.orientation.x, odom.pose.pose.orientation.y, odom.pose.pose.orientation.z,
             odom.pose.pose.orientation.w) = q
            self.odom_pub.publish(odom)
            js = self.types.JointState(header=self.types.Header(stamp=now, frame_id="base_link"),
                                       name=[*self.steer_joints, *self.drive_joints],
                                       position=self.types.float_array([*state.wheel_angles, *([0.0] * len(self.drive))]),
                                       velocity=self.types.float_array([0.0] * len(state.wheel_angles)
                                                                       + [float(v) for v in self.drive]),
                                       effort=self.types.float_array([0.0] * (2 * len(self.drive))))
            self.joints_pub.publish(js)

    return RobotNode()


def main(argv: Sequence[str] | None = None) -> int:
    """``steerpath-ros``: spin a :func:`make_node` until interrupted; ROS arguments in ``argv``."""
    try:
        import rclpy
    except ImportError:
        print("steerpath-ros: error: rclpy is not installed (pip install 'steerpath[ros]', Linux x86_64)",
              file=sys.stderr)
        return 2
    rclpy.init(args=list(sys.argv if argv is None else argv))
    try:
        node = make_node()
    except (ValueError, OSError) as exc:
        print(f"steerpath-ros: error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
