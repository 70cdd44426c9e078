"""The topic table: the single source of truth for every topic of a KeJia recording.

Each topic is a :class:`TopicSpec`: its name, the sample type a source yields on it,
the message schema(s) it is written with, its nominal rate, frame and unit. Image topics
offer a raw and a compressed schema; which one a recording uses is a recorder option
(:class:`ImageCodec`). ``docs/log-format.md`` documents this table.

Frames (REP 103 for ``base_link``; optical convention for the cameras):

- ``base_link``: x forward, y left, z up, metres;
- ``kinect_rgb``: the Kinect colour camera's optical frame, z forward, x right, y down;
  the depth image is registered to it and shares it;
- ``camera1394``: the 1394 camera's optical frame (same convention);
- ``laser``: the laser scanner, x forward, y left, z up, beams in its x-y plane.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType

from recorder.errors import RecorderError
from recorder.samples import (
    CameraInfo,
    ColorImage,
    DepthImage,
    DialogueTurn,
    GroundTruth,
    LaserScan,
    Transforms,
)

__all__ = [
    "BASE_LINK",
    "CAMERA1394_CALIBRATION",
    "CAMERA1394_FRAME",
    "CAMERA1394_IMAGE",
    "DIALOGUE",
    "DIALOGUE_LOG",
    "GROUNDING",
    "KB",
    "KINECT_CALIBRATION",
    "KINECT_DEPTH",
    "KINECT_FRAME",
    "KINECT_RGB",
    "LASER_FRAME",
    "LASER_SCAN",
    "PARSE",
    "PLAN",
    "SIM_GROUND_TRUTH",
    "SIM_INSTANCE_MASK",
    "TF",
    "TOPICS",
    "ImageCodec",
    "TopicSpec",
    "UnknownTopicError",
    "topic_spec",
]

# ---------------------------------------------------------------------- frames
BASE_LINK = "base_link"
KINECT_FRAME = "kinect_rgb"
CAMERA1394_FRAME = "camera1394"
LASER_FRAME = "laser"

# ---------------------------------------------------------------------- topic names
KINECT_RGB = "/kinect/rgb"
KINECT_DEPTH = "/kinect/depth"
KINECT_CALIBRATION = "/kinect/calibration"
CAMERA1394_IMAGE = "/camera1394/image"
CAMERA1394_CALIBRATION = "/camera1394/calibration"
LASER_SCAN = "/laser/scan"
TF = "/tf"
DIALOGUE = "/dialogue"
DIALOGUE_LOG = "/dialogue/log"
SIM_GROUND_TRUTH = "/sim/ground_truth"
SIM_INSTANCE_MASK = "/sim/instance_mask"
KB = "/kb"
PARSE = "/parse"
GROUNDING = "/grounding"
PLAN = "/plan"

RAW_IMAGE = "foxglove.RawImage"
COMPRESSED_IMAGE = "foxglove.CompressedImage"


class ImageCodec(StrEnum):
    """How an image topic is written: raw pixels, JPEG (lossy, colour) or PNG (lossless)."""

    RAW = "raw"
    JPEG = "jpeg"
    PNG = "png"


class UnknownTopicError(RecorderError):
    """A topic name that is not in the topic table."""


@dataclass(frozen=True, slots=True)
class TopicSpec:
    """One row of the topic table.

    ``sample_type`` is the :mod:`recorder.samples` type a source yields on the topic
    (``None`` for topics written as messages by the replay, e.g. ``/kb``). ``schema`` is
    the protobuf schema of the raw form; image topics also list the schema of their
    compressed form in ``compressed_schema`` and the codecs they accept in ``codecs``
    (the first is the default). ``shape`` and ``dtype`` constrain image samples;
    ``mirror_of`` names the topic a mirror topic is derived from.
    """

    name: str
    schema: str
    description: str
    sample_type: type | None = None
    rate_hz: float | None = None
    frame_id: str | None = None
    unit: str = ""
    shape: tuple[int, ...] | None = None
    dtype: str | None = None
    encoding: str | None = None
    codecs: tuple[ImageCodec, ...] = ()
    compressed_schema: str | None = None
    mirror_of: str | None = None

    def schema_for(self, codec: ImageCodec | None) -> str:
        """The schema the topic is written with under ``codec`` (``None``: the default)."""
        if not self.codecs:
            return self.schema
        codec = self.codecs[0] if codec is None else ImageCodec(codec)
        if codec not in self.codecs:
            allowed = ", ".join(c.value for c in self.codecs)
            raise RecorderError(
                f"topic {self.name} cannot be written as {codec.value} (allowed: {allowed})")
        return self.schema if codec is ImageCodec.RAW else str(self.compressed_schema)


_TABLE = (
    TopicSpec(KINECT_RGB, RAW_IMAGE, "Kinect colour image, RGB", ColorImage, 30.0,
              KINECT_FRAME, "8-bit sRGB", (480, 640, 3), "uint8", "rgb8",
              (ImageCodec.RAW, ImageCodec.JPEG), COMPRESSED_IMAGE),
    TopicSpec(KINECT_DEPTH, RAW_IMAGE,
              "Kinect depth registered to the colour image (z along the optical axis, "
              "0 = no reading)", DepthImage, 30.0, KINECT_FRAME, "mm (uint16)", (480, 640),
              "uint16", "16UC1", (ImageCodec.RAW, ImageCodec.PNG), COMPRESSED_IMAGE),
    TopicSpec(KINECT_CALIBRATION, "foxglove.CameraCalibration",
              "Kinect colour intrinsics (valid for the registered depth too)", CameraInfo, 1.0,
              KINECT_FRAME, "pixels"),
    TopicSpec(CAMERA1394_IMAGE, RAW_IMAGE, "1394 high-resolution camera image, RGB",
              ColorImage, 15.0, CAMERA1394_FRAME, "8-bit sRGB", (960, 1280, 3), "uint8",
              "rgb8", (ImageCodec.RAW, ImageCodec.JPEG), COMPRESSED_IMAGE),
    TopicSpec(CAMERA1394_CALIBRATION, "foxglove.CameraCalibration",
              "1394 camera intrinsics", CameraInfo, 1.0, CAMERA1394_FRAME, "pixels"),
    TopicSpec(LASER_SCAN, "foxglove.LaserScan", "planar laser scan (e.g. 270 deg, 1081 beams)",
              LaserScan, 40.0, LASER_FRAME, "m, rad"),
    TopicSpec(TF, "foxglove.FrameTransforms", "transforms base_link -> each sensor frame",
              Transforms, 10.0, BASE_LINK, "m, unit quaternion"),
    TopicSpec(DIALOGUE, "kejia.DialogueTurn",
              "user and robot dialogue turns (text, speaker, ASR confidence)", DialogueTurn,
              None, None, ""),
    TopicSpec(DIALOGUE_LOG, "foxglove.Log",
              "mirror of /dialogue as log lines (viewable in Foxglove and rerun)", None, None,
              None, "", mirror_of=DIALOGUE),
    TopicSpec(SIM_GROUND_TRUTH, "kejia.SimGroundTruth",
              "simulation ground truth: objects, poses, boxes, instance mask", GroundTruth,
              30.0, KINECT_FRAME, "m; mask: object ids (uint16)"),
    TopicSpec(SIM_INSTANCE_MASK, RAW_IMAGE,
              "mirror of the ground-truth instance mask as a viewable 16-bit image", None, 30.0,
              KINECT_FRAME, "object id (uint16)", (480, 640), "uint16", "16UC1",
              mirror_of=SIM_GROUND_TRUTH),
    TopicSpec(KB, "kejia.KnowledgeBase", "perception knowledge base (objects, six relations)",
              None, None, BASE_LINK, "m"),
    TopicSpec(PARSE, "kejia.Parse", "semantic parse of a user utterance (logical form)"),
    TopicSpec(GROUNDING, "kejia.Grounding", "grounding of a logical form in the KB"),
    TopicSpec(PLAN, "kejia.Plan", "ASP grasp plan and solver statistics"),
)

TOPICS: Mapping[str, TopicSpec] = MappingProxyType({t.name: t for t in _TABLE})
"""Every topic of a KeJia recording, by name, in documentation order."""


def topic_spec(name: str, topics: Mapping[str, TopicSpec] = TOPICS) -> TopicSpec:
    """The spec of topic ``name``; :class:`UnknownTopicError` names the known topics."""
    try:
        return topics[name]
    except KeyError as err:
        known = ", ".join(topics)
        raise UnknownTopicError(f"unknown topic {name!r} (known topics: {known})") from err
