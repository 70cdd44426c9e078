"""Reading a recording for a replay: a time window, a topic filter, a rate, step and seek.

:class:`Player` walks the messages of an open :class:`~replay.reader.Recording` in replay
order (log time, ties by topic and sequence)::

    with open_recording("session.mcap") as rec:
        player = Player(rec, window=Window(1.0, 3.0), topics={"/dialogue"})
        first = player.step()          # one message, or None at the end
        player.seek(2.5)               # the next step gives the first message at >= 2.5 s
        for msg in player: ...         # the rest

Times of a :class:`Window` and of :meth:`Player.seek` are seconds from the start of the
recording (the log time of its first message). ``rate`` paces the messages at ``rate``
times real time (``None``, the default: as fast as possible); pacing only waits, it never
changes which messages come out or in what order, so every output is the same at any rate.
``read_ahead`` > 0 reads and decodes up to that many messages ahead on a second thread
(image decoding releases the GIL, so it overlaps the stages); the order is unchanged.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass

from mcap.exceptions import McapError
from mcap.reader import make_reader

from replay.errors import ReplayError
from replay.reader import LogMessage, Recording

__all__ = ["Player", "PlayerError", "RecordingSummary", "Window", "recording_summary"]


class PlayerError(ReplayError):
    """A window, rate or seek position out of range."""


@dataclass(frozen=True, slots=True)
class Window:
    """Seconds from the recording's start: ``[start_s, end_s)``; ``None`` is unbounded."""

    start_s: float | None = None
    end_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("start_s", "end_s"):
            v = getattr(self, name)
            if v is not None and not 0 <= v < 1e9:
                raise PlayerError(f"--{'from' if name == 'start_s' else 'to'} must be a time "
                                  f">= 0 s from the recording's start, not {v}")
        if self.start_s is not None and self.end_s is not None and self.end_s <= self.start_s:
            raise PlayerError(f"the window ends ({self.end_s} s) before it starts "
                              f"({self.start_s} s)")

    def to_json_dict(self) -> dict[str, float | None]:
        return {"from_s": self.start_s, "to_s": self.end_s}


@dataclass(frozen=True, slots=True)
class RecordingSummary:
    """What the files' summaries say: log-time span, messages and schema per topic."""

    start_ns: int | None
    end_ns: int | None
    counts: dict[str, int]
    schemas: dict[str, str]


def recording_summary(recording: Recording) -> RecordingSummary | None:
    """The summary of all files of ``recording``; ``None`` when a file has none (then the
    first message read gives the start)."""
    starts, ends = [], []
    counts: dict[str, int] = {}
    schemas: dict[str, str] = {}
    for path in recording.paths:
        try:
            with open(path, "rb") as f:
                summary = make_reader(f).get_summary()
        except (McapError, OSError, ValueError, EOFError):
            return None
        if summary is None or summary.statistics is None:
            return None
        stats = summary.statistics
        if stats.message_count:
            starts.append(stats.message_start_time)
            ends.append(stats.message_end_time)
        for cid, channel in summary.channels.items():
            n = stats.channel_message_counts.get(cid, 0)
            counts[channel.topic] = counts.get(channel.topic, 0) + n
            schema = summary.schemas.get(channel.schema_id)
            schemas[channel.topic] = schema.name if schema is not None else ""
    return RecordingSummary(min(starts) if starts else None, max(ends) if ends else None,
                            dict(sorted(counts.items())), dict(sorted(schemas.items())))


def _ns(seconds: float) -> int:
    return round(seconds * 1e9)


