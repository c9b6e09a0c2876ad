"""run.mcap: a run as ROS 2 messages in an MCAP file, for Foxglove, rosbags and ros2 bag tools
(``steerpath run ... --mcap``; the ``log`` extra: ``pip install 'steerpath[log]'``).

Every log.csv row at time t becomes, stamped t (simulated time from 0, REP-103 frames, the
world frame ``map``, the body frame ``base_link``, REP-105):

====================================  =====================================  ==================================
topic                                  type                                   content
====================================  =====================================  ==================================
``/tf``                                tf2_msgs/msg/TFMessage                 map -> base_link: the robot's pose
``/steerpath/pose``                    geometry_msgs/msg/PoseStamped          the robot's pose (x, y, theta)
``/steerpath/desired_pose``            geometry_msgs/msg/PoseStamped          the desired pose at the target
``/steerpath/wheel_commands``          sensor_msgs/msg/JointState             per wheel: steering joint angle
                                                                              [rad] and rate [rad/s], drive
                                                                              joint angle [rad] (the commanded
                                                                              speed / wheel_radius integrated)
                                                                              and rate [rad/s]; effort 0
``/steerpath/tracking``                steerpath_msgs/msg/TrackingState       s, v, omega, the errors, the mode
====================================  =====================================  ==================================

and ``/steerpath/path`` (nav_msgs/msg/Path, once at t = 0) holds the desired path with the
desired heading, every PATH_SPACING metres. Joint names: ``wheel_<i>_steer`` then
``wheel_<i>_drive``, i = 1..n as in log.csv. The message definitions are embedded (schema
encoding ros2msg), so readers need no ROS installation.
"""

from __future__ import annotations

import importlib
import math
from typing import Callable

import numpy as np

from .ros import joint_names, nanoseconds, quaternion_from_yaw, stamp_parts
from .sim import BASE_COLUMNS, desired_poses

#: spacing [m] of the poses of /steerpath/path (at most MAX_PATH_POSES of them)
PATH_SPACING = 0.01
MAX_PATH_POSES = 20_000
#: the world and body frames (REP-105)
WORLD_FRAME, BODY_FRAME = "map", "base_link"
#: how to install what run.mcap needs
INSTALL_HINT = "pip install 'steerpath[log]'"

_SEP = "=" * 80
_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec"
_HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id"
_POINT = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z"
_QUATERNION = "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1"
_POSE = "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation"
_POSE_STAMPED_BODY = "std_msgs/Header header\ngeometry_msgs/Pose pose"


def _definition(body: str, *deps: str) -> str:
    return "\n".join([body, *(f"{_SEP}\n{d}" for d in deps)]) + "\n"


#: the message definitions (ROS 2 .msg syntax with their dependencies), by type name
DEFINITIONS = {
    "geometry_msgs/msg/PoseStamped": _definition(_POSE_STAMPED_BODY, _HEADER, _TIME, _POSE, _POINT, _QUATERNION),
    "nav_msgs/msg/Path": _definition("std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses", _HEADER, _TIME,
                                     f"MSG: geometry_msgs/PoseStamped\n{_POSE_STAMPED_BODY}", _POSE, _POINT,
                                     _QUATERNION),
    "sensor_msgs/msg/JointState": _definition("std_msgs/Header header\nstring[] name\nfloat64[] position\n"
                                              "float64[] velocity\nfloat64[] effort", _HEADER, _TIME),
    "tf2_msgs/msg/TFMessage": _definition(
        "geometry_msgs/TransformStamped[] transforms",
        "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\nTransform transform",
        _HEADER, _TIME, "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation",
        "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z", _QUATERNION),
    "steerpath_msgs/msg/TrackingState": _definition(
        "# steerpath's tracking state at one control period (docs/cli.md, log.csv)\n"
        "std_msgs/Header header\n"
        "float64 path_parameter            # s [m], the virtual target\n"
        "float64 base_speed                # v [m/s], commanded\n"
        "float64 yaw_rate                  # omega [rad/s], commanded\n"
        "float64 along_track_error         # xe [m]\n"
        "float64 cross_track_error         # ye [m]\n"
        "float64 heading_error             # theta_e [rad]\n"
        "float64 velocity_direction_error  # psi_e [rad]\n"
        "string mode                       # track, reorient, spot_turn, done, stopped, fault", _HEADER, _TIME),
}

TOPICS = {"/tf": "tf2_msgs/msg/TFMessage", "/steerpath/pose": "geometry_msgs/msg/PoseStamped",
          "/steerpath/desired_pose": "geometry_msgs/msg/PoseStamped",
          "/steerpath/wheel_commands": "sensor_msgs/msg/JointState",
          "/steerpath/tracking": "steerpath_msgs/msg/TrackingState", "/steerpath/path": "nav_msgs/msg/Path"}


class McapUnavailable(ImportError):
    """mcap or mcap-ros2-support is not installed: run.mcap needs the ``log`` extra."""


def require_mcap() -> None:
    """Import the MCAP writer, or raise :class:`McapUnavailable` saying how to install it."""
    try:
        importlib.import_module("mcap_ros2.writer")
    except ImportError:
        raise McapUnavailable(f"--mcap needs mcap and mcap-ros2-support, which are not installed "
                              f"({INSTALL_HINT})") from None


