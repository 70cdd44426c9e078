"""Colour that confirms a weak recognition, and the library's colour histograms."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.perception.colour import COLOUR_BINS, colour_histogram
from pipeline.perception.features import Features
from pipeline.perception.library import LibraryEntry, LibraryError, ObjectLibrary
from pipeline.perception.recognition import RecognitionConfig, recognize_features

RED = colour_histogram(np.tile(np.array((220, 20, 20), np.uint8), (8, 8, 1)))
BLUE = colour_histogram(np.tile(np.array((20, 20, 220), np.uint8), (8, 8, 1)))
ENTRIES = (LibraryEntry("red can", ("drink", "can"), (0.07, 0.07, 0.12), "can"),
           LibraryEntry("blue box", ("food", "box"), (0.05, 0.1, 0.2), "box"))


def _view(rng: np.random.Generator, n: int = 20) -> Features:
    pts = (np.rint(rng.uniform(10, 200, (n, 2)) * 8) / 8).astype(np.float32)
    return Features(pts, np.zeros(n, np.float32), rng.integers(0, 256, (n, 128), np.uint8))


def _library(colours: bool = True) -> ObjectLibrary:
    rng = np.random.default_rng(3)
    views = [(e, _view(rng), np.full((20, 3), np.nan, np.float32), (c if colours else None))
             for e, c in zip(ENTRIES, (RED, BLUE), strict=True)]
    return ObjectLibrary.from_features(views)


def _query(lib: ObjectLibrary, matches: int) -> Features:
    """``matches`` of the red can's keypoints, seen scaled and shifted (one homography)."""
    lo = int(lib.entry_start[0])
    idx = np.arange(lo, lo + matches)
    pts = (lib.points[idx] * np.float32(1.5) + np.float32(7.0)).astype(np.float32)
    return Features(pts, np.zeros(matches, np.float32), lib.descriptors[idx].copy())


@pytest.mark.parametrize("matches", [6, 7])
def test_a_weak_match_is_named_only_when_its_colours_are_the_nearest(matches: int) -> None:
    lib = _library()
    q = _query(lib, matches)
    plain = recognize_features(lib, q, 300.0)
    assert plain.name is None and plain.score == matches and plain.candidate == "red can"
    assert plain.rejected is not None and "fewer than 8" in plain.rejected
    red = recognize_features(lib, q, 300.0, colour=RED)
    assert red.name == "red can" and red.colour_confirmed and red.rejected is None
    assert red.categories == ("drink", "can")
    blue = recognize_features(lib, q, 300.0, colour=BLUE)
    assert blue.name is None and not blue.colour_confirmed
    assert blue.rejected is not None and "nearest colours are those of 'blue box'" in blue.rejected
    # the size filter still applies to a name confirmed by colour
    far = recognize_features(lib, q, 300.0, (0.05, 0.05, 0.5), colour=RED)
    assert far.name is None and far.rejected is not None and far.rejected.startswith("size:")


def test_colour_never_names_without_enough_geometry() -> None:
    lib = _library()
    few = recognize_features(lib, _query(lib, 4), 300.0, colour=RED)
    assert few.name is None and few.score < RecognitionConfig().min_colour_inliers
    off = recognize_features(lib, _query(lib, 6), 300.0,
                             config=RecognitionConfig(min_colour_inliers=0), colour=RED)
    assert off.name is None
    no_colours = _library(colours=False)
    assert no_colours.colours is None
    assert recognize_features(no_colours, _query(no_colours, 6), 300.0, colour=RED).name is None


def test_strong_matches_do_not_need_colour() -> None:
    lib = _library()
    r = recognize_features(lib, _query(lib, 12), 300.0, colour=BLUE)
    assert r.name == "red can" and not r.colour_confirmed and r.score == 12


def test_leaving_a_view_out_leaves_its_colours_out() -> None:
    lib = _library()
    q = _query(lib, 6)
    # without the red can's only view, its colours cannot confirm it (nor can it match)
    r = recognize_features(lib, q, 300.0, colour=RED, exclude_view=0)
    assert r.name is None


def test_colours_round_trip_in_the_file_and_json_forms() -> None:
    lib = _library()
    assert lib.colours is not None and lib.colours.shape == (2, COLOUR_BINS)
    data = lib.dumps()
    back = ObjectLibrary.loads(data)
    assert back.colours is not None and np.array_equal(back.colours, lib.colours)
    assert back.dumps() == data
    assert ObjectLibrary.from_json_dict(lib.to_json_dict()).dumps() == data
    plain = _library(colours=False)
    assert ObjectLibrary.loads(plain.dumps()).colours is None
    assert len(plain.dumps()) < len(data)
    sub = lib.without_views([0])
    assert sub.colours is not None and np.array_equal(sub.colours, lib.colours[1:])


def test_malformed_colours_are_refused() -> None:
    lib = _library()
    with pytest.raises(LibraryError, match="colours must be"):
        ObjectLibrary(lib.entries, lib.descriptors, lib.points, lib.view_of, lib.view_entry,
                      None, np.zeros((3, COLOUR_BINS)))
    rng = np.random.default_rng(0)
    with pytest.raises(LibraryError, match="colour histogram"):
        ObjectLibrary.from_features([(ENTRIES[0], _view(rng), np.full((20, 3), np.nan),
                                      np.full(COLOUR_BINS, 2.0))])
    with pytest.raises(Exception, match="min_colour_inliers"):
        RecognitionConfig(min_colour_inliers=2)


def test_the_shipped_library_has_a_colour_histogram_per_view() -> None:
    from pipeline.perception.recognition import default_library

    lib = default_library()
    assert lib.colours is not None and lib.colours.shape == (lib.view_count, COLOUR_BINS)
    assert np.allclose(lib.colours.sum(axis=1), 1.0, atol=1e-3)
