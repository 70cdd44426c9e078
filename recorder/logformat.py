"""Encoding of samples into log messages and decoding back: the log format's codecs.

Every sample type of :mod:`recorder.samples` has one :class:`Encoder` in
:data:`ENCODERS` (keyed by the sample type) that turns it into its protobuf message,
and every schema has one :class:`Decoder` in :data:`DECODERS` (keyed by the schema
name) that turns a message back into a sample. Decoding depends on the message alone
(and on the channel metadata for the laser's range limits), not on the topic, so files
written by other tools decode as well as ours.

Image codecs (:class:`~recorder.topics.ImageCodec`) are chosen in :class:`CodecOptions`:
colour images raw (``rgb8``) or JPEG, depth raw (``16UC1``) or PNG (16-bit, lossless).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan as FoxgloveLaserScan
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf.message import DecodeError, Message
from google.protobuf.timestamp_pb2 import Timestamp

from recorder.errors import RecorderError
from recorder.proto.kejia import (
    dialogue_pb2,
    ground_truth_pb2,
    grounding_pb2,
    knowledge_base_pb2,
    parse_pb2,
    plan_pb2,
)
from recorder.samples import (
    CameraInfo,
    ColorImage,
    DepthImage,
    DialogueTurn,
    GroundTruth,
    GroundTruthObject,
    LaserScan,
    Sample,
    Transform,
    Transforms,
)
from recorder.topics import (
    DIALOGUE_LOG,
    SIM_INSTANCE_MASK,
    ImageCodec,
)

__all__ = [
    "DECODERS",
    "ENCODERS",
    "MESSAGE_CLASSES",
    "MIRRORS",
    "CodecOptions",
    "Decoder",
    "Encoder",
    "LogFormatError",
    "channel_metadata",
    "decode",
    "encode",
    "from_timestamp",
    "mirrors",
    "parse_message",
    "schema_name",
    "serialize",
    "to_timestamp",
]


class LogFormatError(RecorderError):
    """A sample cannot be encoded or a message cannot be decoded."""


@dataclass(frozen=True, slots=True)
class CodecOptions:
    """How images are written: ``rgb`` raw|jpeg, ``depth`` raw|png, and codec parameters."""

    rgb: ImageCodec = ImageCodec.RAW
    depth: ImageCodec = ImageCodec.RAW
    jpeg_quality: int = 90
    png_level: int = 1

    def __post_init__(self) -> None:
        rgb, depth = ImageCodec(self.rgb), ImageCodec(self.depth)
        if rgb not in (ImageCodec.RAW, ImageCodec.JPEG):
            raise LogFormatError(f"colour images are written raw or jpeg, not {rgb.value}")
        if depth not in (ImageCodec.RAW, ImageCodec.PNG):
            raise LogFormatError(
                f"depth images are written raw or png (lossless), not {depth.value}")
        if not 1 <= self.jpeg_quality <= 100:
            raise LogFormatError(f"jpeg_quality must be in 1..100, not {self.jpeg_quality}")
        if not 0 <= self.png_level <= 9:
            raise LogFormatError(f"png_level must be in 0..9, not {self.png_level}")
        object.__setattr__(self, "rgb", rgb)
        object.__setattr__(self, "depth", depth)


# ---------------------------------------------------------------------- time
def to_timestamp(ns: int) -> Timestamp:
    seconds, nanos = divmod(int(ns), 1_000_000_000)
    return Timestamp(seconds=seconds, nanos=nanos)


def from_timestamp(ts: Timestamp) -> int:
    return int(ts.seconds) * 1_000_000_000 + int(ts.nanos)


# ---------------------------------------------------------------------- protocols
class Encoder(Protocol):
    """Turns one sample type into its protobuf message."""

    def schema(self, options: CodecOptions) -> str:
        """The schema name the sample is written with under ``options``."""
        ...

    def encode(self, sample: Any, options: CodecOptions) -> Message: ...


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        byte = n & 0x7F
        n >>= 7
        if n:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


_RAW_DATA_FIELD = RawImage.DESCRIPTOR.fields_by_name["data"].number
_RAW_DATA_TAG = _varint((_RAW_DATA_FIELD << 3) | 2)  # length-delimited
_RAW_AFTER_DATA = frozenset(f.name for f in RawImage.DESCRIPTOR.fields
                            if f.number > _RAW_DATA_FIELD)


def _raw_image_parts(ns: int, frame_id: str, array: np.ndarray, encoding: str,
                     channels: int) -> tuple[type[Message], list[bytes | memoryview]]:
    """The serialized ``foxglove.RawImage`` of ``array`` as parts, without copying pixels.

    Protobuf writes fields in field-number order, so the fields numbered below ``data``,
    then ``data``, then those numbered above it (``frame_id``) give byte for byte what
    ``SerializeToString`` gives.
    """
    h, w = array.shape[:2]
    fields: dict[str, Any] = {"timestamp": to_timestamp(ns), "frame_id": frame_id,
                              "width": w, "height": h, "encoding": encoding,
                              "step": w * channels * array.dtype.itemsize}
    head = RawImage(**{k: v for k, v in fields.items() if k not in _RAW_AFTER_DATA})
    tail = RawImage(**{k: v for k, v in fields.items() if k in _RAW_AFTER_DATA})
    if array.size == 0:  # proto3 leaves empty fields out
        return RawImage, [head.SerializeToString(), tail.SerializeToString()]
    payload = np.ascontiguousarray(array).data.cast("B")
    return RawImage, [head.SerializeToString(), _RAW_DATA_TAG + _varint(payload.nbytes),
                      payload, tail.SerializeToString()]


class Decoder(Protocol):
    """Turns a message of one schema back into a sample."""

    def decode(self, message: Any, channel_metadata: Mapping[str, str]) -> Sample: ...


# ---------------------------------------------------------------------- image helpers
def _cv2() -> Any:
    import cv2

    return cv2


def _encode_png(array: np.ndarray, level: int, *, label_image: bool = False) -> bytes:
    cv2 = _cv2()
    params = [cv2.IMWRITE_PNG_COMPRESSION, level]
    if label_image:  # large constant regions: run-length coding, no prediction filter (3x faster)
        params += [cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_RLE,
                   cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_NONE]
    ok, buf = cv2.imencode(".png", array, params)
    if not ok:
        raise LogFormatError(f"PNG encoding failed for an array of shape {array.shape}")
    return bytes(buf)


def _decode_image_bytes(data: bytes) -> np.ndarray:
    cv2 = _cv2()
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise LogFormatError("compressed image data could not be decoded")
    if image.ndim == 3:
        conversion = cv2.COLOR_BGRA2RGB if image.shape[2] == 4 else cv2.COLOR_BGR2RGB
        image = cv2.cvtColor(image, conversion)
    return np.asarray(image)


_RAW_DTYPES: dict[str, tuple[np.dtype[Any], int]] = {
    "rgb8": (np.dtype(np.uint8), 3),
    "bgr8": (np.dtype(np.uint8), 3),
    "rgba8": (np.dtype(np.uint8), 4),
    "mono8": (np.dtype(np.uint8), 1),
    "8UC1": (np.dtype(np.uint8), 1),
    "16UC1": (np.dtype("<u2"), 1),
    "mono16": (np.dtype("<u2"), 1),
}


def _raw_array(msg: RawImage) -> np.ndarray:
    try:
        dtype, channels = _RAW_DTYPES[msg.encoding]
    except KeyError as err:
        raise LogFormatError(f"unsupported RawImage encoding {msg.encoding!r}") from err
    row = msg.width * channels * dtype.itemsize
    step = msg.step or row
    if len(msg.data) < step * msg.height:
        raise LogFormatError(
            f"RawImage {msg.width}x{msg.height} {msg.encoding} needs {step * msg.height} "
            f"bytes, has {len(msg.data)}")
    buf = np.frombuffer(msg.data, np.uint8)[: step * msg.height].reshape(msg.height, step)
    pixels = buf[:, :row].copy().view(dtype)
    shape = (msg.height, msg.width) if channels == 1 else (msg.height, msg.width, channels)
    array = pixels.reshape(shape).astype(dtype.newbyteorder("="), copy=False)
    if msg.encoding == "bgr8":
        array = array[..., ::-1]
    elif msg.encoding == "rgba8":
        array = array[..., :3]
    return np.ascontiguousarray(array)


# ---------------------------------------------------------------------- encoders
class _ColorEncoder:
    def schema(self, options: CodecOptions) -> str:
        return "foxglove.RawImage" if options.rgb is ImageCodec.RAW else "foxglove.CompressedImage"

    def encode(self, sample: ColorImage, options: CodecOptions) -> Message:
        ts = to_timestamp(sample.capture_ns)
        image = np.ascontiguousarray(sample.data, dtype=np.uint8)
        if options.rgb is ImageCodec.JPEG:
            cv2 = _cv2()
            bgr = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
            ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, options.jpeg_quality])
            if not ok:
                raise LogFormatError(f"JPEG encoding failed for an image of shape {image.shape}")
            return CompressedImage(timestamp=ts, frame_id=sample.frame_id, data=bytes(buf),
                                   format="jpeg")
        h, w = image.shape[:2]
        return RawImage(timestamp=ts, frame_id=sample.frame_id, width=w, height=h,
                        encoding="rgb8", step=w * 3, data=image.tobytes())

    def serialize(self, sample: ColorImage, options: CodecOptions
                  ) -> tuple[type[Message], list[bytes | memoryview]]:
        if options.rgb is not ImageCodec.RAW:
            msg = self.encode(sample, options)
            return type(msg), [msg.SerializeToString()]
        image = np.ascontiguousarray(sample.data, dtype=np.uint8)
        return _raw_image_parts(sample.capture_ns, sample.frame_id, image, "rgb8", 3)


class _DepthEncoder:
    def schema(self, options: CodecOptions) -> str:
        return "foxglove.RawImage" if options.depth is ImageCodec.RAW else (
            "foxglove.CompressedImage")

    def encode(self, sample: DepthImage, options: CodecOptions) -> Message:
        ts = to_timestamp(sample.capture_ns)
        depth = np.ascontiguousarray(sample.data, dtype=np.uint16)
        if options.depth is ImageCodec.PNG:
            return CompressedImage(timestamp=ts, frame_id=sample.frame_id,
                                   data=_encode_png(depth, options.png_level), format="png")
        h, w = depth.shape
        return RawImage(timestamp=ts, frame_id=sample.frame_id, width=w, height=h,
                        encoding="16UC1", step=w * 2, data=depth.astype("<u2").tobytes())

    def serialize(self, sample: DepthImage, options: CodecOptions
                  ) -> tuple[type[Message], list[bytes | memoryview]]:
        if options.depth is not ImageCodec.RAW:
            msg = self.encode(sample, options)
            return type(msg), [msg.SerializeToString()]
        depth = np.ascontiguousarray(sample.data, dtype="<u2")
        return _raw_image_parts(sample.capture_ns, sample.frame_id, depth, "16UC1", 1)


class _CameraInfoEncoder:
    def schema(self, options: CodecOptions) -> str:
        return "foxglove.CameraCalibration"

    def encode(self, sample: CameraInfo, options: CodecOptions) -> Message:
        k = [float(v) for v in sample.k]
        if len(k) != 9:
            raise LogFormatError(f"camera matrix k needs 9 values, has {len(k)}")
        p = [k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0]
        return CameraCalibration(
            timestamp=to_timestamp(sample.capture_ns), frame_id=sample.frame_id,
            width=sample.width, height=sample.height,
            distortion_model=sample.distortion_model, D=[float(v) for v in sample.d], K=k,
            R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], P=p)


class _LaserEncoder:
    def schema(self, options: CodecOptions) -> str:
        return "foxglove.LaserScan"

    def encode(self, sample: LaserScan, options: CodecOptions) -> Message:
        ranges = np.asarray(sample.ranges, dtype=np.float32)
        n = ranges.shape[0]
        end = sample.angle_min + sample.angle_increment * max(n - 1, 0)
        return FoxgloveLaserScan(
            timestamp=to_timestamp(sample.capture_ns), frame_id=sample.frame_id,
            start_angle=sample.angle_min, end_angle=end, ranges=ranges.tolist(),
            intensities=np.asarray(sample.intensities, dtype=np.float32).tolist())


class _TransformsEncoder:
    def schema(self, options: CodecOptions) -> str:
        return "foxglove.FrameTransforms"

    def encode(self, sample: Transforms, options: CodecOptions) -> Message:
        ts = to_timestamp(sample.capture_ns)
        msg = FrameTransforms()
        for t in sample.transforms:
            ft: Any = FrameTransform(timestamp=ts, parent_frame_id=t.parent_frame_id,
                                     child_frame_id=t.child_frame_id)
            ft.translation.x, ft.translation.y, ft.translation.z = t.translation
            ft.rotation.x, ft.rotation.y, ft.rotation.z, ft.rotation.w = t.rotation
            msg.transforms.append(ft)
        return msg


class _DialogueEncoder:
    def schema(self, options: CodecOptions) -> str:
        return "kejia.DialogueTurn"

    def encode(self, sample: DialogueTurn, options: CodecOptions) -> Message:
        return dialogue_pb2.DialogueTurn(timestamp=to_timestamp(sample.capture_ns),
                                         speaker=sample.speaker, text=sample.text,
                                         confidence=sample.confidence)


class _GroundTruthEncoder:
    """Ground truth; the mask's PNG is reused while the mask does not change (a static
    scene gives the same mask every frame), which is exact: equal masks, equal bytes."""

    def __init__(self) -> None:
        self._last: tuple[np.ndarray, int, bytes] | None = None

    def schema(self, options: CodecOptions) -> str:
        return "kejia.SimGroundTruth"

    def _png(self, mask: np.ndarray, level: int) -> bytes:
        last = self._last  # one atomic read: safe with several writer threads
        if last is not None and last[1] == level and np.array_equal(last[0], mask):
            return last[2]
        png = _encode_png(mask, level, label_image=True)
        self._last = (mask.copy(), level, png)
        return png

    def encode(self, sample: GroundTruth, options: CodecOptions) -> Message:
        mask = np.ascontiguousarray(sample.instance_mask, dtype=np.uint16)
        msg: Any = ground_truth_pb2.SimGroundTruth(
            timestamp=to_timestamp(sample.capture_ns), frame_id=sample.frame_id,
            instance_mask_png=self._png(mask, options.png_level),
            mask_width=mask.shape[1], mask_height=mask.shape[0])
        for o in sample.objects:
            obj = msg.objects.add(id=o.id, name=o.name, categories=list(o.categories),
                                  shape=o.shape)
            obj.position.x, obj.position.y, obj.position.z = o.position
            obj.rotation.x, obj.rotation.y, obj.rotation.z, obj.rotation.w = o.rotation
            obj.size.x, obj.size.y, obj.size.z = o.size
            if o.supported_by is not None:
                obj.supported_by = o.supported_by
        return msg  # type: ignore[no-any-return]


ENCODERS: dict[type, Encoder] = {
    ColorImage: _ColorEncoder(),
    DepthImage: _DepthEncoder(),
    CameraInfo: _CameraInfoEncoder(),
    LaserScan: _LaserEncoder(),
    Transforms: _TransformsEncoder(),
    DialogueTurn: _DialogueEncoder(),
    GroundTruth: _GroundTruthEncoder(),
}
"""Encoder of each sample type; add one entry to support a new sample type."""


def _encoder(sample: object) -> Encoder:
    try:
        return ENCODERS[type(sample)]
    except KeyError as err:
        known = ", ".join(t.__name__ for t in ENCODERS)
        raise LogFormatError(
            f"no encoder for samples of type {type(sample).__name__} (known: {known})") from err


def schema_name(sample_type: type, options: CodecOptions) -> str:
    """The schema samples of ``sample_type`` are written with under ``options``."""
    try:
        return ENCODERS[sample_type].schema(options)
    except KeyError as err:
        raise LogFormatError(f"no encoder for samples of type {sample_type.__name__}") from err


def encode(sample: object, options: CodecOptions | None = None) -> Message:
    """The protobuf message of ``sample``."""
    return _encoder(sample).encode(sample, options or CodecOptions())


def serialize(sample: object, options: CodecOptions | None = None
              ) -> tuple[type[Message], list[bytes | memoryview]]:
    """The message class of ``sample`` and its serialized bytes, as parts to concatenate.

    Equal to ``encode(sample).SerializeToString()``; encoders with a ``serialize`` method
    (raw images) avoid copying the pixels.
    """
    encoder = _encoder(sample)
    opts = options or CodecOptions()
    fast = getattr(encoder, "serialize", None)
    if fast is not None:
        return fast(sample, opts)  # type: ignore[no-any-return]
    msg = encoder.encode(sample, opts)
    return type(msg), [msg.SerializeToString()]


# ---------------------------------------------------------------------- mirrors
def _dialogue_log(sample: DialogueTurn, options: CodecOptions) -> Message:
    return Log(timestamp=to_timestamp(sample.capture_ns), level=Log.INFO,
               message=f"{sample.speaker}: {sample.text}", name=sample.speaker)


def _instance_mask_image(sample: GroundTruth, options: CodecOptions) -> Message:
    mask = np.ascontiguousarray(sample.instance_mask, dtype=np.uint16)
    h, w = mask.shape
    return RawImage(timestamp=to_timestamp(sample.capture_ns), frame_id=sample.frame_id,
                    width=w, height=h, encoding="16UC1", step=w * 2,
                    data=mask.astype("<u2").tobytes())


MirrorFn = Callable[[Any, CodecOptions], Message]

MIRRORS: dict[str, tuple[type, MirrorFn]] = {
    DIALOGUE_LOG: (DialogueTurn, _dialogue_log),
    SIM_INSTANCE_MASK: (GroundTruth, _instance_mask_image),
}
"""Mirror topic -> (sample type it is derived from, function building its message)."""


def mirrors(sample: object, enabled: frozenset[str] | set[str],
            options: CodecOptions | None = None) -> list[tuple[str, Message]]:
    """The mirror messages of ``sample`` on the ``enabled`` mirror topics (sorted by topic)."""
    opts = options or CodecOptions()
    return [(topic, fn(sample, opts)) for topic, (stype, fn) in sorted(MIRRORS.items())
            if topic in enabled and type(sample) is stype]


def channel_metadata(sample: object) -> dict[str, str]:
    """Channel metadata a sample's topic carries (the laser's range limits)."""
    if isinstance(sample, LaserScan):
        return {"range_min": repr(float(sample.range_min)),
                "range_max": repr(float(sample.range_max))}
    return {}


# ---------------------------------------------------------------------- decoders
class _RawImageDecoder:
    def decode(self, message: RawImage, channel_metadata: Mapping[str, str]) -> Sample:
        array = _raw_array(message)
        ns = from_timestamp(message.timestamp)
        if array.ndim == 3:
            return ColorImage(ns, message.frame_id, array)
        if array.dtype == np.uint8:
            return ColorImage(ns, message.frame_id, np.repeat(array[..., None], 3, axis=2))
        return DepthImage(ns, message.frame_id, array)


class _CompressedImageDecoder:
    def decode(self, message: CompressedImage, channel_metadata: Mapping[str, str]) -> Sample:
        array = _decode_image_bytes(message.data)
        ns = from_timestamp(message.timestamp)
        if array.ndim == 3:
            return ColorImage(ns, message.frame_id, array)
        if array.dtype == np.uint16:
            return DepthImage(ns, message.frame_id, array)
        return ColorImage(ns, message.frame_id, np.repeat(array[..., None], 3, axis=2))


class _CalibrationDecoder:
    def decode(self, message: CameraCalibration, channel_metadata: Mapping[str, str]) -> Sample:
        return CameraInfo(from_timestamp(message.timestamp), message.frame_id, message.width,
                          message.height, tuple(message.K), tuple(message.D),
                          message.distortion_model)


class _LaserDecoder:
    def decode(self, message: FoxgloveLaserScan, channel_metadata: Mapping[str, str]
               ) -> Sample:
        ranges = np.asarray(message.ranges, dtype=np.float32)
        n = ranges.shape[0]
        inc = (message.end_angle - message.start_angle) / (n - 1) if n > 1 else 0.0
        return LaserScan(
            from_timestamp(message.timestamp), message.frame_id, message.start_angle, inc,
            ranges, np.asarray(message.intensities, dtype=np.float32),
            float(channel_metadata.get("range_min", 0.02)),
            float(channel_metadata.get("range_max", 30.0)))


class _TransformsDecoder:
    def decode(self, message: FrameTransforms, channel_metadata: Mapping[str, str]) -> Sample:
        ts = [from_timestamp(t.timestamp) for t in message.transforms]
        return Transforms(min(ts) if ts else 0, tuple(
            Transform(t.parent_frame_id, t.child_frame_id,
                      (t.translation.x, t.translation.y, t.translation.z),
                      (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w))
            for t in message.transforms))


class _DialogueDecoder:
    def decode(self, message: Any, channel_metadata: Mapping[str, str]) -> Sample:
        return DialogueTurn(from_timestamp(message.timestamp), message.speaker, message.text,
                            message.confidence)


class _GroundTruthDecoder:
    def decode(self, message: Any, channel_metadata: Mapping[str, str]) -> Sample:
        if message.instance_mask_png:
            mask = _decode_image_bytes(message.instance_mask_png).astype(np.uint16)
        else:
            mask = np.zeros((message.mask_height, message.mask_width), np.uint16)
        objects = tuple(
            GroundTruthObject(
                o.id, o.name, tuple(o.categories), o.shape,
                (o.position.x, o.position.y, o.position.z),
                (o.rotation.x, o.rotation.y, o.rotation.z, o.rotation.w),
                (o.size.x, o.size.y, o.size.z),
                o.supported_by if o.HasField("supported_by") else None)
            for o in message.objects)
        return GroundTruth(from_timestamp(message.timestamp), message.frame_id, objects, mask)


DECODERS: dict[str, Decoder] = {
    "foxglove.RawImage": _RawImageDecoder(),
    "foxglove.CompressedImage": _CompressedImageDecoder(),
    "foxglove.CameraCalibration": _CalibrationDecoder(),
    "foxglove.LaserScan": _LaserDecoder(),
    "foxglove.FrameTransforms": _TransformsDecoder(),
    "kejia.DialogueTurn": _DialogueDecoder(),
    "kejia.SimGroundTruth": _GroundTruthDecoder(),
}
"""Decoder of each schema that has a sample type."""

MESSAGE_CLASSES: dict[str, type[Message]] = {
    "foxglove.RawImage": RawImage,
    "foxglove.CompressedImage": CompressedImage,
    "foxglove.CameraCalibration": CameraCalibration,
    "foxglove.LaserScan": FoxgloveLaserScan,
    "foxglove.FrameTransforms": FrameTransforms,
    "foxglove.Log": Log,
    "kejia.DialogueTurn": dialogue_pb2.DialogueTurn,
    "kejia.SimGroundTruth": ground_truth_pb2.SimGroundTruth,
    "kejia.KnowledgeBase": knowledge_base_pb2.KnowledgeBase,
    "kejia.Parse": parse_pb2.Parse,
    "kejia.Grounding": grounding_pb2.Grounding,
    "kejia.Plan": plan_pb2.Plan,
}
"""Protobuf class of every schema of the log format, by full name."""


def parse_message(schema: str, data: bytes) -> Message:
    """Parse serialized ``data`` of the log format's ``schema`` into its protobuf class."""
    try:
        cls = MESSAGE_CLASSES[schema]
    except KeyError as err:
        raise LogFormatError(f"schema {schema!r} is not part of the KeJia log format") from err
    msg = cls()
    try:
        msg.ParseFromString(data)
    except DecodeError as err:
        raise LogFormatError(f"message of schema {schema} is corrupt: {err}") from err
    return msg


def decode(message: Message, channel_metadata: Mapping[str, str] | None = None) -> Sample:
    """The sample a message of the log format stands for."""
    name = message.DESCRIPTOR.full_name
    try:
        decoder = DECODERS[name]
    except KeyError as err:
        raise LogFormatError(f"no sample type for messages of schema {name}") from err
    return decoder.decode(message, channel_metadata or {})
