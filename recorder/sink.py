"""Where an edited recording is written: the KeJia chunked writer, or mcap's Writer.

:func:`open_sink` gives a :class:`Sink` over an output stream. Without attachments it is
the recorder's :class:`~recorder.mcapfile.ChunkedMcapWriter`, with the recorder's
defaults (zstd level 1, chunks of at most 8 MiB and 1 s of log time, compressed on two
background threads): edited files are chunked like recordings and written as fast.
That writer has no attachment records, so a file that must keep attachments is written
with the ``mcap`` package's :class:`~mcap.writer.Writer` instead (chunks of at most
8 MiB, zstd at its default level). Both write the full summary and chunk CRCs.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import IO, Protocol

from mcap.records import Attachment
from mcap.writer import CompressionType, Writer

from recorder.errors import RecorderError
from recorder.mcapfile import ChunkedMcapWriter, Compression

__all__ = ["CHUNK_DURATION_NS", "CHUNK_SIZE", "ZSTD_LEVEL", "Sink", "open_sink"]

CHUNK_SIZE = 8 * 1024 * 1024
"""Largest uncompressed chunk, bytes (the recorder's default)."""
CHUNK_DURATION_NS = 1_000_000_000
"""Longest log-time span of a chunk (the recorder's default), ns."""
ZSTD_LEVEL = 1
"""zstd level of the chunks (the recorder's default: fast)."""

_COMPRESSION_TYPES = {Compression.NONE: CompressionType.NONE,
                      Compression.LZ4: CompressionType.LZ4,
                      Compression.ZSTD: CompressionType.ZSTD}


class Sink(Protocol):
    """The records an edit writes, in the order it writes them."""

    def register_schema(self, name: str, encoding: str, data: bytes) -> int: ...

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Mapping[str, str]) -> int: ...

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None: ...

    def add_attachment(self, attachment: Attachment) -> None: ...

    def add_message(self, channel_id: int, log_time: int, publish_time: int, sequence: int,
                    data: bytes) -> None: ...

    def finish(self) -> None: ...

    def abort(self) -> None: ...


class _KejiaSink:
    def __init__(self, stream: IO[bytes], compression: Compression, profile: str,
                 library: str) -> None:
        self._writer = ChunkedMcapWriter(
            stream, compression=compression, chunk_size=CHUNK_SIZE,
            chunk_duration_ns=CHUNK_DURATION_NS, zstd_level=ZSTD_LEVEL, profile=profile,
            library=library, background=True)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        return self._writer.register_schema(name, encoding, data)

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Mapping[str, str]) -> int:
        return self._writer.register_channel(topic, message_encoding, schema_id, metadata)

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        self._writer.add_metadata(name, data)

    def add_attachment(self, attachment: Attachment) -> None:
        raise RecorderError("the KeJia writer has no attachment records")  # see open_sink

    def add_message(self, channel_id: int, log_time: int, publish_time: int, sequence: int,
                    data: bytes) -> None:
        self._writer.add_message(channel_id, log_time, publish_time, sequence, data)

    def finish(self) -> None:
        self._writer.finish()

    def abort(self) -> None:
        self._writer.abort()


class _McapSink:
    def __init__(self, stream: IO[bytes], compression: Compression, profile: str,
                 library: str) -> None:
        self._writer = Writer(stream, chunk_size=CHUNK_SIZE,
                              compression=_COMPRESSION_TYPES[compression])
        self._writer.start(profile=profile, library=library)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        return int(self._writer.register_schema(name, encoding, data))

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Mapping[str, str]) -> int:
        return int(self._writer.register_channel(topic, message_encoding, schema_id,
                                                 dict(metadata)))

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        self._writer.add_metadata(name, dict(data))

    def add_attachment(self, attachment: Attachment) -> None:
        a = attachment
        self._writer.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)

    def add_message(self, channel_id: int, log_time: int, publish_time: int, sequence: int,
                    data: bytes) -> None:
        self._writer.add_message(channel_id, log_time, data, publish_time, sequence)

    def finish(self) -> None:
        self._writer.finish()

    def abort(self) -> None:
        pass  # no threads


@contextmanager
def open_sink(stream: IO[bytes], *, compression: Compression, profile: str, library: str,
              attachments: bool) -> Iterator[Sink]:
    """A sink on ``stream`` (finish it in the block); on an error its threads are stopped."""
    cls = _McapSink if attachments else _KejiaSink
    sink = cls(stream, Compression(compression), profile, library)
    try:
        yield sink
    except BaseException:
        sink.abort()
        raise
