"""The object library's file and JSON forms, and the shipped library."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.perception.features import Features
from pipeline.perception.library import LIBRARY_MAGIC, LibraryEntry, LibraryError, ObjectLibrary
from pipeline.perception.recognition import default_library


def _library(seed: int = 0) -> ObjectLibrary:
    rng = np.random.default_rng(seed)
    entries = [LibraryEntry("a", ("drink", "can"), (0.07, 0.07, 0.12), "can"),
               LibraryEntry("b", ("food", "box"), (0.05, 0.1, 0.2), "box")]
    views = []
    for k in range(5):
        n = int(rng.integers(0, 30))
        pts = np.rint(rng.uniform(0, 300, (n, 2)) * 8) / 8
        views.append((entries[k % 2], Features(pts.astype(np.float32),
                                                np.zeros(n, np.float32),
                                                rng.integers(0, 256, (n, 128), dtype=np.uint8))))
    return ObjectLibrary.from_features(views)


def _same(a: ObjectLibrary, b: ObjectLibrary) -> None:
    assert a.entries == b.entries
    for name in ("descriptors", "points", "view_of", "view_entry"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(a.object_points, b.object_points, equal_nan=True)


def _library_3d(seed: int = 0) -> ObjectLibrary:
    """Views with object-frame points (some unknown)."""
    rng = np.random.default_rng(seed)
    e = LibraryEntry("a", ("drink", "can"), (0.07, 0.07, 0.12), "can")
    views = []
    for _ in range(3):
        n = 20
        pts = (np.rint(rng.uniform(0, 300, (n, 2)) * 8) / 8).astype(np.float32)
        xyz = rng.uniform(-0.06, 0.06, (n, 3)).astype(np.float32)
        xyz[::7] = np.nan
        views.append((e, Features(pts, np.zeros(n, np.float32),
                                  rng.integers(0, 256, (n, 128), dtype=np.uint8)), xyz))
    return ObjectLibrary.from_features(views)


def test_object_points_round_trip_at_a_tenth_of_a_millimetre() -> None:
    lib = _library_3d()
    known = np.isfinite(lib.object_points)
    assert known.any() and not known.all()
    back = ObjectLibrary.loads(lib.dumps())
    _same(lib, back)
    assert back.dumps() == lib.dumps()
    _same(lib, ObjectLibrary.from_json_dict(lib.to_json_dict()))
    assert "object_points" in lib.to_json_dict()["arrays"]
    # a library of 2D views only has no object_points array (the file form of before)
    assert "object_points" not in _library().to_json_dict()["arrays"]
    assert np.isnan(ObjectLibrary.loads(_library().dumps()).object_points).all()
    fewer = lib.without_views([1])
    assert len(fewer.object_points) == len(fewer)


def test_round_trip_bytes() -> None:
    lib = _library()
    data = lib.dumps()
    assert data.startswith(LIBRARY_MAGIC)
    back = ObjectLibrary.loads(data)
    _same(lib, back)
    assert back.dumps() == data


def test_round_trip_json() -> None:
    lib = _library(1)
    d = lib.to_json_dict()
    assert d["format"] == "kejia.objects/1"
    _same(lib, ObjectLibrary.from_json_dict(d))


def test_descriptors_are_grouped_by_entry() -> None:
    lib = _library(2)
    assert np.all(np.diff(lib.entry_of) >= 0)
    assert lib.view_count == 5
    fewer = lib.without_views([0, 3])
    assert fewer.view_count == 3 and len(fewer) == len(lib) - int(
        np.sum(np.isin(lib.view_of, [0, 3])))


@pytest.mark.parametrize("data, match", [
    (b"not a library", "does not start"),
    (LIBRARY_MAGIC + b"garbage", "damaged"),
])
def test_bad_files_are_refused(data: bytes, match: str) -> None:
    with pytest.raises(LibraryError, match=match):
        ObjectLibrary.loads(data)


def test_truncated_file_is_refused() -> None:
    import zlib

    data = _library().dumps()
    body = zlib.decompress(data[len(LIBRARY_MAGIC):])
    with pytest.raises(LibraryError, match="truncated"):
        ObjectLibrary.loads(LIBRARY_MAGIC + zlib.compress(body[:-10]))


def test_shipped_library_holds_the_catalogue() -> None:
    from sim.objects import CATALOGUE

    lib = default_library()
    assert lib.names == tuple(CATALOGUE)
    for name, m in CATALOGUE.items():
        e = lib.entry(name)
        assert e.categories == m.categories and e.size_m == m.size and e.shape == m.shape
    assert np.all(np.bincount(lib.entry_of, minlength=25) > 0)
