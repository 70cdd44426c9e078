"""recorder.split: part names, folders, and the parts that are missing."""

from __future__ import annotations

from pathlib import Path

import pytest

from recorder.errors import RecorderError
from recorder.split import resolve_inputs, split_index, split_path


def _touch(folder: Path, *names: str) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name in names:
        (folder / name).write_bytes(b"")
        out.append(folder / name)
    return out


def test_part_names_round_trip() -> None:
    base = Path("/data/long.mcap")
    assert split_path(base, 3) == Path("/data/long_003.mcap")
    assert split_index(Path("/data/long_003.mcap")) == (base, 3)
    assert split_index(Path("/data/run_2024.mcap")) == (Path("/data/run.mcap"), 2024)
    assert split_index(Path("/data/long.mcap")) is None
    assert split_index(Path("/data/long_03.mcap")) is None  # three digits at least


def test_a_gap_and_a_named_absent_part_are_missing(tmp_path: Path) -> None:
    a, c = _touch(tmp_path, "s_000.mcap", "s_002.mcap")
    found = resolve_inputs([a, c])
    assert found.files == (a, c)
    (group,) = found.groups
    assert group.missing == (tmp_path / "s_001.mcap",)
    assert "1 part missing (s_001.mcap); 2 parts found" in found.warnings[0]
    found = resolve_inputs([a, tmp_path / "s_003.mcap"])
    assert [p.name for p in found.groups[0].missing] == ["s_001.mcap", "s_003.mcap"]


def test_a_folder_expands_in_name_order_without_hidden_files(tmp_path: Path) -> None:
    _touch(tmp_path / "rec", "b_001.mcap", "b_000.mcap", ".b_002.mcap.tmp", "notes.txt",
           ".hidden.mcap", "other.mcap")
    found = resolve_inputs([tmp_path / "rec"])
    assert [p.name for p in found.files] == ["b_000.mcap", "b_001.mcap", "other.mcap"]
    assert found.warnings == ()


def test_a_whole_split_and_unrelated_files_give_no_warning(tmp_path: Path) -> None:
    files = _touch(tmp_path, "x_000.mcap", "x_001.mcap", "y.mcap", "y_backup.mcap")
    assert resolve_inputs(files).warnings == ()


def test_an_empty_folder_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(RecorderError, match=r"holds no \.mcap files"):
        resolve_inputs([tmp_path / "empty"])
