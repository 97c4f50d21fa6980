"""The ROS 2 recording (SPEC §7): an MCAP file, profile ``ros2``, every channel CDR with a ``ros2msg`` schema.

Speed is the design constraint: mcap_ros2's encoder and mcap's ``Writer.add_message`` cost about 20–60 µs
and 4 µs per message in Python, and a step has nine messages. Every per-step message here has a fixed
size (the joint names, frame names and array lengths never change within a run), so each is encoded once
as a *template* with the byte offsets of its variable fields (stamps, doubles). A chunk of n steps is
then an (n, bytes per step) uint8 array: the template tiled n times, with each variable field written as
one numpy column assignment. The MCAP records around it (chunks, message indexes, summary) are written
here too, using ``mcap.records`` for every record but the per-message ones.

CDR is little-endian XCDR1 as ROS 2 writes it: a 4-byte encapsulation header (00 01 00 00), then fields
aligned to their size relative to the byte after that header; strings are a uint32 length that counts a
terminating NUL; sequences are a uint32 count, then the elements. Tests compare the bytes with
mcap_ros2's serializer.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

import urvel
from urvel.plan import Plan
from urvel.recorders.base import commit, discard, temp_path
from urvel.recorders.links import parse_urdf
from urvel.streams import Chunk as StreamChunk
from urvel.streams import Final

# --- message definitions: ROS 2 .msg texts, dependencies appended (the rosbag2 / MCAP ros2msg form) ---

_SEP = "=" * 80 + "\n"


def _msgdef(main: str, *deps: tuple[str, str]) -> str:
    return main + "".join(f"{_SEP}MSG: {name}\n{text}" for name, text in deps)


_TIME = ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n")
_HEADER = ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n")
_VECTOR3 = ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n")
_POINT = ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n")
_QUATERNION = ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n")

MSGDEFS: dict[str, str] = {
    "sensor_msgs/msg/JointState": _msgdef(
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        _HEADER,
        _TIME,
    ),
    "tf2_msgs/msg/TFMessage": _msgdef(
        "geometry_msgs/TransformStamped[] transforms\n",
        (
            "geometry_msgs/TransformStamped",
            "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
        ),
        _HEADER,
        _TIME,
        ("geometry_msgs/Transform", "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"),
        _VECTOR3,
        _QUATERNION,
    ),
    "std_msgs/msg/String": "string data\n",
    "geometry_msgs/msg/PoseStamped": _msgdef(
        "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
        _HEADER,
        _TIME,
        ("geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"),
        _POINT,
        _QUATERNION,
    ),
    "geometry_msgs/msg/TwistStamped": _msgdef(
        "std_msgs/Header header\ngeometry_msgs/Twist twist\n",
        _HEADER,
        _TIME,
        ("geometry_msgs/Twist", "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"),
        _VECTOR3,
    ),
    "std_msgs/msg/Float64MultiArray": _msgdef(
        "std_msgs/MultiArrayLayout layout\nfloat64[] data\n",
        ("std_msgs/MultiArrayLayout", "std_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n"),
        ("std_msgs/MultiArrayDimension", "string label\nuint32 size\nuint32 stride\n"),
    ),
    "std_msgs/msg/Float64": "float64 data\n",
}

# topic → type, in channel order (SPEC §7)
TOPICS: dict[str, str] = {
    "/robot_description": "std_msgs/msg/String",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tool_pose": "geometry_msgs/msg/PoseStamped",
    "/target_pose": "geometry_msgs/msg/PoseStamped",
    "/controller/error": "geometry_msgs/msg/TwistStamped",
    "/controller/command": "std_msgs/msg/Float64MultiArray",
    "/controller/manipulability": "std_msgs/msg/Float64MultiArray",
    "/controller/singular_values": "std_msgs/msg/Float64MultiArray",
    "/controller/damping": "std_msgs/msg/Float64",
}
LATCHED = ("/robot_description", "/tf_static")

# rosbag2's QoS record for a latched (transient local, reliable) publisher, so `ros2 bag play` latches them.
_QOS_LATCHED = (
    "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1\n"
    "  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n"
    "  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n"
    "  liveliness: 1\n"
    "  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
    "  avoid_ros_namespace_conventions: false\n"
)

# --- CDR ------------------------------------------------------------------------------------------------


class CdrWriter:
    """Little-endian CDR with named slots: ``slots[name]`` lists the byte offsets where values went.

    Offsets count from the start of the payload (the encapsulation header included), so a template's
    variable fields can be overwritten in place.
    """

    def __init__(self) -> None:
        self.buf = bytearray(b"\x00\x01\x00\x00")  # CDR_LE, no options
        self.slots: dict[str, list[int]] = {}

    def _align(self, size: int) -> None:
        self.buf += b"\x00" * (-(len(self.buf) - 4) % size)

    def _mark(self, slot: str | None) -> None:
        if slot is not None:
            self.slots.setdefault(slot, []).append(len(self.buf))

    def uint32(self, value: int) -> None:
        self._align(4)
        self.buf += struct.pack("<I", value)

    def string(self, value: str) -> None:
        data = value.encode()
        self.uint32(len(data) + 1)
        self.buf += data + b"\x00"

    def stamp(self, t_ns: int, slot: str | None = None) -> None:
        """builtin_interfaces/Time: int32 sec, uint32 nanosec."""
        self._align(4)
        self._mark(slot)
        sec, nanosec = divmod(int(t_ns), 1_000_000_000)
        self.buf += struct.pack("<iI", sec, nanosec)

    def float64s(self, values, slot: str | None = None) -> None:
        """Consecutive float64 fields (a fixed-size group: x y z, or a sequence's elements)."""
        values = np.asarray(values, dtype="<f8").ravel()
        if len(values) == 0:
            return
        self._align(8)
        self._mark(slot)
        self.buf += values.tobytes()

    def float64_sequence(self, values, slot: str | None = None) -> None:
        self.uint32(len(values))
        self.float64s(values, slot)

    def header(self, t_ns: int, frame_id: str, slot: str | None = "stamp") -> None:
        self.stamp(t_ns, slot)
        self.string(frame_id)


def encode_joint_state(w: CdrWriter, t_ns: int, names, position, velocity) -> None:
    """sensor_msgs/msg/JointState with an empty frame_id and no effort."""
    w.header(t_ns, "")
    w.uint32(len(names))
    for name in names:
        w.string(name)
    w.float64_sequence(position, "position")
    w.float64_sequence(velocity, "velocity")
    w.float64_sequence([])  # effort


def encode_tf_message(w: CdrWriter, t_ns: int, parents, children, xyz, quat_xyzw) -> None:
    """tf2_msgs/msg/TFMessage: transform i is child i in parent i; xyz (J, 3), quat_xyzw (J, 4)."""
    w.uint32(len(parents))
    for i, (parent, child) in enumerate(zip(parents, children, strict=True)):
        w.header(t_ns, parent)
        w.string(child)
        w.float64s(np.concatenate([xyz[i], quat_xyzw[i]]), f"transform{i}")  # translation, then rotation


def encode_pose_stamped(w: CdrWriter, t_ns: int, frame_id: str, xyz_quat_xyzw) -> None:
    """geometry_msgs/msg/PoseStamped from [x, y, z, qx, qy, qz, qw]."""
    w.header(t_ns, frame_id)
    w.float64s(xyz_quat_xyzw, "pose")


def encode_twist_stamped(w: CdrWriter, t_ns: int, frame_id: str, linear, angular) -> None:
    w.header(t_ns, frame_id)
    w.float64s(np.concatenate([linear, angular]), "twist")


def encode_float64_multi_array(w: CdrWriter, data) -> None:
    """std_msgs/msg/Float64MultiArray with an empty layout (no dimensions, data_offset 0)."""
    w.uint32(0)  # layout.dim
    w.uint32(0)  # layout.data_offset
    w.float64_sequence(data, "data")


def encode_float64(w: CdrWriter, value: float) -> None:
    w.float64s([value], "data")


def encode_string(w: CdrWriter, value: str) -> None:
    w.string(value)


# --- MCAP records -----------------------------------------------------------------------------------------

_MESSAGE_PREFIX = struct.Struct(
    "<BQHIQQ"
)  # opcode, record length, channel id, sequence, log time, publish time
_MESSAGE_INDEX_PREFIX = struct.Struct("<BQHI")  # opcode, record length, channel id, entries length


@dataclass
class McapFile:
    """A minimal chunked, indexed MCAP writer: header, schemas, channels, metadata, pre-built chunks, summary.

    Chunks arrive as uncompressed record bytes plus, per channel, the (log time, offset) of each message;
    they are zstd-compressed, written with their message indexes, and listed in the summary.
    """

    stream: BinaryIO
    profile: str
    library: str
    compression_level: int = 1  # zstd: level 3 costs 60 % more time here for 0.5 % smaller files
    schemas: list[Schema] = field(default_factory=list)
    channels: list[Channel] = field(default_factory=list)
    chunk_indexes: list[ChunkIndex] = field(default_factory=list)
    metadata_indexes: list[MetadataIndex] = field(default_factory=list)
    channel_message_counts: dict[int, int] = field(default_factory=dict)
    message_count: int = 0
    message_start_time: int | None = None
    message_end_time: int = 0

    def __post_init__(self) -> None:
        self._zstd = zstandard.ZstdCompressor(level=self.compression_level)
        self.stream.write(MCAP0_MAGIC)
        self._write_records(Header(profile=self.profile, library=self.library))

    def _write_records(self, *records) -> int:
        """Write records at the current position; return that position."""
        builder = RecordBuilder()
        for record in records:
            record.write(builder)
        offset = self.stream.tell()
        self.stream.write(builder.end())
        return offset

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self.schemas) + 1, name=name, encoding=encoding, data=data)
        self.schemas.append(schema)
        self._write_records(schema)
        return schema.id

    def add_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]) -> int:
        channel = Channel(
            id=len(self.channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=metadata,
        )
        self.channels.append(channel)
        self._write_records(channel)
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        record = Metadata(name=name, metadata=data)
        builder = RecordBuilder()
        record.write(builder)
        blob = builder.end()
        offset = self.stream.tell()
        self.stream.write(blob)
        self.metadata_indexes.append(MetadataIndex(offset=offset, length=len(blob), name=name))

    def add_chunk(self, records, index: dict[int, tuple[np.ndarray, np.ndarray]]) -> None:
        """records: the uncompressed message records (a buffer); index: channel → (log times, offsets)."""
        counts = {c: len(times) for c, (times, _) in index.items()}
        if not sum(counts.values()):
            return
        start = min(int(times.min()) for times, _ in index.values() if len(times))
        end = max(int(times.max()) for times, _ in index.values() if len(times))
        data = memoryview(records).cast("B")
        compressed = self._zstd.compress(data)
        chunk = Chunk(
            compression="zstd",
            data=compressed,
            message_start_time=start,
            message_end_time=end,
            uncompressed_crc=zlib.crc32(data),
            uncompressed_size=len(data),
        )
        builder = RecordBuilder()
        chunk.write(builder)
        chunk_blob = builder.end()
        chunk_offset = self.stream.tell()
        self.stream.write(chunk_blob)

        index_offsets, index_parts, pos = {}, [], chunk_offset + len(chunk_blob)
        for channel_id, (times, offsets) in index.items():
            entries = np.empty((len(times), 2), dtype="<u8")
            entries[:, 0], entries[:, 1] = times, offsets
            body = entries.tobytes()
            part = (
                _MESSAGE_INDEX_PREFIX.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(body), channel_id, len(body))
                + body
            )
            index_offsets[channel_id] = pos
            index_parts.append(part)
            pos += len(part)
        self.stream.write(b"".join(index_parts))

        self.chunk_indexes.append(
            ChunkIndex(
                message_start_time=start,
                message_end_time=end,
                chunk_start_offset=chunk_offset,
                chunk_length=len(chunk_blob),
                message_index_offsets=index_offsets,
                message_index_length=pos - chunk_offset - len(chunk_blob),
                compression="zstd",
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        for channel_id, n in counts.items():
            self.channel_message_counts[channel_id] = self.channel_message_counts.get(channel_id, 0) + n
        self.message_count += sum(counts.values())
        self.message_start_time = (
            start if self.message_start_time is None else min(self.message_start_time, start)
        )
        self.message_end_time = max(self.message_end_time, end)

    def finish(self) -> None:
        """Data end, the summary (schemas, channels, statistics, chunk and metadata indexes), footer, magic."""
        self._write_records(DataEnd(data_section_crc=0))
        summary_start = self.stream.tell()
        builder = RecordBuilder()
        offsets = []
        statistics = Statistics(
            message_count=self.message_count,
            schema_count=len(self.schemas),
            channel_count=len(self.channels),
            attachment_count=0,
            metadata_count=len(self.metadata_indexes),
            chunk_count=len(self.chunk_indexes),
            message_start_time=self.message_start_time or 0,
            message_end_time=self.message_end_time,
            channel_message_counts=dict(self.channel_message_counts),
        )
        groups = (
            (Opcode.SCHEMA, self.schemas),
            (Opcode.CHANNEL, self.channels),
            (Opcode.STATISTICS, [statistics]),
            (Opcode.CHUNK_INDEX, self.chunk_indexes),
            (Opcode.METADATA_INDEX, self.metadata_indexes),
        )
        for opcode, records in groups:
            if not records:
                continue
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(
                SummaryOffset(
                    group_opcode=opcode,
                    group_start=summary_start + group_start,
                    group_length=builder.count - group_start,
                )
            )
        summary_offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        footer_prefix = struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start)
        crc = zlib.crc32(footer_prefix, zlib.crc32(summary))
        self.stream.write(summary)
        self._write_records(
            Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc)
        )
        self.stream.write(MCAP0_MAGIC)


