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
message that is not an image or whose image cannot be decoded (counted in
:attr:`Reencoder.kept_undecodable`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache

from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf.message import Message
from mcap_protobuf.schema import build_file_descriptor_set

from recorder.errors import RecorderError
from recorder.logformat import MESSAGE_CLASSES, CodecOptions, decode, encode, parse_message
from recorder.samples import ColorImage, DepthImage
from recorder.topics import TOPICS, ImageCodec

__all__ = ["ReencodeOptions", "Reencoder", "SchemaKey"]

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


@dataclass(slots=True)
class Reencoder:
    """Applies :class:`ReencodeOptions` to one message at a time."""

    options: ReencodeOptions
    converted: int = 0
    kept_undecodable: int = 0
    _codecs: CodecOptions = field(init=False)

    def __post_init__(self) -> None:
        try:
            self._codecs = self.options.codec_options()
        except RecorderError as err:
            raise RecorderError(f"cannot re-encode: {err}") from err

    def _target(self, sample: object) -> ImageCodec | None:
        if isinstance(sample, ColorImage):
            return self.options.rgb
        if isinstance(sample, DepthImage):
            return self.options.depth
        return None

    def apply(self, topic: str, schema: SchemaKey, data: bytes,
              channel_metadata: Mapping[str, str]) -> tuple[SchemaKey, bytes]:
        """The schema and bytes of the message as the options want it."""
        name, encoding, _ = schema
        kind = _topic_kind(topic)
        if kind is None or encoding != "protobuf" or name not in (_RAW, _COMPRESSED):
            return schema, data
        if self.options.rgb is None and self.options.depth is None:
            return schema, data
        try:
            msg = parse_message(name, data)
            current = _current_codec(msg)
            sample = decode(msg, channel_metadata)
        except RecorderError:
            self.kept_undecodable += 1
            return schema, data
        if kind is not object and not isinstance(sample, kind):
            return schema, data
        target = self._target(sample)
        if target is None or target is current:
            return schema, data
        new = encode(sample, self._codecs)
        self.converted += 1
        return _schema_key(new.DESCRIPTOR.full_name), new.SerializeToString()
