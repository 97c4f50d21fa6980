"""The ROS 2 MCAP recording (docs/outputs.md), read back with independent tools: rosbags, mcap, mcap_ros2, rerun.

Messages are decoded with rosbags' ROS 2 Humble type store (not the schemas in the file), and their
bytes are compared with mcap_ros2's serializer fed the Humble message definitions.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from helpers import rerun_cli
from mcap.reader import make_reader
from mcap_ros2._dynamic import serialize_dynamic
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

import urvel
from urvel.atomic import temp_path
from urvel.plan import build_plan
from urvel.recorders.mcap import McapRecorder
from urvel.recorders.mcap.cdr import encode_float64_multi_array
from urvel.recorders.mcap.msgdefs import QOS_LATCHED
from urvel.recorders.mcap.topics import TOPICS, Topic
from urvel.scenario import validate
from urvel.simulate import Simulator, run_arrays
from urvel.streams import rows

HUMBLE = get_typestore(Stores.ROS2_HUMBLE)

EXPECTED_TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/robot_description": "std_msgs/msg/String",
    "/tool_pose": "geometry_msgs/msg/PoseStamped",
    "/target_pose": "geometry_msgs/msg/PoseStamped",
    "/controller/error": "geometry_msgs/msg/TwistStamped",
    "/controller/command": "std_msgs/msg/Float64MultiArray",
    "/controller/manipulability": "std_msgs/msg/Float64MultiArray",
    "/controller/singular_values": "std_msgs/msg/Float64MultiArray",
    "/controller/damping": "std_msgs/msg/Float64",
}

DT_S = 0.002
STEPS = 150


def _scenario(model: str) -> dict:
    return {
        "robot": {"model": model, "joint_velocity_limit": 0.3},  # low, so that qd ≠ u at times
        "simulation": {
            "dt": DT_S,
            "duration": STEPS * DT_S,
            "initial": [0, "-pi/2", "pi/2", "-pi/2", "-pi/2", 0],
        },
        "controller": {"lambda": 0.05},
        "targets": {
            "t1": {"joints": [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]},
            "t2": {"position": [0.25, 0.15, 0.30], "rotation": {"rpy": ["pi", 0, "pi/2"]}},
        },
        "singular": {
            "singular_1": [0, "-pi/2", 0, "-pi/2", 0, 0],
            "singular_2": ["pi/3", 0, 0, "-pi/2", 0, 0],
        },
        "schedule": [{"at": 0.0, "target": "t1"}, {"at": 0.1, "target": "t2"}, {"at": 0.2, "lambda": 0.01}],
    }


class Recording:
    """A written MCAP plus the simulation it came from, decoded once."""

    def __init__(self, model: str, folder: Path, chunk_bytes: int | None = None):
        self.plan = build_plan(validate(_scenario(model), "test.yaml"))
        self.path = folder / f"{model}.mcap"
        recorder = McapRecorder(self.plan, self.path)
        if chunk_bytes is not None:
            recorder.chunk_bytes = chunk_bytes  # several MCAP chunks per simulation chunk
        sim = Simulator([self.plan], chunk_steps=64)
        for chunks in sim:
            recorder.write(chunks[0])
        recorder.close(sim.final[0])
        (self.run,), _ = run_arrays([self.plan])  # an independent simulation of the same plan

        self.raw: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
        self.msgs: dict[str, list[tuple[int, object]]] = defaultdict(list)
        with AnyReader([self.path]) as reader:
            self.types = {c.topic: c.msgtype for c in reader.connections}
            self.file_msgdefs = {c.msgtype: c.msgdef.data for c in reader.connections}
            for conn, t, raw in reader.messages():
                self.raw[conn.topic].append((t, raw))
                self.msgs[conn.topic].append((t, HUMBLE.deserialize_cdr(raw, conn.msgtype)))


@pytest.fixture(scope="module", params=["ur3e", "ur5"])
def rec(request, tmp_path_factory) -> Recording:
    chunk_bytes = 40_000 if request.param == "ur5" else None
    return Recording(request.param, tmp_path_factory.mktemp(request.param), chunk_bytes)


def _t_ns(k: int) -> int:
    return round(k * DT_S * 1e9)


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _se3(translation, rotation) -> pin.SE3:
    return pin.XYZQUATToSE3(np.array([translation.x, translation.y, translation.z, *_xyzw(rotation)]))


def _xyzw(q) -> list[float]:
    return [q.x, q.y, q.z, q.w]


def test_every_topic_has_its_type(rec):
    """Every topic of docs/outputs.md is in the file with its ROS 2 type, and nothing else is."""
    assert rec.types == EXPECTED_TOPICS


def test_schemas_define_the_humble_types(rec):
    """Each schema in the file parses to the same fields as ROS 2 Humble's definition of its type."""
    for msgtype, text in rec.file_msgdefs.items():
        ours = get_types_from_msg(text, msgtype)
        theirs = get_types_from_msg(HUMBLE.generate_msgdef(msgtype, ros_version=2)[0], msgtype)
        assert ours.keys() == theirs.keys()
        for name in ours:
            assert ours[name][1] == theirs[name][1], name  # field names and types, in order


