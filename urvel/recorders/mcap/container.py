"""A minimal chunked, indexed MCAP writer: header, schemas, channels, metadata, pre-built chunks, summary.

mcap's ``Writer.add_message`` costs about 4 µs per message in Python, and a step has nine messages. Here a
chunk arrives as its uncompressed message records, already laid out (``recorder.py`` tiles a per-step
template), plus per channel the (log time, offset) of each message; it is zstd-compressed and written
with its message indexes, and listed in the summary. ``mcap.records`` writes every other record.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from typing import BinaryIO

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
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

# A Message record's fixed part: opcode, record length, channel id, sequence, log time, publish time.
MESSAGE_PREFIX = struct.Struct("<BQHIQQ")
MESSAGE_SEQUENCE_OFFSET = 11  # where sequence, log time and publish time (20 bytes) start in a record
_MESSAGE_INDEX_PREFIX = struct.Struct("<BQHI")  # opcode, record length, channel id, entries length
# A Chunk record's fields before its compression string: start and end time, uncompressed size and CRC,
# then the string's length.
_CHUNK_PREFIX = struct.Struct("<QQQII")


def message_record(channel_id: int, payload: bytes, t_ns: int = 0, sequence: int = 0) -> bytes:
    """One Message record, logged and published at t_ns."""
    length = MESSAGE_PREFIX.size - 9 + len(payload)  # the record length excludes opcode and length
    return MESSAGE_PREFIX.pack(Opcode.MESSAGE, length, channel_id, sequence, t_ns, t_ns) + payload


@dataclass
class McapFile:
    """Writes an MCAP file to ``stream``: records as they come, the summary and footer in ``finish``."""

    stream: BinaryIO
    profile: str
    library: str
    # zstd's fast level -3: 2–4 µs a step less than level 1 in the child writer, for a 5 % larger file
    # (level 3 cost 60 % more time than 1 for 0.5 % smaller files); make bench
    compression_level: int = -3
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

    def _write_records(self, *records) -> tuple[int, int]:
        """Write records at the current position; return that position and the bytes written."""
        builder = RecordBuilder()
        for record in records:
            record.write(builder)
        offset, blob = self.stream.tell(), builder.end()
        self.stream.write(blob)
        return offset, len(blob)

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
        offset, length = self._write_records(Metadata(name=name, metadata=data))
        self.metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))

    def add_chunk(self, records, index: dict[int, tuple[np.ndarray, np.ndarray]]) -> None:
        """records: the uncompressed message records (a buffer); index: channel → (log times, offsets)."""
        counts = {c: len(times) for c, (times, _) in index.items()}
        if not sum(counts.values()):
            return
        start = min(int(times.min()) for times, _ in index.values() if len(times))
        end = max(int(times.max()) for times, _ in index.values() if len(times))
        data = memoryview(records).cast("B")
        compressed = self._zstd.compress(data)
        # The Chunk record as mcap.records.Chunk writes it, its compressed bytes written as they are (not
        # copied through mcap's RecordBuilder); uncompressed_crc 0 is "not computed", as the spec allows.
        head = _CHUNK_PREFIX.pack(start, end, len(data), 0, 4) + b"zstd" + struct.pack("<Q", len(compressed))
        chunk_offset, chunk_length = self.stream.tell(), 9 + len(head) + len(compressed)
        self.stream.write(struct.pack("<BQ", Opcode.CHUNK, chunk_length - 9) + head)
        self.stream.write(compressed)

        index_offsets, index_parts, pos = {}, [], chunk_offset + chunk_length
        for channel_id, (times, offsets) in index.items():
            entries = np.empty((len(times), 2), dtype="<u8")
            entries[:, 0], entries[:, 1] = times, offsets
            body = entries.tobytes()
            head = _MESSAGE_INDEX_PREFIX.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(body), channel_id, len(body))
            index_offsets[channel_id] = pos
            index_parts.append(head + body)
            pos += len(head) + len(body)
        self.stream.write(b"".join(index_parts))

        self.chunk_indexes.append(
            ChunkIndex(
                message_start_time=start,
                message_end_time=end,
                chunk_start_offset=chunk_offset,
                chunk_length=chunk_length,
                message_index_offsets=index_offsets,
                message_index_length=pos - chunk_offset - chunk_length,
                compression="zstd",
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        for channel_id, n in counts.items():
            self.channel_message_counts[channel_id] = self.channel_message_counts.get(channel_id, 0) + n
        self.message_count += sum(counts.values())
        first = self.message_start_time
        self.message_start_time = start if first is None else min(first, start)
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
