"""The recording API: :class:`Recorder` writes samples to MCAP off the producer's thread.

::

    with Recorder("session.mcap", metadata={"robot": "kejia"},
                  options=RecorderOptions(compression="zstd")) as rec:
        rec.write("/kinect/rgb", color_image)          # capture time from the sample
        rec.write("/kb", kb_message, capture_ns=t)     # a protobuf message of the topic
    print(rec.stats.dropped)

:meth:`Recorder.write` validates the sample on the caller's thread (unknown topic, wrong
sample type, image shape or dtype, non-monotonic capture time per topic, a failed writer:
each a :class:`RecorderError` subclass naming the problem) and puts it in a bounded
queue. A writer thread takes the samples in order, has them encoded on a small pool
(JPEG, PNG, protobuf), appends them to the open chunk in queue order, and hands closed
chunks to :class:`~recorder.mcapfile.ChunkedMcapWriter`, which compresses them on another
pool and writes them in order; the bytes never depend on the threads. When the queue is full
the sample is dropped and counted per topic (``backpressure="drop"``, the default: the
producer never blocks) or the producer waits and the time it waited is counted
(``backpressure="block"``). Counts are returned as :class:`RecordingStats` and written at
close into every file as the MCAP metadata record ``recorder_stats``.

Time: ``publish_time`` is the sample's capture time, ``log_time`` the time the recorder
received it, taken from :attr:`RecorderOptions.clock`: :class:`SystemClock` for live
sensors, :class:`FixedLatency` (capture time plus a constant) for simulated sources, so
that the same source and seed give a byte-identical file.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import errno
import os
import threading
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType, TracebackType
from typing import IO, Any, Literal, Protocol

import numpy as np
from google.protobuf.message import Message
from mcap_protobuf.schema import build_file_descriptor_set

from recorder import logformat
from recorder.errors import RecorderError
from recorder.logformat import CodecOptions
from recorder.mcapfile import ChunkedMcapWriter, Compression
from recorder.topics import DIALOGUE_LOG, TOPICS, TopicSpec, topic_spec

__all__ = [
    "RECORDER_STATS",
    "RECORDING_METADATA",
    "BadSampleError",
    "ClockError",
    "DiskFullError",
    "FixedLatency",
    "LogClock",
    "OutputError",
    "Recorder",
    "RecorderClosedError",
    "RecorderOptions",
    "RecordingStats",
    "SystemClock",
    "split_path",
]

RECORDING_METADATA = "recording"
RECORDER_STATS = "recorder_stats"


# ---------------------------------------------------------------------- errors
class BadSampleError(RecorderError):
    """A sample that does not fit its topic (type, image shape or dtype)."""


class ClockError(RecorderError):
    """Capture times that go backwards on a topic."""


class OutputError(RecorderError):
    """The output file cannot be created or written."""


class DiskFullError(OutputError):
    """The disk is full (ENOSPC); what was written before stays recoverable."""


class RecorderClosedError(RecorderError):
    """A write to a recorder that is closed or not started."""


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
            raise RecorderError("encode_threads must be >= 0")
        if self.queue_messages < 1 or self.queue_bytes < 1:
            raise RecorderError("the queue bounds must be positive")
        if self.chunk_duration_s <= 0 or self.chunk_size <= 0:
            raise RecorderError("chunk_size and chunk_duration_s must be positive")
        if self.split_size is not None and self.split_size <= 0:
            raise RecorderError("split_size must be positive")
        if self.split_duration_s is not None and self.split_duration_s <= 0:
            raise RecorderError("split_duration_s must be positive")
        for name in (self.topics or frozenset()) | self.mirrors:
            topic_spec(name, self.topic_table)
        for name in self.mirrors:
            if name not in logformat.MIRRORS:
                raise RecorderError(f"{name} is not a mirror topic "
                                    f"(mirrors: {', '.join(sorted(logformat.MIRRORS))})")


@dataclass(frozen=True, slots=True)
class RecordingStats:
    """What a recording wrote and lost, per topic.

    ``received`` counts the samples accepted by :meth:`Recorder.write` (including the
    dropped ones), ``written`` the messages in the files (mirrors included), ``dropped``
    those lost to a full queue, ``skipped`` those of topics outside the topic filter.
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

    @property
    def total_dropped(self) -> int:
        return sum(self.dropped.values())

    @property
    def total_written(self) -> int:
        return sum(self.written.values())


