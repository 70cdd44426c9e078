"""Fixtures of the perception tests: the embedded sample's Kinect frames, the library."""

from __future__ import annotations

import pytest

from tests.conftest import RECORDINGS


@pytest.fixture(scope="session")
def table1_bundles():
    """The first three Kinect frames of ``recordings/table1.mcap`` as sensor bundles
    (read through the replay; the ground truth is not read)."""
    from replay.reader import open_recording
    from replay.sensors import recording_bundles

    with open_recording(RECORDINGS / "table1.mcap") as rec:
        out = []
        for b in recording_bundles(rec):
            out.append(b)
            if len(out) == 3:
                break
    return out


@pytest.fixture(scope="session")
def library():
    """The shipped object library; the tests that need it skip while it is not built."""
    from pipeline.perception.library import LibraryError
    from pipeline.perception.recognition import default_library

    try:
        return default_library()
    except LibraryError as err:
        pytest.skip(f"no shipped object library: {err}")
