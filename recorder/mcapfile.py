"""A chunked MCAP file writer whose chunks are bounded in size *and* in log time.

The ``mcap`` package's :class:`mcap.writer.Writer` closes a chunk only when it is full,
so at low data rates a crash can lose minutes. This writer, built on the ``mcap``
package's record types, also closes a chunk when its messages span ``chunk_duration_ns``
of log time, writes schemas, channels and metadata to the data section as soon as they
are registered, and flushes the stream to the OS after every chunk: a killed process
leaves a file whose every complete chunk can be restored (:mod:`recorder.recovery`).
With ``background=True`` chunks are compressed and checksummed on a small thread pool
and written in order by an I/O thread (zstd, lz4, zlib and file writes release the
GIL), so encoding the next chunk overlaps compressing and writing the last ones; the
bytes are the same as in the foreground. The file it finishes has the full summary
(schemas, channels, statistics, chunk and metadata indexes, summary offsets) that
indexed readers expect.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import os
import queue
import struct
import threading
import zlib
from collections.abc import Mapping, Sequence
from enum import StrEnum
from typing import IO, Any

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from recorder.errors import RecorderError

__all__ = ["MAGIC", "ChunkedMcapWriter", "Compression"]

MAGIC = b"\x89MCAP0\r\n"
"""The 8 bytes that open and close every MCAP file (the one definition in the project)."""


class Compression(StrEnum):
    """Chunk compression of a recording."""

    NONE = "none"
    LZ4 = "lz4"
    ZSTD = "zstd"

    @property
    def mcap_name(self) -> str:
        """The chunk record's compression string ("" for none)."""
        return "" if self is Compression.NONE else self.value


class _Packer:
    """Compresses chunk data and computes its CRC; safe to call from several threads
    (one zstd context per thread). Each chunk is compressed on its own, so the output
    does not depend on which thread compressed it."""

    def __init__(self, compression: Compression, zstd_level: int) -> None:
        self._compression = compression
        self._level = zstd_level
        self._local = threading.local()

    def __call__(self, raw: bytes) -> tuple[bytes, int]:
        crc = zlib.crc32(raw)
        if self._compression is Compression.ZSTD:
            ctx = getattr(self._local, "zstd", None)
            if ctx is None:
                import zstandard

                ctx = self._local.zstd = zstandard.ZstdCompressor(level=self._level)
            return ctx.compress(raw), crc
        if self._compression is Compression.LZ4:
            import lz4.frame

            return lz4.frame.compress(raw), crc
        return raw, crc


