"""Reading an MCAP file through its summary, every chunk's CRC checked.

:func:`read_summary` finds the footer, checks the summary's CRC and parses the summary
records strictly (schemas, channels, statistics, chunk and metadata indexes); a summary
that fails is reported as damage, and callers fall back to :mod:`recorder.scan`.
:func:`iter_chunks` reads every chunk the chunk index lists and yields its records, or
the :class:`~recorder.damage.Damage` of a chunk that fails its CRC, with the messages it
held per topic from its message indexes. :func:`read_metadata` reads the metadata
records the metadata index lists, each checked.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    Header,
    McapRecord,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)

from recorder.damage import Damage
from recorder.errors import RecorderError
from recorder.mcapfile import MAGIC
from recorder.records import ChunkError, chunk_records, parse_record

__all__ = ["Summary", "iter_chunks", "message_index_at", "read_metadata", "read_summary"]

_FOOTER_BYTES = 9 + 20


@dataclass(frozen=True, slots=True)
class Summary:
    """The summary section of a file (and its header)."""

    header: Header | None
    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    statistics: Statistics | None
    chunk_indexes: tuple[ChunkIndex, ...]
    metadata_indexes: tuple[MetadataIndex, ...]
    summary_start: int

    def topic(self, channel_id: int) -> str:
        ch = self.channels.get(channel_id)
        return ch.topic if ch is not None else f"(channel {channel_id})"


def _record_at(buf: Any, offset: int, end: int) -> tuple[int, McapRecord, int]:
    if offset + 9 > end:
        raise RecorderError(f"a record header at byte {offset} runs past byte {end}")
    opcode, length = struct.unpack_from("<BQ", buf, offset)
    if offset + 9 + length > end:
        raise RecorderError(f"the record at byte {offset} (opcode 0x{opcode:02x}) runs "
                            f"past byte {end}")
    return opcode, parse_record(opcode, memoryview(buf)[offset + 9: offset + 9 + length]), \
        offset + 9 + length


def read_summary(buf: Any) -> tuple[Summary | None, Damage | None]:
    """The file's summary, or ``None`` and why (``None`` too when it has none at all)."""
    size = len(buf)
    if size < 8 + _FOOTER_BYTES + 8 or buf[size - 8:] != MAGIC:
        return None, None
    footer_pos = size - 8 - _FOOTER_BYTES
    opcode, length, summary_start, offsets_start, crc = struct.unpack_from(
        "<BQQQI", buf, footer_pos)
    if opcode != Opcode.FOOTER or length != 20:
        return None, Damage(footer_pos, _FOOTER_BYTES, "footer", "not a footer record",
                            fatal=False)
    if summary_start == 0:
        return None, None
    if not 8 <= summary_start <= footer_pos or not (
            offsets_start == 0 or summary_start <= offsets_start <= footer_pos):
        return None, Damage(footer_pos, _FOOTER_BYTES, "footer",
                            f"summary offsets {summary_start}, {offsets_start} point outside "
                            "the file", fatal=False)
    if crc and zlib.crc32(buf[summary_start: size - 8 - 4]) != crc:
        return None, Damage(summary_start, size - summary_start, "summary",
                            "summary CRC mismatch", fatal=False)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    statistics = None
    chunks: list[ChunkIndex] = []
    metas: list[MetadataIndex] = []
    pos = summary_start
    try:
        while pos < footer_pos:
            _op, record, pos = _record_at(buf, pos, footer_pos)
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Statistics):
                statistics = record
            elif isinstance(record, ChunkIndex):
                chunks.append(record)
            elif isinstance(record, MetadataIndex):
                metas.append(record)
    except RecorderError as err:
        return None, Damage(summary_start, size - summary_start, "summary", str(err),
                            fatal=False)
    header = None
    try:
        _op, rec, _end = _record_at(buf, 8, summary_start)
        header = rec if isinstance(rec, Header) else None
    except RecorderError:  # a damaged header: the summary is still good
        pass
    for ci in chunks:
        if ci.chunk_start_offset + ci.chunk_length > summary_start:
            return None, Damage(summary_start, size - summary_start, "summary",
                                f"a chunk index points past the data section "
                                f"(byte {ci.chunk_start_offset})", fatal=False)
    return Summary(header, schemas, channels, statistics,
                   tuple(sorted(chunks, key=lambda c: c.chunk_start_offset)), tuple(metas),
                   summary_start), None


def message_index_at(buf: Any, offset: int) -> MessageIndex | None:
    """The message index record at ``offset``, or ``None`` when there is none intact."""
    try:
        _op, record, _end = _record_at(buf, offset, len(buf))
    except RecorderError:
        return None
    return record if isinstance(record, MessageIndex) else None


def _lost(buf: Any, ci: ChunkIndex, summary: Summary) -> tuple[dict[str, int], bool]:
    """Messages per topic that ``ci``'s message indexes list; the flag: all counted."""
    lost: dict[str, int] = {}
    counted = bool(ci.message_index_offsets) or ci.message_index_length == 0
    for cid, offset in ci.message_index_offsets.items():
        try:
            _op, record, _end = _record_at(buf, offset, len(buf))
        except RecorderError:
            counted = False
            continue
        if not isinstance(record, MessageIndex) or record.channel_id != cid:
            counted = False
            continue
        topic = summary.topic(cid)
        lost[topic] = lost.get(topic, 0) + len(record.records)
    return lost, counted


def iter_chunks(buf: Any, summary: Summary
                ) -> Iterator[tuple[ChunkIndex, list[McapRecord] | Damage]]:
    """Each indexed chunk (in file order) with its records, or the damage that lost it."""
    for ci in summary.chunk_indexes:
        offset, n = ci.chunk_start_offset, ci.chunk_length
        try:
            try:
                opcode, record, _end = _record_at(buf, offset, offset + n)
            except RecorderError:  # a damaged length field: the index knows the length
                if offset + n > len(buf) or n < 9 or buf[offset] != Opcode.CHUNK:
                    raise
                opcode, _end = Opcode.CHUNK, offset + n
                record = parse_record(opcode, memoryview(buf)[offset + 9: offset + n])
            if not isinstance(record, Chunk) or opcode != Opcode.CHUNK:
                raise ChunkError(f"the chunk index points at a record of opcode "
                                 f"0x{opcode:02x}, not a chunk")
            if _end != offset + n:
                raise ChunkError(f"the record is {_end - offset} bytes, the index says {n}")
            yield ci, chunk_records(record)
        except RecorderError as err:
            lost, counted = _lost(buf, ci, summary)
            yield ci, Damage(offset, n, "chunk", str(err), MappingProxyType(lost), counted)


def read_metadata(buf: Any, summary: Summary) -> Iterator[Metadata | Damage]:
    """The metadata records the index lists, in file order; damage for those that fail."""
    for mi in sorted(summary.metadata_indexes, key=lambda m: m.offset):
        try:
            _op, record, end = _record_at(buf, mi.offset, mi.offset + mi.length)
            if not isinstance(record, Metadata) or end != mi.offset + mi.length:
                raise RecorderError("the metadata index points at another record")
            yield record
        except RecorderError as err:
            yield Damage(mi.offset, mi.length, "metadata record", f"{mi.name!r}: {err}")
