"""Object ids: the paper's numbering, and keeping ids across frames of a static scene.

:func:`paper_order` numbers objects as the paper's Table 1 does: rows from the back to
the front, left to right within a row, and within a stack from the top down. A *row* is
a group of objects whose boxes overlap in depth (x), joined transitively; rows are
ordered by their mean depth, farthest first. Within a row, objects whose footprints
overlap (a stack) form a *column*; columns go by decreasing y (REP 103: y points left),
objects in a column by decreasing height.

:class:`Tracker` keeps, for a static scene, each object's id and recognition from frame
to frame: a new object (cluster) takes the id of the track whose centroid is within
``track_distance_m`` and whose extents differ by less than ``track_size_change``
(a fraction), nearest first; recognition then runs only for the objects that matched no
track (new or changed). The ids of the first frame follow :func:`paper_order`; objects
that appear later take the next free ids in the same order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from pipeline.perception.segment import connected_components

__all__ = ["Track", "Tracker", "paper_order"]


def paper_order(centers: np.ndarray, sizes: np.ndarray) -> list[int]:
    """Indices of the boxes (``centers``, ``sizes``: (N, 3)) in the paper's order."""
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
    s = np.asarray(sizes, dtype=np.float64).reshape(-1, 3)
    n = len(c)
    if n == 0:
        return []
    lo, hi = c - s / 2, c + s / 2
    iu, ju = np.triu_indices(n, 1)
    ov = np.minimum(hi[iu], hi[ju]) - np.maximum(lo[iu], lo[ju]) > 0  # (pairs, 3)
    rows = connected_components(n, iu[ov[:, 0]], ju[ov[:, 0]])
    stack = ov[:, 0] & ov[:, 1]
    cols = connected_components(n, iu[stack], ju[stack])
    row_ids = np.unique(rows)
    row_depth = {int(r): float(c[rows == r, 0].mean()) for r in row_ids}
    col_y = {int(k): float(c[cols == k, 1].mean()) for k in np.unique(cols)}
    keys = [(-row_depth[int(rows[i])], -col_y[int(cols[i])], -c[i, 2], i) for i in range(n)]
    return [k[-1] for k in sorted(keys)]


@dataclass(slots=True)
class Track:
    """An object seen in earlier frames: its id, last box, what recognition said of it
    (kept until the object changes) and the frames since it was last seen."""

    id: int
    center: np.ndarray
    size: np.ndarray
    name: str
    categories: tuple[str, ...]
    confidence: float
    recognition: object = None
    missed: int = 0
    parent: tuple[np.ndarray, np.ndarray] | None = None
    """The box of the cluster it was split from (a stack), or ``None``."""
    support_z: float = 0.0
    """The height it stands on (for a stack's upper part: where the stack was cut)."""


@dataclass(slots=True)
class Tracker:
    """Tracks of a static scene (see the module docstring); ``max_missed`` frames without
    a match drop a track."""

    distance_m: float
    size_change: float
    max_missed: int = 3
    tracks: list[Track] = field(default_factory=list)

    def match(self, centers: np.ndarray, sizes: np.ndarray) -> list[Track | None]:
        """For each new box the track it continues (or ``None``): greedy, nearest pair
        first, each track at most once."""
        c = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
        s = np.asarray(sizes, dtype=np.float64).reshape(-1, 3)
        out: list[Track | None] = [None] * len(c)
        if not self.tracks or not len(c):
            return out
        tc = np.array([t.center for t in self.tracks])
        ts = np.array([t.size for t in self.tracks])
        dist = np.linalg.norm(c[:, None] - tc[None], axis=2)
        change = np.max(np.abs(s[:, None] - ts[None]) / np.maximum(ts[None], 1e-3), axis=2)
        ok = (dist <= self.distance_m) & (change <= self.size_change)
        pairs = sorted(zip(dist[ok].tolist(), *np.nonzero(ok), strict=True))
        used_new: set[int] = set()
        used_old: set[int] = set()
        for _, i, j in pairs:
            if int(i) in used_new or int(j) in used_old:
                continue
            used_new.add(int(i))
            used_old.add(int(j))
            out[int(i)] = self.tracks[int(j)]
        return out

    def match_parent(self, center: np.ndarray, size: np.ndarray) -> list[Track]:
        """The tracks split from a cluster whose box matches this one (a stack seen again
        whole), highest first; empty when there are none."""
        out = []
        for t in self.tracks:
            if t.parent is None:
                continue
            pc, ps = t.parent
            change = np.max(np.abs(np.asarray(size) - ps) / np.maximum(ps, 1e-3))
            if (np.linalg.norm(np.asarray(center) - pc) <= self.distance_m
                    and change <= self.size_change):
                out.append(t)
        return sorted(out, key=lambda t: -t.support_z)

    def next_ids(self, count: int) -> list[int]:
        start = max((t.id for t in self.tracks), default=0) + 1
        return list(range(start, start + count))

    def update(self, seen: Sequence[Track]) -> None:
        """Replace the tracks by ``seen`` (this frame's objects) plus the unseen tracks
        that have not been missed too often."""
        ids = {t.id for t in seen}
        kept = []
        for t in self.tracks:
            if t.id in ids:
                continue
            t.missed += 1
            if t.missed <= self.max_missed:
                kept.append(t)
        for t in seen:
            t.missed = 0
        self.tracks = sorted([*seen, *kept], key=lambda t: t.id)
