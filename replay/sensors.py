"""From recorded sensor samples to perception's input, and perception of a recording.

The replay is the only place that turns log samples into pipeline records:

- :func:`bundle_from_samples` builds a :class:`~pipeline.perception.frame.SensorBundle`
  from a Kinect colour + depth pair, the Kinect calibration, the transforms and
  optionally the 1394 image with its calibration (depth millimetres -> metres, ``K`` ->
  :class:`~pipeline.perception.frame.PinholeCamera`, the TF chain ``base_link -> frame``
  -> a 4x4 pose);
- :class:`TfBuffer` holds the latest transform of every (parent, child) edge and looks
  up chains of them in either direction (``base_link -> head -> kinect_rgb``);
- :func:`perceive_recording` runs perception (with tracking) over a recording's Kinect
  frames up to a time and returns the :class:`~pipeline.perception.frame.PerceptionFrame`
  of the frame at that time. It never reads ``/sim/ground_truth``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from pipeline.errors import PipelineError
from pipeline.perception.frame import PerceptionConfig, PinholeCamera, SensorBundle
from recorder.samples import CameraInfo, ColorImage, DepthImage, Transform, Transforms
from recorder.topics import (
    BASE_LINK,
    CAMERA1394_CALIBRATION,
    CAMERA1394_IMAGE,
    KINECT_CALIBRATION,
    KINECT_DEPTH,
    KINECT_RGB,
    TF,
)
from replay.errors import ReplayError

if TYPE_CHECKING:
    from pipeline.perception.frame import PerceptionFrame
    from replay.reader import Recording

__all__ = [
    "SensorError",
    "TfBuffer",
    "bundle_from_samples",
    "camera_from_info",
    "perceive_recording",
    "recording_bundles",
    "transform_matrix",
]

DEPTH_SCALE_M = 1e-3
"""Metres per unit of a recorded depth image (``/kinect/depth`` is in millimetres)."""


class SensorError(ReplayError):
    """Recorded sensor data cannot be turned into perception input (missing calibration or
    transform, sizes that do not match)."""


def transform_matrix(t: Transform) -> np.ndarray:
    """The 4x4 pose of ``t.child_frame_id`` in ``t.parent_frame_id``."""
    x, y, z, w = (float(v) for v in t.rotation)
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    if not np.isfinite(norm) or norm < 1e-9:
        raise SensorError(f"transform {t.parent_frame_id} -> {t.child_frame_id}: rotation "
                          f"{t.rotation} is not a unit quaternion")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = [float(v) for v in t.translation]
    if not np.all(np.isfinite(m)):
        raise SensorError(f"transform {t.parent_frame_id} -> {t.child_frame_id} is not finite")
    return m


@dataclass(slots=True)
class TfBuffer:
    """The latest transform of every (parent, child) edge; :meth:`lookup` walks chains.

    Static rigs (the KeJia's sensors) need nothing more; a moving head would need the
    transforms interpolated at the capture time, which the recordings do not have yet.
    """

    _edges: dict[tuple[str, str], np.ndarray] = field(default_factory=dict)

    def add(self, transforms: Transforms | Iterable[Transform]) -> None:
        items = transforms.transforms if isinstance(transforms, Transforms) else transforms
        for t in items:
            self._edges[(t.parent_frame_id, t.child_frame_id)] = transform_matrix(t)

    @property
    def frames(self) -> frozenset[str]:
        return frozenset(f for edge in self._edges for f in edge)

    def lookup(self, parent: str, child: str) -> np.ndarray:
        """The 4x4 pose of ``child`` in ``parent`` through any chain of edges (an edge may
        be walked backwards, inverted). :class:`SensorError` names the known frames."""
        if parent == child:
            return np.eye(4)
        neighbours: dict[str, list[tuple[str, np.ndarray]]] = {}
        for (p, c), m in self._edges.items():
            neighbours.setdefault(p, []).append((c, m))
            neighbours.setdefault(c, []).append((p, _inverse(m)))
        # breadth-first from parent; pose[f] = pose of f in parent
        pose = {parent: np.eye(4)}
        queue = deque([parent])
        while queue:
            f = queue.popleft()
            for g, m in sorted(neighbours.get(f, ()), key=lambda e: e[0]):
                if g not in pose:
                    pose[g] = pose[f] @ m
                    if g == child:
                        return pose[g]
                    queue.append(g)
        known = ", ".join(sorted(self.frames)) or "none"
        raise SensorError(f"no transform chain from {parent} to {child} (frames with "
                          f"transforms: {known})")


def _inverse(m: np.ndarray) -> np.ndarray:
    inv = np.eye(4)
    inv[:3, :3] = m[:3, :3].T
    inv[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return inv


def camera_from_info(info: CameraInfo) -> PinholeCamera:
    """The intrinsics of a recorded calibration."""
    try:
        return PinholeCamera.from_k(info.k, info.width, info.height, tuple(info.d[:5]))
    except PipelineError as err:
        raise SensorError(f"calibration of {info.frame_id}: {err}") from err


def _pose(transforms: Transforms | TfBuffer | None, frame_id: str) -> np.ndarray | None:
    if transforms is None:
        return None
    if isinstance(transforms, Transforms):
        buf = TfBuffer()
        buf.add(transforms)
        transforms = buf
    return transforms.lookup(BASE_LINK, frame_id)


def bundle_from_samples(rgb: ColorImage, depth: DepthImage, kinect_info: CameraInfo,
                        transforms: Transforms | TfBuffer | None,
                        hires: ColorImage | None = None, hires_info: CameraInfo | None = None,
                        *, depth_scale_m: float = DEPTH_SCALE_M) -> SensorBundle:
    """The perception input of one Kinect frame (see the module docstring).

    ``transforms`` ``None`` leaves the camera pose unknown (perception then derives the
    frame from the table plane); a 1394 image without its calibration or transform is
    left out (recognition then uses the Kinect colour image).
    """
    camera = camera_from_info(kinect_info)
    if rgb.data.ndim != 3 or rgb.data.shape[2] != 3:
        raise SensorError(f"Kinect colour image must be (H, W, 3), got {rgb.data.shape}")
    if depth.data.ndim != 2:
        raise SensorError(f"Kinect depth image must be (H, W), got {depth.data.shape}")
    if rgb.data.shape[:2] != depth.data.shape or depth.data.shape != camera.shape:
        raise SensorError(
            f"Kinect image sizes do not match: colour {rgb.data.shape[1]}x{rgb.data.shape[0]}, "
            f"depth {depth.data.shape[1]}x{depth.data.shape[0]}, calibration "
            f"{camera.width}x{camera.height}")
    depth_m = depth.data.astype(np.float32) * np.float32(depth_scale_m)
    pose = _pose(transforms, depth.frame_id or kinect_info.frame_id)
    hi_img = hi_cam = hi_pose = None
    if hires is not None and hires_info is not None:
        cam2 = camera_from_info(hires_info)
        if hires.data.shape[:2] != cam2.shape:
            raise SensorError(
                f"1394 image is {hires.data.shape[1]}x{hires.data.shape[0]} but its "
                f"calibration says {cam2.width}x{cam2.height}")
        try:
            p2 = _pose(transforms, hires.frame_id or hires_info.frame_id)
        except SensorError:
            p2 = None
        if p2 is not None and pose is not None:
            hi_img, hi_cam, hi_pose = hires.data, cam2, p2
    return SensorBundle(stamp_ns=int(depth.capture_ns), rgb=rgb.data, depth_m=depth_m,
                        camera=camera, camera_to_base=pose, hires=hi_img,
                        hires_camera=hi_cam, hires_to_base=hi_pose)


def recording_bundles(recording: Recording, until_ns: int | None = None,
                      ) -> Iterable[SensorBundle]:
    """The sensor bundles of a recording's Kinect frames (capture time <= ``until_ns``),
    in capture order, each with the latest calibrations and transforms received before it
    (or the first ones, for frames recorded before any) and the 1394 image nearest in
    capture time."""
    topics = [KINECT_RGB, KINECT_DEPTH, KINECT_CALIBRATION, CAMERA1394_IMAGE,
              CAMERA1394_CALIBRATION, TF]
    rgbs: dict[int, ColorImage] = {}
    depths: dict[int, DepthImage] = {}
    hires: list[ColorImage] = []
    events: list[tuple[int, str, object]] = []
    for m in recording.messages(topics):
        s = m.sample
        if m.topic == KINECT_RGB and isinstance(s, ColorImage):
            rgbs[s.capture_ns] = s
        elif m.topic == KINECT_DEPTH and isinstance(s, DepthImage):
            depths[s.capture_ns] = s
        elif m.topic == CAMERA1394_IMAGE and isinstance(s, ColorImage):
            hires.append(s)
        else:
            events.append((m.log_ns, m.topic, s))
    stamps = sorted(set(rgbs) & set(depths))
    if until_ns is not None:
        stamps = [t for t in stamps if t <= until_ns]
    hires_times = np.array([h.capture_ns for h in hires], dtype=np.int64)
    for t in stamps:
        kinfo = _latest(events, KINECT_CALIBRATION, t)
        if not isinstance(kinfo, CameraInfo):
            raise SensorError(f"the recording has no {KINECT_CALIBRATION} (Kinect "
                              "intrinsics are needed to back-project the depth)")
        buf = TfBuffer()
        for log_ns, topic, tf in events:
            if topic == TF and isinstance(tf, Transforms) and log_ns <= t:
                buf.add(tf)
        if not buf.frames:
            first = next((tf for _, topic, tf in events if topic == TF), None)
            if isinstance(first, Transforms):
                buf.add(first)
        hi = hinfo = None
        if hires:
            hi = hires[int(np.argmin(np.abs(hires_times - t)))]
            info = _latest(events, CAMERA1394_CALIBRATION, t)
            hinfo = info if isinstance(info, CameraInfo) else None
        yield bundle_from_samples(rgbs[t], depths[t], kinfo, buf if buf.frames else None,
                                  hi, hinfo)


def _latest(events: list[tuple[int, str, object]], topic: str, t: int) -> object | None:
    before = [s for log_ns, tp, s in events if tp == topic and log_ns <= t]
    if before:
        return before[-1]
    return next((s for _, tp, s in events if tp == topic), None)


def perceive_recording(recording: Recording, at_s: float | None = None,
                       config: PerceptionConfig | None = None, library: object | None = None,
                       ) -> PerceptionFrame:
    """Perceive the recording's Kinect frames up to ``at_s`` seconds after its first frame
    (``None``: all of them), with tracking, and return the last frame's result."""
    from pipeline.perception.perceiver import Perceiver

    first = next((m.sample.capture_ns for m in recording.messages([KINECT_DEPTH])
                  if isinstance(m.sample, DepthImage)), None)
    if first is None:
        raise SensorError(f"the recording has no {KINECT_DEPTH} frames to perceive")
    if at_s is not None and (not np.isfinite(at_s) or at_s < 0):
        raise SensorError(f"--at must be a time >= 0 s after the first frame, got {at_s}")
    until = None if at_s is None else first + round(at_s * 1e9)
    perceiver = Perceiver(config or PerceptionConfig(), library)  # type: ignore[arg-type]
    result = None
    for bundle in recording_bundles(recording, until):
        result = perceiver.step(bundle)
    if result is None:  # pragma: no cover - the first frame is always <= until
        raise SensorError(f"no Kinect frame at or before {at_s} s")
    return result
