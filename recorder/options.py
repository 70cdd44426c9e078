"""How a recording is written and what it reports: clocks, options and statistics.

:class:`RecorderOptions` bounds chunks, files and the queue and chooses codecs and
compression; :class:`LogClock` implementations give the ``log_time`` of a sample;
:class:`RecordingStats` is what a recording wrote and lost, per topic.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Protocol

from recorder import logformat
from recorder.errors import RecorderError
from recorder.logformat import CodecOptions
from recorder.mcapfile import Compression
from recorder.topics import DIALOGUE_LOG, TOPICS, TopicSpec, topic_spec

__all__ = [
    "RECORDER_STATS",
    "RECORDING_METADATA",
    "FixedLatency",
    "LogClock",
    "RecorderOptions",
    "RecordingStats",
    "SystemClock",
]

RECORDING_METADATA = "recording"
"""Name of the metadata record written at the start of every file."""
RECORDER_STATS = "recorder_stats"
"""Name of the metadata record written at the close of every file."""


# ---------------------------------------------------------------------- clocks
class LogClock(Protocol):
    """Gives the ``log_time`` (ns since the epoch) of a sample received now."""

    def __call__(self, capture_ns: int) -> int: ...


@dataclass(frozen=True, slots=True)
class SystemClock:
    """The wall clock: the true reception time, for live sensors."""

    def __call__(self, capture_ns: int) -> int:
        return time.time_ns()


@dataclass(frozen=True, slots=True)
class FixedLatency:
    """Deterministic reception time: capture time plus ``latency_ns`` (simulated sources)."""

    latency_ns: int = 1_000_000

    def __call__(self, capture_ns: int) -> int:
        return capture_ns + self.latency_ns


# ---------------------------------------------------------------------- options and stats
@dataclass(frozen=True, slots=True)
class RecorderOptions:
    """How a recording is written.

    ``chunk_size`` (bytes, uncompressed) and ``chunk_duration_s`` (log time) bound each
    chunk: a crash loses at most the open chunk. ``split_size`` (bytes) and
    ``split_duration_s`` start a new file ``NAME_000.mcap``, ``NAME_001.mcap``, ...
    ``topics`` restricts the recording to those topics (others are skipped and counted
    in ``skipped``); ``mirrors`` lists the mirror topics to write (e.g. ``/dialogue/log``).
    ``queue_messages`` and ``queue_bytes`` bound the queue between producer and writer;
    ``encode_threads`` encode samples (JPEG, PNG, protobuf) in parallel, written in
    order; ``background_io`` compresses and writes chunks on other threads; ``fsync``
    forces every chunk to the disk (survives a power loss; slower).
    """

    compression: Compression = Compression.ZSTD
    zstd_level: int = 1
    chunk_size: int = 8 * 1024 * 1024
    chunk_duration_s: float = 1.0
    codecs: CodecOptions = field(default_factory=CodecOptions)
    split_size: int | None = None
    split_duration_s: float | None = None
    topics: frozenset[str] | None = None
    mirrors: frozenset[str] = frozenset({DIALOGUE_LOG})
    queue_messages: int = 512
    queue_bytes: int = 512 * 1024 * 1024
    background_io: bool = True
    encode_threads: int = 2
    fsync: bool = False
    backpressure: Literal["drop", "block"] = "drop"
    clock: LogClock = field(default_factory=SystemClock)
    topic_table: Mapping[str, TopicSpec] = field(default_factory=lambda: TOPICS)

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "compression", Compression(self.compression))
        except ValueError as err:
            raise RecorderError(f"unknown compression {self.compression!r} "
                                f"(expected none, lz4 or zstd)") from err
        if self.backpressure not in ("drop", "block"):
            raise RecorderError(f"backpressure must be 'drop' or 'block', not "
                                f"{self.backpressure!r}")
        if self.encode_threads < 0:
            raise RecorderError(f"encode_threads must be >= 0, not {self.encode_threads}")
        if self.queue_messages < 1 or self.queue_bytes < 1:
            raise RecorderError(f"the queue bounds must be positive (queue_messages "
                                f"{self.queue_messages}, queue_bytes {self.queue_bytes})")
        if not 1 <= self.zstd_level <= 22:
            raise RecorderError(f"zstd_level must be in 1..22, not {self.zstd_level}")
        _positive("chunk_size", self.chunk_size)
        _positive("chunk_duration_s", self.chunk_duration_s)
        if self.split_size is not None:
            _positive("split_size", self.split_size)
        if self.split_duration_s is not None:
            _positive("split_duration_s", self.split_duration_s)
        for name in (self.topics or frozenset()) | self.mirrors:
            topic_spec(name, self.topic_table)
        for name in self.mirrors:
            if name not in logformat.MIRRORS:
                raise RecorderError(f"{name} is not a mirror topic "
                                    f"(mirrors: {', '.join(sorted(logformat.MIRRORS))})")


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise RecorderError(f"{name} must be a positive finite number, not {value!r}")


@dataclass(frozen=True, slots=True)
class RecordingStats:
    """What a recording wrote and lost, per topic.

    ``received`` counts the samples accepted by :meth:`Recorder.write` (including the
    dropped ones), ``written`` the messages in the files (mirrors included), ``dropped``
    those lost to a full queue, ``skipped`` those of topics outside the topic filter.
    ``realtime_factor`` is the capture time recorded per second of wall time when the
    recording was paced to real time (``None`` otherwise; below 1 the source could not
    keep up), ``stopped`` why it ended early (``"interrupted"``, an error), else ``""``.
    """

    files: tuple[Path, ...]
    received: Mapping[str, int]
    written: Mapping[str, int]
    dropped: Mapping[str, int]
    skipped: Mapping[str, int]
    bytes_written: int
    chunks: int
    blocked_s: float
    start_ns: int | None
    end_ns: int | None
    realtime_factor: float | None = None
    stopped: str = ""

    @property
    def total_dropped(self) -> int:
        return sum(self.dropped.values())

    @property
    def total_written(self) -> int:
        return sum(self.written.values())
