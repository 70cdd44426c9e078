"""An object's pixel mask in the organised image, with the holes of its depth filled.

Dark, shiny or grazing surfaces return no depth reading over part of an object; those
pixels belong to no point, but they are the object's in the image: the pixels inside the
convex hull of its pixels that have no reading join its mask (pixels with a reading keep
the object they belong to).
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["fill_dropouts", "fill_dropouts_idx"]


def fill_dropouts(mask: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """An object's pixel mask with the holes of its depth filled: the pixels inside the
    convex hull of its pixels that have no depth reading (dark, shiny or grazing surfaces
    return none) join it; pixels with a reading keep the object they belong to."""
    out, _ = fill_dropouts_idx(np.flatnonzero(mask), depth)
    return out.reshape(mask.shape)


def fill_dropouts_idx(pixels: np.ndarray, depth: np.ndarray,
                      ) -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """:func:`fill_dropouts` of the mask of ``pixels`` (flat indices into the ``(H, W)``
    ``depth``): ``(mask (H, W) bool, (y0, y1, x0, x1))``, the box that holds it (only that
    box of the image is touched)."""
    h, w = depth.shape
    out = np.zeros((h, w), dtype=bool)
    pix = np.asarray(pixels, dtype=np.int64).reshape(-1)
    if len(pix) == 0:
        return out, (0, 0, 0, 0)
    if len(pix) > 1 and bool(np.any(pix[1:] < pix[:-1])):
        pix = np.sort(pix)  # raster order (a mask is a set of pixels)
    out.reshape(-1)[pix] = True
    ys = pix // w
    xs = pix - ys * w
    # each row's first and last pixel, from where the row changes in raster order
    change = np.flatnonzero(ys[1:] != ys[:-1]) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change - 1, [len(pix) - 1]])
    rows, first, last = ys[starts], xs[starts], xs[stops]
    y0, y1, x0, x1 = int(rows[0]), int(rows[-1]) + 1, int(first.min()), int(last.max()) + 1
    sub = out[y0:y1, x0:x1]
    # the convex hull of the pixels is that of each row's first and last pixel
    m = len(rows)
    ends = np.empty((2 * m, 2), dtype=np.int32)
    ends[:m, 0], ends[m:, 0] = first - x0, last - x0
    ends[:m, 1] = ends[m:, 1] = rows - y0
    hull = cv2.convexHull(ends.reshape(-1, 1, 2))
    filled = np.zeros(sub.shape, np.uint8)
    cv2.fillConvexPoly(filled, hull, 1)
    holes = ~np.isfinite(depth[y0:y1, x0:x1])
    holes &= filled.view(bool)
    sub |= holes
    return out, (y0, y1, x0, x1)
