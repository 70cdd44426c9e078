"""Reading recordings into typed pipeline-side records.

:func:`open_recording` is a context manager over one or several MCAP files (a split
recording, or recordings to merge) that yields :class:`LogMessage` tuples in the replay's
order: by ``log_time``, ties broken by the stable key (topic, sequence), files merged with
:func:`heapq.merge` on that key. Messages of the KeJia log format are decoded into the
samples of :mod:`recorder.samples`; mirror topics (``/dialogue/log``) and messages of other
schemas are passed over (and counted in :attr:`Recording.skipped`), so recordings written
by other tools replay as far as they can.

Compressed images (JPEG, PNG) are decoded lazily: their sample (a :class:`ColorImage` or
:class:`DepthImage`, which one told by the image's header) decodes its pixels the first
time ``.data`` is read, and keeps them; so the many frames a replay never perceives cost
no decoding. The pixels are those the eager decoder gives (it is the one called); an image
that cannot be decoded raises :class:`RecordingReadError` (naming the file, the message and
the topic) when its pixels are read.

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
from typing import IO, Any

import numpy as np

from recorder.damage import DamagedRecordingError
from recorder.errors import RecorderError
from recorder.logformat import DECODERS, decode, from_timestamp, parse_message
from recorder.reading import ReadReport, read_file_metadata, read_messages
from recorder.samples import ColorImage, DepthImage, Sample
from recorder.scan import file_buffer
from recorder.split import resolve_inputs
from replay.errors import ReplayError

__all__ = ["LogMessage", "Recording", "RecordingReadError", "open_recording"]

_COMPRESSED = "foxglove.CompressedImage"
_PNG = b"\x89PNG\r\n\x1a\n"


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
                where = f"{path}: message {message.sequence} on {channel.topic}"
                try:
                    parsed = parse_message(name, message.data)
                    sample: Sample | None = (_lazy_image(parsed, channel.metadata, where)
                                             if name == _COMPRESSED else None)
                    if sample is None:
                        sample = decode(parsed, channel.metadata)
                except RecorderError as err:
                    raise RecordingReadError(f"{where}: {err}") from err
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


# ---------------------------------------------------------------------- lazy images
class _Pixels:
    """The pixels of one compressed image, decoded on first use (then kept)."""

    __slots__ = ("_array", "_message", "_metadata", "_where")

    def __init__(self, message: Any, metadata: Mapping[str, str], where: str) -> None:
        self._message: Any = message
        self._metadata = metadata
        self._where = where
        self._array: np.ndarray | None = None

    @classmethod
    def decoded(cls, array: np.ndarray) -> _Pixels:
        """Pixels already decoded."""
        out = cls(None, {}, "")
        out._array = array
        return out

    def get(self) -> np.ndarray:
        if self._array is None:
            try:
                sample = decode(self._message, self._metadata)
            except RecorderError as err:
                raise RecordingReadError(f"{self._where}: {err}") from err
            assert isinstance(sample, ColorImage | DepthImage)
            self._array = sample.data
            self._message = None  # the compressed bytes are no longer needed
        return self._array


class _Lazy:
    """What the two lazy samples share: ``data`` decoded on first read, pickling as the
    plain sample, and ``dataclasses.replace`` (which calls the class with every field,
    ``data`` decoded) giving a sample with those pixels."""

    __slots__ = ()
    _pixels: _Pixels
    _plain: type

    def __init__(self, capture_ns: int, frame_id: str, data: np.ndarray | None = None,
                 pixels: _Pixels | None = None) -> None:
        if pixels is None:  # from dataclasses.replace: the pixels given
            if data is None:
                raise TypeError("a lazy image needs its data or its pixels")
            pixels = _Pixels.decoded(data)
        object.__setattr__(self, "capture_ns", capture_ns)
        object.__setattr__(self, "frame_id", frame_id)
        object.__setattr__(self, "_pixels", pixels)

    @property
    def data(self) -> np.ndarray:
        return self._pixels.get()

    def __reduce__(self) -> tuple[Any, ...]:  # pickles as the plain sample
        return (self._plain, (self.capture_ns, self.frame_id, self.data))  # type: ignore[attr-defined]


class _LazyColorImage(_Lazy, ColorImage):  # type: ignore[misc]
    """A :class:`ColorImage` whose ``data`` is decoded when first read."""

    __slots__ = ("_pixels",)
    _plain = ColorImage


class _LazyDepthImage(_Lazy, DepthImage):  # type: ignore[misc]
    """A :class:`DepthImage` whose ``data`` is decoded when first read."""

    __slots__ = ("_pixels",)
    _plain = DepthImage


def _lazy_image(message: Any, metadata: Mapping[str, str], where: str,
                ) -> ColorImage | DepthImage | None:
    """The lazily decoded sample of a ``foxglove.CompressedImage``, or ``None`` when its
    header does not say which sample it decodes to (then it is decoded at once).

    The eager decoder makes a :class:`DepthImage` of a 16-bit single-channel image and a
    :class:`ColorImage` of anything else; a JPEG is 8-bit, a PNG says its bit depth and
    colour type in its IHDR chunk (bytes 24 and 25). Only the common kinds are decoded
    lazily: JPEG, and PNG grey, RGB or RGBA."""
    data = bytes(message.data[:26])
    if data[:3] == b"\xff\xd8\xff":
        kind: type[_LazyColorImage] | type[_LazyDepthImage] = _LazyColorImage
    elif data[:8] == _PNG and len(data) >= 26 and data[12:16] == b"IHDR":
        depth, colour = data[24], data[25]
        if colour == 0 and depth == 16:
            kind = _LazyDepthImage
        elif colour in (0, 2, 6) and depth in (1, 2, 4, 8, 16):
            kind = _LazyColorImage
        else:
            return None
    else:
        return None
    return kind(from_timestamp(message.timestamp), message.frame_id,
                pixels=_Pixels(message, metadata, where))
