"""OpenCV cameras: a video file written with cv2.VideoWriter is the device."""

from __future__ import annotations

import threading
from pathlib import Path

import cv2
import numpy as np
import pytest

from recorder.live.capture import CameraDevice
from recorder.live.device import DeviceError
from recorder.live.session import LiveOptions, record_live
from recorder.options import RecorderOptions
from replay.reader import open_recording
from tests.recorder.live_helpers import Events

FPS = 40.0
N = 4


def _video(path: Path) -> list[np.ndarray]:
    frames = []
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (640, 480))
    assert w.isOpened()
    for i in range(N):
        rgb = np.zeros((480, 640, 3), np.uint8)
        rgb[:, :, 0] = 40 + 50 * i          # red steps with the frame
        rgb[100:200, 100 + 60 * i:160 + 60 * i, 1] = 255  # a green box moving right
        frames.append(rgb)
        w.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    w.release()
    return frames


def test_video_file_recorded_as_a_camera(tmp_path: Path) -> None:
    video = tmp_path / "cam.avi"
    frames = _video(video)
    cam = CameraDevice(str(video), topic="/kinect/rgb", frame_id="kinect_rgb", name="kinect",
                       rate_hz=FPS)
    out = tmp_path / "cam.mcap"
    events, stop = Events(), threading.Event()
    result: list = []
    th = threading.Thread(target=lambda: result.append(record_live(
        [cam], out, options=RecorderOptions(), stop=stop,
        live=LiveOptions(status_every_s=0.02), on_event=events, on_status=events.on_status)))
    th.start()
    try:
        events.wait(lambda e: e.received("/kinect/rgb") >= N + 2, "frames (looped once)")
    finally:
        stop.set()
        th.join()
    assert not result[0].gaps and not result[0].rejected
    with open_recording(out) as rec:
        got = [m for m in rec.messages(["/kinect/rgb"])]
    assert len(got) >= N + 2
    for k, m in enumerate(got):
        ref = frames[k % N]
        assert m.sample.frame_id == "kinect_rgb"
        assert np.abs(m.sample.data.astype(int) - ref.astype(int)).mean() < 4.0  # MJPG
    # capture times on the recording clock: increasing, never after the arrival
    caps = [m.publish_ns for m in got]
    assert caps == sorted(caps) and all(m.publish_ns <= m.log_ns for m in got)


def test_file_frames_stamped_by_their_position_across_loops(tmp_path: Path) -> None:
    video = tmp_path / "cam.avi"
    _video(video)
    conn = CameraDevice(str(video), topic="/kinect/rgb", rate_hz=None).connect()
    stamps = []
    try:
        while len(stamps) < 2 * N + 1:
            stamps += [r.sample.capture_ns for r in conn.read(1.0)]
    finally:
        conn.close()
    assert conn.fps == FPS
    assert stamps == [round(k * 1e9 / FPS) for k in range(2 * N + 1)]


def test_missing_device_is_a_device_error(tmp_path: Path) -> None:
    with pytest.raises(DeviceError, match="cannot open"):
        CameraDevice(str(tmp_path / "nothing.avi")).connect()
    with pytest.raises(DeviceError, match="backend"):
        CameraDevice(backend="nope")
