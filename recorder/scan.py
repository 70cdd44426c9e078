"""A tolerant sequential reader of MCAP files: every intact record, around the damage.

A file whose writer was killed has no summary and ends inside a record; a file hit by a
bad disk or a bad copy has damaged bytes anywhere. :func:`scan` reads record by record
and checks each one strictly (:mod:`recorder.records`: complete fields, chunk CRCs). A
damaged record whose length is intact is skipped; when the length itself is damaged the
scan *resynchronises*: it searches forward for the next offset where a valid record
starts (a known opcode, a length that fits, a record that parses, followed by another
plausible record or the end of the file) and goes on from there. Every skipped region
becomes a :class:`~recorder.damage.Damage` in :attr:`ScanState.damage`, with the
messages it held when the message indexes that follow a damaged chunk say so. A chunk
cut off by the end of the file is salvaged up to its last complete message (streaming
decompression of the part that reached the disk; those messages have no CRC to check).
"""

from __future__ import annotations

import mmap
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import IO, Any

import numpy as np
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, McapRecord, Message, MessageIndex

from recorder.damage import Damage
from recorder.errors import RecorderError
from recorder.mcapfile import MAGIC
from recorder.records import RECORD_TYPES, ChunkError, RecordError, chunk_records, parse_record

__all__ = ["NotMcapError", "ScanState", "file_buffer", "scan"]

_VALID = np.zeros(256, dtype=bool)
_VALID[[int(op) for op in RECORD_TYPES]] = True
_BLOCK = 1 << 20


class NotMcapError(RecorderError):
    """The file is not an MCAP file (wrong magic)."""


@dataclass(slots=True)
class _Region:
    offset: int
    length: int
    what: str
    reason: str
    channels: dict[int, int] = field(default_factory=dict)
    counted: bool = True
    salvaged: int = 0
    fatal: bool = True


