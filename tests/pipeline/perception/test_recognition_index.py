"""The coarse index (inverted file) of recognition's first pass, and OpenCV's product."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.perception.features import Features
from pipeline.perception.index import build_index, dot_t
from pipeline.perception.library import LibraryEntry, LibraryError, ObjectLibrary
from pipeline.perception.recognition import RecognitionConfig, recognize_features


def _descriptors(n: int, entries: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` SIFT-like integer descriptors in ``entries`` clusters of objects, grouped."""
    rng = np.random.default_rng(seed)
    entry_of = np.sort(rng.integers(0, entries, n))
    centres = rng.integers(0, 120, (entries * 4, 128))
    d = centres[entry_of * 4 + rng.integers(0, 4, n)] + rng.integers(0, 40, (n, 128))
    return np.clip(d, 0, 255).astype(np.float32), entry_of


def _exact(q: np.ndarray, d: np.ndarray, entry_of: np.ndarray, entries: int) -> np.ndarray:
    d2 = ((q[:, None, :].astype(np.float64) - d[None, :, :]) ** 2).sum(axis=2)
    out = np.full((len(q), entries), np.inf)
    for e in range(entries):
        if (entry_of == e).any():
            out[:, e] = d2[:, entry_of == e].min(axis=1)
    return out


def test_all_probes_give_the_exact_minima_and_fewer_give_upper_bounds() -> None:
    d, entry_of = _descriptors(900, 5)
    rng = np.random.default_rng(1)  # queries near library descriptors
    q = np.clip(d[rng.choice(900, 60)] + rng.integers(-6, 7, (60, 128)), 0, 255)
    qn = np.einsum("ij,ij->i", q, q)
    index = build_index(d, entry_of, 5, cells=16, iterations=1, seed=0)
    assert sorted(index.members.tolist()) == list(range(900))
    exact = _exact(q, d, entry_of, 5)
    assert np.array_equal(index.per_entry(q, qn, 16), exact.astype(np.float32))
    coarse = index.per_entry(q, qn, 3)
    assert np.all(coarse >= exact.astype(np.float32))
    # most query descriptors find their nearest object's nearest descriptor in 3 cells
    assert np.mean(np.argmin(coarse, axis=1) == np.argmin(exact, axis=1)) > 0.8


def test_the_index_is_deterministic_and_honours_exclusions() -> None:
    d, entry_of = _descriptors(600, 4)
    a = build_index(d, entry_of, 4, cells=8, iterations=2, seed=3)
    b = build_index(d.copy(), entry_of, 4, cells=8, iterations=2, seed=3)
    for name in ("centres", "members", "bounds", "cell_entries"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    q = d[:10].copy()  # each query is a library descriptor: distance 0 unless excluded
    qn = np.einsum("ij,ij->i", q, q)
    assert np.all(a.per_entry(q, qn, 8)[np.arange(10), entry_of[:10]] == 0)
    excluded = np.zeros(len(d), bool)
    excluded[:10] = True
    assert np.all(a.per_entry(q, qn, 8, excluded)[np.arange(10), entry_of[:10]] > 0)


def test_opencv_product_is_numpys_exactly_on_integer_descriptors() -> None:
    d, _ = _descriptors(300, 3)
    q, _ = _descriptors(40, 3, seed=2)
    assert np.array_equal(dot_t(q, d), q @ d.T)
    assert dot_t(q[:0], d).shape == (0, 300)


def test_index_config_is_validated() -> None:
    with pytest.raises(LibraryError, match="index_cells"):
        RecognitionConfig(index_cells=0)
    with pytest.raises(LibraryError, match="index_probes"):
        RecognitionConfig(index_probes=-1)


def _library(n_views: int = 40, per_view: int = 60, entries: int = 4) -> ObjectLibrary:
    """Views of ``entries`` objects whose descriptors scatter around 4 centres each."""
    rng = np.random.default_rng(5)
    centres = rng.integers(0, 120, (entries, 4, 128))
    views = []
    for v in range(n_views):
        e = v * entries // n_views
        d = centres[e, rng.integers(0, 4, per_view)] + rng.integers(0, 40, (per_view, 128))
        pts = rng.uniform(0, 200, (per_view, 2)).astype(np.float32)
        views.append((LibraryEntry(f"object {e}", ("thing",), (0.1, 0.1, 0.1), "box"),
                      Features(pts, np.ones(per_view, np.float32), d.astype(np.uint8))))
    return ObjectLibrary.from_features(views)


def test_recognition_through_the_index_is_cached_and_agrees_with_exhaustive() -> None:
    lib = _library()
    assert len(lib) >= 2000
    rng = np.random.default_rng(9)
    exhaustive = RecognitionConfig(index_probes=0, ransac_iterations=50)
    indexed = RecognitionConfig(index_min_descriptors=0, index_min_queries=0, index_cells=16,
                                index_probes=4, ransac_iterations=50)
    for view in (3, 17, 38):
        sel = np.flatnonzero(lib.view_of == view)
        desc = np.clip(lib.descriptors[sel].astype(int) + rng.integers(-3, 4, (len(sel), 128)),
                       0, 255).astype(np.uint8)
        feats = Features(lib.points[sel].copy(), np.ones(len(sel), np.float32), desc)
        a = recognize_features(lib, feats, 200.0, None, exhaustive, exclude_view=view)
        b = recognize_features(lib, feats, 200.0, None, indexed, exclude_view=view)
        assert a.candidate == b.candidate == lib.entries[int(lib.view_entry[view])].name
        assert b.votes > 0
    assert lib.coarse_index(16, 1) is lib.coarse_index(16, 1)


def test_small_products_are_the_same_bytes() -> None:
    from pipeline.perception.index import dot

    d, _ = _descriptors(2000, 3)
    for rows in (1, 5, 15, 16, 40):
        q = d[:rows]
        assert np.array_equal(dot_t(q, d), q @ d.T), rows
        assert np.array_equal(dot(q, np.ascontiguousarray(d.T)), q @ d.T), rows
