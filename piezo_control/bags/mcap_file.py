"""An MCAP file written as mcap's Writer writes it (chunked, uncompressed, indexed, with a
summary), but with each message packed straight into the open chunk: one struct call and a
copy of its bytes, where the Writer builds a record object and writes it field by field (most
of a recorder's time per message at 1 kHz).

The rare records (header, schemas, channels, chunk indexes, statistics, metadata, footer) are
mcap's own record classes; the Message, Chunk and MessageIndex records are packed here, by the
MCAP specification (https://mcap.dev/spec): opcode uint8, length uint64, then the fields; a
chunk goes to the file without a copy.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Mapping
from typing import BinaryIO

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

# Message: opcode, length, channel_id uint16, sequence uint32, log_time, publish_time uint64.
_MESSAGE = struct.Struct("<BQHIQQ")
_MESSAGE_OPCODE = int(Opcode.MESSAGE)  # an int: struct converts an IntEnum member slowly
_MESSAGE_FIELDS = _MESSAGE.size - 9  # the length counts what follows opcode and length
# MessageIndex: opcode, length, channel_id uint16, byte length of its (log_time, offset) pairs.
_MESSAGE_INDEX = struct.Struct("<BQHI")
# Chunk, uncompressed: opcode, length, message_start_time, message_end_time, uncompressed_size
# uint64, uncompressed_crc uint32, compression '' (its length uint32), the records' byte length
# uint64; the records follow.
_CHUNK = struct.Struct("<BQQQQIIQ")
_FOOTER_PREFIX = struct.Struct("<BQQQ")  # what the footer's CRC covers besides the summary


def _record(record: McapRecord) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


class McapFile:
    """``add_message`` into the open chunk; ``flush`` writes it with its message indexes to
    ``stream``; ``finish`` writes the summary and the footer (it does not close ``stream``).

    Parameters
    ----------
    stream : binary file
        Where the file goes (a BackgroundFile); the header is written at once.
    profile : str
        The header's profile, ``"ros2"`` for a rosbag2 bag.
    library : str
        The header's writer name.
    """

    def __init__(self, stream: BinaryIO, profile: str, library: str) -> None:
        self.stream = stream
        self.schemas: list[Schema] = []
        self.channels: list[Channel] = []
        self.chunk_indexes: list[ChunkIndex] = []
        self.metadata_indexes: list[MetadataIndex] = []
        self.counts: dict[int, int] = {}  # messages per channel id
        self.start_ns: int | None = None  # the earliest and latest log time written
        self.end_ns = 0
        self.chunk = bytearray()  # the open chunk's records
        # per channel id: the open chunk's (log_time, offset) pairs, flat
        self.indexes: dict[int, list[int]] = {}
        stream.write(MCAP0_MAGIC + _record(Header(profile, library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """A schema (a message type's definition) into the open chunk; its id."""
        schema = Schema(id=len(self.schemas) + 1, name=name, encoding=encoding, data=data)
        self.schemas.append(schema)
        self.chunk += _record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Mapping[str, str]) -> int:
        """A channel (a topic) into the open chunk; its id."""
        channel = Channel(id=len(self.channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=dict(metadata))
        self.channels.append(channel)
        self.counts[channel.id] = 0
        self.indexes[channel.id] = []
        self.chunk += _record(channel)
        return channel.id

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int) -> None:
        """One message into the open chunk; times [ns].

        Parameters
        ----------
        channel_id : int
            Its topic's (:meth:`register_channel`).
        log_time : int
            [ns].
        data : bytes
            The serialized message.
        publish_time : int
            [ns].
        sequence : int
            Its number on the channel.
        """
        chunk = self.chunk
        self.indexes[channel_id] += (log_time, len(chunk))
        chunk += _MESSAGE.pack(_MESSAGE_OPCODE, _MESSAGE_FIELDS + len(data), channel_id,
                               sequence, log_time, publish_time)
        chunk += data

    def flush(self) -> None:
        """The open chunk, if it holds a message, and its indexes to the stream."""
        indexes = {channel: pairs for channel, pairs in self.indexes.items() if pairs}
        if not indexes:
            return
        times = [t for pairs in indexes.values() for t in pairs[::2]]
        start, end = min(times), max(times)
        data, size = self.chunk, len(self.chunk)
        offset = self.stream.tell()
        self.stream.write(_CHUNK.pack(Opcode.CHUNK, _CHUNK.size - 9 + size, start, end, size,
                                      zlib.crc32(data), 0, size))
        self.stream.write(data)
        chunk_length = _CHUNK.size + size
        index, offsets = bytearray(), {}
        for channel, pairs in indexes.items():
            offsets[channel] = offset + chunk_length + len(index)
            index += _MESSAGE_INDEX.pack(Opcode.MESSAGE_INDEX, 6 + 8 * len(pairs), channel,
                                         8 * len(pairs))
            index += struct.pack(f"<{len(pairs)}Q", *pairs)
            self.counts[channel] += len(pairs) // 2
            pairs.clear()
        self.stream.write(index)
        self.chunk_indexes.append(ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=offset,
            chunk_length=chunk_length, message_index_offsets=offsets,
            message_index_length=len(index), compression="", compressed_size=size,
            uncompressed_size=size))
        self.start_ns = start if self.start_ns is None else min(self.start_ns, start)
        self.end_ns = max(self.end_ns, end)
        self.chunk = bytearray()  # the stream may still hold the last one

    def add_metadata(self, name: str, metadata: Mapping[str, str]) -> None:
        """A Metadata record of ``name`` (string keys and values), indexed in the summary."""
        record = _record(Metadata(name=name, metadata=dict(metadata)))
        self.metadata_indexes.append(MetadataIndex(offset=self.stream.tell(),
                                                   length=len(record), name=name))
        self.stream.write(record)

    def finish(self) -> None:
        """The last chunk, the data end, the summary (schemas, channels, statistics, chunk
        and metadata indexes, their offsets) and the footer."""
        self.flush()
        self.stream.write(_record(DataEnd(data_section_crc=0)))
        summary_start = self.stream.tell()
        statistics = Statistics(
            message_count=sum(self.counts.values()), schema_count=len(self.schemas),
            channel_count=len(self.channels), attachment_count=0,
            metadata_count=len(self.metadata_indexes), chunk_count=len(self.chunk_indexes),
            message_start_time=self.start_ns or 0, message_end_time=self.end_ns,
            channel_message_counts=dict(self.counts))
        groups = [(Opcode.SCHEMA, self.schemas), (Opcode.CHANNEL, self.channels),
                  (Opcode.STATISTICS, [statistics]), (Opcode.CHUNK_INDEX, self.chunk_indexes),
                  (Opcode.METADATA_INDEX, self.metadata_indexes)]
        summary, offsets = b"", []
        for opcode, records in groups:
            group = b"".join(map(_record, records))
            offsets.append(SummaryOffset(group_opcode=opcode,
                                         group_start=summary_start + len(summary),
                                         group_length=len(group)))
            summary += group
        offsets_start = summary_start + len(summary)
        summary += b"".join(map(_record, offsets))
        crc = zlib.crc32(summary + _FOOTER_PREFIX.pack(Opcode.FOOTER, 20, summary_start,
                                                       offsets_start))
        self.stream.write(summary + _record(Footer(summary_start=summary_start,
                                                   summary_offset_start=offsets_start,
                                                   summary_crc=crc)) + MCAP0_MAGIC)