def split_path(path: Path, index: int) -> Path:
    """The name of the ``index``-th file of a split recording: ``NAME_003.mcap``."""
    return path.with_name(f"{path.stem}_{index:03d}{path.suffix or '.mcap'}")


def _software_version() -> str:
    try:
        from importlib.metadata import version

        return f"kejia {version('kejia')}"
    except Exception:  # not installed (running from a checkout)
        return "kejia (unknown version)"


# ---------------------------------------------------------------------- the recorder
@dataclass(slots=True)
class _Item:
    topic: str
    payload: Any  # a sample or a protobuf message
    capture_ns: int
    log_ns: int
    sequence: int
    nbytes: int


_STOP = object()


class Recorder:
    """Records samples and messages to ``output`` (a path, or a binary stream).

    Use as a context manager (or call :meth:`open` and :meth:`close`). ``metadata``
    becomes the ``recording`` metadata record of every file (robot, session, scene,
    source options, ...); the software version and the recorder options are added.
    """

    def __init__(self, output: str | os.PathLike[str] | IO[bytes],
                 metadata: Mapping[str, str] | None = None,
                 options: RecorderOptions | None = None) -> None:
        self.options = options or RecorderOptions()
        self._metadata = {str(k): str(v) for k, v in (metadata or {}).items()}
        if isinstance(output, str | os.PathLike):
            self._path: Path | None = Path(output)
            self._stream_arg: IO[bytes] | None = None
        else:
            self._path = None
            self._stream_arg = output
            if self.options.split_size or self.options.split_duration_s:
                raise RecorderError("splitting needs an output path, not a stream")
        self._queue: deque[Any] = deque()
        self._queued_bytes = 0
        self._cond = threading.Condition()
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self._closed = False
        self._opened = False
        self._last_capture: dict[str, int] = {}
        self._received: dict[str, int] = {}
        self._dropped: dict[str, int] = {}
        self._skipped: dict[str, int] = {}
        self._blocked_ns = 0
        self._stats: RecordingStats | None = None
        # writer-thread state
        self._files: list[Path] = []
        self._file: IO[bytes] | None = None
        self._mcap: ChunkedMcapWriter | None = None
        self._channels: dict[str, int] = {}
        self._written: dict[str, int] = {}
        self._file_written: dict[str, int] = {}
        self._file_start_ns: int | None = None
        self._bytes_done = 0
        self._chunks_done = 0
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self._schema_ids: dict[str, int] = {}
        self._dropped_at_file_start: dict[str, int] = {}

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> Recorder:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close(raise_errors=exc is None)

    def open(self) -> None:
        """Create the first output file and start the writer thread."""
        if self._opened:
            raise RecorderError("the recorder is already open")
        self._open_file(0)
        self._opened = True
        self._thread = threading.Thread(target=self._run, name="kejia-recorder", daemon=True)
        self._thread.start()

    def close(self, raise_errors: bool = True) -> RecordingStats:
        """Drain the queue, finish the files (summary, ``recorder_stats``) and return stats."""
        if self._stats is not None:
            return self._stats
        if not self._opened:
            raise RecorderClosedError("the recorder was never opened")
        with self._cond:
            self._closed = True
            self._queue.append(_STOP)
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join()
        if self._error is None:
            try:
                self._finish_file()
            except OSError as err:
                self._error = self._output_error(err)
        else:
            self._abandon_file()
        self._stats = self._make_stats()
        if self._error is not None and raise_errors:
            raise self._error
        return self._stats

    @property
    def stats(self) -> RecordingStats:
        """The final statistics (after close) or a snapshot of the running recording."""
        return self._stats if self._stats is not None else self._make_stats()

    @property
    def files(self) -> tuple[Path, ...]:
        return tuple(self._files)

    # ------------------------------------------------------------------ producer side
    def write(self, topic: str, sample: Any, capture_ns: int | None = None) -> bool:
        """Queue ``sample`` (a sample or a protobuf message of ``topic``).

        Returns ``True`` when queued, ``False`` when dropped (queue full) or skipped
        (topic filtered out). Raises on invalid input and when the writer has failed.
        """
        if self._error is not None:
            raise self._error
        if self._closed or not self._opened:
            raise RecorderClosedError(f"write to {topic} on a recorder that is not open")
        spec = topic_spec(topic, self.options.topic_table)
        if capture_ns is None:
            capture_ns = getattr(sample, "capture_ns", None)
            if capture_ns is None:
                raise ClockError(f"a message on {topic} needs capture_ns")
        capture_ns = int(capture_ns)
        nbytes = self._validate(spec, sample)
        if capture_ns < 0:
            raise ClockError(f"negative capture time {capture_ns} on {topic}")
        last = self._last_capture.get(topic)
        if last is not None and capture_ns < last:
            raise ClockError(
                f"non-monotonic clock on {topic}: capture time {capture_ns} ns is "
                f"{(last - capture_ns) / 1e6:.3f} ms before the previous sample's ({last} ns)")
        if self.options.topics is not None and topic not in self.options.topics:
            self._skipped[topic] = self._skipped.get(topic, 0) + 1
            return False
        self._last_capture[topic] = capture_ns
        sequence = self._received.get(topic, 0)
        self._received[topic] = sequence + 1
        item = _Item(topic, sample, capture_ns, int(self.options.clock(capture_ns)), sequence,
                     nbytes)
        with self._cond:
            if self._full(nbytes):
                if self.options.backpressure == "drop":
                    self._dropped[topic] = self._dropped.get(topic, 0) + 1
                    return False
                start = time.monotonic_ns()
                while self._full(nbytes) and self._error is None:
                    self._cond.wait(0.1)
                self._blocked_ns += time.monotonic_ns() - start
                if self._error is not None:
                    raise self._error
            self._queue.append(item)
            self._queued_bytes += nbytes
            self._cond.notify_all()
        return True

    def _full(self, nbytes: int) -> bool:
        if not self._queue:
            return False  # one item always fits, however large
        return (len(self._queue) >= self.options.queue_messages
                or self._queued_bytes + nbytes > self.options.queue_bytes)

    def _validate(self, spec: TopicSpec, sample: Any) -> int:
        if spec.mirror_of is not None:
            raise BadSampleError(f"{spec.name} is a mirror of {spec.mirror_of}: write "
                                 f"{spec.mirror_of} and enable the mirror instead")
        if isinstance(sample, Message):
            name = sample.DESCRIPTOR.full_name
            allowed = {s for s in (spec.schema, spec.compressed_schema) if s is not None}
            if name not in allowed:
                raise BadSampleError(f"{spec.name} takes {' or '.join(sorted(allowed))} "
                                     f"messages, not {name}")
            return sample.ByteSize()
        if spec.sample_type is None or type(sample) is not spec.sample_type:
            want = spec.sample_type.__name__ if spec.sample_type else f"{spec.schema} messages"
            raise BadSampleError(f"{spec.name} takes {want}, not {type(sample).__name__}")
        data = getattr(sample, "data", None)
        if data is None:
            data = getattr(sample, "instance_mask", None)
        if isinstance(data, np.ndarray) and spec.shape is not None:
            if data.dtype != np.dtype(spec.dtype):
                raise BadSampleError(f"{spec.name} needs {spec.dtype} images, got {data.dtype}")
            if data.shape != spec.shape:
                raise BadSampleError(f"{spec.name} needs images of shape {spec.shape} "
                                     f"(rows, cols[, channels]), got {data.shape}")
        if isinstance(data, np.ndarray):
            return int(data.nbytes)
        ranges = getattr(sample, "ranges", None)
        return int(ranges.nbytes) * 2 if isinstance(ranges, np.ndarray) else 256

    # ------------------------------------------------------------------ writer side
    def _run(self) -> None:
        pool = (concurrent.futures.ThreadPoolExecutor(
            max_workers=self.options.encode_threads, thread_name_prefix="kejia-encode")
            if self.options.encode_threads > 0 else None)
        # samples being encoded, in queue order; written in that order
        pending: deque[tuple[_Item, Any]] = deque()
        depth = 2 * max(1, self.options.encode_threads)
        try:
            while True:
                with self._cond:
                    while not self._queue and not pending:
                        self._cond.wait()
                    item = self._queue.popleft() if self._queue else None
                    if item is not None and item is not _STOP:
                        self._queued_bytes -= item.nbytes
                    self._cond.notify_all()
                if item is None:  # nothing new: finish the oldest encoding
                    self._write_encoded(*pending.popleft())
                    continue
                if item is _STOP:
                    while pending:
                        self._write_encoded(*pending.popleft())
                    return
                if pool is None:
                    self._write_encoded(item, self._encode(item))
                    continue
                pending.append((item, pool.submit(self._encode, item)))
                if len(pending) >= depth:
                    self._write_encoded(*pending.popleft())
        except OSError as err:
            self._fail(self._output_error(err))
        except RecorderError as err:
            self._fail(err)
        except Exception as err:  # a bug or a codec failure: never hang the producer
            self._fail(RecorderError(f"recorder writer thread failed: {err!r}"))
        finally:
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)

    def _fail(self, err: BaseException) -> None:
        with self._cond:
            self._error = err
            self._queue.clear()
            self._queued_bytes = 0
            self._cond.notify_all()

    def _encode(self, item: _Item) -> tuple[list[tuple[str, type[Message], Any]],
                                            dict[str, str]]:
        """The serialized messages of ``item`` (runs on the encoding pool)."""
        opts = self.options
        if isinstance(item.payload, Message):
            return [(item.topic, type(item.payload), item.payload.SerializeToString())], {}
        cls, data = logformat.serialize(item.payload, opts.codecs)
        parts: list[tuple[str, type[Message], Any]] = [(item.topic, cls, data)]
        parts += [(t, type(m), m.SerializeToString())
                  for t, m in logformat.mirrors(item.payload, opts.mirrors, opts.codecs)]
        return parts, logformat.channel_metadata(item.payload)

    def _write_encoded(self, item: _Item, encoded: Any) -> None:
        if isinstance(encoded, concurrent.futures.Future):
            encoded = encoded.result()
        parts, meta = encoded
        self._maybe_split(item.log_ns)
        mcap = self._mcap
        assert mcap is not None
        for topic, cls, data in parts:
            channel_id = self._channels.get(topic)
            if channel_id is None:
                channel_id = self._register(topic, cls, meta if topic == item.topic else {})
            mcap.add_message(channel_id, item.log_ns, item.capture_ns, item.sequence, data)
            self._file_written[topic] = self._file_written.get(topic, 0) + 1
        if self._start_ns is None:
            self._start_ns = item.log_ns
        self._end_ns = item.log_ns if self._end_ns is None else max(self._end_ns, item.log_ns)

    def _register(self, topic: str, cls: type[Message], meta: Mapping[str, str]) -> int:
        mcap = self._mcap
        assert mcap is not None
        name = cls.DESCRIPTOR.full_name
        schema_id = self._schema_ids.get(name)
        if schema_id is None:
            data = build_file_descriptor_set(cls).SerializeToString()
            schema_id = mcap.register_schema(name, "protobuf", data)
            self._schema_ids[name] = schema_id
        channel_id = mcap.register_channel(topic, "protobuf", schema_id, meta)
        self._channels[topic] = channel_id
        return channel_id

    def _maybe_split(self, log_ns: int) -> None:
        opts = self.options
        mcap = self._mcap
        assert mcap is not None
        if self._file_start_ns is None:
            self._file_start_ns = log_ns
            return
        size_hit = (opts.split_size is not None
                    and mcap.bytes_written + mcap.open_chunk_bytes >= opts.split_size)
        time_hit = (opts.split_duration_s is not None
                    and log_ns - self._file_start_ns >= opts.split_duration_s * 1e9)
        if size_hit or time_hit:
            self._finish_file()
            self._open_file(len(self._files))
            self._file_start_ns = log_ns

    # ------------------------------------------------------------------ files
    def _open_file(self, index: int) -> None:
        opts = self.options
        split = bool(opts.split_size or opts.split_duration_s)
        if self._path is not None:
            path = split_path(self._path, index) if split else self._path
            try:
                stream: IO[bytes] = open(path, "wb")  # noqa: SIM115 (closed in _finish_file)
            except OSError as err:
                raise self._output_error(err, path) from err
            self._files.append(path)
        else:
            assert self._stream_arg is not None
            stream = self._stream_arg
        self._file = stream
        try:
            self._mcap = ChunkedMcapWriter(
                stream, compression=opts.compression, chunk_size=opts.chunk_size,
                chunk_duration_ns=int(opts.chunk_duration_s * 1e9), zstd_level=opts.zstd_level,
                library=_software_version(), background=opts.background_io,
                fsync=opts.fsync and self._path is not None)
            self._channels = {}
            self._schema_ids = {}
            self._file_written = {}
            meta = {
                **self._metadata,
                "software": _software_version(),
                "compression": opts.compression.value,
                "rgb_codec": opts.codecs.rgb.value,
                "depth_codec": opts.codecs.depth.value,
                "chunk_duration_s": repr(opts.chunk_duration_s),
                "file_index": str(index),
            }
            self._mcap.add_metadata(RECORDING_METADATA, meta)
        except OSError as err:
            self._abandon_file()
            raise self._output_error(err) from err

    def _stats_record(self) -> dict[str, str]:
        """The ``recorder_stats`` record of the current file: its own messages and drops."""
        with self._cond:
            dropped = {t: n - self._dropped_at_file_start.get(t, 0)
                       for t, n in self._dropped.items()}
            dropped = {t: n for t, n in dropped.items() if n}
            self._dropped_at_file_start = dict(self._dropped)
            blocked = self._blocked_ns
        out = {
            "messages_total": str(sum(self._file_written.values())),
            "dropped_total": str(sum(dropped.values())),
            "blocked_s": f"{blocked / 1e9:.3f}",
            "queue_messages": str(self.options.queue_messages),
            "queue_bytes": str(self.options.queue_bytes),
            "backpressure": self.options.backpressure,
        }
        for topic, n in sorted(self._file_written.items()):
            out[f"messages:{topic}"] = str(n)
        for topic, n in sorted(dropped.items()):
            out[f"dropped:{topic}"] = str(n)
        return out

    def _finish_file(self) -> None:
        mcap, stream = self._mcap, self._file
        if mcap is None or stream is None:
            return
        mcap.close_chunk()
        mcap.add_metadata(RECORDER_STATS, self._stats_record())
        mcap.finish()
        self._bytes_done += mcap.bytes_written
        self._chunks_done += mcap.chunk_count
        for topic, n in self._file_written.items():
            self._written[topic] = self._written.get(topic, 0) + n
        self._file_written = {}
        self._mcap = None
        self._file = None
        if self._path is not None:
            stream.close()

    def _abandon_file(self) -> None:
        """After a write error: keep what reached the disk; close without a footer."""
        mcap, stream = self._mcap, self._file
        if mcap is not None:
            mcap.abort()
            self._bytes_done += mcap.bytes_written
            self._chunks_done += mcap.chunk_count
        for topic, n in self._file_written.items():
            self._written[topic] = self._written.get(topic, 0) + n
        self._mcap = None
        self._file = None
        if stream is not None and self._path is not None:
            with contextlib.suppress(OSError):  # the buffered tail cannot be written either
                stream.close()

    def _output_error(self, err: OSError, path: Path | None = None) -> OutputError:
        where = path or (self._files[-1] if self._files else self._path or "the output stream")
        if err.errno == errno.ENOSPC:
            return DiskFullError(
                f"disk full while writing {where}: the complete chunks written so far are "
                f"kept (restore them with `kejia recover {where}`)")
        reason = err.strerror or str(err)
        return OutputError(f"cannot write {where}: {reason} (check the path and permissions)")

    def _make_stats(self) -> RecordingStats:
        with self._cond:
            dropped = dict(self._dropped)
            blocked = self._blocked_ns
        written = dict(self._written)
        for topic, n in self._file_written.items():
            written[topic] = written.get(topic, 0) + n
        mcap = self._mcap  # the writer thread replaces it when a file is split
        live = mcap.bytes_written if mcap is not None else 0
        return RecordingStats(
            files=tuple(self._files), received=MappingProxyType(dict(self._received)),
            written=MappingProxyType(written), dropped=MappingProxyType(dropped),
            skipped=MappingProxyType(dict(self._skipped)), bytes_written=self._bytes_done + live,
            chunks=self._chunks_done + (mcap.chunk_count if mcap is not None else 0),
            blocked_s=blocked / 1e9, start_ns=self._start_ns, end_ns=self._end_ns)
