"""recorder.atomic: the output appears only on success, with the permissions open() gives."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from recorder.atomic import OutputExistsError, atomic_output


def test_success_replaces_and_failure_keeps(tmp_path: Path) -> None:
    target = tmp_path / "out.bin"
    with atomic_output(target) as stream:
        stream.write(b"first")
    assert target.read_bytes() == b"first"
    with pytest.raises(RuntimeError), atomic_output(target) as stream:
        stream.write(b"half")
        raise RuntimeError("the writer failed")
    assert target.read_bytes() == b"first"
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"]  # no temporary file left
    with pytest.raises(OutputExistsError, match=r"out\.bin exists"):
        atomic_output(target, overwrite=False).__enter__()


def test_permissions_are_those_of_a_new_file_or_of_the_replaced_one(tmp_path: Path) -> None:
    umask = os.umask(0o027)
    try:
        target = tmp_path / "new.bin"
        with atomic_output(target) as stream:
            stream.write(b"x")
        assert target.stat().st_mode & 0o777 == 0o640  # 0666 less the umask, not 0600
        target.chmod(0o604)
        with atomic_output(target) as stream:
            stream.write(b"y")
        assert target.stat().st_mode & 0o777 == 0o604
    finally:
        os.umask(umask)
