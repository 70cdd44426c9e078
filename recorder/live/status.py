"""The live status of a recording: per-topic rates against the expected, drops, gaps,
clock errors and the file's size (what ``kejia record --robot`` shows on a terminal)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

__all__ = ["LiveStatus", "TopicStatus"]


@dataclass(frozen=True, slots=True)
class TopicStatus:
    """One topic: its rate over the last seconds, the expected rate (``None``:
    irregular), samples received and dropped, gaps so far and whether one is open."""

    topic: str
    source: str
    rate_hz: float
    expected_hz: float | None
    received: int
    dropped: int
    gaps: int
    in_gap: bool


@dataclass(frozen=True, slots=True)
class LiveStatus:
    """A snapshot of a live recording; ``clock_error_ms`` is each device clock's error
    bound (``None`` before its first sample)."""

    elapsed_s: float
    duration_s: float | None
    topics: tuple[TopicStatus, ...]
    clock_error_ms: Mapping[str, float | None]
    bytes_written: int

    def lines(self) -> list[str]:
        """The status as lines of text (a header, one line per topic, the clocks)."""
        total = "" if self.duration_s is None else f" / {self.duration_s:.1f}"
        out = [f"recording {self.elapsed_s:.1f}{total} s  {self.bytes_written / 1e6:.1f} MB"]
        for t in self.topics:
            expected = f"{t.expected_hz:5.1f}" if t.expected_hz is not None else "    -"
            flag = "  GAP" if t.in_gap else ""
            out.append(f"  {t.topic:24} {t.rate_hz:6.1f} Hz (expected {expected})  "
                       f"{t.received:6d} received  {t.dropped} dropped  "
                       f"{t.gaps} gap{'s' if t.gaps != 1 else ''}{flag}")
        clocks = ", ".join(f"{name} {'-' if err is None else f'{err:.3f} ms'}"
                           for name, err in sorted(self.clock_error_ms.items()))
        if clocks:
            out.append(f"  clock error bound: {clocks}")
        return out
