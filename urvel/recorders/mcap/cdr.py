"""CDR, as ROS 2 writes it, with named slots: a message encoded once with zeros is a template whose
variable fields (stamps, doubles) are overwritten per step.

Little-endian XCDR1: a 4-byte encapsulation header (00 01 00 00), then fields aligned to their size
relative to the byte after that header; strings are a uint32 length that counts a terminating NUL;
sequences are a uint32 count, then the elements. tests/test_mcap.py compares the bytes with
mcap_ros2's serializer.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np


class CdrWriter:
    """Little-endian CDR with named slots: ``slots[name]`` lists the byte offsets where values went, and
    ``widths[name]`` their size in bytes.

    Offsets count from the start of the payload (the encapsulation header included), so a template's
    variable fields can be overwritten in place.
    """

    def __init__(self) -> None:
        self.buf = bytearray(b"\x00\x01\x00\x00")  # CDR_LE, no options
        self.slots: dict[str, list[int]] = {}
        self.widths: dict[str, int] = {}

    def _align(self, size: int) -> None:
        self.buf += b"\x00" * (-(len(self.buf) - 4) % size)

    def _mark(self, slot: str | None, width: int) -> None:
        if slot is None:
            return
        if self.widths.setdefault(slot, width) != width:
            raise ValueError(
                f"slot {slot!r} is {self.widths[slot]} bytes at one place and {width} at another"
            )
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
        self._mark(slot, 8)
        sec, nanosec = divmod(int(t_ns), 1_000_000_000)
        self.buf += struct.pack("<iI", sec, nanosec)

    def float64s(self, values, slot: str | None = None) -> None:
        """Consecutive float64 fields (a fixed-size group: x y z, or a sequence's elements)."""
        values = np.asarray(values, dtype="<f8").ravel()
        if len(values) == 0:
            return
        self._align(8)
        self._mark(slot, values.nbytes)
        self.buf += values.tobytes()

    def float64_sequence(self, values, slot: str | None = None) -> None:
        self.uint32(len(values))
        self.float64s(values, slot)

    def header(self, t_ns: int, frame_id: str, slot: str | None = "stamp") -> None:
        """std_msgs/Header; its stamp is the slot ``stamp``, which every message's stamps share."""
        self.stamp(t_ns, slot)
        self.string(frame_id)


# One encoder per message type: the slot names are what a topic's fill provides (topics.py).


def encode_joint_state(w: CdrWriter, t_ns: int, names: Sequence[str], position, velocity) -> None:
    """sensor_msgs/msg/JointState with an empty frame_id and no effort; slots position, velocity."""
    w.header(t_ns, "")
    w.uint32(len(names))
    for name in names:
        w.string(name)
    w.float64_sequence(position, "position")
    w.float64_sequence(velocity, "velocity")
    w.float64_sequence([])  # effort


def encode_tf_message(
    w: CdrWriter, t_ns: int, parents: Sequence[str], children: Sequence[str], xyz, quat_xyzw
) -> None:
    """tf2_msgs/msg/TFMessage: transform i is parent i → child i, xyz (J, 3) [m] and quat_xyzw (J, 4)
    (the ROS order); slot ``transform{i}`` is its 7 doubles, translation then rotation."""
    w.uint32(len(parents))
    for i, (parent, child) in enumerate(zip(parents, children, strict=True)):
        w.header(t_ns, parent)
        w.string(child)
        w.float64s(np.concatenate([xyz[i], quat_xyzw[i]]), f"transform{i}")


def encode_pose_stamped(w: CdrWriter, t_ns: int, frame_id: str, xyz_quat_xyzw) -> None:
    """geometry_msgs/msg/PoseStamped from [x, y, z, qx, qy, qz, qw] (m; the ROS order); slot pose."""
    w.header(t_ns, frame_id)
    w.float64s(xyz_quat_xyzw, "pose")


def encode_twist_stamped(w: CdrWriter, t_ns: int, frame_id: str, linear, angular) -> None:
    """geometry_msgs/msg/TwistStamped; slot twist: linear then angular, 6 doubles."""
    w.header(t_ns, frame_id)
    w.float64s(np.concatenate([linear, angular]), "twist")


def encode_float64_multi_array(w: CdrWriter, data) -> None:
    """std_msgs/msg/Float64MultiArray with an empty layout (no dimensions, data_offset 0); slot data."""
    w.uint32(0)  # layout.dim
    w.uint32(0)  # layout.data_offset
    w.float64_sequence(data, "data")


def encode_float64(w: CdrWriter, value: float) -> None:
    """std_msgs/msg/Float64; slot data."""
    w.float64s([value], "data")


def encode_string(w: CdrWriter, value: str) -> None:
    """std_msgs/msg/String."""
    w.string(value)
