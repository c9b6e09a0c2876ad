"""ROS 2: conversions between steerpath's types and ROS 2 messages, and a node
(:mod:`steerpath.ros.node`, the ``ros`` extra) that runs a follower on a robot.

The conversions are pure functions. They read messages by their fields only, so any class
with the ROS 2 field names works: rclpy's generated classes, a rosbags typestore's, or one's
own. The few that build messages take a :class:`MessageTypes`, made by
:meth:`MessageTypes.from_rclpy` (importing the ROS 2 message packages) or
:meth:`MessageTypes.from_typestore` (rosbags, no ROS installation needed).

Frames and units as REP-103: world x, y [m], yaw counter-clockwise [rad]; a JointState's
steering joints in rad and rad/s, drive joints in rad/s of the wheel (ground speed over the
wheel radius).
"""

from __future__ import annotations

import array
import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from ..commands import WheelCommands
from ..errors import InvalidParameter
from ..geometry import Pose2d, WheelState
from ..heading import KeyframesHeading
from ..paths import Path
from ..spline import Spline

#: consecutive nav_msgs/Path poses closer than this [m] are one waypoint
MIN_WAYPOINT_SPACING = 1e-3


@dataclass(frozen=True)
class MessageTypes:
    """The message classes the builders use: ``Time`` (builtin_interfaces), ``Header``,
    ``JointState``, ``Float64MultiArray``, ``MultiArrayLayout``, ``MultiArrayDimension``, and
    how a float64[] field is given (``float_array``: a sequence of floats -> what the classes
    take)."""

    Time: Any
    Header: Any
    JointState: Any
    Float64MultiArray: Any
    MultiArrayLayout: Any
    MultiArrayDimension: Any
    float_array: Callable[[Sequence[float]], Any]

    @classmethod
    def from_rclpy(cls) -> "MessageTypes":
        """rclpy's classes (the ROS 2 packages builtin_interfaces, std_msgs, sensor_msgs)."""
        from builtin_interfaces.msg import Time
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout

        return cls(Time, Header, JointState, Float64MultiArray, MultiArrayLayout, MultiArrayDimension,
                   lambda values: array.array("d", values))

    @classmethod
    def from_typestore(cls, store) -> "MessageTypes":
        """The classes of the rosbags typestore ``store`` (e.g. ``get_typestore(Stores.ROS2_KILTED)``)."""
        t = store.types
        return cls(t["builtin_interfaces/msg/Time"], t["std_msgs/msg/Header"], t["sensor_msgs/msg/JointState"],
                   t["std_msgs/msg/Float64MultiArray"], t["std_msgs/msg/MultiArrayLayout"],
                   t["std_msgs/msg/MultiArrayDimension"], lambda values: np.array(values, dtype=np.float64))


def yaw_from_quaternion(q) -> float:
    """The rotation about z [rad] of the quaternion ``q`` (fields x, y, z, w; any norm > 0:
    the formula is scale-free), in [-pi, pi]."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def quaternion_from_yaw(theta: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the rotation by ``theta`` [rad] about z."""
    return 0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta)


def pose_from_msg(pose) -> Pose2d:
    """The planar pose of a geometry_msgs/Pose (position x, y [m]; yaw from the orientation)."""
    return Pose2d(float(pose.position.x), float(pose.position.y), yaw_from_quaternion(pose.orientation))


def pose_from_odometry(msg) -> Pose2d:
    """The robot's pose from a nav_msgs/Odometry (``msg.pose.pose``, in ``msg.header.frame_id``)."""
    return pose_from_msg(msg.pose.pose)


def time_seconds(stamp) -> float:
    """A builtin_interfaces/Time ``stamp`` as seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def nanoseconds(t: float) -> int:
    """``t`` [s] as integer nanoseconds, rounded."""
    return int(round(t * 1e9))


def stamp_parts(t: float) -> tuple[int, int]:
    """builtin_interfaces/Time's (sec, nanosec) of ``t`` [s] >= 0, nanoseconds rounded."""
    return divmod(nanoseconds(t), 1_000_000_000)


def time_msg(t: float, types: MessageTypes):
    """builtin_interfaces/Time of ``t`` [s] >= 0 (nanoseconds rounded), of ``types``' class."""
    sec, nanosec = stamp_parts(t)
    return types.Time(sec=sec, nanosec=nanosec)


def joint_names(n_wheels: int) -> list[str]:
    """steerpath's joint names for ``n_wheels`` wheels (run.mcap's and the node's defaults):
    every steering joint ``wheel_<i>_steer``, then every drive ``wheel_<i>_drive``."""
    return [f"wheel_{i + 1}_steer" for i in range(n_wheels)] + [f"wheel_{i + 1}_drive" for i in range(n_wheels)]


