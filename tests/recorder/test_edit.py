"""recorder.edit: filter, merge and compress, checked message by message against the input."""

from __future__ import annotations

import hashlib
import os
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader

from recorder.edit import (
    EDIT_METADATA,
    EditError,
    compress_recording,
    filter_recording,
    merge_recordings,
)
from recorder.errors import RecorderError
from recorder.logformat import decode, parse_message
from recorder.mcapfile import Compression
from recorder.reencode import ReencodeOptions
from recorder.samples import ColorImage, DepthImage
from recorder.selection import Selection, SelectionError, TimeBound
from recorder.topics import ImageCodec
from tests.recorder.editing import (
    SAMPLE,
    Row,
    attachments,
    chunk_compressions,
    messages,
    metadata,
    write_foreign,
)

LOG, TOPIC, SCHEMA, DATA = 6, 0, 1, 9  # fields of editing.messages rows


@pytest.fixture(scope="module")
def sample_rows() -> list[Row]:
    return messages(SAMPLE)


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sample's first 0.7 s without the 1394 camera and the ground truth (quick to
    re-encode: four colour and four depth images)."""
    path = tmp_path_factory.mktemp("edit") / "small.mcap"
    filter_recording(SAMPLE, path, Selection(
        exclude=frozenset({"/camera1394/image", "/sim/ground_truth"}),
        end=TimeBound.parse("0.7")))
    return path


@pytest.fixture(scope="module")
def foreign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("foreign") / "other.mcap"
    write_foreign(path)
    return path


def _pixels(row: Row) -> np.ndarray:
    msg = parse_message(str(row[SCHEMA]), bytes(row[DATA]))
    sample = decode(msg, dict(row[5]))
    assert isinstance(sample, ColorImage | DepthImage)
    return np.asarray(sample.data)


def test_filter_of_everything_is_the_input(tmp_path: Path,
                                           sample_rows: list[Row]) -> None:
    out = tmp_path / "all.mcap"
    report = filter_recording(SAMPLE, out)
    assert messages(out) == sample_rows
    assert report.messages == len(sample_rows) == 146
    meta = metadata(out)
    assert meta[:-1] == metadata(SAMPLE)
    assert meta[-1] == (EDIT_METADATA, {"operation": "filter", "inputs": "table1.mcap",
                                        "compression": "zstd"})
    assert chunk_compressions(out) == {"zstd"}


def test_edited_files_are_chunked_like_recordings(tmp_path: Path) -> None:
    out = tmp_path / "all.mcap"
    filter_recording(SAMPLE, out, compression=Compression.LZ4)
    with open(out, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and len(summary.chunk_indexes) >= 5  # 4.3 s: 1 s chunks
    for c in summary.chunk_indexes:
        assert c.message_end_time - c.message_start_time < 1_000_000_000
        assert c.compression == "lz4"


def test_filter_output_is_deterministic(tmp_path: Path) -> None:
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    sel = Selection(topics=frozenset({"/dialogue", "/laser/scan"}), start=TimeBound.parse("1"))
    filter_recording(SAMPLE, a, sel)
    filter_recording(SAMPLE, b, sel)
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize(("selection", "keep"), [
    (Selection(topics=frozenset({"/dialogue", "/tf"})),
     lambda r, t0: r[TOPIC] in ("/dialogue", "/tf")),
    (Selection(exclude=frozenset({"/kinect/rgb", "/camera1394/image"})),
     lambda r, t0: r[TOPIC] not in ("/kinect/rgb", "/camera1394/image")),
    (Selection(start=TimeBound.parse("1.5"), end=TimeBound.parse("3s")),
     lambda r, t0: t0 + 1_500_000_000 <= r[LOG] < t0 + 3_000_000_000),
    (Selection(start=TimeBound.parse("1767225602001000000ns")),
     lambda r, t0: r[LOG] >= 1767225602001000000),
    (Selection(topics=frozenset({"/laser/scan"}), exclude=frozenset({"/tf"}),
               end=TimeBound.parse("0.25")),
     lambda r, t0: r[TOPIC] == "/laser/scan" and r[LOG] < t0 + 250_000_000),
])
def test_filter_takes_exactly_the_selected_messages(
        tmp_path: Path, sample_rows: list[Row], selection: Selection,
        keep: Any) -> None:
    out = tmp_path / "f.mcap"
    t0 = min(int(r[LOG]) for r in sample_rows)
    expected = [r for r in sample_rows if keep(r, t0)]
    assert expected and len(expected) < len(sample_rows)
    report = filter_recording(SAMPLE, out, selection)
    assert messages(out) == expected
    assert report.messages == len(expected)


def test_filter_keeps_channels_without_messages_in_the_window(tmp_path: Path) -> None:
    out = tmp_path / "late.mcap"
    filter_recording(SAMPLE, out, Selection(topics=frozenset({"/dialogue", "/laser/scan"}),
                                            start=TimeBound.parse("4.2")))
    assert {r[TOPIC] for r in messages(out)} == {"/laser/scan"}
    with open(out, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    assert sorted(c.topic for c in summary.channels.values()) == ["/dialogue", "/laser/scan"]


def test_merge_of_two_parts_is_the_input(tmp_path: Path,
                                         sample_rows: list[Row]) -> None:
    first, second, out = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "ab.mcap"
    filter_recording(SAMPLE, first, Selection(end=TimeBound.parse("2")))
    filter_recording(SAMPLE, second, Selection(start=TimeBound.parse("2")))
    report = merge_recordings([second, first], out)  # the order given matters only for ties
    assert messages(out) == sample_rows
    assert report.messages == 146
    with open(out, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    assert len(summary.channels) == 10 and len(summary.schemas) == 7  # one each, not two
    names = [name for name, _ in metadata(out)]
    assert names == ["recording", "recorder_stats", "edit"] * 2 + ["edit"]
    assert metadata(out)[-1][1]["inputs"] == "b.mcap, a.mcap"


def test_merge_keeps_the_given_order_for_equal_log_times(tmp_path: Path, small: Path) -> None:
    out = tmp_path / "twice.mcap"
    merge_recordings([small, small], out)
    once = messages(small)
    expected: list[Row] = []
    for t in sorted({r[LOG] for r in once}):
        group = [r for r in once if r[LOG] == t]
        expected += group + group  # all of the first file's, then the second's
    assert messages(out) == expected


def test_merge_needs_two_inputs(tmp_path: Path, small: Path) -> None:
    with pytest.raises(EditError, match="at least two input files, got 1"):
        merge_recordings([small], tmp_path / "m.mcap")
    assert not (tmp_path / "m.mcap").exists()


def test_compress_to_raw_and_back(tmp_path: Path, small: Path) -> None:
    raw, back = tmp_path / "raw.mcap", tmp_path / "back.mcap"
    src = messages(small)
    report = compress_recording(small, raw, ReencodeOptions(rgb=ImageCodec.RAW,
                                                            depth=ImageCodec.RAW),
                                compression=Compression.LZ4)
    images = [r for r in src if r[TOPIC] in ("/kinect/rgb", "/kinect/depth",
                                             "/camera1394/image")]
    assert report.reencoded == len(images) > 0
    raw_rows = messages(raw)
    assert len(raw_rows) == len(src)
    for before, after in zip(src, raw_rows, strict=True):
        assert before[:3] == after[:3] or after[SCHEMA] == "foxglove.RawImage"
        assert before[LOG:DATA] == after[LOG:DATA]  # log time, publish time, sequence
        if before in images:
            assert after[SCHEMA] == "foxglove.RawImage"
            np.testing.assert_array_equal(_pixels(before), _pixels(after))  # decoded pixels
            a = parse_message(str(before[SCHEMA]), bytes(before[DATA]))
            b = parse_message(str(after[SCHEMA]), bytes(after[DATA]))
            assert (a.timestamp, a.frame_id) == (b.timestamp, b.frame_id)
        else:
            assert before == after
    assert chunk_compressions(raw) == {"lz4"}
    recording = dict(metadata(raw))["recording"]
    assert (recording["rgb_codec"], recording["depth_codec"], recording["compression"]) == (
        "raw", "raw", "lz4")
    # depth back to PNG is lossless; colour stays raw (copied byte for byte)
    compress_recording(raw, back, ReencodeOptions(depth=ImageCodec.PNG),
                       compression=Compression.NONE)
    for before, after in zip(raw_rows, messages(back), strict=True):
        if before[TOPIC] == "/kinect/depth":
            assert after[SCHEMA] == "foxglove.CompressedImage"
            np.testing.assert_array_equal(_pixels(before), _pixels(after))
        else:
            assert before == after
    assert chunk_compressions(back) == {""}
    assert dict(metadata(back))["recording"]["rgb_codec"] == "raw"


def test_compress_does_not_reencode_what_is_already_in_the_codec(tmp_path: Path,
                                                                 small: Path) -> None:
    out = tmp_path / "same.mcap"
    report = compress_recording(small, out, ReencodeOptions(rgb=ImageCodec.JPEG,
                                                            depth=ImageCodec.PNG))
    assert report.reencoded == 0
    assert messages(out) == messages(small)


def test_compress_to_jpeg(tmp_path: Path, small: Path) -> None:
    raw, jpeg = tmp_path / "raw.mcap", tmp_path / "jpeg.mcap"
    compress_recording(small, raw, ReencodeOptions(rgb=ImageCodec.RAW))
    compress_recording(raw, jpeg, ReencodeOptions(rgb=ImageCodec.JPEG, jpeg_quality=95))
    for before, after in zip(messages(raw), messages(jpeg), strict=True):
        if before[TOPIC] in ("/kinect/rgb", "/camera1394/image"):
            assert after[SCHEMA] == "foxglove.CompressedImage"
            a, b = _pixels(before).astype(int), _pixels(after).astype(int)
            assert a.shape == b.shape and np.abs(a - b).mean() < 3  # lossy, but close
        else:
            assert before == after


def test_other_tools_files_keep_everything(tmp_path: Path, foreign: Path) -> None:
    out = tmp_path / "png.mcap"
    report = compress_recording(foreign, out, ReencodeOptions(depth=ImageCodec.PNG))
    assert report.reencoded == 6  # /camera/depth: a 16-bit image, by its sample type
    assert report.kept_undecodable == 6  # /camera/float: 32FC1 has no decoder
    assert "copied 6 images as they were" in report.summary()
    for before, after in zip(messages(foreign), messages(out), strict=True):
        if before[TOPIC] == "/camera/depth":
            assert after[SCHEMA] == "foxglove.CompressedImage"
            np.testing.assert_array_equal(_pixels(before), _pixels(after))
        else:
            assert before == after
    assert attachments(out) == attachments(foreign) == [
        (1767225600000000000, 1767225600000000005, "calib.yaml", "application/yaml",
         b"fx: 525\n")]
    assert metadata(out)[0] == ("session", {"robot": "other"})


def test_the_output_is_never_the_input(tmp_path: Path, small: Path) -> None:
    copy = tmp_path / "copy.mcap"
    copy.write_bytes(small.read_bytes())
    digest = hashlib.sha256(copy.read_bytes()).hexdigest()
    with pytest.raises(EditError, match="is the input"):
        filter_recording(copy, copy)
    os.link(copy, tmp_path / "hard.mcap")
    with pytest.raises(EditError, match="is the input"):
        compress_recording(copy, tmp_path / "hard.mcap", ReencodeOptions(rgb=ImageCodec.RAW))
    with pytest.raises(EditError, match="is the input"):
        merge_recordings([small, copy], tmp_path / "." / "copy.mcap")
    assert hashlib.sha256(copy.read_bytes()).hexdigest() == digest


def test_a_failed_filter_leaves_the_existing_output(tmp_path: Path, small: Path) -> None:
    damaged = tmp_path / "damaged.mcap"
    data = bytearray(small.read_bytes())
    with open(small, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and len(summary.chunk_indexes) >= 1
    last = max(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    middle = last.chunk_start_offset + last.chunk_length // 2
    data[middle:middle + 64] = bytes(64)  # zeroes in the last chunk's compressed data
    damaged.write_bytes(bytes(data))
    out = tmp_path / "out.mcap"
    out.write_bytes(b"the previous output")
    with pytest.raises(RecorderError, match=r"damaged\.mcap: damaged at byte \d+"):
        filter_recording(damaged, out)
    assert out.read_bytes() == b"the previous output"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["damaged.mcap", "out.mcap"]
    assert not [t for t in threading.enumerate() if t.name.startswith("kejia-mcap")]
    # read around the damage when asked: the rest is copied, what was skipped is reported
    report = filter_recording(damaged, out, skip_damaged=True)
    lost = [r for r in messages(small) if r[LOG] >= last.message_start_time]
    assert messages(out) == [r for r in messages(small) if r not in lost]
    assert len(report.warnings) == 1 and "skipped" in report.warnings[0]


@pytest.mark.parametrize(("selection", "message"), [
    (Selection(topics=frozenset({"/kinect/rbg"})), "--topics: topic /kinect/rbg not in"),
    (Selection(exclude=frozenset({"/a", "/b"})), "--exclude: topics /a, /b not in"),
    (Selection(start=TimeBound.parse("0.5"), end=TimeBound.parse("0.2")),
     "start 0.5 s is not before end 0.2 s"),
    (Selection(start=TimeBound.parse("99")), "start 99 s is after the last message"),
    (Selection(end=TimeBound.parse("5ns")), "end 5 ns is not after the first message"),
])
def test_bad_selections_name_the_value(tmp_path: Path, small: Path, selection: Selection,
                                       message: str) -> None:
    with pytest.raises(SelectionError, match=message):
        filter_recording(small, tmp_path / "x.mcap", selection)
    assert not (tmp_path / "x.mcap").exists()


def test_missing_and_non_mcap_inputs_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(RecorderError, match=r"nope\.mcap"):
        filter_recording(tmp_path / "nope.mcap", tmp_path / "x.mcap")
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording")
    with pytest.raises(RecorderError, match=r"notes\.mcap"):
        filter_recording(text, tmp_path / "x.mcap")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(RecorderError, match=r"holds no \.mcap files"):
        filter_recording(empty, tmp_path / "x.mcap")


def test_a_folder_of_a_split_recording_is_read_as_one(tmp_path: Path, small: Path) -> None:
    parts = tmp_path / "long"
    parts.mkdir()
    bounds = ["0", "0.2", "0.4", "0.7"]
    for i in range(3):
        filter_recording(small, parts / f"long_{i:03d}.mcap", Selection(
            start=TimeBound.parse(bounds[i]), end=TimeBound.parse(bounds[i + 1])))
    out = tmp_path / "whole.mcap"
    report = filter_recording(parts, out)
    assert messages(out) == messages(small) and report.warnings == ()
    assert len(report.inputs) == 3
    (parts / "long_001.mcap").unlink()
    report = merge_recordings([parts], out)
    assert report.warnings and "1 part missing (long_001.mcap)" in report.warnings[0]


def test_compress_does_not_depend_on_the_threads(tmp_path: Path, small: Path) -> None:
    one, three = tmp_path / "one.mcap", tmp_path / "three.mcap"
    options = ReencodeOptions(rgb=ImageCodec.RAW, depth=ImageCodec.RAW)
    compress_recording(small, one, options, threads=1)
    report = compress_recording(small, three, options, threads=3)
    assert report.reencoded == 8
    assert one.read_bytes() == three.read_bytes()
