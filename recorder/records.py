"""Strict parsing of MCAP records and chunks, for the readers that must not be fooled.

The ``mcap`` package's record readers accept short reads and never look at a chunk's
CRC unless asked; a damaged file then yields shortened strings, bare struct or Unicode
errors, or silently changed messages. :func:`parse_record` reads one record body and
fails with :class:`RecordError` unless every field is complete and valid;
:func:`chunk_records` decompresses a chunk, checks its CRC and parses its records, and
fails with :class:`ChunkError` naming what is wrong. The CRC is the authority: a chunk
whose data matches its CRC is accepted even when its ``uncompressed_size`` is damaged.
"""

from __future__ import annotations

import struct
import zlib
from io import BytesIO
from typing import Any

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from recorder.errors import RecorderError

__all__ = [
    "RECORD_TYPES",
    "ChunkError",
    "RecordError",
    "chunk_records",
    "decompress",
    "message_index_counts",
    "parse_record",
]

RECORD_TYPES: dict[int, Any] = {
    Opcode.HEADER: Header, Opcode.FOOTER: Footer, Opcode.SCHEMA: Schema,
    Opcode.CHANNEL: Channel, Opcode.MESSAGE: Message, Opcode.CHUNK: Chunk,
    Opcode.MESSAGE_INDEX: MessageIndex, Opcode.CHUNK_INDEX: ChunkIndex,
    Opcode.ATTACHMENT: Attachment, Opcode.ATTACHMENT_INDEX: AttachmentIndex,
    Opcode.STATISTICS: Statistics, Opcode.METADATA: Metadata,
    Opcode.METADATA_INDEX: MetadataIndex, Opcode.SUMMARY_OFFSET: SummaryOffset,
    Opcode.DATA_END: DataEnd,
}
"""The record type of every opcode of the MCAP specification."""

_COMPRESSIONS = ("", "zstd", "lz4")
_MAX_CHUNK = 1 << 31  # uncompressed bytes a chunk may claim (2 GiB)


class RecordError(RecorderError):
    """A record whose fields are incomplete or invalid."""


class ChunkError(RecorderError):
    """A chunk that cannot be trusted: CRC mismatch, bad compression or layout."""


class _Exact(BytesIO):
    """A stream whose short reads are errors (the mcap readers do not check)."""

    def read(self, n: int | None = -1, /) -> bytes:
        data = super().read(n)
        if n is not None and n >= 0 and len(data) != n:
            raise RecordError(f"a field needs {n} bytes, the record has {len(data)} left")
        return data


def parse_record(opcode: int, body: bytes | memoryview) -> McapRecord:
    """The record of ``opcode`` in ``body``; :class:`RecordError` unless it is whole.

    Every field must be present and its strings valid UTF-8; the fields must use the
    whole body (MCAP lets newer writers append fields, but a KeJia file has none, and a
    body longer than its fields is how a damaged length shows).
    """
    record_type = RECORD_TYPES.get(opcode)
    if record_type is None:
        raise RecordError(f"unknown opcode 0x{opcode:02x}")
    stream = _Exact(bytes(body))
    try:
        rs = ReadDataStream(stream)
        record = (record_type.read(rs, len(body)) if opcode == Opcode.MESSAGE
                  else record_type.read(rs))
    except RecordError:
        raise
    except Exception as err:  # struct, Unicode, EndOfFile: all mean a broken record
        raise RecordError(f"{type(err).__name__}: {err}") from err
    if opcode != Opcode.MESSAGE and stream.tell() != len(body):
        raise RecordError(f"its fields take {stream.tell()} of its {len(body)} bytes")
    if isinstance(record, Chunk) and record.compression not in _COMPRESSIONS:
        raise RecordError(f"unknown chunk compression {record.compression!r}")
    return record


def decompress(compression: str, data: bytes, size: int) -> bytes:
    """The uncompressed data of a chunk (``size`` is a hint: it may be damaged)."""
    if compression == "zstd":
        import zstandard

        dctx = zstandard.ZstdDecompressor()
        try:
            return dctx.decompress(data, max_output_size=min(max(size, 1), _MAX_CHUNK))
        except zstandard.ZstdError:  # a damaged size hint: decompress as a stream
            return dctx.decompressobj().decompress(data)
    if compression == "lz4":
        import lz4.frame

        return bytes(lz4.frame.decompress(data))
    if compression == "":
        return data
    raise ChunkError(f"unsupported chunk compression {compression!r}")


def _chunk_body_records(data: bytes) -> list[McapRecord]:
    out: list[McapRecord] = []
    pos, n = 0, len(data)
    while pos < n:
        if pos + 9 > n:
            raise ChunkError(f"a record header is cut off at byte {pos} of the chunk data")
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if pos + 9 + length > n:
            raise ChunkError(f"a record at byte {pos} of the chunk data runs past its end")
        if opcode in (Opcode.MESSAGE, Opcode.CHANNEL, Opcode.SCHEMA):
            try:
                out.append(parse_record(opcode, memoryview(data)[pos + 9: pos + 9 + length]))
            except RecordError as err:
                raise ChunkError(f"record at byte {pos} of the chunk data: {err}") from err
        pos += 9 + length
    return out


def chunk_records(chunk: Chunk) -> list[McapRecord]:
    """The messages, channels and schemas of ``chunk``, its CRC checked.

    A chunk without a CRC (0, allowed by MCAP) is accepted when it decompresses and
    parses; every other failure is a :class:`ChunkError`.
    """
    try:
        data = decompress(chunk.compression, chunk.data, chunk.uncompressed_size)
    except ChunkError:
        raise
    except Exception as err:
        raise ChunkError(f"{chunk.compression} decompression failed ({err})") from err
    if chunk.uncompressed_crc:
        crc = zlib.crc32(data)
        if crc != chunk.uncompressed_crc:
            raise ChunkError(f"CRC mismatch (stored 0x{chunk.uncompressed_crc:08x}, data "
                             f"0x{crc:08x})")
    elif len(data) != chunk.uncompressed_size:
        raise ChunkError(f"the data has {len(data)} bytes, the chunk says "
                         f"{chunk.uncompressed_size} (and it has no CRC)")
    return _chunk_body_records(data)


def message_index_counts(index: MessageIndex) -> tuple[int, int]:
    """``(channel id, number of messages)`` that a message index lists."""
    return index.channel_id, len(index.records)
