"""Helpers of the editing tests: a short cut of the sample, a foreign file, message lists."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf.duration_pb2 import Duration
from mcap.reader import make_reader
from mcap.writer import Writer
from mcap_protobuf.schema import build_file_descriptor_set

from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"
T0 = 1_767_225_600_000_000_000  # log times of the foreign file start here

Row = tuple[Any, ...]


def messages(path: Path) -> list[Row]:
    """Every message of ``path`` in log-time order, with all that identifies it:
    (topic, schema name, schema encoding, schema data, message encoding, channel metadata,
    log time, publish time, sequence, data). Chunk CRCs are checked."""
    with open(path, "rb") as f:
        return [(c.topic, s.name if s else "", s.encoding if s else "", s.data if s else b"",
                 c.message_encoding, tuple(sorted(c.metadata.items())), m.log_time,
                 m.publish_time, m.sequence, m.data)
                for s, c, m in make_reader(f, validate_crcs=True).iter_messages()]


def metadata(path: Path) -> list[tuple[str, dict[str, str]]]:
    with open(path, "rb") as f:
        return [(m.name, dict(m.metadata)) for m in make_reader(f).iter_metadata()]


def attachments(path: Path) -> list[tuple[int, int, str, str, bytes]]:
    with open(path, "rb") as f:
        return [(a.create_time, a.log_time, a.name, a.media_type, bytes(a.data))
                for a in make_reader(f).iter_attachments()]


def chunk_compressions(path: Path) -> set[str]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return {c.compression for c in summary.chunk_indexes}


def write_foreign(path: Path) -> None:
    """A file another tool might write: a JSON channel, a protobuf schema the log format
    does not know, an undecodable encoding, a 16-bit depth image and a 32-bit float image
    on topics outside the topic table, an attachment and a metadata record. Chunks of 1 kB
    so that it has several."""
    depth = (np.arange(12 * 16, dtype=np.uint16).reshape(12, 16) * 7).astype("<u2")
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=1024)
        w.start(profile="", library="another tool")
        js = w.register_schema("Pose", "jsonschema", b'{"type": "object"}')
        pb = w.register_schema("google.protobuf.Duration", "protobuf",
                               build_file_descriptor_set(Duration).SerializeToString())
        img = w.register_schema("foxglove.RawImage", "protobuf",
                                build_file_descriptor_set(RawImage).SerializeToString())
        c_json = w.register_channel("/pose", "json", js, {"unit": "m"})
        c_pb = w.register_channel("/latency", "protobuf", pb)
        c_raw = w.register_channel("/ros", "ros1msg", 0)
        c_depth = w.register_channel("/camera/depth", "protobuf", img)
        c_float = w.register_channel("/camera/float", "protobuf", img)
        w.add_metadata("session", {"robot": "other"})
        w.add_attachment(T0, T0 + 5, "calib.yaml", "application/yaml", b"fx: 525\n")
        for i in range(6):
            t = T0 + i * 100_000_000
            w.add_message(c_json, t, json.dumps({"x": i, "y": -i}).encode(), t, i)
            w.add_message(c_pb, t, Duration(seconds=i, nanos=5).SerializeToString(), t, i)
            w.add_message(c_raw, t, bytes([i]) * 10, t, i)
            ts = {"seconds": t // 10**9, "nanos": t % 10**9}
            w.add_message(c_depth, t, RawImage(
                timestamp=ts, frame_id="cam", width=16, height=12, encoding="16UC1", step=32,
                data=(depth + i).tobytes()).SerializeToString(), t, i)
            w.add_message(c_float, t, RawImage(
                timestamp=ts, frame_id="cam", width=2, height=2, encoding="32FC1", step=8,
                data=np.zeros(4, "<f4").tobytes()).SerializeToString(), t, i)
        w.finish()
