"""Fixtures of the annotation tests: one extraction of the sample recording per session."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.conftest import RECORDINGS


@pytest.fixture(scope="session")
def table1_ds_master(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``recordings/table1.mcap`` extracted every 2 s (3 scenes), read-only by convention."""
    from annotate.extract import ExtractConfig, extract_scenes

    folder = tmp_path_factory.mktemp("table1-ds") / "ds"
    extract_scenes([RECORDINGS / "table1.mcap"], folder, ExtractConfig(every_s=2.0))
    return folder


@pytest.fixture
def table1_ds(table1_ds_master: Path, tmp_path: Path) -> Path:
    """A private copy of the extracted dataset (tests may annotate it)."""
    return Path(shutil.copytree(table1_ds_master, tmp_path / "ds"))
