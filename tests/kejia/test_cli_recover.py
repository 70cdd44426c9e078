"""``kejia recover``: default names, errors that name the file, outputs never destroyed,
a non-zero status when nothing could be recovered, and the numbered cases of issue 7."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from mcap.reader import make_reader

from kejia.cli import main
from recorder.info import read_info
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"


def _sample_layout() -> tuple[list[tuple[int, int, int]], list[object]]:
    """The sample's data-section records (opcode, offset, length) and chunk indexes."""
    data = SAMPLE.read_bytes()
    with open(SAMPLE, "rb") as f:
        summary = make_reader(f).get_summary()
    records, pos = [], 8
    first_chunk = summary.chunk_indexes[0].chunk_start_offset
    while pos < first_chunk:
        op, n = struct.unpack_from("<BQ", data, pos)
        records.append((op, pos, n))
        pos += 9 + n
    return records, list(summary.chunk_indexes)


def _damaged(tmp_path: Path, offset: int, value: int = 0xFF) -> Path:
    data = bytearray(SAMPLE.read_bytes())
    data[offset] ^= value
    path = tmp_path / "damaged.mcap"
    path.write_bytes(bytes(data))
    return path


@pytest.mark.parametrize("name", ["session.mcap", "session.bag", "session"])
def test_default_output_is_name_recovered_mcap(tmp_path: Path, name: str,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / name
    src.write_bytes(SAMPLE.read_bytes()[:3_000_000])
    assert main(["recover", str(src)]) == 0
    assert (tmp_path / "session.recovered.mcap").exists()
    assert "session.recovered.mcap" in capsys.readouterr().out


def test_errors_name_the_file_and_never_destroy_the_output(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # issue 7, case 3: `recover notmcap.mcap -o existing.mcap` left existing.mcap empty
    notmcap = tmp_path / "notmcap.mcap"
    notmcap.write_bytes(b"hello, not a recording at all")
    existing = tmp_path / "existing.mcap"
    existing.write_bytes(b"precious")
    assert main(["recover", str(notmcap), "-o", str(existing)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("kejia recover: error:") and "notmcap.mcap" in err
    assert existing.read_bytes() == b"precious"
    assert main(["recover", str(tmp_path / "absent.mcap")]) == 1
    assert "absent.mcap" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["existing.mcap", "notmcap.mcap"]


def test_nothing_recovered_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    # issue 7, case 8: recover exited 0 when it recovered nothing
    _records, chunks = _sample_layout()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(SAMPLE.read_bytes()[: chunks[0].chunk_start_offset + 1000])
    assert main(["recover", str(cut), "--no-salvage"]) == 1
    err = capsys.readouterr().err
    assert "nothing could be recovered" in err and "cut.mcap" in err
    assert not (tmp_path / "cut.recovered.mcap").exists()


@pytest.mark.parametrize("what", ["metadata", "schema"])
def test_one_flipped_byte_in_metadata_or_schema_loses_nothing(
        tmp_path: Path, what: str, capsys: pytest.CaptureFixture[str]) -> None:
    # issue 7, case 2: one byte in the metadata or a schema record gave "recovered 0 messages"
    records, _chunks = _sample_layout()
    opcode = 0x0C if what == "metadata" else 0x03
    _op, offset, length = next(r for r in records if r[0] == opcode)
    path = _damaged(tmp_path, offset + 9 + length // 2)
    assert main(["recover", str(path), "-o", str(tmp_path / "out.mcap")]) == 0
    assert read_info(tmp_path / "out.mcap").messages == read_info(SAMPLE).messages
    if what == "metadata":
        assert "metadata record" in capsys.readouterr().out


def test_demo_reader_on_damaged_metadata_names_the_offset(tmp_path: Path) -> None:
    # issue 7, case 2: `kejia demo` on the metadata case ended in a UnicodeDecodeError
    from replay.reader import RecordingReadError, open_recording

    records, _chunks = _sample_layout()
    _op, offset, _n = next(r for r in records if r[0] == 0x0C)
    path = _damaged(tmp_path, offset + 60, 0x80)  # invalid UTF-8 in a key or value
    with pytest.raises(RecordingReadError, match=rf"damaged.mcap.*byte {offset}"):
        open_recording(path).__enter__()
    with open_recording(path, skip_damaged=True) as rec:
        n = sum(1 for _ in rec.messages())
        assert n > 100 and any("metadata record" in line for line in rec.report.lines())


def test_a_damaged_chunk_length_loses_only_that_chunk_and_is_reported(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # issue 7, case 2: a damaged chunk length lost the intact chunks after it
    _records, chunks = _sample_layout()
    data = bytearray(SAMPLE.read_bytes())
    c = chunks[1]
    struct.pack_into("<Q", data, c.chunk_start_offset + 1, 10**12)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(bytes(data[: chunks[-1].chunk_start_offset]))  # no summary: scanned
    assert main(["recover", str(cut), "-o", str(tmp_path / "out.mcap")]) == 0
    out = capsys.readouterr().out
    assert "recovered" in out and "4 intact chunks" in out


def test_a_changed_dialogue_byte_is_caught_everywhere(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    # issue 7, case 5: a changed byte replayed with exit 0, info said fine, recover said
    # "nothing was lost" and then "skipped 1 corrupt chunks"
    from replay.reader import RecordingReadError, open_recording
    from tests.recorder.test_damage_fuzz import _original

    data = bytearray(_original("none"))
    at = data.index(b"turn 9: the drink")
    data[at + 8] ^= 0x20  # "the drink" -> "tHe drink": valid UTF-8, a different message
    path = tmp_path / "changed.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingReadError, match=r"changed\.mcap: damaged at byte \d+"), \
            open_recording(path) as rec:
        list(rec.messages())
    assert main(["info", "--check", str(path)]) == 1
    assert "CRC mismatch" in capsys.readouterr().out
    assert main(["recover", str(path), "-o", str(tmp_path / "out.mcap")]) == 0
    out = capsys.readouterr().out
    assert "nothing was lost" not in out and "lost in all: " in out and "/dialogue: 4" in out
    assert "1 chunks" not in out
