"""recorder.cat: every message decoded on one line, images by shape, dtype and digest."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from recorder.cat import cat_messages
from recorder.edit import compress_recording, filter_recording
from recorder.logformat import decode, parse_message
from recorder.reencode import ReencodeOptions
from recorder.samples import ColorImage, DepthImage
from recorder.selection import Selection, TimeBound
from recorder.topics import ImageCodec
from tests.recorder.editing import SAMPLE, messages, write_foreign


def _strict(text: str) -> Any:
    def refuse(name: str) -> None:
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_every_message_of_the_sample(tmp_path: Path) -> None:
    rows = [r for r in messages(SAMPLE) if r[6] < 1767225601501000000]  # its first 1.5 s
    cat = list(cat_messages([SAMPLE], Selection(end=TimeBound.parse("1.5"))))
    assert len(cat) == len(rows) > 40
    assert {m.topic for m in cat} == {r[0] for r in messages(SAMPLE)}  # every topic
    for row, m in zip(rows, cat, strict=True):
        assert (m.topic, m.schema, m.log_time, m.publish_time, m.sequence) == (
            row[0], row[1], row[6], row[7], row[8])
        line = m.line()
        assert "\n" not in line and line.startswith(f"{m.log_time} {m.topic} [{m.schema}] ")
        assert _strict(json.dumps(m.to_json_dict()))["data"] == m.data  # valid JSON
        msg = parse_message(m.schema, row[9])
        if m.topic == "/tf":
            assert m.data["transforms"][0]["timestamp"] == row[7]  # ns integers
        else:
            assert m.data["timestamp"] == row[7]  # timestamps as ns integers
        if m.schema in ("foxglove.CompressedImage", "foxglove.RawImage"):
            sample = decode(msg)
            assert isinstance(sample, ColorImage | DepthImage)
            pixels = np.ascontiguousarray(sample.data)
            assert m.data["data"] == {"shape": list(pixels.shape), "dtype": str(pixels.dtype),
                                      "sha256": hashlib.sha256(pixels.tobytes()).hexdigest(),
                                      "bytes": len(msg.data)}
            assert f"sha256:{m.data['data']['sha256'][:12]}" in line
        if m.topic == "/dialogue":
            assert m.data["text"] == msg.text
            assert f'text="{msg.text}"' in line
        if m.topic == "/laser/scan":
            assert len(m.data["ranges"]) == 1081 and "... 1081 values]" in line
        if m.topic == "/sim/ground_truth":
            assert m.data["instance_mask_png"]["shape"] == [480, 640]
            assert "supported_by" not in m.data["objects"][0]  # amsa stands on the table
            assert m.data["objects"][1]["supported_by"] == 3  # ice tea on porridge


def test_raw_and_png_depth_have_the_same_digest(tmp_path: Path) -> None:
    part = tmp_path / "depth.mcap"
    raw = tmp_path / "raw.mcap"
    sel = Selection(topics=frozenset({"/kinect/depth"}), end=TimeBound.parse("0.5"))
    filter_recording(SAMPLE, part, sel)
    compress_recording(part, raw, ReencodeOptions(depth=ImageCodec.RAW))
    png = list(cat_messages([part]))
    unpacked = list(cat_messages([raw]))
    assert {m.schema for m in png} == {"foxglove.CompressedImage"}
    assert {m.schema for m in unpacked} == {"foxglove.RawImage"}
    assert [m.data["data"]["sha256"] for m in png] == [
        m.data["data"]["sha256"] for m in unpacked]


def test_selection_and_determinism() -> None:
    sel = Selection(topics=frozenset({"/dialogue"}), start=TimeBound.parse("1"),
                    end=TimeBound.parse("3"))
    texts = [m.data["text"] for m in cat_messages([SAMPLE], sel)]
    assert texts == ["There are eight objects on the table. Which one do you want?",
                     "I want food", "Ok, there are two kinds of food on the table"]
    once = [json.dumps(m.to_json_dict()) for m in cat_messages([SAMPLE], sel)]
    assert once == [json.dumps(m.to_json_dict()) for m in cat_messages([SAMPLE], sel)]


def test_files_of_other_tools(tmp_path: Path) -> None:
    path = tmp_path / "other.mcap"
    write_foreign(path)
    by_topic: dict[str, list[Any]] = {}
    for m in cat_messages([path]):
        by_topic.setdefault(m.topic, []).append(m)
    assert [m.data for m in by_topic["/pose"]][:2] == [{"x": 0, "y": 0}, {"x": 1, "y": -1}]
    # a protobuf schema the log format does not know: decoded with the embedded schema
    assert by_topic["/latency"][3].data == {"seconds": 3, "nanos": 5}
    assert by_topic["/ros"][0].data == {"encoding": "ros1msg", "bytes": 10,
                                        "sha256": hashlib.sha256(bytes(10)).hexdigest()}
    assert by_topic["/camera/depth"][0].data["data"]["shape"] == [12, 16]
    unknown = by_topic["/camera/float"][0].data["data"]  # 32FC1: no decoder, bytes only
    assert unknown["bytes"] == 16 and "32FC1" in unknown["error"]
    assert "<16 bytes sha256:" in by_topic["/camera/float"][0].line()


def test_non_finite_floats_are_valid_json(tmp_path: Path) -> None:
    from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan
    from mcap.records import Channel, Schema

    from recorder.cat import message_data

    scan = LaserScan(ranges=[1.0, float("inf"), float("nan"), float("-inf")])
    schema = Schema(id=1, name="foxglove.LaserScan", encoding="protobuf", data=b"")
    channel = Channel(id=1, topic="/laser/scan", message_encoding="protobuf", schema_id=1,
                      metadata={})
    data = message_data(schema, channel, scan.SerializeToString())
    assert data["ranges"] == [1.0, "Infinity", "NaN", "-Infinity"]
    assert _strict(json.dumps(data)) == data


def test_several_files_are_merged_by_log_time(tmp_path: Path) -> None:
    dialogue = Selection(topics=frozenset({"/dialogue"}))
    first, second = tmp_path / "p0.mcap", tmp_path / "p1.mcap"
    filter_recording(SAMPLE, first, Selection(topics=dialogue.topics, end=TimeBound.parse("2")))
    filter_recording(SAMPLE, second, Selection(topics=dialogue.topics,
                                               start=TimeBound.parse("2")))
    whole = [m.data["text"] for m in cat_messages([SAMPLE], dialogue)]
    assert len(whole) == 6
    assert [m.data["text"] for m in cat_messages([second, first])] == whole
    # times are relative to the earliest first message of all the files
    late = Selection(start=TimeBound.parse("3"))
    assert [m.data["text"] for m in cat_messages([second, first], late)] == whole[-2:]