class ChunkedMcapWriter:
    """Writes one MCAP file to ``stream`` (which it does not close).

    Call :meth:`register_schema`, :meth:`register_channel`, :meth:`add_message` and
    :meth:`add_metadata`, then :meth:`finish`. Messages must be added in non-decreasing
    log time per channel for the message indexes to be ordered; the recorder does so.
    """

    def __init__(self, stream: IO[bytes], *, compression: Compression = Compression.ZSTD,
                 chunk_size: int = 4 * 1024 * 1024, chunk_duration_ns: int = 1_000_000_000,
                 zstd_level: int = 3, profile: str = "", library: str = "kejia",
                 background: bool = False, compress_threads: int = 2,
                 pending_chunks: int = 3, fsync: bool = False) -> None:
        if chunk_size <= 0 or chunk_duration_ns <= 0:
            raise RecorderError("chunk size and chunk duration must be positive")
        self._stream = stream
        self._error: BaseException | None = None
        self._ops: queue.Queue[tuple[Any, ...]] | None = None
        self._worker: threading.Thread | None = None
        self._compression = Compression(compression)
        self._pack = _Packer(self._compression, zstd_level)
        self._pool: concurrent.futures.ThreadPoolExecutor | None = None
        self._fsync = fsync
        self._pending_lock = threading.Lock()
        self._pending_raw = 0
        self._chunk_size = chunk_size
        self._chunk_duration_ns = chunk_duration_ns
        self._offset = 0
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._channel_counts: dict[int, int] = {}
        self._message_count = 0
        self._start_time: int | None = None
        self._end_time = 0
        # the open chunk
        self._chunk = RecordBuilder()
        self._chunk_indices: dict[int, list[tuple[int, int]]] = {}
        self._chunk_start: int | None = None
        self._chunk_end = 0
        self._finished = False
        builder = RecordBuilder()
        Header(profile=profile, library=library).write(builder)
        self._apply(("bytes", MAGIC + builder.end(), True))  # fails here on a full disk
        if background:
            if self._compression is not Compression.NONE and compress_threads > 0:
                self._pool = concurrent.futures.ThreadPoolExecutor(
                    max_workers=compress_threads, thread_name_prefix="kejia-mcap-compress")
            self._ops = queue.Queue(maxsize=max(1, pending_chunks))
            self._worker = threading.Thread(target=self._io_loop, name="kejia-mcap-io",
                                            daemon=True)
            self._worker.start()

    # ------------------------------------------------------------------ properties
    @property
    def bytes_written(self) -> int:
        """Bytes handed to the stream so far (the open chunk and the chunks still being
        compressed in the background not included)."""
        return self._offset

    @property
    def open_chunk_bytes(self) -> int:
        """Uncompressed bytes of the open chunk and of the chunks not written yet: with
        :attr:`bytes_written`, an upper bound of the file's size after they are written."""
        with self._pending_lock:
            return self._chunk.count + self._pending_raw

    @property
    def chunk_count(self) -> int:
        return len(self._chunk_indexes)

    @property
    def message_count(self) -> int:
        return self._message_count

    # ------------------------------------------------------------------ records
    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema_id = len(self._schemas) + 1
        schema = Schema(id=schema_id, data=data, encoding=encoding, name=name)
        self._schemas[schema_id] = schema
        self._write_record(schema)
        return schema_id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Mapping[str, str] | None = None) -> int:
        channel_id = len(self._channels) + 1
        channel = Channel(id=channel_id, topic=topic, message_encoding=message_encoding,
                          metadata=dict(metadata or {}), schema_id=schema_id)
        self._channels[channel_id] = channel
        self._channel_counts[channel_id] = 0
        self._write_record(channel)
        return channel_id

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        builder = RecordBuilder()
        Metadata(name=name, metadata=dict(data)).write(builder)
        self._submit(("metadata", name, builder.end()))

    def add_message(self, channel_id: int, log_time: int, publish_time: int, sequence: int,
                    data: bytes | Sequence[bytes | memoryview]) -> None:
        """Add a message; ``data`` is its bytes or a sequence of parts to concatenate."""
        if channel_id not in self._channels:
            raise RecorderError(f"message on unregistered channel {channel_id}")
        if self._chunk_start is not None and (
                log_time - self._chunk_start >= self._chunk_duration_ns):
            self.close_chunk()
        if self._chunk_start is None:
            self._chunk_start = log_time
        self._chunk_start = min(self._chunk_start, log_time)
        self._chunk_end = max(self._chunk_end, log_time)
        self._chunk_indices.setdefault(channel_id, []).append((log_time, self._chunk.count))
        parts = (data,) if isinstance(data, bytes | bytearray | memoryview) else data
        size = sum(memoryview(p).nbytes for p in parts)
        self._chunk.write(struct.pack("<BQHIQQ", Opcode.MESSAGE, 22 + size, channel_id,
                                      sequence & 0xFFFFFFFF, log_time, publish_time))
        for part in parts:
            self._chunk.write(part)
        self._channel_counts[channel_id] += 1
        self._message_count += 1
        self._start_time = log_time if self._start_time is None else min(self._start_time,
                                                                         log_time)
        self._end_time = max(self._end_time, log_time)
        if self._chunk.count >= self._chunk_size:
            self.close_chunk()

    def close_chunk(self) -> None:
        """Hand the open chunk to compression and writing (then flushed to the OS)."""
        if self._chunk_start is None:
            return
        raw = self._chunk.end()
        with self._pending_lock:
            self._pending_raw += len(raw)
        packed: Any = self._pool.submit(self._pack, raw) if self._pool is not None else None
        self._submit(("chunk", raw, packed, self._chunk_start, self._chunk_end,
                      self._chunk_indices))
        self._chunk_indices = {}
        self._chunk_start = None
        self._chunk_end = 0

    def _write_chunk(self, raw: bytes, packed: Any, start: int, end: int,
                     indices: dict[int, list[tuple[int, int]]]) -> None:
        compressed, crc = packed.result() if packed is not None else self._pack(raw)
        name = self._compression.mcap_name.encode()
        # the Chunk record, written field by field so the compressed data is not copied
        length = 8 + 8 + 8 + 4 + 4 + len(name) + 8 + len(compressed)
        head = struct.pack("<BQQQQII", Opcode.CHUNK, length, start, end, len(raw), crc,
                           len(name)) + name + struct.pack("<Q", len(compressed))
        chunk_start_offset = self._offset
        chunk_length = 9 + length
        builder = RecordBuilder()
        offsets: dict[int, int] = {}
        for channel_id in sorted(indices):
            offsets[channel_id] = chunk_start_offset + chunk_length + builder.count
            MessageIndex(channel_id=channel_id, records=indices[channel_id]).write(builder)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=start, message_end_time=end,
            chunk_start_offset=chunk_start_offset, chunk_length=chunk_length,
            message_index_offsets=offsets, message_index_length=builder.count,
            compression=self._compression.mcap_name, compressed_size=len(compressed),
            uncompressed_size=len(raw)))
        self._write(head)
        self._write(compressed)
        self._write(builder.end())
        with self._pending_lock:
            self._pending_raw -= len(raw)
        self._stream.flush()
        if self._fsync:  # survive a power loss too, not only a killed process
            os.fsync(self._stream.fileno())

    # ------------------------------------------------------------------ I/O operations
    def _apply(self, op: tuple[Any, ...]) -> None:
        kind = op[0]
        if kind == "bytes":
            self._write(op[1])
            if op[2]:
                self._stream.flush()
        elif kind == "metadata":
            _kind, name, raw = op
            self._metadata_indexes.append(MetadataIndex(offset=self._offset, length=len(raw),
                                                        name=name))
            self._write(raw)
            self._stream.flush()
        elif kind == "chunk":
            self._write_chunk(*op[1:])

    def _submit(self, op: tuple[Any, ...]) -> None:
        if self._error is not None:
            raise self._error
        if self._ops is None:
            self._apply(op)
            return
        while True:
            try:
                self._ops.put(op, timeout=0.1)
                return
            except queue.Full:
                if self._error is not None:
                    raise self._error from None

    def _io_loop(self) -> None:
        assert self._ops is not None
        while True:
            op = self._ops.get()
            if op[0] == "stop":
                return
            if self._error is not None:
                continue  # drain after a failure
            try:
                self._apply(op)
            except BaseException as err:  # re-raised on the writer's thread
                self._error = err

    def _drain(self) -> None:
        """Wait for the background operations; re-raise their error."""
        if self._worker is not None and self._ops is not None:
            self._ops.put(("stop",))
            self._worker.join()
            self._worker = None
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        if self._error is not None:
            raise self._error

    def abort(self) -> None:
        """Stop the background thread without finishing the file (after an error)."""
        if self._worker is not None and self._ops is not None:
            self._error = self._error or RecorderError("aborted")
            while True:
                try:
                    self._ops.put(("stop",), timeout=0.1)
                    break
                except queue.Full:
                    with contextlib.suppress(queue.Empty):
                        self._ops.get_nowait()
            self._worker.join()
            self._worker = None
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def finish(self) -> None:
        """Close the open chunk and write the summary, footer and closing magic."""
        if self._finished:
            return
        self.close_chunk()
        self._drain()
        builder = RecordBuilder()
        DataEnd(data_section_crc=0).write(builder)
        self._write(builder.end())
        summary_start = self._offset
        summary = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: int, records: list[Any]) -> None:
            if not records:
                return
            start = summary.count
            for record in records:
                record.write(summary)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                         group_length=summary.count - start))

        group(Opcode.SCHEMA, list(self._schemas.values()))
        group(Opcode.CHANNEL, list(self._channels.values()))
        group(Opcode.STATISTICS, [Statistics(
            attachment_count=0, channel_count=len(self._channels),
            channel_message_counts=dict(self._channel_counts),
            chunk_count=len(self._chunk_indexes), message_count=self._message_count,
            message_end_time=self._end_time, message_start_time=self._start_time or 0,
            metadata_count=len(self._metadata_indexes), schema_count=len(self._schemas))])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        summary_offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        data = summary.end()
        crc = zlib.crc32(data)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start,
                                     summary_offset_start), crc)
        self._write(data)
        footer = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
               summary_crc=crc).write(footer)
        self._write(footer.end())
        self._write(MAGIC)
        self._stream.flush()
        self._finished = True

    # ------------------------------------------------------------------ helpers
    def _write_record(self, record: Any) -> None:
        builder = RecordBuilder()
        record.write(builder)
        self._submit(("bytes", builder.end(), False))

    def _write(self, data: bytes) -> None:
        self._stream.write(data)
        self._offset += len(data)
