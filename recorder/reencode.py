"""Re-encoding image messages between codecs: ``kejia compress --rgb/--depth``.

A :class:`Reencoder` turns the messages of colour topics into ``raw`` (``foxglove.RawImage``
``rgb8``) or ``jpeg`` and those of depth topics into ``raw`` (``16UC1``) or ``png``
(16-bit, lossless), through the log format's decoders and encoders
(:mod:`recorder.logformat`), so the result is exactly what the recorder would have
written with those codecs. Which topics are colour or depth: for the topics of the
KeJia topic table, the codecs the table allows (mirror topics such as
``/sim/instance_mask`` are never re-encoded); for other topics, the type of the decoded
sample (a 3-channel image is colour, a 16-bit one depth). A message already in the
target codec is copied byte for byte (no second JPEG generation), and so is every
message that is not an image or whose image cannot be decoded (its outcome says so).
"""

from __future__ import annotations

import concurrent.futures
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cache
from typing import TypeVar

from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf.message import Message
from mcap_protobuf.schema import build_file_descriptor_set

from recorder.errors import RecorderError
from recorder.logformat import MESSAGE_CLASSES, CodecOptions, decode, encode, parse_message
from recorder.samples import ColorImage, DepthImage
from recorder.topics import TOPICS, ImageCodec

__all__ = ["Outcome", "ReencodeOptions", "Reencoded", "Reencoder", "SchemaKey"]

_T = TypeVar("_T")

SchemaKey = tuple[str, str, bytes]
"""A schema as (name, encoding, data): equal keys are one schema in the output."""

_RAW = RawImage.DESCRIPTOR.full_name
_COMPRESSED = CompressedImage.DESCRIPTOR.full_name
_FORMATS = {"jpeg": ImageCodec.JPEG, "jpg": ImageCodec.JPEG, "png": ImageCodec.PNG}


@cache
def _schema_key(name: str) -> SchemaKey:
    """The schema the recorder writes for ``name`` (the same bytes, so it deduplicates)."""
    data = build_file_descriptor_set(MESSAGE_CLASSES[name]).SerializeToString()
    return (name, "protobuf", data)


@dataclass(frozen=True, slots=True)
class ReencodeOptions:
    """Target codecs: ``rgb`` raw|jpeg, ``depth`` raw|png; ``None`` leaves a kind as it is.
    ``jpeg_quality`` (1-100, default 90) and ``png_level`` (0-9, default 1) apply to the
    messages that are converted."""

    rgb: ImageCodec | None = None
    depth: ImageCodec | None = None
    jpeg_quality: int = 90
    png_level: int = 1

    def codec_options(self) -> CodecOptions:
        """The log format's options (validates codecs and parameters)."""
        return CodecOptions(rgb=self.rgb or ImageCodec.RAW, depth=self.depth or ImageCodec.RAW,
                            jpeg_quality=self.jpeg_quality, png_level=self.png_level)


def _topic_kind(topic: str) -> type | None:
    """ColorImage / DepthImage for table topics that accept codecs; ``None`` for other
    table topics; ``object`` for topics the table does not know (decided per message)."""
    spec = TOPICS.get(topic)
    if spec is None:
        return object
    if spec.mirror_of is not None or not spec.codecs:
        return None
    return spec.sample_type


def _current_codec(msg: Message) -> ImageCodec | None:
    if isinstance(msg, RawImage):
        return ImageCodec.RAW
    if isinstance(msg, CompressedImage):
        return _FORMATS.get(msg.format.lower())
    return None


class Outcome(StrEnum):
    """What :meth:`Reencoder.apply` did to a message."""

    KEPT = "kept"  # copied as it was (not an image, or already in the target codec)
    CONVERTED = "converted"
    UNDECODABLE = "undecodable"  # an image whose encoding cannot be decoded: copied


@dataclass(frozen=True, slots=True)
class Reencoded:
    """A message's schema and bytes after :meth:`Reencoder.apply`."""

    schema: SchemaKey
    data: bytes
    outcome: Outcome


@dataclass(frozen=True, slots=True)
class Reencoder:
    """Applies :class:`ReencodeOptions` to one message at a time; it holds no state, so
    :meth:`map` can run it on several threads (OpenCV's codecs release the GIL)."""

    options: ReencodeOptions
    _codecs: CodecOptions = field(init=False)

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "_codecs", self.options.codec_options())
        except RecorderError as err:
            raise RecorderError(f"cannot re-encode: {err}") from err

    def _target(self, sample: object) -> ImageCodec | None:
        if isinstance(sample, ColorImage):
            return self.options.rgb
        if isinstance(sample, DepthImage):
            return self.options.depth
        return None

    def apply(self, topic: str, schema: SchemaKey, data: bytes,
              channel_metadata: Mapping[str, str]) -> Reencoded:
        """The schema and bytes of the message as the options want it."""
        kept = Reencoded(schema, data, Outcome.KEPT)
        name, encoding, _ = schema
        kind = _topic_kind(topic)
        if kind is None or encoding != "protobuf" or name not in (_RAW, _COMPRESSED):
            return kept
        if self.options.rgb is None and self.options.depth is None:
            return kept
        try:
            msg = parse_message(name, data)
            current = _current_codec(msg)
            sample = decode(msg, channel_metadata)
        except RecorderError:
            return Reencoded(schema, data, Outcome.UNDECODABLE)
        if kind is not object and not isinstance(sample, kind):
            return kept
        target = self._target(sample)
        if target is None or target is current:
            return kept
        new = encode(sample, self._codecs)
        return Reencoded(_schema_key(new.DESCRIPTOR.full_name), new.SerializeToString(),
                         Outcome.CONVERTED)

    def map(self, items: Iterable[_T], args: Callable[[_T], tuple[str, SchemaKey, bytes,
                                                                  Mapping[str, str]]],
            threads: int = 1) -> Iterator[tuple[_T, Reencoded]]:
        """``(item, apply(*args(item)))`` for each item, in order; ``threads`` > 1 works
        ahead on a pool (at most ``2 * threads`` items in flight). The results do not
        depend on the threads."""
        if threads <= 1:
            for item in items:
                yield item, self.apply(*args(item))
            return
        with concurrent.futures.ThreadPoolExecutor(
                max_workers=threads, thread_name_prefix="kejia-reencode") as pool:
            window: deque[tuple[_T, concurrent.futures.Future[Reencoded]]] = deque()
            for item in items:
                window.append((item, pool.submit(self.apply, *args(item))))
                if len(window) >= 2 * threads:
                    done, future = window.popleft()
                    yield done, future.result()
            while window:
                done, future = window.popleft()
                yield done, future.result()
