"""What is in an MCAP file: ``kejia info FILE... [--json]``.

:func:`read_info` uses the file's summary when its CRC holds (chunk and message indexes
give exact per-topic counts and time ranges without decompressing anything) and falls
back to a sequential scan (:mod:`recorder.scan`) for files without one, e.g. a
recording whose process was killed, or whose summary is damaged. It works on MCAP files
written by any tool: schemas the KeJia log format does not know are listed
(``known: false``), not fatal. Drops, the achieved real-time factor and early stops come
from the ``recorder_stats`` metadata record the recorder writes at close.
:func:`combine` totals the files of one split recording.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from mcap.records import Channel, Header, Message, Metadata, Schema

from recorder.damage import Damage, plural
from recorder.errors import RecorderError
from recorder.indexed import Summary, read_metadata, read_summary
from recorder.logformat import MESSAGE_CLASSES
from recorder.mcapfile import MAGIC
from recorder.options import RECORDER_STATS
from recorder.scan import ScanState, file_buffer, scan

__all__ = ["InfoError", "RecordingInfo", "RecordingTotal", "TopicInfo", "combine",
           "format_info", "format_total", "read_info"]


class InfoError(RecorderError):
    """A file cannot be inspected."""


@dataclass(frozen=True, slots=True)
class TopicInfo:
    topic: str
    schema: str
    schema_encoding: str
    message_encoding: str
    messages: int
    first_ns: int | None
    last_ns: int | None
    dropped: int
    known: bool

    @property
    def rate_hz(self) -> float | None:
        """Mean rate from the log times (``None`` for fewer than two messages)."""
        if self.messages < 2 or self.first_ns is None or self.last_ns is None:
            return None
        span = (self.last_ns - self.first_ns) / 1e9
        return (self.messages - 1) / span if span > 0 else None


@dataclass(frozen=True, slots=True)
class RecordingInfo:
    path: Path
    size: int
    library: str
    profile: str
    has_summary: bool
    damage: str
    start_ns: int | None
    end_ns: int | None
    messages: int
    chunks: int
    compression: Mapping[str, int]
    compressed_bytes: int | None
    uncompressed_bytes: int | None
    topics: tuple[TopicInfo, ...]
    metadata: tuple[tuple[str, Mapping[str, str]], ...]
    damaged: tuple[Damage, ...] = ()

    @property
    def duration_s(self) -> float:
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9

    @property
    def dropped(self) -> int:
        return sum(t.dropped for t in self.topics)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "path": str(self.path), "size": self.size, "library": self.library,
            "profile": self.profile, "has_summary": self.has_summary, "damage": self.damage,
            "damaged": [{"offset": d.offset, "length": d.length, "what": d.what,
                         "reason": d.reason, "lost": dict(d.lost), "fatal": d.fatal}
                        for d in self.damaged],
            "start_ns": self.start_ns, "end_ns": self.end_ns, "duration_s": self.duration_s,
            "messages": self.messages, "chunks": self.chunks,
            "compression": dict(self.compression), "compressed_bytes": self.compressed_bytes,
            "uncompressed_bytes": self.uncompressed_bytes, "dropped": self.dropped,
            "topics": [{
                "topic": t.topic, "schema": t.schema, "schema_encoding": t.schema_encoding,
                "message_encoding": t.message_encoding, "messages": t.messages,
                "first_ns": t.first_ns, "last_ns": t.last_ns, "rate_hz": t.rate_hz,
                "dropped": t.dropped, "known": t.known} for t in self.topics],
            "metadata": [{"name": n, "data": dict(d)} for n, d in self.metadata],
        }


def read_info(path: str | os.PathLike[str]) -> RecordingInfo:
    """Inspect the MCAP file ``path``."""
    p = Path(path)
    try:
        stream = open(p, "rb")  # noqa: SIM115
    except OSError as err:
        raise InfoError(f"cannot read {p}: {err.strerror}") from err
    with stream:
        if stream.read(8) != MAGIC:
            raise InfoError(f"{p} is not an MCAP file (the magic bytes are missing)")
        buf = file_buffer(stream)
        summary, problem = read_summary(buf)
        if summary is not None and (summary.chunk_indexes or summary.statistics is None
                                    or summary.statistics.message_count == 0):
            try:
                return _from_summary(p, buf, summary)
            except (RecorderError, ValueError, struct.error):  # indexes that point nowhere
                pass
        return _from_scan(p, buf, problem)


# ---------------------------------------------------------------------- with a summary
def _from_summary(path: Path, buf: Any, summary: Summary) -> RecordingInfo:
    counts: dict[int, int] = {}
    first: dict[int, int] = {}
    last: dict[int, int] = {}
    compression: dict[str, int] = {}
    compressed = uncompressed = 0
    for ci in summary.chunk_indexes:
        key = ci.compression or "none"
        compression[key] = compression.get(key, 0) + 1
        compressed += ci.compressed_size
        uncompressed += ci.uncompressed_size
        if ci.message_index_length:
            start = ci.chunk_start_offset + ci.chunk_length
            for cid, times in _message_indexes(bytes(buf[start: start + ci.message_index_length])):
                if times.size == 0:
                    continue
                counts[cid] = counts.get(cid, 0) + int(times.size)
                lo, hi = int(times.min()), int(times.max())
                first[cid] = min(first.get(cid, lo), lo)
                last[cid] = max(last.get(cid, hi), hi)
    stats = summary.statistics
    if stats is not None and not counts:  # no message indexes: counts from statistics
        counts = dict(stats.channel_message_counts)
    metadata: list[Metadata] = []
    damaged: list[Damage] = []
    for item in read_metadata(buf, summary):
        (damaged if isinstance(item, Damage) else metadata).append(item)  # type: ignore[arg-type]
    topics = _topics(summary.schemas, summary.channels, counts, first, last, metadata)
    start = stats.message_start_time if stats is not None else (min(first.values(), default=0))
    end = stats.message_end_time if stats is not None else (max(last.values(), default=0))
    messages = stats.message_count if stats is not None else sum(counts.values())
    header = summary.header
    return RecordingInfo(
        path=path, size=len(buf), library=header.library if header else "",
        profile=header.profile if header else "", has_summary=True,
        damage="; ".join(d.describe() for d in damaged),
        start_ns=start if messages else None, end_ns=end if messages else None,
        messages=messages, chunks=len(summary.chunk_indexes),
        compression=MappingProxyType(compression), compressed_bytes=compressed,
        uncompressed_bytes=uncompressed, topics=topics,
        metadata=tuple((m.name, MappingProxyType(dict(m.metadata))) for m in metadata),
        damaged=tuple(damaged))


def _message_indexes(data: bytes) -> list[tuple[int, np.ndarray]]:
    out = []
    pos = 0
    while pos + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        body = pos + 9
        if opcode == 0x07 and 6 <= length <= len(data) - body:
            cid, n = struct.unpack_from("<HI", data, body)
            n = min(n, length - 6)
            entries = np.frombuffer(data, dtype="<u8", count=n // 8, offset=body + 6)
            out.append((cid, entries[0::2]))
        pos = body + length
    return out


# ---------------------------------------------------------------------- without a summary
def _from_scan(path: Path, buf: Any, problem: Damage | None) -> RecordingInfo:
    state = ScanState()
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    metadata: list[Metadata] = []
    counts: dict[int, int] = {}
    first: dict[int, int] = {}
    last: dict[int, int] = {}
    header: Header | None = None
    for record in scan(buf, state):
        if isinstance(record, Message):
            cid = record.channel_id
            counts[cid] = counts.get(cid, 0) + 1
            first[cid] = min(first.get(cid, record.log_time), record.log_time)
            last[cid] = max(last.get(cid, record.log_time), record.log_time)
        elif isinstance(record, Schema):
            schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            channels.setdefault(record.id, record)
        elif isinstance(record, Metadata):
            metadata.append(record)
        elif isinstance(record, Header):
            header = record
    topics = _topics(schemas, channels, counts, first, last, metadata)
    damaged = ([problem] if problem is not None else []) + list(state.damage)
    parts = [d.describe() for d in damaged]
    if state.truncated or any(d.fatal for d in damaged):
        parts.append(f"run `kejia recover {path}`")
    damage = ("no summary: " if problem is None else "") + "; ".join(parts)
    return RecordingInfo(
        path=path, size=state.size, library=header.library if header else "",
        profile=header.profile if header else "", has_summary=False, damage=damage,
        start_ns=min(first.values(), default=None), end_ns=max(last.values(), default=None),
        messages=sum(counts.values()), chunks=state.complete_chunks,
        compression=MappingProxyType(dict(state.compressions)), compressed_bytes=None,
        uncompressed_bytes=None, topics=topics,
        metadata=tuple((m.name, MappingProxyType(dict(m.metadata))) for m in metadata),
        damaged=tuple(damaged))


# ---------------------------------------------------------------------- shared
def _topics(schemas: Mapping[int, Schema], channels: Mapping[int, Channel],
            counts: Mapping[int, int], first: Mapping[int, int], last: Mapping[int, int],
            metadata: list[Metadata]) -> tuple[TopicInfo, ...]:
    dropped: dict[str, int] = {}
    for m in metadata:
        if m.name != RECORDER_STATS:
            continue
        for key, value in m.metadata.items():
            if key.startswith("dropped:"):
                topic = key[len("dropped:"):]
                try:
                    dropped[topic] = dropped.get(topic, 0) + int(value)
                except ValueError:
                    continue
    out = []
    for cid, ch in sorted(channels.items(), key=lambda kv: (kv[1].topic, kv[0])):
        schema = schemas.get(ch.schema_id)
        name = schema.name if schema else ""
        out.append(TopicInfo(
            topic=ch.topic, schema=name or "(none)",
            schema_encoding=schema.encoding if schema else "",
            message_encoding=ch.message_encoding, messages=counts.get(cid, 0),
            first_ns=first.get(cid), last_ns=last.get(cid), dropped=dropped.get(ch.topic, 0),
            known=name in MESSAGE_CLASSES and ch.message_encoding == "protobuf"))
    return tuple(out)


@dataclass(frozen=True, slots=True)
class RecordingTotal:
    """The files of one recording (e.g. the parts of a split) added up."""

    files: tuple[Path, ...]
    size: int
    messages: int
    chunks: int
    dropped: int
    start_ns: int | None
    end_ns: int | None
    per_topic: Mapping[str, int]
    warnings: tuple[str, ...] = ()

    @property
    def duration_s(self) -> float:
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9

    def to_json_dict(self) -> dict[str, Any]:
        return {"files": [str(f) for f in self.files], "size": self.size,
                "messages": self.messages, "chunks": self.chunks, "dropped": self.dropped,
                "start_ns": self.start_ns, "end_ns": self.end_ns,
                "duration_s": self.duration_s, "per_topic": dict(self.per_topic),
                "warnings": list(self.warnings)}


def combine(infos: Sequence[RecordingInfo], warnings: Sequence[str] = ()) -> RecordingTotal:
    """The total of ``infos`` (time span from the earliest start to the latest end)."""
    per_topic: dict[str, int] = {}
    for info in infos:
        for t in info.topics:
            per_topic[t.topic] = per_topic.get(t.topic, 0) + t.messages
    starts = [i.start_ns for i in infos if i.start_ns is not None]
    ends = [i.end_ns for i in infos if i.end_ns is not None]
    return RecordingTotal(
        files=tuple(i.path for i in infos), size=sum(i.size for i in infos),
        messages=sum(i.messages for i in infos), chunks=sum(i.chunks for i in infos),
        dropped=sum(i.dropped for i in infos), start_ns=min(starts, default=None),
        end_ns=max(ends, default=None), per_topic=MappingProxyType(per_topic),
        warnings=tuple(warnings))


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.1f} GiB"


def format_total(total: RecordingTotal) -> str:
    """A human-readable total of several files."""
    lines = [f"total:       {plural(len(total.files), 'file')}, {_size(total.size)}, "
             f"{plural(total.messages, 'message')}, {plural(total.chunks, 'chunk')}, "
             f"{total.duration_s:.3f} s, {total.dropped} dropped"]
    width = max((len(t) for t in total.per_topic), default=5)
    for topic, n in sorted(total.per_topic.items()):
        lines.append(f"  {topic:<{width}}  {n:7d} msgs")
    lines += [f"warning:     {w}" for w in total.warnings]
    return "\n".join(lines)


def format_info(info: RecordingInfo) -> str:
    """A human-readable report of ``info``."""
    lines = [
        f"file:        {info.path}",
        f"size:        {_size(info.size)}",
        f"library:     {info.library or '-'}" + (f" (profile {info.profile})"
                                                 if info.profile else ""),
        f"summary:     {'yes' if info.has_summary else 'no (scanned)'}"
        + (" (chunk CRCs not checked: --check verifies every record and CRC)"
           if info.has_summary else ""),
    ]
    if info.damage:
        lines.append(f"damage:      {info.damage}")
    lines.append(f"duration:    {info.duration_s:.3f} s"
                 + (f" (from {info.start_ns} ns)" if info.start_ns is not None else ""))
    stats = dict(info.metadata).get(RECORDER_STATS, {})
    if "realtime_factor" in stats:
        lines.append(f"real time:   {float(stats['realtime_factor']):.2f}x (capture time "
                     "recorded per second of wall time)")
    if "stopped" in stats:
        lines.append(f"stopped:     {stats['stopped']} after "
                     f"{stats.get('recorded_duration_s', '?')} s of the requested "
                     f"{stats.get('requested_duration_s', '?')} s")
    lines.append(f"messages:    {info.messages}")
    comp = ", ".join(f"{k}: {v}" for k, v in sorted(info.compression.items())) or "-"
    lines.append(f"chunks:      {info.chunks} ({comp})")
    if info.compressed_bytes and info.uncompressed_bytes:
        ratio = info.uncompressed_bytes / max(info.compressed_bytes, 1)
        lines.append(f"compression: {_size(info.uncompressed_bytes)} -> "
                     f"{_size(info.compressed_bytes)} (x{ratio:.2f})")
    lines.append(f"dropped:     {info.dropped}")
    lines.append("topics:")
    width = max((len(t.topic) for t in info.topics), default=5)
    swidth = max((len(t.schema) for t in info.topics), default=6)
    for t in info.topics:
        rate = f"{t.rate_hz:8.2f} Hz" if t.rate_hz is not None else "         - "
        extra = "" if t.known else "  (schema not in the KeJia log format)"
        drops = f"  dropped {t.dropped}" if t.dropped else ""
        lines.append(f"  {t.topic:<{width}}  {t.schema:<{swidth}}  {t.messages:7d} msgs "
                     f"{rate}{drops}{extra}")
    if info.metadata:
        lines.append("metadata:")
        for name, data in info.metadata:
            lines.append(f"  {name}:")
            for key, value in sorted(data.items()):
                lines.append(f"    {key}: {value}")
    return "\n".join(lines)
