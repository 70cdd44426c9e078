"""Rows gathered per entity and sent as one chunk: the same rows, times and values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from replay.rerun_columns import ColumnLog
from replay.rerun_sink import new_stream


def test_rows_are_sent_as_one_chunk_per_entity(tmp_path: Path) -> None:
    from rerun.chunk import RrdReader

    out = tmp_path / "c.rrd"
    stream = new_stream("00000000-0000-0000-0000-000000000001")
    stream.save(str(out))
    log = ColumnLog()
    for i, n in enumerate((3, 0, 2)):
        log.add("scan", rr.Points3D, 1_000_000 * (i + 1), i, {"radii": 0.01},
                {"positions": np.full((n, 3), float(i), np.float32)})
        log.add("text", rr.TextLog, 1_000_000 * (i + 1), i, {"text": f"line {i}", "level": "INFO"})
    log.send(stream)
    stream.flush()
    stream.disconnect()
    chunks = {c.entity_path: c.to_record_batch().to_pydict() for c in RrdReader(out).stream()}
    scan = chunks["/scan"]
    assert [len(p) for p in scan["Points3D:positions"]] == [3, 0, 2]
    assert scan["Points3D:positions"][2][0] == [2.0, 2.0, 2.0]
    assert scan["frame"] == [0, 1, 2]
    assert chunks["/text"]["TextLog:text"] == [["line 0"], ["line 1"], ["line 2"]]


def test_instance_fields_of_unequal_lengths_are_refused() -> None:
    with pytest.raises(ValueError, match="unequal lengths"):
        ColumnLog().add("boxes", rr.Boxes3D, 0, 0, many={
            "centers": np.zeros((2, 3)), "labels": ["a"]})