class Player:
    """Steps through a recording (see the module docstring)."""

    def __init__(self, recording: Recording, *, topics: Collection[str] | None = None,
                 window: Window | None = None, rate: float | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep, read_ahead: int = 0) -> None:
        if rate is not None and not 0 < rate <= 1e6:
            raise PlayerError(f"--rate must be a factor > 0 of real time, not {rate}")
        self.recording = recording
        self.topics = None if topics is None else frozenset(topics)
        self.window = window or Window()
        self.rate = rate
        self._clock = clock
        self._sleep = sleep
        self.read_ahead = max(0, int(read_ahead))
        self._stop: threading.Event | None = None
        self.summary = recording_summary(recording)
        self._origin: int | None = self.summary.start_ns if self.summary else None
        self.end_ns: int | None = self.summary.end_ns if self.summary else None
        self._iter: Iterator[LogMessage] | None = None
        self._resume_ns: int | None = None
        self._pace_origin: tuple[float, int] | None = None
        self.position_ns: int | None = None

    # ------------------------------------------------------------------ times
    @property
    def start_ns(self) -> int | None:
        """Log time of the recording's first message (``None`` until known)."""
        return self._origin

    def _abs(self, seconds: float | None) -> int | None:
        if seconds is None:
            return None
        if self._origin is None:
            first = next(iter(self.recording.messages(self.topics)), None)
            if first is None:
                return None
            self._origin = first.log_ns
        return self._origin + _ns(seconds)

    def _bounds(self) -> tuple[int | None, int | None]:
        start = self._abs(self.window.start_s)
        if self._resume_ns is not None:
            start = self._resume_ns if start is None else max(start, self._resume_ns)
        return start, self._abs(self.window.end_s)

    # ------------------------------------------------------------------ stepping
    def _messages(self) -> Iterator[LogMessage]:
        if self._iter is None:
            start, end = self._bounds()
            messages = self.recording.messages(self.topics, start_ns=start, end_ns=end)
            self._iter = self._ahead(messages) if self.read_ahead else messages
        return self._iter

    def _ahead(self, messages: Iterator[LogMessage]) -> Iterator[LogMessage]:
        """``messages`` read on a thread, at most ``read_ahead`` in advance, in order."""
        buffer: queue.Queue[tuple[LogMessage | None, BaseException | None]] = queue.Queue(
            self.read_ahead)
        stop = self._stop = threading.Event()

        def put(item: tuple[LogMessage | None, BaseException | None]) -> bool:
            while not stop.is_set():
                try:
                    buffer.put(item, timeout=0.1)
                    return True
                except queue.Full:
                    continue
            return False

        def read() -> None:
            try:
                for msg in messages:
                    if not put((msg, None)):
                        return
                put((None, None))
            except BaseException as err:  # handed to the reading thread
                put((None, err))

        thread = threading.Thread(target=read, name="kejia-replay-read", daemon=True)
        thread.start()
        try:
            while True:
                msg, err = buffer.get()
                if err is not None:
                    raise err
                if msg is None:
                    return
                yield msg
        finally:
            stop.set()
            thread.join()

    def close(self) -> None:
        """Stop reading ahead (the player can go on after a :meth:`seek`)."""
        if self._stop is not None:
            self._stop.set()
        if self._iter is not None and hasattr(self._iter, "close"):
            self._iter.close()
        self._iter = None

    def step(self) -> LogMessage | None:
        """The next message (paced by ``rate``), or ``None`` at the end of the window."""
        msg = next(self._messages(), None)
        if msg is None:
            return None
        if self._origin is None:
            self._origin = msg.log_ns
        self.position_ns = msg.log_ns
        if self.rate is not None:
            self._pace(msg.log_ns)
        return msg

    def seek(self, seconds: float) -> None:
        """Continue at ``seconds`` from the recording's start (forwards or backwards)."""
        if not 0 <= seconds < 1e9:
            raise PlayerError(f"cannot seek to {seconds} s (must be >= 0)")
        target = self._abs(seconds)
        self.close()
        self._resume_ns = target
        self._pace_origin = None

    def __iter__(self) -> Iterator[LogMessage]:
        while (msg := self.step()) is not None:
            yield msg

    def _pace(self, log_ns: int) -> None:
        assert self.rate is not None
        now = self._clock()
        if self._pace_origin is None:
            self._pace_origin = (now, log_ns)
            return
        wall0, log0 = self._pace_origin
        due = wall0 + (log_ns - log0) / 1e9 / self.rate
        if due > now:
            self._sleep(due - now)