def test_per_step_topics_have_one_message_per_step_at_t_k(rec):
    """Each per-step topic has one message per step, logged and stamped at t_k = k·dt in integer ns."""
    expected = [_t_ns(k) for k in range(STEPS)]
    for topic in EXPECTED_TOPICS:
        if topic in ("/tf_static", "/robot_description"):
            assert [t for t, _ in rec.msgs[topic]] == [0], topic
            continue
        assert [t for t, _ in rec.msgs[topic]] == expected, topic
        if hasattr(rec.msgs[topic][0][1], "header"):
            assert [_stamp_ns(m) for _, m in rec.msgs[topic]] == expected, topic


def test_joint_states_equal_the_simulation(rec):
    """/joint_states carries the joint names, q_k and qd_k of the simulation, bit for bit."""
    msgs = [m for _, m in rec.msgs["/joint_states"]]
    assert all(m.name == list(rec.plan.robot.joint_names) for m in msgs)
    np.testing.assert_array_equal(np.array([m.position for m in msgs]), rec.run.q)
    np.testing.assert_array_equal(np.array([m.velocity for m in msgs]), rec.run.qd)
    assert all(len(m.effort) == 0 for m in msgs)
    assert rec.run.saturated.any()  # so velocity (qd, after the limit) and command (u) differ


def test_controller_topics_equal_the_simulation(rec):
    """Error, command, manipulability, singular values, damping and both poses equal the simulated arrays."""
    run, plan = rec.run, rec.plan
    m = {topic: [msg for _, msg in rec.msgs[topic]] for topic in rec.msgs}
    err = np.array([[*_v3(x.twist.linear), *_v3(x.twist.angular)] for x in m["/controller/error"]])
    np.testing.assert_array_equal(err, np.concatenate([run.e_pos, run.e_ori], axis=1))
    np.testing.assert_array_equal(np.array([x.data for x in m["/controller/command"]]), run.u)
    manip = np.array([x.data for x in m["/controller/manipulability"]])
    np.testing.assert_array_equal(manip, np.stack([run.w, run.w_position, run.w_orientation], axis=1))
    np.testing.assert_array_equal(np.array([x.data for x in m["/controller/singular_values"]]), run.sigma)
    np.testing.assert_array_equal(np.array([x.data for x in m["/controller/damping"]]), run.lam)
    assert set(run.lam) == {0.05, 0.01}

    tool = np.array([[*_v3(x.pose.position), *_xyzw(x.pose.orientation)] for x in m["/tool_pose"]])
    np.testing.assert_array_equal(tool, run.tool_xyzquat)
    assert all(x.header.frame_id == "base_link" for x in m["/tool_pose"] + m["/target_pose"])
    assert all(x.pose.orientation.w >= 0 for x in m["/target_pose"])
    for k, x in enumerate(m["/target_pose"]):
        T = _se3(x.pose.position, x.pose.orientation).homogeneous
        np.testing.assert_allclose(T, plan.base_from_goal[run.goal[k]], atol=1e-12)
    assert set(run.goal) == {0, 1}  # the schedule switched targets


