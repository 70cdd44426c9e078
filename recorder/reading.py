"""Reading the messages and metadata of one MCAP file, every chunk's CRC checked.

:func:`read_messages` yields ``(schema, channel, message)`` in log-time order through
the file's chunk index (chunks loaded lazily and merged on a heap, as the ``mcap``
package's indexed reader does, but each chunk CRC-checked), or in file order through a
sequential scan when the file has no usable summary (an interrupted recording). Damage
is an error naming the file and the byte offset (:class:`DamagedRecordingError`)
unless ``skip_damaged`` is true; then it is skipped and listed in the
:class:`ReadReport`, as are the non-fatal problems (a damaged summary whose data is
intact). :func:`read_file_metadata` does the same for the metadata records; for a file
without a summary it scans the whole file, so that a cut-off or damaged file fails when
it is opened rather than after its messages.
"""

from __future__ import annotations

import heapq
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Channel, McapRecord, Message, Metadata, Schema

from recorder.damage import Damage, DamagedRecordingError
from recorder.indexed import Summary, iter_chunks, read_metadata, read_summary
from recorder.scan import ScanState, scan

__all__ = ["ReadReport", "read_file_metadata", "read_messages"]


@dataclass(slots=True)
class ReadReport:
    """What a read skipped: damage per file (fatal and not), in the order met."""

    damage: list[tuple[Path, Damage]] = field(default_factory=list)

    @property
    def skipped(self) -> list[tuple[Path, Damage]]:
        return [(p, d) for p, d in self.damage if d.fatal]

    def lines(self) -> list[str]:
        return [f"{p}: {'skipped' if d.fatal else 'note'}: {d.describe()}"
                for p, d in self.damage]


def _usable(summary: Summary | None) -> bool:
    if summary is None:
        return False
    stats = summary.statistics
    return bool(summary.chunk_indexes) or stats is None or stats.message_count == 0


def _meet(path: Path, damage: Damage, skip: bool, report: ReadReport) -> None:
    if damage.fatal and not skip:
        raise DamagedRecordingError(path, damage)
    if (path, damage) not in report.damage:
        report.damage.append((path, damage))


def read_file_metadata(buf: Any, path: Path, *, skip_damaged: bool = False,
                       report: ReadReport | None = None) -> list[Metadata]:
    """The metadata records of the file in ``buf``, checked."""
    report = report if report is not None else ReadReport()
    summary, problem = read_summary(buf)
    if problem is not None:
        _meet(path, problem, skip_damaged, report)
    out: list[Metadata] = []
    if summary is not None:
        for item in read_metadata(buf, summary):
            if isinstance(item, Damage):
                _meet(path, item, skip_damaged, report)
            else:
                out.append(item)
        return out
    state = ScanState()
    for record in scan(buf, state, salvage=False, expand_chunks=False):
        if isinstance(record, Metadata):
            out.append(record)
    for d in state.damage:  # a damaged or cut-off file fails here, before any message
        _meet(path, d, skip_damaged, report)
    return out


def read_messages(buf: Any, path: Path, *, topics: Collection[str] | None = None,
                  skip_damaged: bool = False, report: ReadReport | None = None
                  ) -> Iterator[tuple[Schema | None, Channel, Message]]:
    """The messages of ``topics`` (all when ``None``) in the file in ``buf``, checked."""
    report = report if report is not None else ReadReport()
    summary, problem = read_summary(buf)
    if problem is not None:
        _meet(path, problem, skip_damaged, report)
    if summary is not None and _usable(summary):
        yield from _indexed(buf, path, summary, topics, skip_damaged, report)
    else:
        yield from _scanned(buf, path, topics, skip_damaged, report)


def _indexed(buf: Any, path: Path, summary: Summary, topics: Collection[str] | None,
             skip: bool, report: ReadReport) -> Iterator[tuple[Schema | None, Channel, Message]]:
    wanted = None if topics is None else {
        cid for cid, ch in summary.channels.items() if ch.topic in set(topics)}
    indexes = [ci for ci in summary.chunk_indexes
               if wanted is None or not ci.message_index_offsets
               or wanted & set(ci.message_index_offsets)]
    indexes.sort(key=lambda c: (c.message_start_time, c.chunk_start_offset))
    chunks = iter_chunks(buf, Summary(summary.header, summary.schemas, summary.channels,
                                      summary.statistics, tuple(indexes),
                                      summary.metadata_indexes, summary.summary_start))
    channels: dict[int, Channel] = dict(summary.channels)
    schemas: dict[int, Schema] = dict(summary.schemas)
    heap: list[tuple[int, int, int, Message]] = []
    loaded = 0
    pending = next(chunks, None)
    while pending is not None or heap:
        while pending is not None and (not heap or pending[0].message_start_time <= heap[0][0]):
            _ci, result = pending
            if isinstance(result, Damage):
                _meet(path, result, skip, report)
            else:
                _push(result, loaded, heap, channels, schemas, wanted)
            loaded += 1
            pending = next(chunks, None)
        if heap:
            _t, _c, _i, message = heapq.heappop(heap)
            channel = channels[message.channel_id]
            yield schemas.get(channel.schema_id), channel, message


def _push(records: list[McapRecord], chunk_no: int, heap: list[tuple[int, int, int, Message]],
          channels: dict[int, Channel], schemas: dict[int, Schema], wanted: set[int] | None
          ) -> None:
    for i, record in enumerate(records):
        if isinstance(record, Schema):
            schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            channels.setdefault(record.id, record)
        elif isinstance(record, Message) and record.channel_id in channels and (
                wanted is None or record.channel_id in wanted):
            heapq.heappush(heap, (record.log_time, chunk_no, i, record))


def _scanned(buf: Any, path: Path, topics: Collection[str] | None, skip: bool,
             report: ReadReport) -> Iterator[tuple[Schema | None, Channel, Message]]:
    state = ScanState()
    channels: dict[int, Channel] = {}
    schemas: dict[int, Schema] = {}
    want = None if topics is None else set(topics)
    seen = 0
    for record in scan(buf, state, salvage=False):
        for d in state.damage[seen:]:
            _meet(path, d, skip, report)
        seen = len(state.regions)
        if isinstance(record, Schema):
            schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            channels.setdefault(record.id, record)
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is not None and (want is None or channel.topic in want):
                yield schemas.get(channel.schema_id), channel, record
    for d in state.damage[seen:]:
        _meet(path, d, skip, report)
