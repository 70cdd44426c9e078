"""Crash recovery: rebuild a valid MCAP file from one whose writer was killed.

``kejia recover FILE [-o OUT]`` reads FILE sequentially (:mod:`recorder.scan`), keeps
the schemas, channels, metadata and every message of every complete chunk (and, unless
``salvage=False``, the complete messages at the start of the chunk the crash cut off),
and writes them with a full summary to OUT (default ``FILE.recovered.mcap``). The
original is never modified. The :class:`RecoveryReport` says what was restored and
what was lost: the bytes after the last complete record and, when the cut-off chunk's
header reached the disk, the log-time span of that chunk.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema

from recorder.errors import RecorderError
from recorder.mcapfile import ChunkedMcapWriter, Compression
from recorder.scan import ScanState, scan

__all__ = ["RecoverError", "RecoveryReport", "default_output", "recover"]


class RecoverError(RecorderError):
    """A file cannot be recovered (not MCAP, unreadable, or the output is the input)."""


@dataclass(frozen=True, slots=True)
class RecoveryReport:
    source: Path
    output: Path
    was_complete: bool
    messages: int
    per_topic: Mapping[str, int]
    chunks: int
    salvaged: int
    bad_chunks: int
    bytes_total: int
    bytes_lost: int
    last_log_ns: int | None
    lost_span: tuple[int, int] | None
    attachments_dropped: int
    reason: str

    def summary(self) -> str:
        lines = [
            f"recovered {self.messages} messages from {self.chunks} complete chunks"
            + (f" (+{self.salvaged} salvaged from the cut-off chunk)" if self.salvaged else "")
            + f" into {self.output}",
        ]
        if self.was_complete:
            lines.append("the file was complete (it has a footer): nothing was lost")
        else:
            lines.append(f"lost: {self.bytes_lost} of {self.bytes_total} bytes after the last "
                         f"complete record ({self.reason})")
            if self.lost_span is not None:
                start, end = self.lost_span
                lines.append(f"lost: the messages of the cut-off chunk logged "
                             f"{(end - start) / 1e9:.3f} s from {start} ns, apart from those "
                             "salvaged; messages still in the writer's memory are not in the "
                             "file and cannot be counted")
        if self.bad_chunks:
            lines.append(f"skipped {self.bad_chunks} corrupt chunks (CRC or decompression)")
        if self.attachments_dropped:
            lines.append(f"attachments not copied: {self.attachments_dropped}")
        return "\n".join(lines)


def default_output(path: Path) -> Path:
    return path.with_name(f"{path.stem}.recovered{path.suffix or '.mcap'}")


def recover(path: str | os.PathLike[str], output: str | os.PathLike[str] | None = None, *,
            salvage: bool = True, compression: Compression = Compression.ZSTD,
            ) -> RecoveryReport:
    """Restore every complete message of ``path`` into ``output``; never touches ``path``."""
    src = Path(path)
    dst = Path(output) if output is not None else default_output(src)
    if dst.resolve() == src.resolve():
        raise RecoverError(f"the output {dst} is the damaged file itself: choose another "
                           "name with -o")
    try:
        infile = open(src, "rb")  # noqa: SIM115
    except OSError as err:
        raise RecoverError(f"cannot read {src}: {err.strerror}") from err
    state = ScanState()
    try:
        out = open(dst, "wb")  # noqa: SIM115
    except OSError as err:
        infile.close()
        raise RecoverError(f"cannot create {dst}: {err.strerror}") from err
    per_topic: dict[str, int] = {}
    schema_map: dict[int, int] = {0: 0}
    channel_map: dict[int, int] = {}
    topics: dict[int, str] = {}
    pending_schemas: dict[int, Schema] = {}
    last_log: int | None = None
    attachments = 0
    with infile, out:
        records = scan(infile, state, salvage=salvage)
        first = next(records, None)
        header = first if isinstance(first, Header) else None
        if first is not None and header is None:
            records = itertools.chain([first], records)
        writer = ChunkedMcapWriter(
            out, compression=Compression(compression),
            profile=header.profile if header else "",
            library=header.library if header else "kejia recover")
        for record in records:
            if isinstance(record, Schema):
                pending_schemas[record.id] = record
                if record.id not in schema_map:
                    schema_map[record.id] = writer.register_schema(
                        record.name, record.encoding, record.data)
            elif isinstance(record, Channel):
                if record.id not in channel_map:
                    if record.schema_id not in schema_map:
                        continue  # a channel whose schema never reached the disk
                    channel_map[record.id] = writer.register_channel(
                        record.topic, record.message_encoding, schema_map[record.schema_id],
                        record.metadata)
                    topics[record.id] = record.topic
            elif isinstance(record, Message):
                new_id = channel_map.get(record.channel_id)
                if new_id is None:
                    continue
                writer.add_message(new_id, record.log_time, record.publish_time,
                                   record.sequence, record.data)
                topic = topics[record.channel_id]
                per_topic[topic] = per_topic.get(topic, 0) + 1
                last_log = record.log_time if last_log is None else max(last_log,
                                                                        record.log_time)
            elif isinstance(record, Metadata):
                writer.add_metadata(record.name, record.metadata)
            elif isinstance(record, Attachment):
                attachments += 1
        writer.add_metadata("recovery", {
            "source": src.name, "complete_chunks": str(state.complete_chunks),
            "salvaged_messages": str(state.salvaged), "bad_chunks": str(state.bad_chunks),
            "bytes_lost": str(state.size - state.complete_bytes)})
        writer.finish()
    return RecoveryReport(
        source=src, output=dst, was_complete=state.footer,
        messages=sum(per_topic.values()), per_topic=MappingProxyType(per_topic),
        chunks=state.complete_chunks, salvaged=state.salvaged, bad_chunks=state.bad_chunks,
        bytes_total=state.size, bytes_lost=state.size - state.complete_bytes,
        last_log_ns=last_log, lost_span=state.incomplete_chunk,
        attachments_dropped=attachments, reason=state.reason or "complete")