def _v3(v) -> list[float]:
    return [v.x, v.y, v.z]


def _static_frames(rec) -> dict[str, tuple[str, pin.SE3]]:
    ((_, msg),) = rec.msgs["/tf_static"]
    return {
        tf.child_frame_id: (tf.header.frame_id, _se3(tf.transform.translation, tf.transform.rotation))
        for tf in msg.transforms
    }


def test_tf_chain_reproduces_the_tool_pose(rec):
    """Chaining /tf_static and /tf from base_link to tool0 gives Pinocchio's tool0 pose to 1e-9, every step."""
    static = _static_frames(rec)
    for k, (_, msg) in enumerate(rec.msgs["/tf"]):
        parent_of = dict(static)
        for tf in msg.transforms:
            assert tf.child_frame_id not in parent_of
            parent_of[tf.child_frame_id] = (
                tf.header.frame_id,
                _se3(tf.transform.translation, tf.transform.rotation),
            )
        frame, base_from_tool = "tool0", pin.SE3.Identity()
        while frame != "base_link":
            frame, parent_from_frame = parent_of[frame]
            base_from_tool = parent_from_frame * base_from_tool
        expected = pin.XYZQUATToSE3(rec.run.tool_xyzquat[k])
        np.testing.assert_allclose(base_from_tool.translation, expected.translation, atol=1e-9)
        np.testing.assert_allclose(base_from_tool.rotation, expected.rotation, atol=1e-9)


def test_tf_static_holds_every_goal_frame(rec):
    """/tf_static holds base_link → every target and singular frame, at its pose."""
    static = _static_frames(rec)
    names = ["t1", "t2", "singular_1", "singular_2"]
    assert list(rec.plan.goal_names) == names
    for i, name in enumerate(names):
        parent, T = static[name]
        assert parent == "base_link"
        np.testing.assert_allclose(T.homogeneous, rec.plan.base_from_goal[i], atol=1e-12)


def test_robot_description_is_the_urdf(rec):
    """/robot_description is the robot's URDF with the run's limits, once."""
    ((_, msg),) = rec.msgs["/robot_description"]
    assert msg.data == rec.plan.robot_description
    assert "<robot" in msg.data and 'velocity="0.3"' in msg.data


