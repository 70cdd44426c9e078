"""Synchronisation of recorded sensor streams into Kinect frames for perception.

:class:`Synchroniser` is fed the messages of a recording in log order and releases one
:class:`SyncedFrame` per Kinect colour + depth pair, in capture order:

- a colour and a depth image pair when their capture times differ by at most
  ``rgb_depth_tolerance_s`` (default 1/60 s: half a frame period at the Kinect's 30 Hz,
  so that no image can pair with two of the other stream); each image pairs at most once;
- the 1394 image nearest in capture time within ``hires_tolerance_s`` (default 0.5 s:
  the robot stands still while it looks at the table, and the 1394 camera may be
  recorded at a few hertz);
- per transform edge (parent, child), the transform nearest in capture time within
  ``tf_tolerance_s`` (default 1.0 s: the mounts of the KeJia's sensors are static and
  ``/tf`` is recorded at 1-10 Hz);
- per camera, the calibration nearest in capture time within
  ``calibration_tolerance_s`` (default 5.0 s: intrinsics do not change during a session;
  they are recorded at about 1 Hz).

A frame is released once the stream has passed its capture time by the largest of the
tolerances (the look-ahead), or at :meth:`Synchroniser.finish`: the result depends on the
messages alone, never on when they were read. What could not be paired is counted in
:class:`SyncStats`. A :class:`SyncedFrame` turns into perception's
:class:`~pipeline.perception.frame.SensorBundle` with :meth:`SyncedFrame.bundle`
(:func:`replay.sensors.bundle_from_samples`).
"""

from __future__ import annotations

import bisect
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from recorder.samples import CameraInfo, ColorImage, DepthImage, Transform, Transforms
from recorder.topics import (
    CAMERA1394_CALIBRATION,
    CAMERA1394_IMAGE,
    KINECT_CALIBRATION,
    KINECT_DEPTH,
    KINECT_RGB,
    TF,
)
from replay.errors import ReplayError
from replay.reader import LogMessage

if TYPE_CHECKING:
    from pipeline.perception.frame import SensorBundle

__all__ = ["SYNC_TOPICS", "SyncConfig", "SyncError", "SyncStats", "SyncedFrame", "Synchroniser"]

SYNC_TOPICS = frozenset({KINECT_RGB, KINECT_DEPTH, KINECT_CALIBRATION, CAMERA1394_IMAGE,
                         CAMERA1394_CALIBRATION, TF})
"""The topics the synchroniser reads."""


class SyncError(ReplayError):
    """A synchronisation setting out of range."""


def _ns(seconds: float) -> int:
    return round(seconds * 1e9)


@dataclass(frozen=True, slots=True)
class SyncConfig:
    """Pairing tolerances, in seconds of capture time (see the module docstring)."""

    rgb_depth_tolerance_s: float = 1 / 60
    hires_tolerance_s: float = 0.5
    tf_tolerance_s: float = 1.0
    calibration_tolerance_s: float = 5.0

    def __post_init__(self) -> None:
        for name in ("rgb_depth_tolerance_s", "hires_tolerance_s", "tf_tolerance_s",
                     "calibration_tolerance_s"):
            value = getattr(self, name)
            if not 0 <= value <= 3600:
                raise SyncError(f"{name} must be in 0..3600 s, not {value}")

    @property
    def lookahead_ns(self) -> int:
        """How far past a frame's capture time the stream must be before it is released."""
        return _ns(max(self.rgb_depth_tolerance_s, self.hires_tolerance_s,
                       self.tf_tolerance_s, self.calibration_tolerance_s))

    def to_json_dict(self) -> dict[str, float]:
        return {"rgb_depth_tolerance_s": self.rgb_depth_tolerance_s,
                "hires_tolerance_s": self.hires_tolerance_s,
                "tf_tolerance_s": self.tf_tolerance_s,
                "calibration_tolerance_s": self.calibration_tolerance_s}


