from __future__ import annotations

from pathlib import Path

import pytest

from recorder.samples import DialogueTurn, GroundTruth
from recorder.topics import DIALOGUE, SIM_GROUND_TRUTH
from replay.reader import RecordingReadError, open_recording
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"


def test_messages_come_in_log_order_with_stable_ties() -> None:
    with open_recording(SAMPLE) as rec:
        keys = [m.sort_key for m in rec.messages()]
    assert keys == sorted(keys)
    assert len(keys) > 100


def test_topic_filter_and_typed_samples() -> None:
    with open_recording(SAMPLE) as rec:
        assert rec.metadata["recording"]["scene"] == "table1"
        msgs = list(rec.messages([DIALOGUE, SIM_GROUND_TRUTH]))
    assert {m.topic for m in msgs} == {DIALOGUE, SIM_GROUND_TRUTH}
    turns = [m.sample for m in msgs if m.topic == DIALOGUE]
    assert all(isinstance(t, DialogueTurn) for t in turns)
    assert [t.speaker for t in turns] == ["user", "robot"] * 3
    gts = [m.sample for m in msgs if m.topic == SIM_GROUND_TRUTH]
    assert isinstance(gts[0], GroundTruth) and len(gts[0].objects) == 8


def test_merging_two_files_interleaves_them(tmp_path: Path) -> None:
    with open_recording(SAMPLE) as one:
        single = [m.sort_key for m in one.messages([DIALOGUE])]
    with open_recording(SAMPLE, SAMPLE) as two:
        merged = [m.sort_key for m in two.messages([DIALOGUE])]
    assert merged == sorted(single + single)


def test_unreadable_files_name_the_problem(tmp_path: Path) -> None:
    with pytest.raises(RecordingReadError, match="cannot open"), \
            open_recording(tmp_path / "missing.mcap"):
        pass
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"this is not an mcap file at all")
    with pytest.raises(RecordingReadError, match="not a readable MCAP"), open_recording(junk):
        pass


def test_images_decode_lazily_to_the_eager_decoders_pixels() -> None:
    import dataclasses
    import pickle

    import numpy as np

    from recorder.logformat import decode, parse_message
    from recorder.reading import read_messages
    from recorder.samples import ColorImage, DepthImage
    from recorder.scan import file_buffer
    from recorder.topics import CAMERA1394_IMAGE, KINECT_DEPTH, KINECT_RGB

    topics = [KINECT_RGB, KINECT_DEPTH, CAMERA1394_IMAGE]
    with open_recording(SAMPLE) as rec:
        lazy = [m for m in rec.messages(topics)]
    chosen = {}
    for m in lazy:  # the first three images of each topic
        if sum(k[0] == m.topic for k in chosen) < 3:
            chosen[(m.topic, m.sequence)] = m.sample
    with SAMPLE.open("rb") as f:
        eager = {(c.topic, m.sequence): decode(parse_message(s.name, m.data), c.metadata)
                 for s, c, m in read_messages(file_buffer(f), SAMPLE, topics=topics)
                 if (c.topic, m.sequence) in chosen}
    assert len(eager) == len(chosen) == 9
    kinds = set()
    for key, s in chosen.items():
        e = eager[key]
        plain = type(e)
        assert isinstance(s, plain) and plain in (ColorImage, DepthImage)
        kinds.add(plain)
        assert s.capture_ns == e.capture_ns and s.frame_id == e.frame_id
        assert s.data.dtype == e.data.dtype and np.array_equal(s.data, e.data)
        assert s.data is s.data  # decoded once, then kept
        copy = pickle.loads(pickle.dumps(s))
        assert type(copy) is plain and np.array_equal(copy.data, e.data)
        moved = dataclasses.replace(s, capture_ns=s.capture_ns + 1)  # as user code does
        assert isinstance(moved, plain) and moved.capture_ns == s.capture_ns + 1
        assert moved.frame_id == s.frame_id and np.array_equal(moved.data, e.data)
        flipped = dataclasses.replace(s, data=e.data[::-1])
        assert np.array_equal(flipped.data, e.data[::-1]) and np.array_equal(s.data, e.data)
    assert kinds == {ColorImage, DepthImage}


def test_an_undecodable_image_fails_when_its_pixels_are_read() -> None:
    from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage

    from replay.reader import _lazy_image

    msg = CompressedImage(frame_id="kinect_rgb", format="jpeg",
                          data=b"\xff\xd8\xff\xe0" + b"not a jpeg" * 10)
    msg.timestamp.seconds = 3
    sample = _lazy_image(msg, {}, "rec.mcap: message 7 on /kinect/rgb")
    assert sample is not None and sample.capture_ns == 3_000_000_000
    with pytest.raises(RecordingReadError, match=r"message 7 on /kinect/rgb: .*decoded"):
        _ = sample.data
    assert _lazy_image(CompressedImage(data=b"GIF89a..."), {}, "x") is None  # decoded at once
