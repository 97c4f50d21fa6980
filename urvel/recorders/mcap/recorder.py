"""Writes a run as a ROS 2 MCAP file (profile ``ros2``, every channel CDR with a ``ros2msg`` schema; the
topics are in ``topics.py`` and docs/outputs.md).

Speed is the design constraint: mcap_ros2's encoder costs 20–60 µs per message in Python, and a step
has nine messages. Every per-step message has a fixed size (the joint names, frame names and array
lengths never change within a run), so each is encoded once as a template with named slots. A chunk of n
steps is then n rows of one reused (steps, bytes per step) uint8 buffer holding the template
(``steps.StepBuffer``), each slot written as one typed strided assignment. Everything here is derived
from ``topics.TOPICS``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import urvel
from urvel.atomic import commit, discard, temp_path
from urvel.plan import Plan
from urvel.recorders.mcap.cdr import CdrWriter
from urvel.recorders.mcap.container import MESSAGE_PREFIX, MESSAGE_SEQUENCE_OFFSET, McapFile, message_record
from urvel.recorders.mcap.msgdefs import MSGDEFS, QOS_LATCHED
from urvel.recorders.mcap.steps import RECORD_BYTES, RECORD_FIELDS, STAMP_FIELDS, StepBuffer
from urvel.recorders.mcap.topics import TOPICS, Scene, Topic
from urvel.streams import Chunk, Final, rows


@dataclass(frozen=True)
class _Message:
    """One per-step message in the step template: its topic, channel, where its record starts, its slots."""

    topic: Topic
    channel_id: int
    record_offset: int  # in the step
    slots: dict[str, list[int]]  # name → offsets in the step
    widths: dict[str, int]  # name → bytes


@dataclass
class _Views:
    """Where n steps' values go: each message's record fields, every stamp, each message's doubles."""

    records: list[dict[str, np.ndarray]]
    stamps: list[dict[str, np.ndarray]]
    doubles: list[tuple[_Message, list[tuple[str, list[np.ndarray]]]]]


class McapRecorder:
    """Writes ``path`` under a temp name, chunk by chunk; ``close`` finishes and renames it.

    topics: the table to record (default: every topic of run.mcap).
    """

    chunk_bytes = 4 << 20  # target uncompressed MCAP chunk size

    def __init__(self, plan: Plan, path: Path, topics: tuple[Topic, ...] = TOPICS):
        self.plan = plan
        self.topics = topics
        self.path = Path(path)
        self._tmp = temp_path(self.path)
        self._stream = open(self._tmp, "wb")  # closed in close() or abort()
        self._steps = 0
        self._buffer: StepBuffer | None = None  # made at the first write (chunk_bytes may change before)
        self._view_cache: dict[int, _Views] = {}
        try:
            self._scene = Scene.of(plan)
            self._file = McapFile(self._stream, "ros2", f"urvel/{urvel.__version__}")
            types = dict.fromkeys(t.type for t in topics)
            schema = {kind: self._file.add_schema(kind, "ros2msg", MSGDEFS[kind].encode()) for kind in types}
            self._channel = {
                t.name: self._file.add_channel(
                    t.name, "cdr", schema[t.type], {"offered_qos_profiles": QOS_LATCHED} if t.latched else {}
                )
                for t in topics
            }
            self._write_latched()
            self._build_template()
        except BaseException:
            self.abort()
            raise

    def _write_latched(self) -> None:
        """The latched messages, once at t = 0, in one chunk."""
        records, index, pos = [], {}, 0
        for topic in self.topics:
            if topic.latched:
                w = CdrWriter()
                topic.encode(w, self._scene)
                channel = self._channel[topic.name]
                records.append(message_record(channel, bytes(w.buf)))
                index[channel] = (np.array([0]), np.array([pos]))
                pos += len(records[-1])
        self._file.add_chunk(b"".join(records), index)

    def _build_template(self) -> None:
        """Encode one step of every per-step topic with zeros; remember where its slots are."""
        template, messages, pos = bytearray(), [], 0
        for topic in self.topics:
            if topic.latched:
                continue
            w = CdrWriter()
            topic.encode(w, self._scene)
            channel = self._channel[topic.name]
            record = message_record(channel, bytes(w.buf))
            body = pos + MESSAGE_PREFIX.size
            slots = {name: [body + o for o in offsets] for name, offsets in w.slots.items()}
            slots["record"] = [pos + MESSAGE_SEQUENCE_OFFSET]
            widths = {**w.widths, "record": RECORD_BYTES}
            messages.append(_Message(topic, channel, pos, slots, widths))
            template += record
            pos += len(record)
        self._template = np.frombuffer(bytes(template), dtype=np.uint8)
        self._messages = messages

    def write(self, chunk: Chunk) -> None:
        """Encode the chunk's steps and write them as one or more MCAP chunks."""
        n = len(chunk)
        if n == 0:
            return
        per_chunk = max(1, self.chunk_bytes // len(self._template))
        for a in range(0, n, per_chunk):
            self._write_steps(rows(chunk, a, min(n, a + per_chunk)))
        self._steps += n

    def _views(self, n: int) -> _Views:
        """The typed views of n steps' slots (kept: every chunk but the last has the same n)."""
        if self._buffer is None or len(self._buffer.buf) < n:
            self._buffer, self._view_cache = StepBuffer(self._template, n), {}
        if n not in self._view_cache:
            b, views = self._buffer, _Views([], [], [])
            for m in self._messages:
                views.records.append(b.fields(m.slots["record"][0], RECORD_FIELDS, n))
                views.stamps.extend(b.fields(o, STAMP_FIELDS, n) for o in m.slots.get("stamp", ()))
                doubles = [
                    (name, [b.doubles(o, m.widths[name], n) for o in offsets])
                    for name, offsets in m.slots.items()
                    if name not in ("record", "stamp")
                ]
                views.doubles.append((m, doubles))
            self._view_cache = {**dict(list(self._view_cache.items())[-2:]), n: views}
        return self._view_cache[n]

    def _write_steps(self, c: Chunk) -> None:
        n, L = len(c), len(self._template)
        views = self._views(n)
        t = np.asarray(c.t_ns, dtype=np.int64)
        for record in views.records:
            record["seq"][:], record["log"][:], record["pub"][:] = c.step, t, t
        sec, nanosec = np.divmod(t, 1_000_000_000)
        for stamp in views.stamps:
            stamp["sec"][:], stamp["nanosec"][:] = sec, nanosec
        for m, doubles in views.doubles:
            assert m.topic.fill is not None  # only per-step topics have a template
            values = m.topic.fill(self._scene, c)
            for name, targets in doubles:
                data = np.asarray(values[name], dtype=np.float64).reshape(n, -1)
                if data.shape[1] * 8 != m.widths[name]:
                    raise ValueError(
                        f"{m.topic.name}: slot {name!r} is {m.widths[name]} bytes, its fill gives {data.shape[1] * 8}"
                    )
                for target in targets:
                    target[...] = data

        steps = np.arange(n, dtype=np.uint64) * np.uint64(L)
        index = {m.channel_id: (t, steps + np.uint64(m.record_offset)) for m in self._messages}
        self._file.add_chunk(self._buffer.records(n), index)  # type: ignore[union-attr]

    def close(self, final: Final | None) -> None:
        """Finish the file (also for an interrupted run, ``final`` None) and move it to its final name."""

        self._file.add_metadata(
            "urvel",
            {
                "scenario": self.plan.scenario_yaml,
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