@dataclass(slots=True)
class SyncStats:
    """Counts of the synchronisation (what was paired and what was not)."""

    frames: int = 0
    rgb_unpaired: int = 0
    depth_unpaired: int = 0
    without_hires: int = 0
    without_transforms: int = 0
    without_calibration: int = 0

    def to_json_dict(self) -> dict[str, int]:
        return {"frames": self.frames, "rgb_unpaired": self.rgb_unpaired,
                "depth_unpaired": self.depth_unpaired, "without_hires": self.without_hires,
                "without_transforms": self.without_transforms,
                "without_calibration": self.without_calibration}


@dataclass(frozen=True, slots=True, eq=False)
class SyncedFrame:
    """One Kinect frame and what was paired with it.

    ``log_ns`` is the log time of the later of the two images (when the pair was
    complete); ``stamp_ns`` the capture time of the depth image.
    """

    log_ns: int
    stamp_ns: int
    rgb: ColorImage
    depth: DepthImage
    kinect_info: CameraInfo | None
    transforms: Transforms | None
    hires: ColorImage | None = None
    hires_info: CameraInfo | None = None

    def bundle(self) -> SensorBundle:
        """Perception's input for this frame (needs the Kinect calibration)."""
        from replay.sensors import bundle_from_samples

        if self.kinect_info is None:
            raise SyncError(f"the Kinect frame at {self.stamp_ns} ns has no {KINECT_CALIBRATION} "
                            "within the calibration tolerance")
        return bundle_from_samples(self.rgb, self.depth, self.kinect_info, self.transforms,
                                   self.hires, self.hires_info)


@dataclass(slots=True)
class _Series:
    """Samples of one stream in capture order, with their log times."""

    stamps: list[int] = field(default_factory=list)
    items: list[object] = field(default_factory=list)
    logs: list[int] = field(default_factory=list)

    def add(self, stamp: int, item: object, log_ns: int) -> None:
        i = bisect.bisect_right(self.stamps, stamp)
        self.stamps.insert(i, stamp)
        self.items.insert(i, item)
        self.logs.insert(i, log_ns)

    def nearest(self, stamp: int, tolerance_ns: int) -> int | None:
        """Index of the sample nearest ``stamp`` within the tolerance (earlier on a tie)."""
        i = bisect.bisect_left(self.stamps, stamp)
        best: int | None = None
        for j in (i - 1, i):
            if 0 <= j < len(self.stamps):
                d = abs(self.stamps[j] - stamp)
                if d <= tolerance_ns and (best is None or d < abs(self.stamps[best] - stamp)):
                    best = j
        return best

    def pop(self, index: int) -> None:
        del self.stamps[index], self.items[index], self.logs[index]

    def drop_before(self, stamp: int) -> int:
        """Forget samples captured before ``stamp``; returns how many."""
        n = bisect.bisect_left(self.stamps, stamp)
        del self.stamps[:n], self.items[:n], self.logs[:n]
        return n


