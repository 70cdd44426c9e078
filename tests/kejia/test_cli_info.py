"""``kejia info``: several files and folders, split totals, missing parts, --check."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader

from kejia.cli import main
from recorder import topics as T
from recorder.options import FixedLatency, RecorderOptions
from recorder.samples import DialogueTurn
from recorder.writer import Recorder
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"
NS = 1_700_000_000_000_000_000


def _split(folder: Path, parts: int = 3) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    opts = RecorderOptions(clock=FixedLatency(), split_duration_s=1.0, chunk_duration_s=0.5)
    with Recorder(folder / "long.mcap", options=opts) as rec:
        for i in range(parts * 10):
            rec.write(T.DIALOGUE, DialogueTurn(NS + i * 100_000_000, "user", f"turn {i}", 1.0))
    return list(rec.files)


def test_every_file_is_reported_even_after_a_bad_one(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # issue 7, case 8: `info A B` stopped at the first bad file
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    assert main(["info", str(junk), str(tmp_path / "missing.mcap"), str(SAMPLE)]) == 1
    captured = capsys.readouterr()
    assert "junk.mcap is not an MCAP file" in captured.err
    assert "missing.mcap" in captured.err
    assert "file:        " + str(SAMPLE) in captured.out


def test_a_folder_of_a_split_recording_gets_a_total(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    files = _split(tmp_path / "rec")
    assert [f.name for f in files] == ["long_000.mcap", "long_001.mcap", "long_002.mcap"]
    assert main(["info", str(tmp_path / "rec")]) == 0
    out = capsys.readouterr().out
    assert "total:       3 files" in out and "60 messages" in out
    assert main(["info", "--json", *map(str, files)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["total"]["messages"] == 60 and len(data["files"]) == 3
    assert data["total"]["per_topic"] == {T.DIALOGUE: 30, T.DIALOGUE_LOG: 30}


def test_a_missing_part_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    files = _split(tmp_path / "rec")
    files[1].unlink()
    assert main(["info", str(tmp_path / "rec")]) == 0
    captured = capsys.readouterr()
    assert "warning" in captured.err and "1 part missing (long_001.mcap)" in captured.err
    assert "total:       2 files" in captured.out


def test_the_reader_gives_the_same_warning(tmp_path: Path) -> None:
    from replay.reader import open_recording

    files = _split(tmp_path / "rec")
    files[1].unlink()
    with open_recording(tmp_path / "rec") as rec:
        assert any("long_001.mcap" in w for w in rec.warnings)
        assert len(list(rec.messages())) == 20


def test_check_passes_the_sample_and_names_a_damaged_chunk(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", "--check", str(SAMPLE)]) == 0
    assert "no problems found" in capsys.readouterr().out
    with open(SAMPLE, "rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[1]
    data = bytearray(SAMPLE.read_bytes())
    data[chunk.chunk_start_offset + chunk.chunk_length // 2] ^= 0x01
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    assert main(["info", "--check", str(bad)]) == 1
    out = capsys.readouterr().out
    assert f"bytes {chunk.chunk_start_offset}-" in out and "chunk" in out
    assert "1 problem" in out
