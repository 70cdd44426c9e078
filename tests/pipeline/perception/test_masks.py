from __future__ import annotations

import numpy as np

from pipeline.perception.masks import fill_dropouts, fill_dropouts_idx


def test_dropouts_inside_the_outline_join_the_mask() -> None:
    depth = np.full((12, 14), 1.0, np.float32)
    mask = np.zeros((12, 14), bool)
    mask[2:9, 3:10] = True
    mask[4:7, 5:8] = False  # a hole in the object's pixels ...
    depth[4:6, 5:8] = np.nan  # ... two rows of it without a reading
    depth[0, 0] = depth[11, 13] = np.nan  # no reading, outside the outline
    out = fill_dropouts(mask, depth)
    expect = mask.copy()
    expect[4:6, 5:8] = True
    assert np.array_equal(out, expect)  # the hole's row with a reading stays out


def test_dropouts_of_unsorted_repeated_pixels() -> None:
    rng = np.random.default_rng(6)
    depth = rng.uniform(0.5, 2, (20, 30)).astype(np.float32)
    depth[rng.random((20, 30)) < 0.3] = np.nan
    pix = rng.choice(600, 120, replace=False)
    ref, box = fill_dropouts_idx(np.sort(pix), depth)
    out, box2 = fill_dropouts_idx(np.concatenate([pix[::-1], pix[:10]]), depth)
    assert np.array_equal(out, ref) and box == box2
    ys, xs = np.divmod(pix, 30)
    assert box == (ys.min(), ys.max() + 1, xs.min(), xs.max() + 1)
    assert fill_dropouts_idx(np.zeros(0, np.int64), depth)[0].sum() == 0
