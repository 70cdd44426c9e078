"""Rows of one entity gathered and sent to rerun in one ``send_columns`` call.

Logging a recording's sensors row by row (``RecordingStream.log``) costs a Python-to-Rust
call, an Arrow conversion per component and a pass through rerun's batcher per message;
:class:`ColumnLog` keeps the rows per (entity, archetype) instead and sends each as one
chunk (about 4x less CPU on the sample's sensors). The rows are the same: one per logged
item, on the ``mcap_log_time`` and ``frame`` timelines (:mod:`replay.rerun_sink`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import rerun as rr

from replay.rerun_sink import FRAME_TIMELINE, LOG_TIMELINE

__all__ = ["ColumnLog"]


@dataclass(slots=True)
class _Rows:
    archetype: Any
    log_ns: list[int] = field(default_factory=list)
    frames: list[int] = field(default_factory=list)
    mono: dict[str, list[Any]] = field(default_factory=dict)
    """One value per row (e.g. a transform's translation, an image's blob)."""
    many: dict[str, list[Any]] = field(default_factory=dict)
    """Arrays of one value per instance (e.g. a scan's points), ``lengths`` per row."""
    lengths: list[int] = field(default_factory=list)


class ColumnLog:
    """Rows per (entity path, archetype), sent by :meth:`send` (in the order the entities
    were first met)."""

    def __init__(self) -> None:
        self._rows: dict[tuple[str, Any], _Rows] = {}

    def add(self, path: str, archetype: Any, log_ns: int, frame: int,
            mono: dict[str, Any] | None = None, many: dict[str, Any] | None = None) -> None:
        """One row of ``archetype`` (e.g. ``rr.Points3D``) at ``path``: ``mono`` fields hold
        one value, ``many`` fields arrays of equal length (the row's instances)."""
        rows = self._rows.setdefault((path, archetype), _Rows(archetype))
        rows.log_ns.append(int(log_ns))
        rows.frames.append(int(frame))
        for name, value in (mono or {}).items():
            rows.mono.setdefault(name, []).append(value)
        if many:
            n = {len(v) for v in many.values()}
            if len(n) != 1:
                raise ValueError(f"{path}: instance fields of unequal lengths {sorted(n)}")
            rows.lengths.append(n.pop())
            for name, value in many.items():
                rows.many.setdefault(name, []).append(value)

    def send(self, stream: rr.RecordingStream) -> None:
        """Send every entity's rows as one chunk each and forget them."""
        for (path, archetype), rows in self._rows.items():
            indexes = [rr.TimeColumn(LOG_TIMELINE,
                                     timestamp=np.asarray(rows.log_ns, "datetime64[ns]")),
                       rr.TimeColumn(FRAME_TIMELINE, sequence=np.asarray(rows.frames))]
            columns: list[Any] = []
            if rows.mono:
                columns += list(archetype.columns(**rows.mono))
            if rows.many:
                joined = {k: _join(v) for k, v in rows.many.items()}
                columns += list(archetype.columns(**joined).partition(rows.lengths))
            stream.send_columns(path, indexes=indexes, columns=columns)
        self._rows.clear()


def _join(parts: list[Any]) -> Any:
    """The rows' instance values end to end (texts stay a list)."""
    if parts and isinstance(parts[0], list) and parts[0] and isinstance(parts[0][0], str):
        return [x for part in parts for x in part]
    return np.concatenate([np.asarray(x) for x in parts])
