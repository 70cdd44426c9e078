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

The output file is created with an exclusive ``fcntl.flock`` lock held until it is
closed, so a second recorder on the same path fails with :class:`OutputLockedError`
instead of interleaving its bytes; ``overwrite=False`` refuses an existing file.
Options, clocks and statistics are in :mod:`recorder.options`; the writer thread and
the file rotation are the private ``_Writer``.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import errno
import os
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType, TracebackType
from typing import IO, Any

import numpy as np
from google.protobuf.message import Message
from mcap_protobuf.schema import build_file_descriptor_set

from recorder import logformat
from recorder.atomic import OutputExistsError
from recorder.errors import (
    BadSampleError,
    ClockError,
    DiskFullError,
    OutputError,
    OutputLockedError,
    RecorderClosedError,
    RecorderError,
)
from recorder.lock import open_locked
from recorder.mcapfile import ChunkedMcapWriter
from recorder.options import (
    RECORDER_STATS,
    RECORDING_METADATA,
    FixedLatency,
    LogClock,
    RecorderOptions,
    RecordingStats,
    SystemClock,
)
from recorder.split import split_path
from recorder.topics import TopicSpec, topic_spec

__all__ = [
    "RECORDER_STATS", "RECORDING_METADATA", "BadSampleError", "ClockError", "DiskFullError",
    "FixedLatency", "LogClock", "OutputError", "OutputLockedError", "Recorder",
    "RecorderClosedError", "RecorderOptions", "RecordingStats", "SystemClock", "open_locked",
    "split_path",
]


def _software_version() -> str:
    try:
        from importlib.metadata import version

        return f"kejia {version('kejia')}"
    except Exception:  # not installed (running from a checkout)
        return "kejia (unknown version)"


# ---------------------------------------------------------------------- the queue items
@dataclass(slots=True)
class _Item:
    topic: str
    payload: Any  # a sample or a protobuf message
    capture_ns: int
    log_ns: int
    sequence: int
    nbytes: int


_STOP = object()
_Encoded = tuple[list[tuple[str, type[Message], Any]], dict[str, str]]


