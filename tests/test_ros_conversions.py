"""steerpath.ros conversions, exercised with rosbags' message classes (no ROS installation):
every message built serialises to CDR and reads back with the values asked for."""

from __future__ import annotations

import math

import numpy as np
import pytest

typesys = pytest.importorskip("rosbags.typesys", reason="rosbags is not installed")

from steerpath import Mode, Pose2d, WheelState  # noqa: E402
from steerpath.commands import TrackingErrors, WheelCommands  # noqa: E402
from steerpath.ros import (MessageTypes, float64_multi_array, forward_commands, joint_state_msg,  # noqa: E402
                           path_from_msg, pose_from_odometry, quaternion_from_yaw, time_msg,
                           wheel_states_from_joint_state, yaw_from_quaternion)

STORE = typesys.get_typestore(typesys.Stores.ROS2_KILTED)
T = STORE.types
TYPES = MessageTypes.from_typestore(STORE)


def roundtrip(msg):
    return STORE.deserialize_cdr(STORE.serialize_cdr(msg, msg.__msgtype__), msg.__msgtype__)


def _header(t=0.0, frame="map"):
    return T["std_msgs/msg/Header"](stamp=time_msg(t, TYPES), frame_id=frame)


def _pose(x, y, q):
    return T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                       orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]))


def test_yaw_against_the_rotation_matrix():
    """For random unit quaternions (any axis), the yaw is atan2(R10, R00) of their rotation
    matrix; scaling the quaternion changes nothing; a pure z rotation round-trips."""
    rng = np.random.default_rng(5)
    Q = T["geometry_msgs/msg/Quaternion"]
    for _ in range(300):
        x, y, z, w = rng.normal(size=4)
        n = math.sqrt(x * x + y * y + z * z + w * w)
        x, y, z, w = x / n, y / n, z / n, w / n
        r00 = 1 - 2 * (y * y + z * z)
        r10 = 2 * (x * y + w * z)
        assert yaw_from_quaternion(Q(x=x, y=y, z=z, w=w)) == pytest.approx(math.atan2(r10, r00), abs=1e-12)
        assert yaw_from_quaternion(Q(x=3 * x, y=3 * y, z=3 * z, w=3 * w)) == pytest.approx(math.atan2(r10, r00),
                                                                                          abs=1e-12)
        theta = float(rng.uniform(-math.pi, math.pi))
        assert yaw_from_quaternion(Q(*quaternion_from_yaw(theta))) == pytest.approx(theta, abs=1e-12)


def test_pose_from_odometry():
    q = quaternion_from_yaw(2.5)
    odom = T["nav_msgs/msg/Odometry"](
        header=_header(1.5, "odom"), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(1.25, -0.5, q), covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                                              angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
            covariance=np.zeros(36)))
    pose = pose_from_odometry(roundtrip(odom))
    assert isinstance(pose, Pose2d) and pose.x == 1.25 and pose.y == -0.5
    assert pose.theta == pytest.approx(2.5, abs=1e-15)


def test_joint_state_by_name_in_any_order():
    js = roundtrip(T["sensor_msgs/msg/JointState"](
        header=_header(), name=["drive_b", "steer_b", "steer_a", "drive_a"],
        position=np.array([9.0, 0.2, -0.1, 7.0]), velocity=np.array([3.0, 0.0, 0.0, -2.0]), effort=np.zeros(4)))
    assert wheel_states_from_joint_state(js, ["steer_a", "steer_b"]) == (-0.1, 0.2)
    states = wheel_states_from_joint_state(js, ["steer_a", "steer_b"], ["drive_a", "drive_b"], wheel_radius=0.05)
    assert states == (WheelState(-0.1, -2.0 * 0.05), WheelState(0.2, 3.0 * 0.05))
    with pytest.raises(ValueError, match="a position for joint 'steer_c'"):
        wheel_states_from_joint_state(js, ["steer_a", "steer_c"])


def test_path_from_msg_through_the_poses():
    """Poses on a circle of radius 2, facing 0.3 rad off the tangent, one repeated: the path
    passes through every distinct position, at the arc lengths of the keyframes, with the
    heading the poses give there (unwrapped past pi)."""
    angles = np.linspace(0.0, 1.5 * math.pi, 13)
    xy = [(2 * math.sin(a), 2 - 2 * math.cos(a)) for a in angles]
    yaws = [math.remainder(a + 0.3, 2 * math.pi) for a in angles]
    poses = [T["geometry_msgs/msg/PoseStamped"](header=_header(), pose=_pose(x, y, quaternion_from_yaw(yw)))
             for (x, y), yw in zip(xy, yaws)]
    poses.insert(4, poses[4])  # a duplicate is dropped
    msg = roundtrip(T["nav_msgs/msg/Path"](header=_header(), poses=poses))
    path, heading = path_from_msg(msg)
    s = [k[0] for k in heading.keyframes]
    assert len(s) == len(xy) and s[0] == 0.0 and s[-1] == pytest.approx(path.length)
    for sk, (x, y), a in zip(s, xy, angles):
        f = path.frame(sk)
        assert (f.x, f.y) == pytest.approx((x, y), abs=1e-9)
        assert heading.evaluate(sk, f).theta == pytest.approx(a + 0.3, abs=1e-12)  # unwrapped
    # a circle's arc: the spline's length is close to the arc's (3 pi)
    assert path.length == pytest.approx(3 * math.pi, rel=2e-3)
    with pytest.raises(ValueError, match="two or more poses"):
        path_from_msg(T["nav_msgs/msg/Path"](header=_header(), poses=poses[:1]))


def _command():
    errors = TrackingErrors(0.0, 0.0, 0.0, 0.0)
    return WheelCommands((0.1, -0.2, 3.0), (0.5, -0.25, 0.0), (1.0, 0.0, -2.0), 0.4, 0.0, 0.1, 1.2, errors, Mode.TRACK)


def test_forward_controller_arrays():
    """Positions: the set-points at the period's end (angle + rate dt), as the command's
    wheels_at(dt); velocities: ground speed over the wheel radius."""
    cmd = _command()
    steer, drive = forward_commands(cmd, 0.02, 0.05)
    assert steer == [w.angle for w in cmd.wheels_at(0.02)]
    assert drive == [10.0, -5.0, 0.0]
    msg = roundtrip(float64_multi_array(steer, TYPES))
    assert list(msg.data) == steer and msg.layout.dim[0].size == 3 and msg.layout.data_offset == 0


def test_joint_state_msg_fills_every_array():
    cmd = _command()
    names = (["s1", "s2", "s3"], ["d1", "d2", "d3"])
    msg = roundtrip(joint_state_msg(cmd, 0.02, 0.05, *names, 12.345678901, TYPES, "base_link"))
    assert list(msg.name) == names[0] + names[1] and msg.header.frame_id == "base_link"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345678901)
    assert len(msg.position) == len(msg.velocity) == len(msg.effort) == 6
    steer, drive = forward_commands(cmd, 0.02, 0.05)
    assert list(msg.position[:3]) == steer and list(msg.velocity[:3]) == list(cmd.steer_rates)
    assert list(msg.velocity[3:]) == drive and not np.any(msg.effort)
