"""What part of a recording a command takes: topics and a log-time window.

``kejia cat``, ``kejia filter`` and the other editing verbs select messages with
``--topics`` / ``--exclude`` and ``--start`` / ``--end``. A time bound is written

- ``S`` or ``Ss`` (e.g. ``2.5``, ``2.5s``): seconds from the recording's start, the
  log time of its first message (what ``kejia info`` prints as "from ... ns"); for
  several files, the earliest first message among them;
- ``Nns`` (e.g. ``1767225600001000000ns``): an absolute log time, nanoseconds since the
  Unix epoch.

The window is half-open, ``start <= log_time < end`` (as the mcap reader's
``starting_at`` / ``ending_before``). :meth:`Selection.resolve` checks the selection
against what the files hold: unknown topics, a start that is not before the end, or a
window that lies wholly after the recording's last message are errors naming the value.
"""

from __future__ import annotations

import re
from collections.abc import Collection, Iterable
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation

from recorder.errors import RecorderError

__all__ = ["ResolvedSelection", "Selection", "SelectionError", "TimeBound", "parse_topics"]

_BOUND = re.compile(r"^\s*(?P<value>[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*"
                    r"(?P<unit>s|ns)?\s*$")
_BOUND_HELP = ("seconds from the recording's start, e.g. 2.5, or an absolute log time in "
               "ns, e.g. 1767225600001000000ns")


class SelectionError(RecorderError):
    """A topic or time selection that does not fit the recording."""


@dataclass(frozen=True, slots=True)
class TimeBound:
    """One end of a time window: ``ns`` after the recording's start, or absolute ``ns``."""

    ns: int
    absolute: bool
    text: str

    @classmethod
    def parse(cls, text: str) -> TimeBound:
        """``"2.5"`` / ``"2.5s"`` (relative seconds) or ``"1767225600001000000ns"``."""
        match = _BOUND.match(text)
        if match is None:
            raise SelectionError(f"not a time: {text!r} ({_BOUND_HELP})")
        try:
            value = Decimal(match["value"])
        except InvalidOperation as err:  # pragma: no cover - the pattern admits numbers only
            raise SelectionError(f"not a time: {text!r} ({_BOUND_HELP})") from err
        if value < 0:
            raise SelectionError(f"time {text!r} is negative ({_BOUND_HELP})")
        if match["unit"] == "ns":
            if value != value.to_integral_value():
                raise SelectionError(f"time {text!r}: nanoseconds must be a whole number")
            return cls(int(value), True, text.strip())
        return cls(int(value * 1_000_000_000), False, text.strip())

    def resolve(self, origin_ns: int) -> int:
        """The absolute log time (ns) of this bound, for a recording starting at ``origin_ns``."""
        return self.ns if self.absolute else origin_ns + self.ns

    def describe(self) -> str:
        return f"{self.ns} ns" if self.absolute else f"{self.ns / 1e9:g} s"


def parse_topics(text: str | None) -> frozenset[str] | None:
    """``"/a,/b"`` -> ``{"/a", "/b"}``; ``None`` or blank -> ``None`` (no restriction)."""
    if text is None:
        return None
    topics = frozenset(t.strip() for t in text.split(",") if t.strip())
    return topics or None


@dataclass(frozen=True, slots=True)
class ResolvedSelection:
    """A selection checked against the recording: absolute ``[start_ns, end_ns)``."""

    topics: frozenset[str] | None
    exclude: frozenset[str]
    start_ns: int | None
    end_ns: int | None

    def takes(self, topic: str) -> bool:
        if self.topics is not None and topic not in self.topics:
            return False
        return topic not in self.exclude

    def takes_time(self, log_ns: int) -> bool:
        return ((self.start_ns is None or log_ns >= self.start_ns)
                and (self.end_ns is None or log_ns < self.end_ns))


@dataclass(frozen=True, slots=True)
class Selection:
    """Topics to keep (``None``: all), topics to leave out, and an optional time window."""

    topics: frozenset[str] | None = None
    exclude: frozenset[str] = frozenset()
    start: TimeBound | None = None
    end: TimeBound | None = None

    def resolve(self, known_topics: Iterable[str], first_ns: int | None,
                last_ns: int | None, *, where: str = "the recording") -> ResolvedSelection:
        """Check against a recording with ``known_topics`` whose messages span
        ``[first_ns, last_ns]`` (``None``: no messages); ``where`` names it in errors."""
        known = sorted(set(known_topics))
        for flag, names in (("--topics", self.topics or ()), ("--exclude", self.exclude)):
            _check_topics(flag, names, known, where)
        left = set(known if self.topics is None else self.topics) - set(self.exclude)
        if known and not left:
            raise SelectionError(f"--exclude {','.join(sorted(self.exclude))} leaves no topic "
                                 f"of {where} to take")
        start_ns = end_ns = None
        if self.start is not None or self.end is not None:
            if first_ns is None or last_ns is None:
                raise SelectionError(f"{where} has no messages: a time window selects nothing")
            if self.start is not None:
                start_ns = self.start.resolve(first_ns)
                if start_ns > last_ns:
                    raise SelectionError(
                        f"start {self.start.describe()} is after the last message of {where} "
                        f"({(last_ns - first_ns) / 1e9:.3f} s after its start, at {last_ns} ns)")
            if self.end is not None:
                end_ns = self.end.resolve(first_ns)
                if end_ns <= first_ns:
                    raise SelectionError(
                        f"end {self.end.describe()} is not after the first message of {where} "
                        f"(at {first_ns} ns): the window selects nothing")
            if start_ns is not None and end_ns is not None and start_ns >= end_ns:
                assert self.start is not None and self.end is not None
                raise SelectionError(f"start {self.start.describe()} is not before end "
                                     f"{self.end.describe()}")
        return ResolvedSelection(self.topics, self.exclude, start_ns, end_ns)


def _check_topics(flag: str, names: Collection[str], known: list[str], where: str) -> None:
    unknown = sorted(set(names) - set(known))
    if unknown:
        word = "topic" if len(unknown) == 1 else "topics"
        raise SelectionError(
            f"{flag}: {word} {', '.join(unknown)} not in {where} "
            f"(its topics: {', '.join(known) or 'none'})")