# ---------------------------------------------------------------------- the writer thread
class _Writer:
    """The writer thread's side: encoding, chunks, files and their rotation.

    It takes queued items through ``take`` (blocking when told to), has them encoded on
    a small pool, writes them in queue order and starts a new file when a split bound is
    reached. Only this thread touches the files once the first one is open; the
    producer reads the counters for snapshots.
    """

    def __init__(self, path: Path | None, stream: IO[bytes] | None, options: RecorderOptions,
                 metadata: Mapping[str, str], *, overwrite: bool,
                 dropped: Callable[[], tuple[dict[str, int], int]],
                 stats_extra: Callable[[], Mapping[str, str]] | None) -> None:
        self.options = options
        self._path = path
        self._stream_arg = stream
        self._metadata = metadata
        self._overwrite = overwrite
        self._dropped = dropped
        self._stats_extra = stats_extra
        self.files: list[Path] = []
        self._file: IO[bytes] | None = None
        self.mcap: ChunkedMcapWriter | None = None
        self._channels: dict[str, int] = {}
        self._schema_ids: dict[str, int] = {}
        self.written: dict[str, int] = {}
        self.file_written: dict[str, int] = {}
        self._file_start_ns: int | None = None
        self._file_end_ns: int | None = None
        self.bytes_done = 0
        self.chunks_done = 0
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self._dropped_at_file_start: dict[str, int] = {}

    @property
    def split(self) -> bool:
        return bool(self.options.split_size or self.options.split_duration_s)

    # ------------------------------------------------------------------ the loop
    def run(self, take: Callable[[bool], Any], fail: Callable[[BaseException], None]) -> None:
        opts = self.options
        pool = (concurrent.futures.ThreadPoolExecutor(
            max_workers=opts.encode_threads, thread_name_prefix="kejia-encode")
            if opts.encode_threads > 0 else None)
        # samples being encoded, in queue order; written in that order
        pending: deque[tuple[_Item, Any]] = deque()
        depth = 2 * max(1, opts.encode_threads)
        try:
            while True:
                item = take(not pending)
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
            fail(self.output_error(err))
        except RecorderError as err:
            fail(err)
        except Exception as err:  # a bug or a codec failure: never hang the producer
            fail(RecorderError(f"recorder writer thread failed: {err!r}"))
        finally:
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)

    def _encode(self, item: _Item) -> _Encoded:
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
        mcap = self.mcap
        assert mcap is not None
        for topic, cls, data in parts:
            channel_id = self._channels.get(topic)
            if channel_id is None:
                channel_id = self._register(topic, cls, meta if topic == item.topic else {})
            mcap.add_message(channel_id, item.log_ns, item.capture_ns, item.sequence, data)
            self.file_written[topic] = self.file_written.get(topic, 0) + 1
        if self.start_ns is None:
            self.start_ns = item.log_ns
        self.end_ns = item.log_ns if self.end_ns is None else max(self.end_ns, item.log_ns)
        if self._file_end_ns is None or item.log_ns > self._file_end_ns:
            self._file_end_ns = item.log_ns

    def _register(self, topic: str, cls: type[Message], meta: Mapping[str, str]) -> int:
        mcap = self.mcap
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

    # ------------------------------------------------------------------ rotation
    def _maybe_split(self, log_ns: int) -> None:
        opts = self.options
        mcap = self.mcap
        assert mcap is not None
        if self._file_start_ns is None:
            self._file_start_ns = log_ns
            return
        size_hit = (opts.split_size is not None
                    and mcap.bytes_written + mcap.open_chunk_bytes >= opts.split_size)
        time_hit = (opts.split_duration_s is not None
                    and log_ns - self._file_start_ns >= opts.split_duration_s * 1e9)
        if size_hit or time_hit:
            self.finish_file()
            self.open_file(len(self.files))
            self._file_start_ns = log_ns
            self._file_end_ns = None

    def check_parts(self) -> None:
        """Without ``overwrite``, refuse before anything is written when a part of a split
        recording of the same name exists."""
        if self._overwrite or self._path is None:
            return
        for index in range(1000):
            part = split_path(self._path, index)
            if part.exists():
                raise OutputExistsError(f"{part} exists (a part of an earlier split "
                                        "recording; pass --overwrite to replace it)")

    def remove_stale_parts(self) -> None:
        """With ``overwrite``, the parts of the replaced recording numbered after the last
        new one (they would read as parts of this recording)."""
        if not (self._overwrite and self.split and self._path is not None):
            return
        index = len(self.files)
        while (stale := split_path(self._path, index)).exists():
            stale.unlink()
            index += 1

    def open_file(self, index: int) -> None:
        opts = self.options
        if self._path is not None:
            path = split_path(self._path, index) if self.split else self._path
            try:
                stream = open_locked(path, overwrite=self._overwrite)
            except OSError as err:
                raise self.output_error(err, path) from err
            self.files.append(path)
        else:
            assert self._stream_arg is not None
            stream = self._stream_arg
        self._file = stream
        try:
            self.mcap = ChunkedMcapWriter(
                stream, compression=opts.compression, chunk_size=opts.chunk_size,
                chunk_duration_ns=int(opts.chunk_duration_s * 1e9), zstd_level=opts.zstd_level,
                library=_software_version(), background=opts.background_io,
                fsync=opts.fsync and self._path is not None)
            self._channels = {}
            self._schema_ids = {}
            self.file_written = {}
            meta = {
                **self._metadata,
                "software": _software_version(),
                "compression": opts.compression.value,
                "rgb_codec": opts.codecs.rgb.value,
                "depth_codec": opts.codecs.depth.value,
                "chunk_duration_s": repr(opts.chunk_duration_s),
                "file_index": str(index),
            }
            self.mcap.add_metadata(RECORDING_METADATA, meta)
        except OSError as err:
            self.abandon_file()
            raise self.output_error(err) from err

    def _stats_record(self) -> dict[str, str]:
        """The ``recorder_stats`` record of the current file: its own messages and drops."""
        all_dropped, blocked = self._dropped()
        dropped = {t: n - self._dropped_at_file_start.get(t, 0) for t, n in all_dropped.items()}
        dropped = {t: n for t, n in dropped.items() if n}
        self._dropped_at_file_start = dict(all_dropped)
        first, last = self._file_start_ns, self._file_end_ns
        span_s = 0.0 if first is None or last is None else (last - first) / 1e9
        out = {
            "duration_s": f"{span_s:.3f}",
            "messages_total": str(sum(self.file_written.values())),
            "dropped_total": str(sum(dropped.values())),
            "blocked_s": f"{blocked / 1e9:.3f}",
            "queue_messages": str(self.options.queue_messages),
            "queue_bytes": str(self.options.queue_bytes),
            "backpressure": self.options.backpressure,
        }
        for topic, n in sorted(self.file_written.items()):
            out[f"messages:{topic}"] = str(n)
        for topic, n in sorted(dropped.items()):
            out[f"dropped:{topic}"] = str(n)
        if self._stats_extra is not None:
            out.update(self._stats_extra())
        return out

    def finish_file(self) -> None:
        mcap, stream = self.mcap, self._file
        if mcap is None or stream is None:
            return
        mcap.close_chunk()
        mcap.add_metadata(RECORDER_STATS, self._stats_record())
        mcap.finish()
        self.bytes_done += mcap.bytes_written
        self.chunks_done += mcap.chunk_count
        for topic, n in self.file_written.items():
            self.written[topic] = self.written.get(topic, 0) + n
        self.file_written = {}
        self.mcap = None
        self._file = None
        if self._path is not None:
            stream.close()

    def abandon_file(self) -> None:
        """After a write error: keep what reached the disk; close without a footer."""
        mcap, stream = self.mcap, self._file
        if mcap is not None:
            mcap.abort()
            self.bytes_done += mcap.bytes_written
            self.chunks_done += mcap.chunk_count
        for topic, n in self.file_written.items():
            self.written[topic] = self.written.get(topic, 0) + n
        self.file_written = {}
        self.mcap = None
        self._file = None
        if stream is not None and self._path is not None:
            with contextlib.suppress(OSError):  # the buffered tail cannot be written either
                stream.close()

    def output_error(self, err: OSError, path: Path | None = None) -> OutputError:
        if isinstance(err, OutputError):
            return err
        where = path or (self.files[-1] if self.files else self._path or "the output stream")
        if err.errno == errno.ENOSPC:
            return DiskFullError(
                f"disk full while writing {where}: the complete chunks written so far are "
                f"kept (restore them with `kejia recover {where}`)")
        reason = err.strerror or str(err)
        return OutputError(f"cannot write {where}: {reason} (check the path and permissions)")