@dataclass(slots=True)
class ScanState:
    """What :func:`scan` found; filled in while iterating.

    ``complete_bytes`` is the offset after the last intact record, ``size`` the file
    size; ``truncated`` says the file ends inside a record, ``reason`` why the scan
    stopped early. ``complete_chunks`` counts the chunks that passed their CRC,
    ``bad_chunks`` those that did not, ``salvaged`` the messages kept from a cut-off
    chunk, ``incomplete_chunk`` its (start, end) log time when its header was readable.
    ``topics`` maps the channel ids seen to their topics.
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
    topics: dict[int, str] = field(default_factory=dict)
    regions: list[_Region] = field(default_factory=list)

    @property
    def damage(self) -> tuple[Damage, ...]:
        """The damaged regions, their lost messages counted per topic."""
        out = []
        for r in self.regions:
            lost: dict[str, int] = {}
            for cid, n in r.channels.items():
                topic = self.topics.get(cid, f"(channel {cid})")
                lost[topic] = lost.get(topic, 0) + n
            out.append(Damage(r.offset, r.length, r.what, r.reason, MappingProxyType(lost),
                              r.counted, r.salvaged, r.fatal))
        return tuple(out)


def file_buffer(stream: IO[bytes]) -> Any:
    """The bytes of ``stream``: a read-only memory map of a file, or its contents."""
    try:
        fileno = stream.fileno()
        stream.seek(0, 2)
        if stream.tell() > 0:
            return mmap.mmap(fileno, 0, access=mmap.ACCESS_READ)
    except (OSError, ValueError, AttributeError):  # not a real file (BytesIO, pipe)
        pass
    stream.seek(0)
    return stream.read()


class _Scanner:
    def __init__(self, buf: Any, state: ScanState, salvage: bool, expand: bool) -> None:
        self.buf = buf
        self.expand = expand
        self.size = len(buf)
        self.state = state
        self.salvage = salvage
        self.attribute: _Region | None = None  # message indexes after a damaged chunk
        self.chunked = False  # top-level messages are not resync candidates in chunked files

    def head(self, pos: int) -> tuple[int, int] | None:
        if pos + 9 > self.size:
            return None
        opcode, length = struct.unpack_from("<BQ", self.buf, pos)
        return opcode, length

    def plausible(self, pos: int) -> bool:
        """A record could start at ``pos`` (or the file ends there, or its magic does)."""
        if pos == self.size or (pos == self.size - 8 and self.buf[pos:] == MAGIC):
            return True
        head = self.head(pos)
        return (head is not None and bool(_VALID[head[0]])
                and pos + 9 + head[1] <= self.size)

    def parse(self, pos: int, opcode: int, length: int) -> McapRecord:
        record = parse_record(opcode, memoryview(self.buf)[pos + 9: pos + 9 + length])
        if isinstance(record, Chunk):
            inner = 8 + 8 + 8 + 4 + 4 + len(record.compression.encode()) + 8 + len(record.data)
            if inner != length:
                raise RecordError(f"its fields take {inner} of its {length} bytes")
        return record

    def inner_chunk_length(self, pos: int) -> int | None:
        """A chunk's body length from its own fields (compression and data sizes)."""
        body = pos + 9
        if body + 32 > self.size:
            return None
        (clen,) = struct.unpack_from("<I", self.buf, body + 28)
        if clen > 16 or body + 32 + clen + 8 > self.size:
            return None
        (dlen,) = struct.unpack_from("<Q", self.buf, body + 32 + clen)
        return 32 + clen + 8 + dlen

    def repaired_chunk(self, pos: int, length: int) -> tuple[int, list[McapRecord]] | None:
        """A chunk whose length field is damaged, read with the length its own fields
        give, when that data passes its CRC: ``(body length, records)``."""
        inner = self.inner_chunk_length(pos)
        if inner is None or inner == length or pos + 9 + inner > self.size:
            return None
        try:
            record = self.parse(pos, Opcode.CHUNK, inner)
            if not isinstance(record, Chunk) or not record.uncompressed_crc:
                return None
            return inner, chunk_records(record)
        except RecorderError:
            return None

    def valid_at(self, pos: int) -> McapRecord | None:
        head = self.head(pos)
        if head is None or not _VALID[head[0]] or pos + 9 + head[1] > self.size:
            return None
        if self.chunked and head[0] == Opcode.MESSAGE:
            return None
        try:
            record = self.parse(pos, *head)
        except RecorderError:
            return None
        return record if self.plausible(pos + 9 + head[1]) else None

    def resync(self, start: int) -> int | None:
        """The first offset at or after ``start`` where a valid record starts."""
        buf, size = self.buf, self.size
        whole = np.frombuffer(buf, dtype=np.uint8)
        block_start = start
        while block_start + 9 <= size:
            n = min(_BLOCK, size - 8 - block_start)
            ops = whole[block_start: block_start + n]
            lengths = np.ndarray(shape=(n,), dtype="<u8", buffer=buf, offset=block_start + 1,
                                 strides=(1,))
            room = (size - 9 - block_start) - np.arange(n, dtype=np.int64)
            ok = _VALID[ops] & (lengths <= room.clip(0).astype(np.uint64))
            for i in np.flatnonzero(ok):
                pos = block_start + int(i)
                if self.valid_at(pos) is not None:
                    return pos
            block_start += n
        return None

    def damaged(self, offset: int, length: int, what: str, reason: str, **kw: Any) -> _Region:
        region = _Region(offset, length, what, reason, **kw)
        self.state.regions.append(region)
        return region

    def run(self) -> Iterator[McapRecord]:
        state, buf, size = self.state, self.buf, self.size
        state.size = size
        if size < 8 or buf[:8] != MAGIC:
            if size >= 17 and sum(a != b for a, b in zip(buf[:8], MAGIC, strict=True)) <= 2 \
                    and self.valid_at(8) is not None:
                self.damaged(0, 8, "magic", "damaged magic bytes", fatal=False)
            else:
                raise NotMcapError("not an MCAP file (the magic bytes are missing)")
        pos = 8
        state.complete_bytes = pos
        while True:
            if pos == size:
                if not state.footer:
                    state.truncated, state.reason = True, "the file ends without a footer"
                    self.damaged(pos, 0, "end of file", "the file ends after a complete "
                                 "record but without a summary or footer (an interrupted "
                                 "recording)", counted=False, fatal=False)
                return
            head = self.head(pos)
            if head is None:
                self.damaged(pos, size - pos, "end of file",
                             f"a record header is cut off at byte {pos}", counted=False)
                state.truncated, state.reason = True, f"record header cut off at byte {pos}"
                return
            opcode, length = head
            end = pos + 9 + length
            if opcode == Opcode.CHUNK:
                self.chunked = True
                repaired = self.repaired_chunk(pos, length)
                if repaired is not None:
                    inner, records = repaired
                    self.damaged(pos, 9, "chunk", f"damaged length field ({length}); read "
                                 f"with the length its own fields give ({inner}), CRC "
                                 "verified", fatal=False)
                    state.complete_chunks += 1
                    yield from self.expanded(records)
                    self.attribute = None
                    pos += 9 + inner
                    state.complete_bytes = pos
                    continue
                if end > size and self.inner_chunk_length(pos) == length:
                    yield from self.cut_off(pos, opcode, length)  # two sizes agree: cut off
                    return
            if not _VALID[opcode] or end > size:
                resume = self.resync(pos + 1)
                if resume is None and end > size and _VALID[opcode]:
                    yield from self.cut_off(pos, opcode, length)
                    return
                if resume is None:
                    self.damaged(pos, size - pos, "data",
                                 f"no valid record from byte {pos} to the end", counted=False)
                    state.truncated, state.reason = True, f"corrupt bytes from byte {pos}"
                    return
                what = "chunk" if opcode == Opcode.CHUNK else "record"
                self.attribute = self.damaged(
                    pos, resume - pos, what,
                    f"damaged record header (opcode 0x{opcode:02x}, length {length})")
                pos = resume
                continue
            try:
                record = self.parse(pos, opcode, length)
            except RecordError as err:
                if self.plausible(end):
                    what = _NAMES.get(opcode, "record")
                    self.attribute = self.damaged(pos, end - pos, what, str(err),
                                                  fatal=opcode in _FATAL)
                    if opcode == Opcode.CHUNK:
                        state.bad_chunks += 1
                    pos = end
                    continue
                resume = self.resync(pos + 1)
                stop = resume if resume is not None else size
                self.attribute = self.damaged(pos, stop - pos, _NAMES.get(opcode, "record"),
                                              f"{err} (and its length is damaged)",
                                              counted=resume is not None)
                if resume is None:
                    state.truncated, state.reason = True, f"corrupt bytes from byte {pos}"
                    return
                pos = resume
                continue
            yield from self.accept(pos, end, opcode, record)
            pos = end
            state.complete_bytes = pos
            if opcode == Opcode.FOOTER:
                state.footer = True
                if buf[pos: pos + 8] != MAGIC:
                    self.damaged(pos, size - pos, "closing magic", "missing or damaged",
                                 fatal=False)
                state.complete_bytes = min(size, pos + 8)
                return

    def accept(self, pos: int, end: int, opcode: int, record: McapRecord
               ) -> Iterator[McapRecord]:
        state = self.state
        if isinstance(record, MessageIndex):
            if self.attribute is not None:
                cid, n = record.channel_id, len(record.records)
                self.attribute.channels[cid] = self.attribute.channels.get(cid, 0) + n
            yield record
            return
        self.attribute = None
        if isinstance(record, Chunk) and not self.expand:
            yield record
            return
        if isinstance(record, Chunk):
            try:
                records = chunk_records(record)
            except ChunkError as err:
                state.bad_chunks += 1
                self.attribute = self.damaged(pos, end - pos, "chunk", str(err))
                return
            state.complete_chunks += 1
            key = record.compression or "none"
            state.compressions[key] = state.compressions.get(key, 0) + 1
            yield from self.expanded(records)
            return
        if isinstance(record, Channel):
            state.topics.setdefault(record.id, record.topic)
        yield record
        if isinstance(record, Footer):
            return

    def expanded(self, records: list[McapRecord]) -> Iterator[McapRecord]:
        for r in records:
            if isinstance(r, Channel):
                self.state.topics.setdefault(r.id, r.topic)
        yield from records

    def cut_off(self, pos: int, opcode: int, length: int) -> Iterator[McapRecord]:
        state = self.state
        state.truncated = True
        state.reason = (f"record (opcode 0x{opcode:02x}) at byte {pos} needs {length} bytes, "
                        f"the file has {self.size - pos - 9}")
        region = self.damaged(pos, self.size - pos, "end of file",
                              f"the file ends inside a {_NAMES.get(opcode, 'record')} "
                              f"(cut off after {self.size - pos} of its {9 + length} bytes)",
                              counted=False)
        if opcode == Opcode.CHUNK and self.salvage:
            for record in _salvage(bytes(self.buf[pos + 9:]), state):
                region.salvaged += isinstance(record, Message)
                yield record