# --- the recorder ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Message:
    """One per-step message in the step template: its channel, where its record starts, its slots."""

    channel_id: int
    record_offset: int  # in the step
    slots: dict[str, list[int]]  # name → offsets in the step


class McapRecorder:
    """Writes a run to ``path`` as a ROS 2 MCAP (SPEC §7); see the module docstring for how."""

    chunk_bytes = 4 << 20  # target uncompressed MCAP chunk size

    def __init__(self, plan: Plan, path: Path):
        self.plan = plan
        self.path = Path(path)
        self._tmp = temp_path(self.path)
        self._stream = open(self._tmp, "wb")  # closed in close() or abort()
        self._steps = 0
        robot = plan.robot
        self._base = robot.base_frame
        urdf_text = plan.robot_description  # the URDF with the limits this run used, not the file's
        self._tree = parse_urdf(urdf_text)
        self._file = McapFile(self._stream, "ros2", f"urvel/{urvel.__version__}")

        schema_ids = {
            t: self._file.add_schema(t, "ros2msg", MSGDEFS[t].encode())
            for t in dict.fromkeys(TOPICS.values())
        }
        self._channel = {
            topic: self._file.add_channel(
                topic,
                "cdr",
                schema_ids[kind],
                {"offered_qos_profiles": _QOS_LATCHED} if topic in LATCHED else {},
            )
            for topic, kind in TOPICS.items()
        }

        # Per-goal target poses [x, y, z, qx, qy, qz, qw], w ≥ 0.
        # The controller's own goal quaternions, so /target_pose is exactly what it tracked.
        quat = np.asarray(plan.goal_quat_wxyz, dtype=float).reshape(-1, 4)[:, [1, 2, 3, 0]]
        quat *= np.where(quat[:, 3:] < 0, -1.0, 1.0)
        self._goal_pose = np.concatenate([plan.base_from_goal[:, :3, 3], quat], axis=1)

        self._write_static(urdf_text)
        self._build_template()

    # latched messages, once at t = 0
    def _write_static(self, urdf_text: str) -> None:
        t0 = 0
        description = CdrWriter()
        encode_string(description, urdf_text)

        fixed = self._tree.fixed
        parents = [j.parent for j in fixed] + [self._base] * len(self.plan.goal_names)
        children = [j.child for j in fixed] + list(self.plan.goal_names)
        xyz = np.array([j.xyz for j in fixed] + list(self._goal_pose[:, :3])).reshape(-1, 3)
        quat = np.array([j.quat_xyzw for j in fixed] + list(self._goal_pose[:, 3:])).reshape(-1, 4)
        static = CdrWriter()
        encode_tf_message(static, t0, parents, children, xyz, quat)

        records, index, pos = [], {}, 0
        for topic, payload in (("/robot_description", description.buf), ("/tf_static", static.buf)):
            channel = self._channel[topic]
            records.append(
                _MESSAGE_PREFIX.pack(Opcode.MESSAGE, 22 + len(payload), channel, 0, t0, t0) + payload
            )
            index[channel] = (np.array([t0]), np.array([pos]))
            pos += len(records[-1])
        self._file.add_chunk(b"".join(records), index)

    def _build_template(self) -> None:
        """Encode one step of every per-step topic with zeros; remember where the variable fields are."""
        plan, tree = self.plan, self._tree
        nv, J = plan.nv, len(tree.moving)
        zeros = np.zeros
        payloads = {}
        for topic in TOPICS:
            if topic in LATCHED:
                continue
            w = CdrWriter()
            if topic == "/joint_states":
                encode_joint_state(w, 0, plan.robot.joint_names, zeros(nv), zeros(nv))
            elif topic == "/tf":
                parents, children = [j.parent for j in tree.moving], [j.child for j in tree.moving]
                encode_tf_message(w, 0, parents, children, zeros((J, 3)), zeros((J, 4)))
            elif topic in ("/tool_pose", "/target_pose"):
                encode_pose_stamped(w, 0, self._base, zeros(7))
            elif topic == "/controller/error":
                encode_twist_stamped(w, 0, self._base, zeros(3), zeros(3))
            elif topic == "/controller/command":
                encode_float64_multi_array(w, zeros(nv))
            elif topic == "/controller/manipulability":
                encode_float64_multi_array(w, zeros(3))
            elif topic == "/controller/singular_values":
                encode_float64_multi_array(w, zeros(6))
            elif topic == "/controller/damping":
                encode_float64(w, 0.0)
            payloads[topic] = w

        template, messages, pos = bytearray(), {}, 0
        for topic, w in payloads.items():
            channel = self._channel[topic]
            record = _MESSAGE_PREFIX.pack(Opcode.MESSAGE, 22 + len(w.buf), channel, 0, 0, 0) + w.buf
            body = pos + _MESSAGE_PREFIX.size
            slots = {name: [body + o for o in offs] for name, offs in w.slots.items()}
            slots["record"] = [pos + 11]  # sequence, log time, publish time: 20 bytes
            messages[topic] = _Message(channel, pos, slots)
            template += record
            pos += len(record)
        self._template = np.frombuffer(bytes(template), dtype=np.uint8)
        self._messages = messages

    def write(self, chunk: StreamChunk) -> None:
        """Encode the chunk's steps and write them as one or more MCAP chunks."""
        n = len(chunk)
        if n == 0:
            return
        L = len(self._template)
        per_chunk = max(1, self.chunk_bytes // L)
        for a in range(0, n, per_chunk):
            self._write_steps(chunk, a, min(n, a + per_chunk), L)
        self._steps += n

    def _write_steps(self, chunk: StreamChunk, a: int, b: int, L: int) -> None:
        n = b - a
        t = np.ascontiguousarray(chunk.t_ns[a:b], dtype=np.int64)
        record = np.empty(n, dtype=[("seq", "<u4"), ("log", "<u8"), ("pub", "<u8")])
        record["seq"], record["log"], record["pub"] = chunk.step[a:b], t, t
        stamp = np.empty(n, dtype=[("sec", "<i4"), ("nanosec", "<u4")])
        stamp["sec"], stamp["nanosec"] = np.divmod(t, 1_000_000_000)

        xyz, quat = self._tree.joint_transforms(chunk.q[a:b], self.plan.robot.joint_names)
        values = {
            ("/joint_states", "position"): chunk.q[a:b],
            ("/joint_states", "velocity"): chunk.qd[a:b],
            ("/tool_pose", "pose"): chunk.tool_xyzquat[a:b],
            ("/target_pose", "pose"): self._goal_pose[chunk.goal[a:b]],
            ("/controller/error", "twist"): np.concatenate([chunk.e_pos[a:b], chunk.e_ori[a:b]], axis=1),
            ("/controller/command", "data"): chunk.u[a:b],
            ("/controller/manipulability", "data"): np.stack(
                [chunk.w[a:b], chunk.w_position[a:b], chunk.w_orientation[a:b]], axis=1
            ),
            ("/controller/singular_values", "data"): chunk.sigma[a:b],
            ("/controller/damping", "data"): chunk.lam[a:b, None],
        }
        tf = np.concatenate([xyz, quat], axis=2)  # (n, J, 7)
        for i in range(tf.shape[1]):
            values[("/tf", f"transform{i}")] = tf[:, i]

        buf = np.empty((n, L), dtype=np.uint8)
        buf[:] = self._template
        as_bytes = {
            "record": record.view(np.uint8).reshape(n, 20),
            "stamp": stamp.view(np.uint8).reshape(n, 8),
        }
        for topic, message in self._messages.items():
            for name, offsets in message.slots.items():
                data = as_bytes.get(name)
                if data is None:
                    data = (
                        np.ascontiguousarray(values[(topic, name)], dtype="<f8").view(np.uint8).reshape(n, -1)
                    )
                width = data.shape[1]
                for o in offsets:
                    buf[:, o : o + width] = data

        rows = np.arange(n, dtype=np.uint64) * np.uint64(L)
        index = {m.channel_id: (t, rows + np.uint64(m.record_offset)) for m in self._messages.values()}
        self._file.add_chunk(buf, index)

    def close(self, final: Final | None) -> None:
        """Finish the file (also for an interrupted run, ``final`` None) and move it to its final name."""
        from urvel.scenario import dump

        self._file.add_metadata(
            "urvel",
            {
                "scenario": dump(self.plan.scenario),
                "version": urvel.__version__,
                "steps": str(self._steps),
                "complete": "true" if final is not None else "false",
            },
        )
        self._file.finish()
        self._stream.close()
        commit(self._tmp, self.path)

    def abort(self) -> None:
        """Drop the partial file."""
        self._stream.close()
        discard(self._tmp)