# ---------------------------------------------------------------------- the recorder
class Recorder:
    """Records samples and messages to ``output`` (a path, or a binary stream).

    Use as a context manager (or call :meth:`open` and :meth:`close`). ``metadata``
    becomes the ``recording`` metadata record of every file (robot, session, scene,
    source options, ...); the software version and the recorder options are added.
    ``overwrite=False`` refuses an existing output file; ``make_parents`` creates
    missing parent folders. ``stats_extra`` returns keys added to every file's
    ``recorder_stats`` record when the file is closed. ``monotonic_ns`` (nanoseconds,
    default :func:`time.monotonic_ns`) times a producer blocked by ``backpressure="block"``.
    """

    def __init__(self, output: str | os.PathLike[str] | IO[bytes],
                 metadata: Mapping[str, str] | None = None,
                 options: RecorderOptions | None = None, *, overwrite: bool = True,
                 make_parents: bool = False, monotonic_ns: Callable[[], int] = time.monotonic_ns,
                 stats_extra: Callable[[], Mapping[str, str]] | None = None) -> None:
        self.options = options or RecorderOptions()
        meta = {str(k): str(v) for k, v in (metadata or {}).items()}
        path: Path | None = None
        stream: IO[bytes] | None = None
        if isinstance(output, str | os.PathLike):
            path = Path(output)
        else:
            stream = output
            if self.options.split_size or self.options.split_duration_s:
                raise RecorderError("splitting needs an output path, not a stream")
        self._make_parents = make_parents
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
        self._monotonic_ns = monotonic_ns
        self._stats: RecordingStats | None = None
        self._writer = _Writer(path, stream, self.options, meta, overwrite=overwrite,
                               dropped=self._dropped_snapshot, stats_extra=stats_extra)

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
        path = self._writer._path
        if path is not None and self._make_parents and not path.parent.exists():
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise self._writer.output_error(err, path.parent) from err
        if path is not None and self._writer.split:
            self._writer.check_parts()
        self._writer.open_file(0)
        self._opened = True
        self._thread = threading.Thread(target=self._writer.run, args=(self._take, self._fail),
                                        name="kejia-recorder", daemon=True)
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
                self._writer.finish_file()
                self._writer.remove_stale_parts()
            except OSError as err:
                self._error = self._writer.output_error(err)
        else:
            self._writer.abandon_file()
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
        return tuple(self._writer.files)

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
                start = self._monotonic_ns()
                while self._full(nbytes) and self._error is None:
                    self._cond.wait(0.1)
                self._blocked_ns += self._monotonic_ns() - start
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

    # ------------------------------------------------------------------ shared with the writer
    def _take(self, wait: bool) -> Any:
        """The next queued item; ``None`` when the queue is empty and ``wait`` is false."""
        with self._cond:
            while wait and not self._queue:
                self._cond.wait()
            item = self._queue.popleft() if self._queue else None
            if item is not None and item is not _STOP:
                self._queued_bytes -= item.nbytes
            self._cond.notify_all()
        return item

    def _fail(self, err: BaseException) -> None:
        with self._cond:
            self._error = err
            self._queue.clear()
            self._queued_bytes = 0
            self._cond.notify_all()

    def _dropped_snapshot(self) -> tuple[dict[str, int], int]:
        with self._cond:
            return dict(self._dropped), self._blocked_ns

    def _make_stats(self) -> RecordingStats:
        dropped, blocked = self._dropped_snapshot()
        w = self._writer
        written = dict(w.written)
        for topic, n in w.file_written.items():
            written[topic] = written.get(topic, 0) + n
        mcap = w.mcap  # the writer thread replaces it when a file is split
        live = mcap.bytes_written if mcap is not None else 0
        return RecordingStats(
            files=tuple(w.files), received=MappingProxyType(dict(self._received)),
            written=MappingProxyType(written), dropped=MappingProxyType(dropped),
            skipped=MappingProxyType(dict(self._skipped)), bytes_written=w.bytes_done + live,
            chunks=w.chunks_done + (mcap.chunk_count if mcap is not None else 0),
            blocked_s=blocked / 1e9, start_ns=w.start_ns, end_ns=w.end_ns)
