"""Recovery: rebuild a valid MCAP file from a damaged one (killed writer, bad bytes).

``kejia recover FILE [-o OUT]`` keeps every message it can prove intact and says exactly
what it could not keep. When FILE has a summary whose CRC holds, its chunk index is the
map: every listed chunk is read and CRC-checked, the schemas and channels come from the
summary (so a damaged copy in the data section costs nothing), and a chunk that fails
loses exactly the messages its message indexes list. Otherwise FILE is read
sequentially (:mod:`recorder.scan`): damaged records are skipped, the scan
resynchronises on the next valid record, and the complete messages at the start of a
chunk cut off by the end of the file are salvaged (``salvage=False`` keeps complete
chunks only). The output (default ``NAME.recovered.mcap``) gets a full summary and a
``recovery`` metadata record, and is written through
:func:`recorder.atomic.atomic_output`: a failure never leaves a half-written or emptied
file behind. FILE itself is never modified. Nothing recovered from a damaged file is an
error (:class:`NothingRecoveredError`).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from mcap.records import Attachment, Channel, Header, McapRecord, Message, Metadata, Schema

from recorder.atomic import atomic_output
from recorder.damage import Damage, format_counts, plural, total_lost
from recorder.errors import RecorderError
from recorder.indexed import Summary, iter_chunks, read_metadata, read_summary
from recorder.mcapfile import ChunkedMcapWriter, Compression
from recorder.scan import NotMcapError, ScanState, file_buffer, scan

__all__ = ["NothingRecoveredError", "RecoverError", "RecoveryReport", "default_output",
           "recover"]


class RecoverError(RecorderError):
    """A file cannot be recovered (not MCAP, unreadable, or the output is the input)."""


class NothingRecoveredError(RecoverError):
    """Not one message of a damaged file could be recovered (no output is written)."""


@dataclass(frozen=True, slots=True)
class RecoveryReport:
    """What :func:`recover` kept and lost.

    ``messages``/``per_topic`` were written to ``output``; ``chunks`` intact chunks were
    read, ``bad_chunks`` failed; ``damage`` lists every damaged byte range with what it
    held; ``lost`` counts the lost messages per topic as far as the file says (the
    statistics of an intact summary, else the message indexes after damaged chunks),
    ``lost_uncounted`` is true when some losses cannot be counted (a cut-off chunk).
    ``used_summary`` says the chunk index was the map.
    """

    source: Path
    output: Path
    was_complete: bool
    used_summary: bool
    messages: int
    per_topic: Mapping[str, int]
    chunks: int
    salvaged: int
    bad_chunks: int
    damage: tuple[Damage, ...]
    lost: Mapping[str, int]
    lost_uncounted: bool
    bytes_total: int
    bytes_lost: int
    last_log_ns: int | None
    lost_span: tuple[int, int] | None
    attachments_dropped: int
    reason: str

    def summary(self) -> str:
        lines = [
            f"recovered {plural(self.messages, 'message')} from "
            f"{plural(self.chunks, 'intact chunk')}"
            + (f" (+{self.salvaged} salvaged from the cut-off chunk, not CRC-checked)"
               if self.salvaged else "")
            + f" into {self.output}"
            + (" (using the file's chunk index)" if self.used_summary else ""),
        ]
        fatal = [d for d in self.damage if d.fatal]
        if not fatal and self.was_complete:
            lines.append("the file was complete (it has a footer): nothing was lost")
        elif not fatal:
            lines.append("no message was lost")
        for d in self.damage:
            lines.append(("lost: " if d.fatal else "note: ") + d.describe())
        if fatal:
            unknown = ("an unknown number of messages (a cut-off chunk has no index; "
                       "samples still in the writer's memory never reached the file)")
            if self.lost:
                total = f"lost in all: {format_counts(self.lost)}"
                if self.lost_uncounted:
                    total += ", and " + unknown.replace("an unknown number of", "an "
                                                        "unknown number more")
            else:
                total = "lost in all: " + unknown
            lines.append(total + f"; {plural(self.bytes_lost, 'byte')} of "
                         f"{self.bytes_total} damaged")
        if self.lost_span is not None:
            start, end = self.lost_span
            lines.append(f"the cut-off chunk held messages logged {(end - start) / 1e9:.3f} s "
                         f"from {start} ns")
        if self.attachments_dropped:
            lines.append(f"attachments not copied: {self.attachments_dropped}")
        return "\n".join(lines)


def default_output(path: Path) -> Path:
    """``NAME.recovered.mcap`` beside ``path`` (whatever the input's extension)."""
    return path.with_name(f"{path.stem if path.suffix else path.name}.recovered.mcap")


class _Copy:
    """Writes the kept records to the output, renumbering schemas and channels."""

    def __init__(self, writer: ChunkedMcapWriter) -> None:
        self.writer = writer
        self.schema_map: dict[int, int] = {0: 0}
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.channel_map: dict[int, int] = {}
        self.per_topic: dict[str, int] = {}
        self.per_channel: dict[int, int] = {}
        self.last_log: int | None = None
        self.attachments = 0
        self.schemaless: set[str] = set()

    def known(self, schemas: Iterable[Schema], channels: Iterable[Channel]) -> None:
        for s in schemas:
            self.schemas.setdefault(s.id, s)
        for c in channels:
            self.channels.setdefault(c.id, c)

    def _channel(self, cid: int) -> int | None:
        new = self.channel_map.get(cid)
        if new is not None:
            return new
        ch = self.channels.get(cid)
        if ch is None:
            return None
        if ch.schema_id not in self.schema_map:
            schema = self.schemas.get(ch.schema_id)
            if schema is None:
                self.schemaless.add(ch.topic)
                self.schema_map[ch.schema_id] = 0
            else:
                self.schema_map[ch.schema_id] = self.writer.register_schema(
                    schema.name, schema.encoding, schema.data)
        new = self.writer.register_channel(ch.topic, ch.message_encoding,
                                           self.schema_map[ch.schema_id], ch.metadata)
        self.channel_map[cid] = new
        return new

    def record(self, record: McapRecord) -> None:
        if isinstance(record, Schema):
            self.schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            self.channels.setdefault(record.id, record)
        elif isinstance(record, Message):
            new = self._channel(record.channel_id)
            if new is None:
                return
            self.writer.add_message(new, record.log_time, record.publish_time,
                                    record.sequence, record.data)
            topic = self.channels[record.channel_id].topic
            self.per_topic[topic] = self.per_topic.get(topic, 0) + 1
            self.per_channel[record.channel_id] = self.per_channel.get(record.channel_id, 0) + 1
            self.last_log = (record.log_time if self.last_log is None
                             else max(self.last_log, record.log_time))
        elif isinstance(record, Metadata):
            self.writer.add_metadata(record.name, record.metadata)
        elif isinstance(record, Attachment):
            self.attachments += 1


def _from_summary(buf: Any, summary: Summary, copy: _Copy) -> tuple[list[Damage], int, int]:
    copy.known(summary.schemas.values(), summary.channels.values())
    damage: list[Damage] = []
    for item in read_metadata(buf, summary):
        if isinstance(item, Damage):
            damage.append(item)
        else:
            copy.record(item)
    good = bad = 0
    for _ci, result in iter_chunks(buf, summary):
        if isinstance(result, Damage):
            damage.append(result)
            bad += 1
            continue
        good += 1
        for record in result:
            copy.record(record)
    return damage, good, bad


def _lost_from_statistics(summary: Summary, copy: _Copy) -> dict[str, int]:
    stats = summary.statistics
    lost: dict[str, int] = {}
    if stats is None:
        return lost
    for cid, n in stats.channel_message_counts.items():
        missing = n - copy.per_channel.get(cid, 0)
        if missing > 0:
            topic = summary.topic(cid)
            lost[topic] = lost.get(topic, 0) + missing
    return lost


def recover(path: str | os.PathLike[str], output: str | os.PathLike[str] | None = None, *,
            salvage: bool = True, compression: Compression = Compression.ZSTD,
            overwrite: bool = True) -> RecoveryReport:
    """Restore every intact message of ``path`` into ``output``; never touches ``path``."""
    src = Path(path)
    dst = Path(output) if output is not None else default_output(src)
    with contextlib.suppress(OSError):
        if dst.resolve() == src.resolve():
            raise RecoverError(f"the output {dst} is the damaged file itself: choose another "
                               "name with -o")
    try:
        infile = open(src, "rb")  # noqa: SIM115
    except OSError as err:
        raise RecoverError(f"cannot read {src}: {err.strerror}") from err
    with infile:
        try:
            buf = file_buffer(infile)
        except OSError as err:
            raise RecoverError(f"cannot read {src}: {err.strerror}") from err
        try:
            return _recover(src, dst, buf, salvage, Compression(compression), overwrite)
        except NotMcapError as err:
            raise NotMcapError(f"{src}: {err}") from err
        finally:
            with contextlib.suppress(AttributeError, BufferError):
                buf.close()


def _recover(src: Path, dst: Path, buf: Any, salvage: bool, compression: Compression,
             overwrite: bool) -> RecoveryReport:
    summary, summary_damage = read_summary(buf)
    usable = summary is not None and (
        summary.chunk_indexes or summary.statistics is None
        or summary.statistics.message_count == 0)
    header: Header | None = summary.header if summary is not None else None
    state = ScanState()
    if not usable:
        first_pass = ScanState()
        records = list(r for r in scan(buf, first_pass, salvage=False, expand_chunks=False)
                       if isinstance(r, Schema | Channel | Header))
        header = next((r for r in records if isinstance(r, Header)), None)
    with atomic_output(dst, overwrite=overwrite) as out:
        writer = ChunkedMcapWriter(out, compression=compression, zstd_level=1, background=True,
                                   profile=header.profile if header else "",
                                   library=header.library if header else "kejia recover")
        try:
            copy = _Copy(writer)
            if usable:
                assert summary is not None
                damage, good, bad = _from_summary(buf, summary, copy)
                lost = _lost_from_statistics(summary, copy) or total_lost(damage)
                uncounted = any(not d.counted for d in damage) and summary.statistics is None
                was_complete, reason, span = True, "complete", None
            else:
                copy.known([r for r in records if isinstance(r, Schema)],
                           [r for r in records if isinstance(r, Channel)])
                for record in scan(buf, state, salvage=salvage):
                    copy.record(record)
                damage = ([summary_damage] if summary_damage else []) + list(state.damage)
                good, bad = state.complete_chunks, state.bad_chunks
                lost = total_lost(damage)
                uncounted = any(d.fatal and not d.counted for d in damage)
                was_complete, reason = state.footer, state.reason or "complete"
                span = state.incomplete_chunk
            for topic in sorted(copy.schemaless):
                damage.append(Damage(0, 0, "schema", f"the schema of {topic} was lost: its "
                                     "messages are kept without a schema", fatal=False))
            messages = sum(copy.per_topic.values())
            fatal = [d for d in damage if d.fatal]
            if messages == 0 and fatal:
                raise NothingRecoveredError(
                    f"{src}: nothing could be recovered: " + "; ".join(d.describe() for d in fatal))
            bytes_lost = sum(d.length for d in fatal)
            writer.add_metadata("recovery", {
                "source": src.name, "complete_chunks": str(good),
                "salvaged_messages": str(sum(d.salvaged for d in damage)),
                "bad_chunks": str(bad), "bytes_lost": str(bytes_lost),
                "damaged_regions": str(len(fatal)),
                "lost_messages": str(sum(lost.values())),
                **{f"damage:{i}": d.describe() for i, d in enumerate(damage)}})
            writer.finish()
        except BaseException:
            writer.abort()  # the output is discarded: stop the writer's threads
            raise
    return RecoveryReport(
        source=src, output=dst, was_complete=was_complete, used_summary=bool(usable),
        messages=messages, per_topic=MappingProxyType(dict(copy.per_topic)), chunks=good,
        salvaged=sum(d.salvaged for d in damage), bad_chunks=bad, damage=tuple(damage),
        lost=MappingProxyType(lost), lost_uncounted=uncounted, bytes_total=len(buf),
        bytes_lost=bytes_lost, last_log_ns=copy.last_log, lost_span=span,
        attachments_dropped=copy.attachments, reason=reason)
