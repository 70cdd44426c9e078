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