def test_metadata_record_holds_scenario_and_version(rec):
    """The `urvel` metadata record holds the resolved scenario YAML and the urvel version."""
    with open(rec.path, "rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
    assert meta["urvel"]["version"] == urvel.__version__
    scenario = yaml.safe_load(meta["urvel"]["scenario"])
    assert scenario["simulation"]["duration"] == pytest.approx(STEPS * DT_S)
    assert set(scenario["targets"]) == {"t1", "t2"}
    assert meta["urvel"]["complete"] == "true"
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert all(c.compression == "zstd" for c in summary.chunk_indexes)


def _expected_messages(rec, topic: str, k: int, t: int) -> dict:
    """What topic's message at step k must hold, built from the simulation arrays."""
    run, stamp = rec.run, {"sec": t // 1_000_000_000, "nanosec": t % 1_000_000_000}

    def header(frame):
        return {"stamp": stamp, "frame_id": frame}

    def pose(p):
        return {
            "position": dict(zip("xyz", p[:3], strict=True)),
            "orientation": dict(zip("xyzw", p[3:], strict=True)),
        }

    def array(values):
        return {"layout": {"dim": [], "data_offset": 0}, "data": list(values)}

    if topic == "/joint_states":
        names = list(rec.plan.robot.joint_names)
        return {
            "header": header(""),
            "name": names,
            "position": list(run.q[k]),
            "velocity": list(run.qd[k]),
            "effort": [],
        }
    if topic == "/tool_pose":
        return {"header": header("base_link"), "pose": pose(run.tool_xyzquat[k])}
    if topic == "/target_pose":
        g = run.goal[k]  # the controller's goal quaternion, sign chosen so that w ≥ 0
        w, x, y, z = rec.plan.goal_quat_wxyz[g] * (1.0 if rec.plan.goal_quat_wxyz[g][0] >= 0 else -1.0)
        return {"header": header("base_link"), "pose": pose([*rec.plan.base_from_goal[g][:3, 3], x, y, z, w])}
    if topic == "/controller/error":
        twist = {
            "linear": dict(zip("xyz", run.e_pos[k], strict=True)),
            "angular": dict(zip("xyz", run.e_ori[k], strict=True)),
        }
        return {"header": header("base_link"), "twist": twist}
    if topic == "/controller/command":
        return array(run.u[k])
    if topic == "/controller/manipulability":
        return array([run.w[k], run.w_position[k], run.w_orientation[k]])
    if topic == "/controller/singular_values":
        return array(run.sigma[k])
    if topic == "/controller/damping":
        return {"data": run.lam[k]}
    raise KeyError(topic)


def _humble_encoder(msgtype: str):
    return serialize_dynamic(msgtype, HUMBLE.generate_msgdef(msgtype, ros_version=2)[0])[msgtype]


def test_cdr_bytes_equal_mcap_ros2(rec):
    """Every message's bytes equal mcap_ros2's serialization of the expected message (Humble definitions)."""
    for topic, msgtype in EXPECTED_TOPICS.items():
        encode = _humble_encoder(msgtype)
        if topic == "/robot_description":
            ((_, raw),) = rec.raw[topic]
            assert raw == encode({"data": rec.plan.robot_description})
            continue
        if topic in ("/tf", "/tf_static"):
            for (_, raw), (_, msg) in zip(rec.raw[topic], rec.msgs[topic], strict=True):
                transforms = [
                    {
                        "header": {
                            "stamp": {"sec": tf.header.stamp.sec, "nanosec": tf.header.stamp.nanosec},
                            "frame_id": tf.header.frame_id,
                        },
                        "child_frame_id": tf.child_frame_id,
                        "transform": {
                            "translation": dict(zip("xyz", _v3(tf.transform.translation), strict=True)),
                            "rotation": dict(zip("xyzw", _xyzw(tf.transform.rotation), strict=True)),
                        },
                    }
                    for tf in msg.transforms
                ]
                assert raw == encode({"transforms": transforms}), topic
            continue
        for k, (t, raw) in enumerate(rec.raw[topic]):
            assert raw == encode(_expected_messages(rec, topic, k, t)), (topic, k)


def test_tf_moving_frames_are_the_urdf_links(rec):
    """/tf carries one transform per moving URDF joint, parent link → child link, and /tf_static the fixed ones."""
    (_, msg) = rec.msgs["/tf"][0]
    pairs = [(tf.header.frame_id, tf.child_frame_id) for tf in msg.transforms]
    assert [child for _, child in pairs] == [
        "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link",
    ]  # fmt: skip
    static = _static_frames(rec)
    assert static["base"][0] == "base_link" and static["tool0"][0] == "wrist_3_link"


def test_rerun_mcap_check_passes(rec, tmp_path):
    """`rerun mcap check --full` (Rerun's own MCAP reader and ROS 2 decoder) finds no issue and exits 0."""
    result = rerun_cli("mcap", "check", "--full", str(rec.path), home=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    for topic in EXPECTED_TOPICS:
        assert topic in result.stdout


def _plan(model: str = "ur3e"):
    return build_plan(validate(_scenario(model), "test.yaml"))


def test_interrupted_run_gives_a_finished_file(tmp_path):
    """close(None) after part of a run still leaves a valid, indexed file holding the steps written."""
    plan = _plan()
    path = tmp_path / "run.mcap"
    recorder = McapRecorder(plan, path)
    first = next(iter(Simulator([plan], chunk_steps=40)))[0]
    recorder.write(first)
    assert not path.exists()  # only complete files appear
    recorder.close(None)
    with AnyReader([path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/joint_states"] == 40 and counts["/tf_static"] == 1
    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary().statistics.message_count == 2 + 9 * 40
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert meta["urvel"]["complete"] == "false" and meta["urvel"]["steps"] == "40"


def _messages(path: Path) -> list[tuple[int, int, int, int, bytes]]:
    with open(path, "rb") as f:
        return [
            (m.channel_id, m.sequence, m.log_time, m.publish_time, m.data)
            for _, _, m in make_reader(f).iter_messages(log_time_order=True)
        ]


def test_messages_do_not_depend_on_how_the_run_is_chunked(tmp_path):
    """The same run written in simulation chunks of 150, of 7 and of mixed sizes (each cut further into
    MCAP chunks of 5 steps in one case) holds the same messages, byte for byte: the reused step buffer
    keeps nothing of an earlier chunk."""
    plan = _plan()
    (run,), _ = run_arrays([plan])
    written = []
    for name, cuts, chunk_bytes in (("whole", [150], None), ("sevens", [7] * 21 + [3], None),
                                    ("mixed", [64, 1, 30, 55], 5 * 1607)):  # fmt: skip
        path = tmp_path / f"{name}.mcap"
        recorder = McapRecorder(plan, path)
        if chunk_bytes is not None:
            recorder.chunk_bytes = chunk_bytes
        a = 0
        for n in cuts:
            recorder.write(rows(run, a, a + n))
            a += n
        assert a == STEPS
        recorder.close(None)
        written.append(_messages(path))
    assert len(written[0]) == 2 + 9 * STEPS
    assert written[1] == written[0] and written[2] == written[0]


def test_abort_leaves_nothing(tmp_path):
    """abort() removes the partial file and never creates the final one."""
    plan = _plan()
    path = tmp_path / "run.mcap"
    recorder = McapRecorder(plan, path)
    recorder.write(next(iter(Simulator([plan], chunk_steps=10)))[0])
    recorder.abort()
    assert not path.exists() and not temp_path(path).exists()
    assert list(tmp_path.iterdir()) == []


def test_channels_are_the_topic_table_in_order(rec):
    """The file's channels are topics.TOPICS in table order; the latched ones carry the latched QoS."""
    with open(rec.path, "rb") as f:
        channels = sorted(make_reader(f).get_summary().channels.values(), key=lambda c: c.id)
    assert [c.topic for c in channels] == [t.name for t in TOPICS]
    for channel, topic in zip(channels, TOPICS, strict=True):
        assert (channel.metadata.get("offered_qos_profiles") == QOS_LATCHED) == topic.latched


def _run_with(topics, path: Path):
    plan = _plan()
    recorder = McapRecorder(plan, path, topics)
    sim = Simulator([plan], chunk_steps=40)
    for chunks in sim:
        recorder.write(chunks[0])
    recorder.close(sim.final[0])
    return sim


def test_one_table_entry_adds_a_topic(tmp_path):
    """An extra Topic entry alone is a new channel, one message per step, holding what its fill gives."""
    extra = Topic(
        "/controller/position_error",
        "std_msgs/msg/Float64MultiArray",
        lambda w, s: encode_float64_multi_array(w, np.zeros(3)),
        lambda s, c: {"data": c.e_pos},
    )
    path = tmp_path / "run.mcap"
    _run_with((*TOPICS, extra), path)
    with AnyReader([path]) as reader:
        (conn,) = [c for c in reader.connections if c.topic == extra.name]
        got = np.array(
            [HUMBLE.deserialize_cdr(raw, conn.msgtype).data for _, _, raw in reader.messages([conn])]
        )
    (run,), _ = run_arrays([_plan()])
    np.testing.assert_array_equal(got, run.e_pos)


def test_a_fill_of_the_wrong_width_is_refused(tmp_path):
    """A fill whose values do not match its template's slot raises, naming the topic and the slot."""
    wrong = Topic(
        "/wrong",
        "std_msgs/msg/Float64MultiArray",
        lambda w, s: encode_float64_multi_array(w, np.zeros(2)),
        lambda s, c: {"data": c.e_pos},
    )
    with pytest.raises(ValueError, match="/wrong: slot 'data' is 16 bytes, its fill gives 24"):
        _run_with((*TOPICS, wrong), tmp_path / "run.mcap")