def wheel_states_from_joint_state(msg, steer_joints: Sequence[str], drive_joints: Sequence[str] | None = None,
                                  wheel_radius: float | None = None) -> tuple:
    """Per wheel, what the sensor_msgs/JointState ``msg`` measured: its steering angle [rad] (the
    position of ``steer_joints[i]``), or with ``drive_joints`` and ``wheel_radius`` [m] a
    :class:`~steerpath.geometry.WheelState` (angle, ground speed = joint velocity x radius).
    Raises InvalidParameter naming a joint the message lacks (or lacks a value for)."""
    index = {name: k for k, name in enumerate(msg.name)}
    position, velocity = list(msg.position), list(msg.velocity)

    def value(values, name, what):
        k = index.get(name)
        if k is None or k >= len(values):
            raise InvalidParameter("joint_state", f"a {what} for joint {name!r}", f"names {list(msg.name)}")
        return float(values[k])

    angles = [value(position, name, "position") for name in steer_joints]
    if drive_joints is None:
        return tuple(angles)
    if wheel_radius is None or len(drive_joints) != len(steer_joints):
        raise InvalidParameter("drive_joints", "one per steering joint, with wheel_radius", list(drive_joints))
    return tuple(WheelState(a, value(velocity, name, "velocity") * wheel_radius)
                 for a, name in zip(angles, drive_joints))


def path_from_msg(msg) -> tuple[Path, KeyframesHeading]:
    """The nav_msgs/Path ``msg`` as a smooth path and heading: a :class:`~steerpath.spline.Spline`
    through its positions (curvature continuous; poses closer than MIN_WAYPOINT_SPACING to
    the last kept one are dropped) and a :class:`~steerpath.heading.KeyframesHeading`
    through their orientations' yaws at their arc lengths, unwrapped so each turn is the
    short way."""
    points, yaws = [], []
    for stamped in msg.poses:
        p = stamped.pose
        x, y = float(p.position.x), float(p.position.y)
        if points and math.hypot(x - points[-1][0], y - points[-1][1]) < MIN_WAYPOINT_SPACING:
            continue
        points.append((x, y))
        yaws.append(yaw_from_quaternion(p.orientation))
    if len(points) < 2:
        raise InvalidParameter("path", f"two or more poses at least {MIN_WAYPOINT_SPACING:g} m apart",
                               f"{len(points)} distinct")
    spline = Spline(points)
    s = [0.0, *(spline.arc_length_at(float(k)) for k in range(1, len(points) - 1)), spline.length]
    angles = [yaws[0]]
    for yaw in yaws[1:]:
        angles.append(angles[-1] + math.remainder(yaw - angles[-1], 2.0 * math.pi))
    return Path([spline]), KeyframesHeading(list(zip(s, angles)))


def forward_commands(cmd: WheelCommands, dt: float, wheel_radius: float) -> tuple[list[float], list[float]]:
    """What ros2_control's forward controllers take for the period ``dt`` [s] of ``cmd``:
    the steering joints' positions [rad], the set-points at the period's end (angle +
    rate x dt: where each wheel is to be at the next update), and the drive joints'
    velocities [rad/s], ground speed over ``wheel_radius`` [m]."""
    return ([a + r * dt for a, r in zip(cmd.angles, cmd.steer_rates)], [v / wheel_radius for v in cmd.speeds])


def float64_multi_array(values: Sequence[float], types: MessageTypes):
    """std_msgs/Float64MultiArray of ``values`` (one dimension, as forward controllers read
    it), of ``types``' classes."""
    values = [float(v) for v in values]
    layout = types.MultiArrayLayout(dim=[types.MultiArrayDimension(label="", size=len(values), stride=len(values))],
                                    data_offset=0)
    return types.Float64MultiArray(layout=layout, data=types.float_array(values))


def joint_state_msg(cmd: WheelCommands, dt: float, wheel_radius: float, steer_joints: Sequence[str],
                    drive_joints: Sequence[str], t: float, types: MessageTypes, frame_id: str = "base_link"):
    """sensor_msgs/JointState (of ``types``' classes, in frame ``frame_id``) of ``cmd`` for a
    period ``dt`` [s] at time ``t`` [s]: the ``steer_joints`` at their end-of-period positions
    [rad] with their rates [rad/s], the ``drive_joints`` with their velocities [rad/s] (ground
    speed over ``wheel_radius`` [m]; position 0: not integrated here), efforts 0; every array
    filled."""
    steer, drive = forward_commands(cmd, dt, wheel_radius)
    n = len(steer)
    return types.JointState(
        header=types.Header(stamp=time_msg(t, types), frame_id=frame_id),
        name=[*steer_joints, *drive_joints],
        position=types.float_array([*steer, *([0.0] * n)]),
        velocity=types.float_array([*map(float, cmd.steer_rates), *drive]),
        effort=types.float_array([0.0] * (2 * n)))


__all__ = ["MIN_WAYPOINT_SPACING", "MessageTypes", "float64_multi_array", "forward_commands", "joint_names",
           "joint_state_msg", "nanoseconds", "path_from_msg", "stamp_parts", "pose_from_msg", "pose_from_odometry", "quaternion_from_yaw", "time_msg", "time_seconds",
           "wheel_states_from_joint_state", "yaw_from_quaternion"]
