"""Cameras through OpenCV's ``VideoCapture``, as a live device.

A V4L2 or FireWire (IEEE 1394, libdc1394) camera that OpenCV opens is a camera here:
``device`` is its index (``"0"``), its path (``/dev/video0``) or a video file, which
then plays like a camera at its own frame rate (``loop``: from the start again at its
end, the stamps going on). ``backend`` picks OpenCV's API (``any``, ``v4l2``,
``firewire``, ``ffmpeg``, ``gstreamer``). Frames are converted from OpenCV's BGR to RGB;
their shape must be the topic's (the recorder refuses other shapes: see
``docs/log-format.md``), ``width`` / ``height`` ask the camera for a mode.

The device stamp is ``CAP_PROP_POS_MSEC``: for V4L2 the driver's buffer time stamp,
for a file the frame's position (plus the length of the file per loop); when the
backend gives none (0 or negative) the frame is stamped on arrival.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from recorder.live.device import DeviceError, Reading, Rejected
from recorder.samples import ColorImage
from recorder.topics import CAMERA1394_FRAME, CAMERA1394_IMAGE

__all__ = ["BACKENDS", "CameraConnection", "CameraDevice", "open_camera_source"]

BACKENDS = ("any", "v4l2", "firewire", "ffmpeg", "gstreamer")


def _api(cv2: Any, backend: str) -> int:
    names = {"any": "CAP_ANY", "v4l2": "CAP_V4L2", "firewire": "CAP_FIREWIRE",
             "ffmpeg": "CAP_FFMPEG", "gstreamer": "CAP_GSTREAMER"}
    return int(getattr(cv2, names[backend]))


class CameraConnection:
    """An open ``VideoCapture``."""

    def __init__(self, device: CameraDevice) -> None:
        import cv2

        self._cv2 = cv2
        self._dev = device
        src: int | str = int(device.device) if device.device.isdigit() else device.device
        self._file = isinstance(src, str) and os.path.isfile(src)
        cap = cv2.VideoCapture(src, _api(cv2, device.backend))
        if not cap.isOpened():
            cap.release()
            raise DeviceError(f"camera {device.device!r}: OpenCV cannot open it "
                              f"(backend {device.backend})")
        if device.width:
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, device.width)
        if device.height:
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, device.height)
        self._cap = cap
        fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.fps = fps if fps > 0 else (device.rate_hz or 30.0)
        self._period_ns = round(1e9 / self.fps)
        self._loop_ns = 0
        self._last_ns = -1
        self._due = time.monotonic()

    def read(self, timeout_s: float) -> Sequence[Reading | Rejected]:
        if self._file:  # a file plays at its frame rate
            wait = self._due - time.monotonic()
            if wait > timeout_s:
                time.sleep(timeout_s)
                return ()
            if wait > 0:
                time.sleep(wait)
            self._due = max(self._due + 1.0 / self.fps, time.monotonic() - 1.0)
        ok, frame = self._cap.read()
        if not ok and self._file and self._dev.loop:
            self._loop_ns = self._last_ns + self._period_ns
            self._cap.set(self._cv2.CAP_PROP_POS_FRAMES, 0)
            ok, frame = self._cap.read()
        if not ok or frame is None:
            raise DeviceError(f"camera {self._dev.device!r}: "
                              f"{'end of the video' if self._file else 'no frame'}")
        pos_ms = float(self._cap.get(self._cv2.CAP_PROP_POS_MSEC))
        rgb = np.ascontiguousarray(
            self._cv2.cvtColor(frame, self._cv2.COLOR_GRAY2RGB if frame.ndim == 2
                               else self._cv2.COLOR_BGR2RGB))
        if self._file:
            # OpenCV's position after a read is the frame's own for most containers;
            # count frames instead when it is not monotonic
            frame_index = int(self._cap.get(self._cv2.CAP_PROP_POS_FRAMES)) - 1
            stamp = self._loop_ns + frame_index * self._period_ns
        elif pos_ms > 0:
            stamp = round(pos_ms * 1e6)
        else:
            now = time.time_ns()
            return (Reading(self._dev.topic, ColorImage(now, self._dev.frame_id, rgb),
                            stamped=False),)
        stamp = max(stamp, self._last_ns + 1)
        self._last_ns = stamp
        return (Reading(self._dev.topic, ColorImage(stamp, self._dev.frame_id, rgb)),)

    def close(self) -> None:
        self._cap.release()


@dataclass(frozen=True, slots=True)
class CameraDevice:
    """A camera (see the module); ``rate_hz`` is the expected frame rate."""

    device: str = "0"
    topic: str = CAMERA1394_IMAGE
    frame_id: str = CAMERA1394_FRAME
    name: str = "camera1394"
    rate_hz: float | None = 15.0
    backend: str = "any"
    width: int = 0
    height: int = 0
    loop: bool = True

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise DeviceError(f"camera backend must be one of {', '.join(BACKENDS)}, not "
                              f"{self.backend!r}")

    @property
    def expected(self) -> Mapping[str, float | None]:
        return {self.topic: self.rate_hz}

    @property
    def metadata(self) -> Mapping[str, str]:
        return {f"device.{self.name}": f"opencv {self.backend} {self.device}"}

    def connect(self) -> CameraConnection:
        return CameraConnection(self)


def open_camera_source(device: str = "0", topic: str = CAMERA1394_IMAGE,
                       frame_id: str = CAMERA1394_FRAME, name: str = "camera1394",
                       rate_hz: float | str = 15.0, backend: str = "any",
                       width: int | str = 0, height: int | str = 0,
                       loop: bool | str = True) -> CameraDevice:
    """A camera through OpenCV's VideoCapture (V4L2, FireWire, or a video file played at
    its frame rate) on topic (a live device: record it with kejia record --robot)."""
    if isinstance(loop, str):
        loop = loop.strip().lower() in ("1", "true", "yes", "on")
    return CameraDevice(str(device), topic, frame_id, name, float(rate_hz), backend,
                        int(width), int(height), bool(loop))
