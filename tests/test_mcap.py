"""run.mcap (steerpath run --mcap, the `log` extra): read back with rosbags (its CDR decoder,
independent of the writer) and compared with log.csv sample by sample, to full precision."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="the log extra (mcap, mcap-ros2-support) is not installed")
rosbags_typesys = pytest.importorskip("rosbags.typesys", reason="rosbags is not installed")

from mcap.reader import make_reader  # noqa: E402

from steerpath.cli import main  # noqa: E402
from steerpath.mcaplog import DEFINITIONS  # noqa: E402
from steerpath.ros import joint_names  # noqa: E402
from steerpath.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FAULTY = """
[faults]
invalid_poses = [[0.3, 0.35]]
position_noise = 0.001
seed = 4
"""


def _typestore():
    ts = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_KILTED)
    body = DEFINITIONS["steerpath_msgs/msg/TrackingState"].split("=" * 80)[0]
    ts.register(rosbags_typesys.get_types_from_msg(body, "steerpath_msgs/msg/TrackingState"))
    return ts


@pytest.fixture(scope="module", params=["clean", "faults"])
def run(request, tmp_path_factory):
    """The PathPlanner example run with --mcap (and again with faults): its scenario, the
    log.csv header and rows, the messages of run.mcap by topic (decoded by rosbags), the file."""
    d = tmp_path_factory.mktemp("mcap")
    example = ROOT / "examples" / "pathplanner_route.toml"
    if request.param == "faults":  # NaN errors while the pose is invalid, noise
        f = d / "faulty.toml"
        text = example.read_text().replace('file = "paths/', f'file = "{ROOT / "examples" / "paths"}/')
        f.write_text(text + FAULTY)
        example = f
    assert main(["run", str(example), "--out", str(d / "o"), "--mcap", "--no-figures"]) in (0, 3)
    ts = _typestore()
    msgs = defaultdict(list)
    with open(d / "o" / "run.mcap", "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            msgs[channel.topic].append((message.log_time, ts.deserialize_cdr(message.data, schema.name)))
    with open(d / "o" / "log.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    return load_scenario(d / "o" / "scenario.toml"), rows[0], rows[1:], msgs, d / "o" / "run.mcap"


def _col(header, rows, name):
    k = header.index(name)
    return [r[k] if name == "mode" else float(r[k]) for r in rows]


def _same(a, b):
    return a == b or (math.isnan(a) and math.isnan(b))


def _yaw(q):
    return 2.0 * math.atan2(q.z, q.w)


def _angle_equal(a, b, tol=4e-15):
    return abs(math.remainder(a - b, 2 * math.pi)) <= tol * max(1.0, abs(a))


def test_every_row_is_one_message_per_topic_at_its_time(run):
    sc, header, rows, msgs, _ = run
    t = _col(header, rows, "t")
    for topic in ("/tf", "/steerpath/pose", "/steerpath/desired_pose", "/steerpath/wheel_commands",
                  "/steerpath/tracking"):
        assert len(msgs[topic]) == len(rows)
        for (log_time, m), tk in zip(msgs[topic], t):
            stamp = m.transforms[0].header.stamp if topic == "/tf" else m.header.stamp
            assert log_time == stamp.sec * 1_000_000_000 + stamp.nanosec == round(tk * 1e9)
    assert len(msgs["/steerpath/path"]) == 1


def test_poses_match_the_log(run):
    sc, header, rows, msgs, _ = run
    x, y, th = (_col(header, rows, c) for c in ("x", "y", "theta"))
    xd, yd, thd = (_col(header, rows, c) for c in ("x_d", "y_d", "theta_d"))
    for k, ((_, pose), (_, tf), (_, want)) in enumerate(zip(msgs["/steerpath/pose"], msgs["/tf"],
                                                           msgs["/steerpath/desired_pose"])):
        p = pose.pose
        assert (p.position.x, p.position.y, p.position.z) == (x[k], y[k], 0.0)
        assert _angle_equal(_yaw(p.orientation), th[k])
        tr = tf.transforms[0]
        assert tr.header.frame_id == "map" and tr.child_frame_id == "base_link"
        assert (tr.transform.translation.x, tr.transform.translation.y) == (x[k], y[k])
        assert tr.transform.rotation == p.orientation
        assert (want.pose.position.x, want.pose.position.y) == (xd[k], yd[k])
        assert _angle_equal(_yaw(want.pose.orientation), thd[k])


def test_wheel_commands_match_the_log(run):
    sc, header, rows, msgs, _ = run
    n, r = sc.robot.n_wheels, sc.robot.wheel_radius
    t = np.array(_col(header, rows, "t"))
    phi = np.array([_col(header, rows, f"phi_{i + 1}") for i in range(n)]).T
    rate = np.array([_col(header, rows, f"steer_rate_{i + 1}") for i in range(n)]).T
    speed = np.array([_col(header, rows, f"speed_{i + 1}") for i in range(n)]).T
    # the drive joints' angles: the commanded speed over the radius, held over each period
    drive = np.vstack([np.zeros(n), np.cumsum(speed[:-1] / r * np.diff(t)[:, None], axis=0)])
    for k, (_, js) in enumerate(msgs["/steerpath/wheel_commands"]):
        assert list(js.name) == joint_names(n) and js.header.frame_id == "base_link"
        assert len(js.position) == len(js.velocity) == len(js.effort) == 2 * n  # every array filled
        assert list(js.position[:n]) == list(phi[k]) and list(js.velocity[:n]) == list(rate[k])
        assert list(js.velocity[n:]) == list(speed[k] / r) and not np.any(js.effort)
        np.testing.assert_allclose(js.position[n:], drive[k], rtol=1e-12, atol=1e-12)


def test_tracking_state_matches_the_log(run):
    sc, header, rows, msgs, _ = run
    fields = {"path_parameter": "s", "base_speed": "v", "yaw_rate": "omega", "along_track_error": "xe",
              "cross_track_error": "ye", "heading_error": "theta_e", "velocity_direction_error": "psi_e"}
    cols = {f: _col(header, rows, c) for f, c in fields.items()}
    modes = _col(header, rows, "mode")
    for k, (_, m) in enumerate(msgs["/steerpath/tracking"]):
        for f in fields:
            assert _same(getattr(m, f), cols[f][k]), (k, f)
        assert m.mode == modes[k]


def test_the_faulty_run_carries_nan_errors(run):
    sc, header, rows, msgs, _ = run
    nan = [m for _, m in msgs["/steerpath/tracking"] if math.isnan(m.cross_track_error)]
    assert (len(nan) > 0) == ("faults" in sc.spec)


def test_path_message_lies_on_the_path(run):
    sc, _, _, msgs, _ = run
    (_, path), = msgs["/steerpath/path"]
    poses = path.poses
    assert path.header.frame_id == "map" and len(poses) >= sc.path.length / 0.01
    s = np.linspace(0.0, sc.path.length, len(poses))
    for k in (0, len(poses) // 3, len(poses) - 1):
        f = sc.path.frame(float(s[k]))
        p = poses[k].pose
        assert p.position.x == pytest.approx(f.x, abs=1e-12) and p.position.y == pytest.approx(f.y, abs=1e-12)
        assert _angle_equal(_yaw(p.orientation), sc.heading.evaluate(float(s[k]), f).theta, 1e-12)


def test_a_second_decoder_reads_it_too(run):
    """mcap-ros2-support's decoder, which parses the embedded schemas itself as other ros2msg
    readers do, gives the same values as rosbags: the custom TrackingState included."""
    from mcap_ros2.decoder import DecoderFactory

    sc, header, rows, msgs, mcap_file = run
    ys = _col(header, rows, "ye")
    got = []
    with open(mcap_file, "rb") as fh:
        for _, channel, _, decoded in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/steerpath/tracking"]):
            got.append(decoded.cross_track_error)
    assert len(got) == len(ys) and all(_same(a, b) for a, b in zip(got, ys))


def test_a_stop_abandons_the_file(run, tmp_path):
    """should_stop() true before the first block: None, and nothing left in the folder."""
    from steerpath.mcaplog import write_mcap

    sc, _, _, _, mcap_file = run
    result = sc.run()
    assert write_mcap(result, tmp_path / "run.mcap", mcap_file.parent / "log.csv", should_stop=lambda: True) is None
    assert list(tmp_path.iterdir()) == []
    assert write_mcap(result, tmp_path / "run.mcap", mcap_file.parent / "log.csv") == tmp_path / "run.mcap"


def test_mcap_without_the_extra_is_a_usage_error(tmp_path):
    code = f"""
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("mcap", "mcap_ros2"):
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None
sys.meta_path.insert(0, Block())
from steerpath.cli import main
sys.exit(main(["run", {str(ROOT / "examples" / "pathplanner_route.toml")!r}, "--out", "o", "--mcap"]))
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "pip install 'steerpath[log]'" in done.stderr and "nothing written" in done.stderr
    assert not (tmp_path / "o").exists()
