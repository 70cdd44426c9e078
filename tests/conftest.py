"""Shared fixtures: the repository's paths and the third-party data beside the checkout."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
RECORDINGS = REPO / "recordings"
SHARED_DATA = REPO.parent / "shared" / "data"


@pytest.fixture(scope="session")
def table1_kb_path() -> Path:
    return RECORDINGS / "table1_kb.json"


@pytest.fixture(scope="session")
def table1_kb(table1_kb_path: Path):
    from pipeline.kb import KnowledgeBase

    return KnowledgeBase.loads(table1_kb_path.read_text())


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` (real third-party data); tests using it skip when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"third-party data not found at {SHARED_DATA}")
    return SHARED_DATA
