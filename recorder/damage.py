"""What damage was found in a recording: byte ranges, reasons and the messages lost.

Every reader of the recorder (:mod:`recorder.scan`, :mod:`recorder.indexed`, recovery,
``kejia info --check`` and the replay's reader) describes damage the same way: one
:class:`Damage` per damaged region, with its byte range, what was there, why it was
rejected, and how many messages of which topics it held when that is known (from the
message indexes or the summary's statistics). :class:`DamagedRecordingError` is raised
by readers that were not asked to skip damage.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from recorder.errors import RecorderError

__all__ = ["Damage", "DamagedRecordingError", "format_counts", "plural", "total_lost"]


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 chunk"``, ``"2 chunks"``."""
    return f"{n} {word if n == 1 else (many or word + 's')}"


def format_counts(counts: Mapping[str, int]) -> str:
    """``"12 messages (/kinect/rgb: 5, /laser/scan: 7)"``."""
    total = sum(counts.values())
    inner = ", ".join(f"{t}: {n}" for t, n in sorted(counts.items()))
    return plural(total, "message") + (f" ({inner})" if inner else "")


@dataclass(frozen=True, slots=True)
class Damage:
    """One damaged region ``[offset, offset + length)`` of a file.

    ``what`` names the record(s) (``"chunk"``, ``"metadata record"``, ``"summary"``,
    ``"end of file"``), ``reason`` why they were rejected. ``lost`` counts the messages
    lost per topic when the file says (message indexes, statistics); ``counted`` is
    false when some of the region's messages could not be counted (e.g. a chunk cut off
    before its index was written). ``salvaged`` counts messages kept from the region.
    ``fatal`` is false for damage that loses no message (a damaged summary whose data
    section is intact, a damaged copy of a schema that the summary also holds).
    """

    offset: int
    length: int
    what: str
    reason: str
    lost: Mapping[str, int] = field(default_factory=lambda: MappingProxyType({}))
    counted: bool = True
    salvaged: int = 0
    fatal: bool = True

    @property
    def end(self) -> int:
        return self.offset + self.length

    @property
    def lost_total(self) -> int:
        return sum(self.lost.values())

    def describe(self) -> str:
        """One line: where, what, why, and what was lost."""
        where = (f"bytes {self.offset}-{self.end} ({plural(self.length, 'byte')})"
                 if self.length else f"byte {self.offset}")
        text = f"{where}: {self.what}: {self.reason}"
        if self.lost:
            text += f"; lost {format_counts(self.lost)}"
            if not self.counted:
                text += " and more that no index counts"
        elif not self.counted:
            text += "; lost messages that no index counts"
        if self.salvaged:
            text += f"; {plural(self.salvaged, 'message')} salvaged"
        return text


def total_lost(damage: Iterable[Damage]) -> dict[str, int]:
    """Messages lost per topic over several regions."""
    out: dict[str, int] = {}
    for d in damage:
        for topic, n in d.lost.items():
            out[topic] = out.get(topic, 0) + n
    return out


class DamagedRecordingError(RecorderError):
    """A recording has damage and the reader was not asked to skip it."""

    def __init__(self, path: Path, damage: Damage) -> None:
        super().__init__(
            f"{path}: damaged at byte {damage.offset}: {damage.describe()} (pass "
            f"--skip-damaged / skip_damaged=True to read the rest, or run "
            f"`kejia recover {path}`)")
        self.path = path
        self.damage = damage
