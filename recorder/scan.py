"""A tolerant sequential reader of MCAP files, for files without a summary.

A file whose writer was killed has no summary, no footer and usually ends inside a
record. :func:`scan` reads record by record, checks every record's length against the
bytes that are really there, and stops cleanly at the first incomplete or corrupt
record, reporting where. Chunks are decompressed and CRC-checked; a chunk cut off by
the crash can also be salvaged up to its last complete message (streaming
decompression of the part that reached the disk).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from typing import IO, Any

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    Channel,
    Chunk,
    Footer,
    Header,
    McapRecord,
    Message,
    Metadata,
    Schema,
)

from recorder.errors import RecorderError
from recorder.mcapfile import MAGIC

__all__ = ["NotMcapError", "ScanState", "scan"]

_RECORD_TYPES: dict[int, Any] = {
    Opcode.HEADER: Header, Opcode.FOOTER: Footer, Opcode.SCHEMA: Schema,
    Opcode.CHANNEL: Channel, Opcode.MESSAGE: Message, Opcode.CHUNK: Chunk,
    Opcode.METADATA: Metadata, Opcode.ATTACHMENT: Attachment,
}


class NotMcapError(RecorderError):
    """The file is not an MCAP file (wrong magic)."""


@dataclass(slots=True)
class ScanState:
    """What :func:`scan` found; filled in while iterating.

    ``complete_bytes`` is the offset after the last complete record, ``size`` the file
    size; ``truncated`` says the file ends inside a record (or in corrupt bytes),
    ``reason`` why the scan stopped early. ``salvaged`` counts messages recovered from
    an incomplete chunk, ``incomplete_chunk`` is its (start, end) log time when its
    header was readable.
    """

    size: int = 0
    complete_bytes: int = 0
    complete_chunks: int = 0
    bad_chunks: int = 0
    footer: bool = False
    truncated: bool = False
    reason: str = ""
    salvaged: int = 0
    incomplete_chunk: tuple[int, int] | None = None
    compressions: dict[str, int] = field(default_factory=dict)


def _read_exact(stream: IO[bytes], n: int) -> bytes:
    data = stream.read(n)
    return data if data is not None else b""


def scan(stream: IO[bytes], state: ScanState, *, salvage: bool = True
         ) -> Iterator[McapRecord]:
    """Yield the records of ``stream`` (chunk contents expanded) until the end or damage."""
    stream.seek(0, 2)
    state.size = stream.tell()
    stream.seek(0)
    if _read_exact(stream, 8) != MAGIC:
        raise NotMcapError("not an MCAP file (the magic bytes are missing)")
    offset = 8
    state.complete_bytes = offset
    while True:
        head = _read_exact(stream, 9)
        if len(head) == 0:
            state.truncated = not state.footer
            state.reason = "" if state.footer else "the file ends without a footer"
            return
        if len(head) < 9:
            state.truncated, state.reason = True, f"record header cut off at byte {offset}"
            return
        opcode, length = struct.unpack("<BQ", head)
        if offset + 9 + length > state.size:
            state.truncated = True
            state.reason = (f"record (opcode 0x{opcode:02x}) at byte {offset} needs "
                            f"{length} bytes, the file has {state.size - offset - 9}")
            if opcode == Opcode.CHUNK and salvage:
                yield from _salvage(_read_exact(stream, state.size - offset - 9), state)
            return
        body = _read_exact(stream, length)
        record_type = _RECORD_TYPES.get(opcode)
        if record_type is not None:
            try:
                rs = ReadDataStream(BytesIO(body))
                record = (record_type.read(rs, length) if opcode == Opcode.MESSAGE
                          else record_type.read(rs))
            except Exception as err:  # mcap raises bare struct/Unicode/EOF errors
                state.truncated, state.reason = True, f"corrupt record at byte {offset}: {err}"
                return
            if isinstance(record, Chunk):
                records = _chunk_records(record)
                if records is None:
                    state.bad_chunks += 1
                else:
                    state.complete_chunks += 1
                    key = record.compression or "none"
                    state.compressions[key] = state.compressions.get(key, 0) + 1
                    yield from records
            else:
                yield record
            if isinstance(record, Footer):
                state.footer = True
        offset += 9 + length
        state.complete_bytes = offset
        if opcode == Opcode.FOOTER:
            state.complete_bytes = min(state.size, offset + 8)
            return


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == "lz4":
        import lz4.frame

        return bytes(lz4.frame.decompress(data))
    if compression == "":
        return data
    raise RecorderError(f"unsupported chunk compression {compression!r}")


def _parse_chunk_data(data: bytes) -> tuple[list[McapRecord], bool]:
    """Records in uncompressed chunk data; the flag says the data ended cleanly."""
    out: list[McapRecord] = []
    pos, n = 0, len(data)
    while pos + 9 <= n:
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if pos + 9 + length > n:
            return out, False
        body = data[pos + 9: pos + 9 + length]
        rs = ReadDataStream(BytesIO(body))
        if opcode == Opcode.MESSAGE:
            out.append(Message.read(rs, length))
        elif opcode == Opcode.CHANNEL:
            out.append(Channel.read(rs))
        elif opcode == Opcode.SCHEMA:
            out.append(Schema.read(rs))
        pos += 9 + length
    return out, pos == n


def _chunk_records(chunk: Chunk) -> list[McapRecord] | None:
    """The records of a chunk; ``None`` when it is corrupt (CRC, decompression, layout)
    or uses a compression this reader does not know."""
    try:
        data = _decompress(chunk.compression, chunk.data, chunk.uncompressed_size)
    except Exception:
        return None
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        return None
    try:
        records, clean = _parse_chunk_data(data)
    except Exception:
        return None
    return records if clean else None


def _salvage(partial: bytes, state: ScanState) -> Iterator[McapRecord]:
    """Complete messages at the start of a chunk whose end did not reach the disk."""
    if len(partial) < 32:  # start, end, size (u64), crc, compression length (u32)
        return
    start, end, _size, _crc, clen = struct.unpack_from("<QQQII", partial, 0)
    state.incomplete_chunk = (start, end)
    pos = 32 + clen
    if clen > 16 or pos + 8 > len(partial):
        return
    compression = partial[32:pos].decode("utf-8", "replace")
    data = partial[pos + 8:]
    try:
        if compression == "zstd":
            import zstandard

            raw = zstandard.ZstdDecompressor().decompressobj().decompress(data)
        elif compression == "lz4":
            import lz4.frame

            raw = lz4.frame.LZ4FrameDecompressor().decompress(data)
        elif compression == "":
            raw = data
        else:
            return
    except Exception:
        return
    try:
        records, _clean = _parse_chunk_data(raw)
    except Exception:
        return
    for record in records:
        if isinstance(record, Message):
            state.salvaged += 1
        yield record