def stamp(t: float) -> dict:
    """builtin_interfaces/Time of ``t`` [s] >= 0: whole seconds and nanoseconds, rounded."""
    sec, nanosec = stamp_parts(t)
    return {"sec": sec, "nanosec": nanosec}


def quaternion(theta: float) -> dict:
    """The rotation by ``theta`` [rad] about z (counter-clockwise), as a unit quaternion."""
    return dict(zip("xyzw", quaternion_from_yaw(theta)))


def _pose(x: float, y: float, theta: float) -> dict:
    return {"position": {"x": x, "y": y, "z": 0.0}, "orientation": quaternion(theta)}


def path_message(path, heading, t: float = 0.0) -> dict:
    """nav_msgs/Path of ``path`` with ``heading``, stamped ``t`` [s]: poses every PATH_SPACING
    metres (at most MAX_PATH_POSES), the end included, each oriented at theta_d(s)."""
    count = min(MAX_PATH_POSES, max(2, int(math.ceil(path.length / PATH_SPACING)) + 1))
    poses = desired_poses(path, heading, np.linspace(0.0, path.length, count))
    header = {"stamp": stamp(t), "frame_id": WORLD_FRAME}
    return {"header": header, "poses": [{"header": header, "pose": _pose(*map(float, p))} for p in poses]}


def row_messages(row, mode: str, desired, drive_angles, names: list[str], radius: float) -> dict:
    """The messages of one log ``row`` (numbers as :func:`steerpath.sim.log_columns`), its
    ``mode``, its ``desired`` pose, each drive joint's integrated angle ``drive_angles``
    [rad], the joint ``names`` (:func:`joint_names`) and the wheel ``radius`` [m], by topic."""
    t, x, y, theta, s, v, omega, xe, ye, th_e, psi_e = row[:len(BASE_COLUMNS)]
    n = len(drive_angles)
    base = len(BASE_COLUMNS)
    phi, speed, rate = row[base:base + n], row[base + n:base + 2 * n], row[base + 2 * n:base + 3 * n]
    header = {"stamp": stamp(t), "frame_id": WORLD_FRAME}
    return {
        "/tf": {"transforms": [{"header": header, "child_frame_id": BODY_FRAME, "transform": {
            "translation": {"x": x, "y": y, "z": 0.0}, "rotation": quaternion(theta)}}]},
        "/steerpath/pose": {"header": header, "pose": _pose(x, y, theta)},
        "/steerpath/desired_pose": {"header": header, "pose": _pose(*desired)},
        "/steerpath/wheel_commands": {"header": {"stamp": header["stamp"], "frame_id": BODY_FRAME}, "name": names,
                                      "position": [*phi, *drive_angles],
                                      "velocity": [*rate, *(sp / radius for sp in speed)],
                                      "effort": [0.0] * (2 * n)},
        "/steerpath/tracking": {"header": header, "path_parameter": s, "base_speed": v, "yaw_rate": omega,
                                "along_track_error": xe, "cross_track_error": ye, "heading_error": th_e,
                                "velocity_direction_error": psi_e, "mode": mode},
    }


def write_mcap(result, target, log, should_stop: Callable[[], bool] | None = None):
    """Write run.mcap of ``result`` (a :class:`~steerpath.sim.SimulationResult`) to ``target``
    (atomically) from its ``log`` file (log.csv, every row, read in blocks so the memory stays
    flat). ``should_stop()``, asked before each block, abandons the file (nothing is left at
    ``target``). Returns the path, or None when stopped."""
    require_mcap()
    from mcap_ros2.writer import Writer

    from .record import atomic_open
    from .trajectory import log_rows

    robot = result.robot
    n = robot.n_wheels
    names = joint_names(n)
    drive = np.zeros(n)
    last = None
    try:
        with atomic_open(target, "wb") as fh:
            writer = Writer(fh)
            schemas = {name: writer.register_msgdef(name, text) for name, text in DEFINITIONS.items()}
            for block, modes, desired in log_rows(log, len(BASE_COLUMNS) + 3 * n):
                if should_stop is not None and should_stop():
                    writer.finish()
                    raise _Stopped
                for row, mode, pose in zip(block.tolist(), modes, desired.tolist()):
                    t = row[0]
                    if last is not None:  # the drive angles integrate the last row's speeds over its period
                        drive += np.asarray(last[len(BASE_COLUMNS) + n:len(BASE_COLUMNS) + 2 * n]) \
                            / robot.wheel_radius * (t - last[0])
                    else:
                        writer.write_message("/steerpath/path", schemas[TOPICS["/steerpath/path"]],
                                             path_message(result.path, result.heading, t), nanoseconds(t))
                    for topic, message in row_messages(row, mode, pose, drive.tolist(), names,
                                                       robot.wheel_radius).items():
                        writer.write_message(topic, schemas[TOPICS[topic]], message, nanoseconds(t))
                    last = row
            writer.finish()
    except _Stopped:
        return None
    return target


class _Stopped(Exception):
    """write_mcap's ``should_stop()`` said stop."""


__all__ = ["DEFINITIONS", "McapUnavailable", "TOPICS", "path_message", "quaternion",
           "require_mcap", "row_messages", "stamp", "write_mcap"]
