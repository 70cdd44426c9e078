"""Reading recordings into typed pipeline-side records.

:func:`open_recording` is a context manager over one or several MCAP files (a split
recording, or recordings to merge) that yields :class:`LogMessage` tuples in the replay's
order: by ``log_time``, ties broken by the stable key (topic, sequence), files merged with
:func:`heapq.merge` on that key. Messages of the KeJia log format are decoded into the
samples of :mod:`recorder.samples`; mirror topics (``/dialogue/log``) and messages of other
schemas are passed over (and counted in :attr:`Recording.skipped`), so recordings written
by other tools replay as far as they can.

Every chunk's CRC is checked (:mod:`recorder.reading`): a damaged recording is an error
naming the file and the byte offset, unless ``skip_damaged=True``; then the damage is
skipped and listed in :attr:`Recording.report` (``report.lines()``). Missing parts of a
split recording are listed in :attr:`Recording.warnings`.
"""

from __future__ import annotations

import heapq
from collections.abc import Collection, Iterator, Mapping
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from recorder.damage import DamagedRecordingError
from recorder.errors import RecorderError
from recorder.logformat import DECODERS, decode, parse_message
from recorder.reading import ReadReport, read_file_metadata, read_messages
from recorder.samples import Sample
from recorder.scan import file_buffer
from recorder.split import resolve_inputs
from replay.errors import ReplayError

__all__ = ["LogMessage", "Recording", "RecordingReadError", "open_recording"]


class RecordingReadError(ReplayError):
    """A recording cannot be opened or one of its messages cannot be decoded."""


@dataclass(frozen=True, slots=True)
class LogMessage:
    """One decoded message: where it came from, its two times and its sample."""

    topic: str
    log_ns: int
    publish_ns: int
    sequence: int
    schema: str
    sample: Sample

    @property
    def sort_key(self) -> tuple[int, str, int]:
        return (self.log_ns, self.topic, self.sequence)


@dataclass(slots=True)
class Recording:
    """Open files of one recording; iterate :meth:`messages` as often as needed."""

    paths: tuple[Path, ...]
    metadata: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    skipped: dict[str, int] = field(default_factory=dict)
    _streams: tuple[IO[bytes], ...] = ()
    skip_damaged: bool = False
    report: ReadReport = field(default_factory=ReadReport)
    warnings: tuple[str, ...] = ()

    def messages(self, topics: Collection[str] | None = None, *, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[LogMessage]:
        """Decoded messages of ``topics`` (all when ``None``) in replay order, with log
        times in ``[start_ns, end_ns)`` (unbounded when ``None``)."""
        per_file = [self._file_messages(p, s, topics, start_ns, end_ns) for p, s in
                    zip(self.paths, self._streams, strict=True)]
        yield from heapq.merge(*per_file, key=lambda m: m.sort_key)

    def _file_messages(self, path: Path, stream: IO[bytes], topics: Collection[str] | None,
                       start_ns: int | None = None, end_ns: int | None = None
                       ) -> Iterator[LogMessage]:
        batch: list[LogMessage] = []
        try:
            for schema, channel, message in read_messages(
                    file_buffer(stream), path, topics=topics, skip_damaged=self.skip_damaged,
                    report=self.report):
                if (start_ns is not None and message.log_time < start_ns) or (
                        end_ns is not None and message.log_time >= end_ns):
                    continue  # outside the time window: not decoded
                name = schema.name if schema is not None else ""
                if name not in DECODERS:  # mirrors (e.g. foxglove.Log) and foreign schemas
                    self.skipped[channel.topic] = self.skipped.get(channel.topic, 0) + 1
                    continue
                try:
                    sample = decode(parse_message(name, message.data), channel.metadata)
                except RecorderError as err:
                    raise RecordingReadError(
                        f"{path}: message {message.sequence} on {channel.topic}: {err}") from err
                item = LogMessage(channel.topic, message.log_time, message.publish_time,
                                  message.sequence, name, sample)
                # Equal log times come out in the stable (topic, sequence) order.
                if batch and batch[0].log_ns != item.log_ns:
                    batch.sort(key=lambda m: m.sort_key)
                    yield from batch
                    batch.clear()
                batch.append(item)
        except RecordingReadError:
            raise
        except RecorderError as err:  # damage (names the file and the offset)
            raise RecordingReadError(str(err)) from err
        batch.sort(key=lambda m: m.sort_key)
        yield from batch


@contextmanager
def open_recording(*paths: str | Path, skip_damaged: bool = False) -> Iterator[Recording]:
    """Open one recording (several files, or a folder of them, are merged in replay order).

    ``skip_damaged`` reads around damaged chunks and records instead of failing; what
    was skipped is in :attr:`Recording.report`.
    """
    if not paths:
        raise RecordingReadError("open_recording needs at least one file")
    try:
        inputs = resolve_inputs(paths)
    except RecorderError as err:
        raise RecordingReadError(str(err)) from err
    report = ReadReport()
    with ExitStack() as stack:
        streams = []
        metadata: dict[str, Mapping[str, str]] = {}
        for p in inputs.files:
            try:
                stream = stack.enter_context(p.open("rb"))
            except OSError as err:
                raise RecordingReadError(f"cannot open recording {p}: {err.strerror}") from err
            try:
                for record in read_file_metadata(file_buffer(stream), p,
                                                 skip_damaged=skip_damaged, report=report):
                    metadata.setdefault(record.name, dict(record.metadata))
            except DamagedRecordingError as err:  # names the file, the offset, the way out
                raise RecordingReadError(str(err)) from err
            except RecorderError as err:
                raise RecordingReadError(
                    f"{p} is not a readable MCAP file ({err}); if the recording was "
                    f"interrupted, run `kejia recover {p}` first") from err
            streams.append(stream)
        yield Recording(inputs.files, metadata, {}, tuple(streams), skip_damaged, report,
                        inputs.warnings)
