"""The synchroniser: pairing by capture time within tolerances, counts of what did not pair."""

from __future__ import annotations

import numpy as np
import pytest

from recorder import topics
from recorder.samples import CameraInfo, ColorImage, DepthImage, Transform, Transforms
from replay.reader import LogMessage, open_recording
from replay.sync import SyncConfig, SyncedFrame, SyncError, Synchroniser
from tests.conftest import RECORDINGS

MS = 1_000_000
T0 = 1_700_000_000_000_000_000
K = (500.0, 0.0, 2.0, 0.0, 500.0, 1.5, 0.0, 0.0, 1.0)


def _msg(topic: str, sample: object, capture_ns: int, latency_ns: int = MS) -> LogMessage:
    return LogMessage(topic, capture_ns + latency_ns, capture_ns, 0, "", sample)  # type: ignore[arg-type]


def _rgb(t: int) -> LogMessage:
    return _msg(topics.KINECT_RGB, ColorImage(t, "kinect_rgb", np.zeros((3, 4, 3), np.uint8)), t)


def _depth(t: int) -> LogMessage:
    return _msg(topics.KINECT_DEPTH,
                DepthImage(t, "kinect_rgb", np.full((3, 4), 1000, np.uint16)), t)


def _calib(t: int) -> LogMessage:
    return _msg(topics.KINECT_CALIBRATION, CameraInfo(t, "kinect_rgb", 4, 3, K), t)


def _tf(t: int, child: str = "kinect_rgb") -> LogMessage:
    tf = Transform("base_link", child, (0.1, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    return _msg(topics.TF, Transforms(t, (tf,)), t)


def _run(messages: list[LogMessage], config: SyncConfig | None = None
         ) -> tuple[list[SyncedFrame], Synchroniser]:
    sync = Synchroniser(config)
    frames: list[SyncedFrame] = []
    for m in sorted(messages, key=lambda m: m.sort_key):
        frames.extend(sync.feed(m))
    frames.extend(sync.finish())
    return frames, sync


def test_pairs_colour_and_depth_within_the_tolerance_and_counts_the_rest() -> None:
    msgs = [_calib(T0), _tf(T0),
            _rgb(T0), _depth(T0 + 5 * MS),           # 5 ms apart: a pair
            _rgb(T0 + 100 * MS), _depth(T0 + 140 * MS),  # 40 ms apart: neither pairs
            _rgb(T0 + 200 * MS), _depth(T0 + 200 * MS)]
    frames, sync = _run(msgs)
    assert [f.stamp_ns for f in frames] == [T0 + 5 * MS, T0 + 200 * MS]
    assert sync.stats.frames == 2
    assert sync.stats.rgb_unpaired == 1 and sync.stats.depth_unpaired == 1
    assert frames[0].rgb.capture_ns == T0
    assert frames[0].log_ns == T0 + 6 * MS  # the later image's log time
    assert all(f.kinect_info is not None and f.transforms is not None for f in frames)


def test_nearest_calibration_and_transform_within_tolerance_also_after_the_frame() -> None:
    # the first frame comes before any calibration or transform: the nearest later ones
    # (within tolerance) are used; a frame far from every transform gets none
    msgs = [_rgb(T0), _depth(T0), _calib(T0 + 300 * MS), _tf(T0 + 400 * MS),
            _rgb(T0 + 3000 * MS), _depth(T0 + 3000 * MS)]
    frames, sync = _run(msgs, SyncConfig(tf_tolerance_s=1.0, calibration_tolerance_s=5.0))
    assert frames[0].kinect_info is not None and frames[0].transforms is not None
    assert frames[1].kinect_info is not None  # 2.7 s <= 5 s
    assert frames[1].transforms is None       # 2.6 s > 1 s
    assert sync.stats.without_transforms == 1 and sync.stats.without_calibration == 0


def test_transforms_are_chosen_per_edge() -> None:
    msgs = [_calib(T0), _tf(T0, "kinect_rgb"), _tf(T0 + 900 * MS, "camera1394"),
            _rgb(T0 + 50 * MS), _depth(T0 + 50 * MS)]
    frames, _ = _run(msgs)
    assert frames[0].transforms is not None
    children = [t.child_frame_id for t in frames[0].transforms.transforms]
    assert children == ["camera1394", "kinect_rgb"]


def test_the_1394_image_is_the_nearest_within_its_tolerance() -> None:
    hires = [_msg(topics.CAMERA1394_IMAGE,
                  ColorImage(t, "camera1394", np.zeros((2, 2, 3), np.uint8)), t)
             for t in (T0 - 300 * MS, T0 + 100 * MS)]
    msgs = [_calib(T0), _tf(T0), *hires, _rgb(T0), _depth(T0),
            _rgb(T0 + 2000 * MS), _depth(T0 + 2000 * MS)]
    frames, sync = _run(msgs, SyncConfig(hires_tolerance_s=0.5))
    assert frames[0].hires is not None and frames[0].hires.capture_ns == T0 + 100 * MS
    assert frames[1].hires is None and sync.stats.without_hires == 1


def test_release_waits_for_the_lookahead_and_never_depends_on_reading_times() -> None:
    sync = Synchroniser(SyncConfig(hires_tolerance_s=0.1, tf_tolerance_s=0.1,
                                   calibration_tolerance_s=0.1))
    assert list(sync.feed(_calib(T0))) == []
    assert list(sync.feed(_rgb(T0))) == []
    assert list(sync.feed(_depth(T0))) == []   # the look-ahead (0.1 s) has not passed
    released = list(sync.feed(_tf(T0 + 200 * MS)))
    assert [f.stamp_ns for f in released] == [T0]
    assert released[0].transforms is None  # 0.2 s from the frame: outside 0.1 s


def test_a_frame_without_calibration_cannot_become_a_bundle() -> None:
    frames, sync = _run([_rgb(T0), _depth(T0)])
    assert sync.stats.without_calibration == 1
    with pytest.raises(SyncError, match="no /kinect/calibration"):
        frames[0].bundle()


def test_bad_tolerances_are_refused() -> None:
    with pytest.raises(SyncError, match="rgb_depth_tolerance_s"):
        SyncConfig(rgb_depth_tolerance_s=-1)


def test_the_sample_pairs_every_kinect_frame() -> None:
    sync = Synchroniser()
    frames: list[SyncedFrame] = []
    with open_recording(RECORDINGS / "table1.mcap") as rec:
        for m in rec.messages(sorted(topics.TOPICS)):
            frames.extend(sync.feed(m))
    frames.extend(sync.finish())
    assert sync.stats.frames == 22 and sync.stats.rgb_unpaired == sync.stats.depth_unpaired == 0
    assert sync.stats.without_transforms == sync.stats.without_calibration == 0
    stamps = [f.stamp_ns for f in frames]
    assert stamps == sorted(stamps)
    bundle = frames[0].bundle()
    assert bundle.depth_m.dtype == np.float32 and bundle.camera_to_base is not None
    assert bundle.hires is not None