_NAMES: dict[int, str] = {Opcode.CHUNK: "chunk", Opcode.SCHEMA: "schema record",
          Opcode.CHANNEL: "channel record", Opcode.METADATA: "metadata record",
          Opcode.MESSAGE_INDEX: "message index", Opcode.HEADER: "header",
          Opcode.FOOTER: "footer", Opcode.MESSAGE: "message", Opcode.ATTACHMENT: "attachment",
          Opcode.STATISTICS: "statistics", Opcode.CHUNK_INDEX: "chunk index",
          Opcode.METADATA_INDEX: "metadata index", Opcode.SUMMARY_OFFSET: "summary offset",
          Opcode.DATA_END: "data end", Opcode.ATTACHMENT_INDEX: "attachment index"}
# damage to these loses data; the others are indexes or copies the reader can do without
_FATAL: set[int] = {Opcode.CHUNK, Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA, Opcode.MESSAGE,
          Opcode.ATTACHMENT}


def scan(stream: IO[bytes] | bytes | Any, state: ScanState, *, salvage: bool = True,
         expand_chunks: bool = True) -> Iterator[McapRecord]:
    """Yield the intact records of ``stream`` (chunk contents expanded), around damage.

    ``expand_chunks=False`` yields the chunks themselves, undecoded and unchecked (a fast
    first pass that only wants the schemas and channels).
    """
    buf = stream if isinstance(stream, bytes | bytearray | mmap.mmap | memoryview) \
        else file_buffer(stream)
    if isinstance(buf, bytes) and not buf:
        state.size = 0
        raise NotMcapError("not an MCAP file (it is empty)")
    yield from _Scanner(buf, state, salvage, expand_chunks).run()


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
    records: list[McapRecord] = []
    p = 0
    while p + 9 <= len(raw):
        opcode, length = struct.unpack_from("<BQ", raw, p)
        if p + 9 + length > len(raw):
            break
        if opcode in (Opcode.MESSAGE, Opcode.CHANNEL, Opcode.SCHEMA):
            try:
                records.append(parse_record(opcode, raw[p + 9: p + 9 + length]))
            except RecordError:
                break
        p += 9 + length
    for record in records:
        if isinstance(record, Message):
            state.salvaged += 1
        yield record