class Synchroniser:
    """Pairs the Kinect streams and attaches the 1394 image, transforms, calibrations."""

    def __init__(self, config: SyncConfig | None = None) -> None:
        self.config = config or SyncConfig()
        self.stats = SyncStats()
        self._rgb = _Series()
        self._depth = _Series()
        self._hires = _Series()
        self._tf: dict[tuple[str, str], _Series] = {}
        self._calib: dict[str, _Series] = {KINECT_CALIBRATION: _Series(),
                                           CAMERA1394_CALIBRATION: _Series()}
        self._now = -(2**63)

    # ------------------------------------------------------------------ feeding
    def feed(self, msg: LogMessage) -> Iterator[SyncedFrame]:
        """Take one message (any topic; others are ignored); yield the frames it releases."""
        s = msg.sample
        if msg.topic == KINECT_RGB and isinstance(s, ColorImage):
            self._rgb.add(s.capture_ns, s, msg.log_ns)
        elif msg.topic == KINECT_DEPTH and isinstance(s, DepthImage):
            self._depth.add(s.capture_ns, s, msg.log_ns)
        elif msg.topic == CAMERA1394_IMAGE and isinstance(s, ColorImage):
            self._hires.add(s.capture_ns, s, msg.log_ns)
        elif msg.topic == TF and isinstance(s, Transforms):
            for t in s.transforms:
                key = (t.parent_frame_id, t.child_frame_id)
                self._tf.setdefault(key, _Series()).add(s.capture_ns, t, msg.log_ns)
        elif msg.topic in self._calib and isinstance(s, CameraInfo):
            self._calib[msg.topic].add(s.capture_ns, s, msg.log_ns)
        self._now = max(self._now, msg.log_ns)
        yield from self._release(self._now - self.config.lookahead_ns)

    def finish(self) -> Iterator[SyncedFrame]:
        """Release every frame still waiting (the end of the recording)."""
        yield from self._release(None)
        self.stats.rgb_unpaired += len(self._rgb.stamps)
        self.stats.depth_unpaired += len(self._depth.stamps)
        self._rgb = _Series()
        self._depth = _Series()

    # ------------------------------------------------------------------ pairing
    def _release(self, until: int | None) -> Iterator[SyncedFrame]:
        pair_tol = _ns(self.config.rgb_depth_tolerance_s)
        while self._depth.stamps:
            stamp = self._depth.stamps[0]
            if until is not None and stamp > until:
                return
            j = self._rgb.nearest(stamp, pair_tol)
            if j is None:
                # no colour image near this depth image: colour images older than it
                # can no longer pair with a later depth image either
                self._depth.pop(0)
                self.stats.depth_unpaired += 1
                self.stats.rgb_unpaired += self._rgb.drop_before(stamp - pair_tol)
                continue
            # colour images captured before the chosen one stay unpaired (greedy, in order)
            del self._rgb.stamps[:j], self._rgb.items[:j], self._rgb.logs[:j]
            self.stats.rgb_unpaired += j
            rgb, rgb_log = self._rgb.items[0], self._rgb.logs[0]
            depth, depth_log = self._depth.items[0], self._depth.logs[0]
            self._rgb.pop(0)
            self._depth.pop(0)
            assert isinstance(rgb, ColorImage) and isinstance(depth, DepthImage)
            yield self._frame(max(rgb_log, depth_log), stamp, rgb, depth)
        if until is not None:
            self.stats.rgb_unpaired += self._rgb.drop_before(until - pair_tol)

    def _frame(self, log_ns: int, stamp: int, rgb: ColorImage, depth: DepthImage
               ) -> SyncedFrame:
        cfg = self.config
        kinfo = self._nearest_calib(KINECT_CALIBRATION, stamp)
        transforms = self._transforms(stamp)
        hires = hinfo = None
        h = self._hires.nearest(stamp, _ns(cfg.hires_tolerance_s))
        if h is not None:
            item = self._hires.items[h]
            assert isinstance(item, ColorImage)
            hires = item
            hinfo = self._nearest_calib(CAMERA1394_CALIBRATION, stamp)
        self.stats.frames += 1
        self.stats.without_hires += hires is None
        self.stats.without_transforms += transforms is None
        self.stats.without_calibration += kinfo is None
        self._forget(stamp)
        return SyncedFrame(log_ns, stamp, rgb, depth, kinfo, transforms, hires, hinfo)

    def _nearest_calib(self, topic: str, stamp: int) -> CameraInfo | None:
        series = self._calib[topic]
        i = series.nearest(stamp, _ns(self.config.calibration_tolerance_s))
        if i is None:
            return None
        item = series.items[i]
        assert isinstance(item, CameraInfo)
        return item

    def _transforms(self, stamp: int) -> Transforms | None:
        tol = _ns(self.config.tf_tolerance_s)
        found: list[Transform] = []
        for key in sorted(self._tf):
            series = self._tf[key]
            i = series.nearest(stamp, tol)
            if i is not None:
                item = series.items[i]
                assert isinstance(item, Transform)
                found.append(item)
        return Transforms(stamp, tuple(found)) if found else None

    def _forget(self, stamp: int) -> None:
        """Drop the samples no later frame can use (frames come in capture order)."""
        cfg = self.config
        self._hires.drop_before(stamp - _ns(cfg.hires_tolerance_s))
        for series in self._tf.values():
            series.drop_before(stamp - _ns(cfg.tf_tolerance_s))
        for series in self._calib.values():
            series.drop_before(stamp - _ns(cfg.calibration_tolerance_s))
