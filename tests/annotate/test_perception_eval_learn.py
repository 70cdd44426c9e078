"""``kejia objects learn``'s library: deterministic, and the shipped file is its output."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from annotate.perception_eval import learn_library
from pipeline.perception.library import ObjectLibrary
from pipeline.perception.recognition import LIBRARY_RESOURCE
from sim import CATALOGUE
from sim.learning import LearningParams
from tests.conftest import REPO

CATALOGUE_NAMES = tuple(CATALOGUE)


@pytest.mark.slow
def test_learning_a_small_library_is_deterministic() -> None:
    params = LearningParams(instances_per_object=2, seed=3, focal_px=(400.0, 500.0))
    a = learn_library(params, ["pretz", "coke"]).dumps()
    b = learn_library(params, ["pretz", "coke"]).dumps()
    assert a == b
    lib = ObjectLibrary.loads(a)
    assert lib.names == ("pretz", "coke") and lib.view_count == 4


def _views_of(lib: ObjectLibrary, name: str) -> list[tuple[bytes, bytes]]:
    """Each learning view of ``name``: its descriptors', keypoints' and object points' bytes,
    in order."""
    k = lib.index(name)
    out = []
    for view in np.flatnonzero(lib.view_entry == k):
        rows = lib.view_of == view
        out.append((lib.descriptors[rows].tobytes(), lib.points[rows].tobytes(),
                    lib.object_points[rows].tobytes()))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", [CATALOGUE_NAMES[0], CATALOGUE_NAMES[-1]])
def test_the_shipped_library_is_what_the_command_builds(name: str) -> None:
    """``kejia objects learn`` with its defaults rebuilds the shipped file; every view is
    seeded by (seed, catalogue index, view), so rebuilding one object's views gives that
    object's part of the file. Two objects stand for the 25 (all 800 views take minutes;
    ``cmp`` of a full rebuild is the documented check). Rendered pixels may differ in the
    last float bit on another CPU: then the keypoints must still be the same, and most
    descriptor bytes."""
    shipped = ObjectLibrary.loads((REPO / "pipeline" / "perception" / LIBRARY_RESOURCE)
                                  .read_bytes())
    assert shipped.names == CATALOGUE_NAMES
    rebuilt = learn_library(None, [name])
    assert rebuilt.entries == (shipped.entry(name),)
    got, want = _views_of(rebuilt, name), _views_of(shipped, name)
    if got == want:
        return   # byte for byte: the machine's floating-point paths are the shipped file's
    warnings.warn(f"{name}: the rebuilt views are not the shipped file's bytes (another "
                  "CPU's floating-point paths?); checking that they are close", stacklevel=1)
    # On a CPU whose vector paths round differently (seen on an AVX-512 host against the
    # file built on another), the renderer's last float bits change: a keypoint now and
    # then takes the place of another among a view's 60 strongest. Then every view must
    # still have its 60 keypoints, at least two thirds of the views exactly the same
    # ones (amsa 23 of 32, tomato sauce 28), and 80 % of the descriptor bytes must be
    # equal (89 %, 99 %). A change of seeds, renderer or keypoint selection moves
    # (nearly) every view's keypoints and fails here.
    assert len(got) == len(want)
    assert all(len(g[1]) == len(w[1]) for g, w in zip(got, want, strict=True))
    same = sum(g[1] == w[1] for g, w in zip(got, want, strict=True))
    assert same * 3 >= 2 * len(want), (same, len(want))
    a = np.frombuffer(b"".join(v[0] for v in got), np.uint8)
    b = np.frombuffer(b"".join(v[0] for v in want), np.uint8)
    assert float(np.mean(a == b)) >= 0.8
