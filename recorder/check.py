"""A doctor for MCAP files: ``kejia info --check FILE`` validates every record and CRC.

:func:`check_file` reads the whole file twice, as ``mcap doctor`` does: sequentially
(every record's framing and fields, every chunk decompressed and CRC-checked, every
record inside every chunk parsed) and through the summary (its CRC, every chunk index
pointing at a chunk, every message index listing as many messages per channel as the
chunk holds, the statistics' counts). Each finding is a :class:`Damage` (with the byte
range) or a line of text for inconsistencies between the two views.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.records import Channel, Message, Schema

from recorder.damage import Damage, plural
from recorder.errors import RecorderError
from recorder.indexed import iter_chunks, message_index_at, read_summary
from recorder.scan import NotMcapError, ScanState, file_buffer, scan

__all__ = ["CheckReport", "check_file"]


@dataclass(frozen=True, slots=True)
class CheckReport:
    """What :func:`check_file` found: damage, inconsistencies, and what it checked."""

    path: Path
    damage: tuple[Damage, ...]
    problems: tuple[str, ...]
    records_checked: int
    chunks_checked: int
    messages_checked: int
    has_summary: bool

    @property
    def ok(self) -> bool:
        return not self.damage and not self.problems

    def summary(self) -> str:
        head = (f"{self.path}: checked {plural(self.records_checked, 'record')}, "
                f"{plural(self.chunks_checked, 'chunk')} (CRC), "
                f"{plural(self.messages_checked, 'message')}"
                + ("" if self.has_summary else "; no usable summary"))
        if self.ok:
            return head + ": no problems found"
        lines = [head + f": {plural(len(self.damage) + len(self.problems), 'problem')}"]
        lines += [f"  damaged: {d.describe()}" for d in self.damage]
        lines += [f"  inconsistent: {p}" for p in self.problems]
        return "\n".join(lines)


def check_file(path: str | os.PathLike[str]) -> CheckReport:
    """Validate every record and every CRC of the MCAP file ``path``."""
    p = Path(path)
    try:
        stream = open(p, "rb")  # noqa: SIM115
    except OSError as err:
        raise RecorderError(f"cannot read {p}: {err.strerror}") from err
    with stream:
        buf = file_buffer(stream)
        state = ScanState()
        records = 0
        per_channel: dict[int, int] = {}
        topics: dict[int, str] = {}
        copies: list[Schema | Channel] = []
        try:
            for record in scan(buf, state, salvage=False):
                records += 1
                if isinstance(record, Message):
                    per_channel[record.channel_id] = per_channel.get(record.channel_id, 0) + 1
                elif isinstance(record, Channel):
                    topics.setdefault(record.id, record.topic)
                    copies.append(record)
                elif isinstance(record, Schema):
                    copies.append(record)
        except NotMcapError as err:
            raise NotMcapError(f"{p}: {err}") from err
        damage = list(state.damage)
        problems: list[str] = []
        summary, problem = read_summary(buf)
        if problem is not None:
            damage.append(problem)
        if summary is not None:
            for copy in copies:
                kind = "schema" if isinstance(copy, Schema) else "channel"
                table: Any = summary.schemas if isinstance(copy, Schema) else summary.channels
                if copy.id in table and table[copy.id] != copy:
                    problems.append(f"a copy of {kind} {copy.id} "
                                    f"({getattr(copy, 'name', '') or getattr(copy, 'topic', '')})"
                                    f" differs from the summary's")
            for ci, result in iter_chunks(buf, summary):
                if isinstance(result, Damage):
                    if not any(d.offset == result.offset for d in damage):
                        damage.append(result)
                    continue
                in_chunk: dict[int, int] = {}
                for r in result:
                    if isinstance(r, Message):
                        in_chunk[r.channel_id] = in_chunk.get(r.channel_id, 0) + 1
                indexed = _indexed_counts(buf, ci.message_index_offsets)
                if indexed is not None and indexed != in_chunk:
                    problems.append(f"the message indexes of the chunk at byte "
                                    f"{ci.chunk_start_offset} list {indexed}, the chunk holds "
                                    f"{in_chunk} (messages per channel id)")
            stats = summary.statistics
            total = sum(per_channel.values())
            if stats is not None and not any(d.fatal for d in damage):
                if stats.message_count != total:
                    problems.append(f"the statistics count {stats.message_count} messages, "
                                    f"the file holds {total}")
                if stats.chunk_count != len(summary.chunk_indexes):
                    problems.append(f"the statistics count {stats.chunk_count} chunks, the "
                                    f"chunk index lists {len(summary.chunk_indexes)}")
                for cid, n in sorted(stats.channel_message_counts.items()):
                    if per_channel.get(cid, 0) != n:
                        problems.append(
                            f"the statistics count {n} messages on "
                            f"{topics.get(cid, f'channel {cid}')}, the file holds "
                            f"{per_channel.get(cid, 0)}")
            scanned = state.complete_chunks + state.bad_chunks
            if not damage and len(summary.chunk_indexes) != scanned:
                problems.append(f"the chunk index lists {len(summary.chunk_indexes)} chunks, "
                                f"the data section holds {scanned}")
    return CheckReport(p, tuple(damage), tuple(problems), records,
                       state.complete_chunks + state.bad_chunks, sum(per_channel.values()),
                       summary is not None)


def _indexed_counts(buf: object, offsets: dict[int, int]) -> dict[int, int] | None:
    out: dict[int, int] = {}
    for cid, offset in offsets.items():
        index = message_index_at(buf, offset)
        if index is None:
            return None
        if index.records:
            out[cid] = len(index.records)
    return out
