"""Clustering the points above the table into object candidates.

- :func:`connected_components`: labels of an undirected graph given as edge arrays
  (``scipy.sparse.csgraph``);
- :func:`euclidean_clusters`: Euclidean clustering on a voxel grid: points are binned into
  cubes of ``voxel_m``; two occupied voxels whose centres are at most
  ``cluster_distance_m`` apart are connected (the offsets are enumerated once, the
  neighbours found by one binary search of the sorted voxel codes); a cluster is a connected
  component. It is PCL's ``EuclideanClusterExtraction`` up to the voxel quantisation;
- :func:`depth_edge_parts`: in an organised cloud, the parts of a cluster that are
  connected in the image without crossing a depth discontinuity (neighbouring pixels
  farther apart along the ray than ``depth_jump_m`` plus 2 % of the depth).

Each returns labels; the caller (:mod:`pipeline.perception.perceiver`) decides what a
cluster becomes and records what it drops and why.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np
from scipy.sparse import csgraph, csr_matrix

from pipeline.perception.geometry import column_range

__all__ = ["connected_components", "depth_edge_components", "depth_edge_parts",
           "euclidean_clusters", "relabel"]


def connected_components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Component label (the smallest node index of its component) of each of ``n`` nodes,
    for the undirected edges ``(u[k], v[k])`` (``scipy.sparse.csgraph``; a small graph,
    at most :data:`SMALL_GRAPH` nodes, by a union-find in Python, which is cheaper than
    building a sparse matrix)."""
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    u = np.asarray(u, dtype=np.int64)
    v = np.asarray(v, dtype=np.int64)
    if n <= SMALL_GRAPH:
        return _small_components(n, u.tolist(), v.tolist())
    if len(u) > 1 and bool(np.any(u[1:] < u[:-1])):
        order = np.argsort(u, kind="stable")
        u, v = u[order], v[order]
    # the compressed rows straight from the sorted edges (no COO conversion, no casts)
    itype = np.int32 if max(n, len(u)) < 2**31 - 1 else np.int64
    indptr = np.zeros(n + 1, dtype=itype)
    np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
    graph = csr_matrix((np.ones(len(u)), v.astype(itype), indptr), shape=(n, n))
    # weakly connected components of the directed edges: those of the undirected graph,
    # without building its symmetric matrix
    k, lab = csgraph.connected_components(graph, directed=True, connection="weak")
    # the components are numbered in order of their smallest node
    first = np.full(k, n, dtype=np.int64)
    np.minimum.at(first, lab, np.arange(n, dtype=np.int64))
    return first[lab]


SMALL_GRAPH = 64
"""Graphs of at most this many nodes are labelled by :func:`_small_components`."""


def _small_components(n: int, u: list[int], v: list[int]) -> np.ndarray:
    """:func:`connected_components` by union-find (the root of a union is the smaller
    node, so every root is its component's smallest node)."""
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in zip(u, v, strict=True):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    return np.array([root(i) for i in range(n)], dtype=np.int64)


def relabel(labels: np.ndarray, valid: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Consecutive labels ``0..k-1`` in order of first appearance (``-1`` where not
    ``valid``) and ``k``."""
    lab = np.asarray(labels)
    out = np.full(lab.shape, -1, dtype=np.int64)
    sel = np.ones(lab.shape, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    if not sel.any():
        return out, 0
    uniq, first, inv = np.unique(lab[sel], return_index=True, return_inverse=True)
    rank = np.empty(len(uniq), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(uniq))
    out[sel] = rank[inv]
    return out, len(uniq)


@lru_cache(maxsize=8)
def _offsets(voxel_m: float, distance_m: float) -> np.ndarray:
    r = int(np.ceil(distance_m / voxel_m))
    rng = np.arange(-r, r + 1)
    g = np.stack(np.meshgrid(rng, rng, rng, indexing="ij"), axis=-1).reshape(-1, 3)
    near = np.linalg.norm(g, axis=1) * voxel_m <= distance_m + 1e-9
    g = g[near]
    # half of the neighbourhood (lexicographically positive): each edge once
    pos = (g[:, 0] > 0) | ((g[:, 0] == 0) & (g[:, 1] > 0)) | (
        (g[:, 0] == 0) & (g[:, 1] == 0) & (g[:, 2] > 0))
    out = g[pos]
    out.flags.writeable = False
    return out


def euclidean_clusters(points: np.ndarray, voxel_m: float, distance_m: float,
                       ) -> tuple[np.ndarray, int]:
    """``(labels, k)``: cluster ``0..k-1`` of each point (N, 3), by the voxel-grid
    Euclidean clustering of the module docstring; clusters are numbered in order of
    their first point.

    The occupied voxels are the distinct codes of one sort; when the grid around the
    points is small (at most :data:`LOOKUP_CELLS_PER_POINT` cells per point) a voxel's
    number and its neighbours are read from a lookup table of every cell, else found by
    binary search of the sorted codes (the same voxels and edges either way)."""
    src = np.asarray(points).reshape(-1, 3)
    if not np.issubdtype(src.dtype, np.floating):
        src = src.astype(np.float64)
    n = len(src)
    if n == 0:
        return np.zeros(0, dtype=np.int64), 0
    r = int(np.ceil(distance_m / voxel_m))
    # the grid's corners from the points' extremes (floor of a quotient is monotonic;
    # float32 extremes are those of the float64 copy: the conversion is exact)
    plo, phi = column_range(src)
    plo, phi = plo.astype(np.float64), phi.astype(np.float64)
    lo, hi = np.floor(plo / voxel_m), np.floor(phi / voxel_m)
    dims = (hi - lo).astype(np.int64) + 2 * r + 1
    cells = int(np.prod(dims))
    ctype = np.int32 if cells < 2**31 else np.int64  # codes as narrow as they fit
    codes: np.ndarray = np.empty(0, dtype=ctype)
    for k in range(3):  # (i d1 + j) d2 + k, coordinate by coordinate (contiguous)
        f = src[:, k].astype(np.float64)
        f /= voxel_m
        np.floor(f, out=f)
        f -= lo[k] - r
        c: np.ndarray = f.astype(ctype)
        if k == 0:
            codes = c
        else:
            np.multiply(codes, ctype(dims[k]), out=codes)
            np.add(codes, c, out=codes)
    srt = np.sort(codes)
    new = np.ones(len(srt), dtype=bool)
    np.not_equal(srt[1:], srt[:-1], out=new[1:])
    vox = srt[new]  # the occupied voxels' codes, ascending
    nv = len(vox)
    offs = _offsets(voxel_m, distance_m)
    oc = ((offs[:, 0] * dims[1] + offs[:, 1]) * dims[2] + offs[:, 2]).astype(ctype)
    # each voxel's neighbours (voxel-major: the edges come sorted by their first voxel);
    # the padding of r cells keeps every neighbour's code inside the grid
    target = (vox[:, None] + oc[None, :]).reshape(-1)
    if cells <= max(LOOKUP_MIN_CELLS, LOOKUP_CELLS_PER_POINT * n) \
            and cells <= LOOKUP_MAX_CELLS:
        ltype = np.int16 if nv < 2**15 else np.int32
        lut = np.full(cells, -1, dtype=ltype)
        lut[vox] = np.arange(nv, dtype=ltype)
        inv = lut[codes]
        nb = lut[target]
        hit = np.flatnonzero(nb >= 0)
        v = nb[hit]
    else:
        inv = np.searchsorted(vox, codes)
        pos = np.minimum(np.searchsorted(vox, target), nv - 1)
        hit = np.flatnonzero(vox[pos] == target)
        v = pos[hit]
    u = hit // len(oc)
    vlab = connected_components(nv, u, v)
    # relabel(vlab[inv]) at the voxels' level: a cluster's rank is that of its first
    # point (the first point of each voxel, then of each component)
    first = np.full(nv, n, dtype=np.int64)
    np.minimum.at(first, inv, np.arange(n, dtype=np.int64))
    comp_first = np.full(nv, n, dtype=np.int64)
    np.minimum.at(comp_first, vlab, first)
    roots = np.flatnonzero(comp_first < n)
    rank = np.empty(nv, dtype=np.int64)
    rank[roots[np.argsort(comp_first[roots], kind="stable")]] = np.arange(len(roots))
    return rank[vlab[inv]], len(roots)


LOOKUP_CELLS_PER_POINT = 128
"""Voxel clustering uses a lookup table of the grid's cells when there are at most this
many cells per point (or :data:`LOOKUP_MIN_CELLS`), and never more than
:data:`LOOKUP_MAX_CELLS` (32 MB of int32): filling a cell costs far less than a binary
search (table tops of 20,000 to 80,000 points span 0.2 to 6 million cells of 5 mm)."""
LOOKUP_MIN_CELLS = 1 << 20
LOOKUP_MAX_CELLS = 1 << 23


def depth_edge_parts(pixels: np.ndarray, depth_m: np.ndarray, jump_m: float,
                     ) -> tuple[np.ndarray, int]:
    """``(labels, k)``: the parts of a set of pixels (flat indices into ``depth_m``, an
    ``(H, W)`` depth image) connected through 4-neighbours whose depths differ by at most
    ``jump_m + 0.02 * depth``."""
    pix = np.asarray(pixels, dtype=np.int64)
    if len(pix) == 0:
        return np.zeros(0, dtype=np.int64), 0
    order = np.argsort(pix, kind="stable")
    comp = depth_edge_components(pix[order], np.zeros(len(pix), np.int64), depth_m, jump_m)
    lab = np.empty(len(pix), dtype=np.int64)
    lab[order] = comp
    return relabel(lab)


def depth_edge_components(pixels: np.ndarray, group: np.ndarray, depth_m: np.ndarray,
                          jump_m: float) -> np.ndarray:
    """The parts of :func:`depth_edge_parts` of several clusters at once: ``pixels``
    flat indices, ``group`` the cluster of each (neighbours in different clusters are not
    connected); a component label per pixel (the labels of different clusters differ;
    :func:`relabel` of a cluster's labels gives its :func:`depth_edge_parts`).

    The graph of the pixels and their 4-neighbour edges is drawn as an image of twice the
    resolution (a pixel at ``(2y, 2x)``, the edge to its right neighbour at ``(2y, 2x+1)``,
    to the one below at ``(2y+1, 2x)``), whose 4-connected components (OpenCV) are the
    graph's: one pass over the pixels' bounding box."""
    spix = np.asarray(pixels, dtype=np.int64)
    grp = np.asarray(group, dtype=np.int64)
    if len(spix) == 0:
        return np.zeros(0, dtype=np.int64)
    w = depth_m.shape[1]
    ys = spix // w
    xs = spix - ys * w
    y0, y1, x0, x1 = int(ys.min()), int(ys.max()) + 1, int(xs.min()), int(xs.max()) + 1
    bh, bw = y1 - y0, x1 - x0
    ys -= y0
    xs -= x0
    g = np.full((bh, bw), -1, dtype=np.int32 if len(grp) < 2**31 else np.int64)
    at = ys * bw
    at += xs
    g.reshape(-1)[at] = grp
    z = np.asarray(depth_m, dtype=np.float32)[y0:y1, x0:x1]
    tol = np.float32(jump_m)
    graph = np.zeros((2 * bh - 1, 2 * bw - 1), dtype=np.uint8)
    occ = g >= 0
    graph[::2, ::2] = occ
    with np.errstate(invalid="ignore"):
        za, zb = z[:, :-1], z[:, 1:]
        graph[::2, 1::2] = (occ[:, :-1] & (g[:, :-1] == g[:, 1:])
                            & (np.abs(za - zb) <= tol + np.float32(0.02) * np.minimum(za, zb)))
        za, zb = z[:-1], z[1:]
        graph[1::2, ::2] = (occ[:-1] & (g[:-1] == g[1:])
                            & (np.abs(za - zb) <= tol + np.float32(0.02) * np.minimum(za, zb)))
    _, lab = cv2.connectedComponents(graph, connectivity=4, ltype=cv2.CV_32S)
    at = ys * (2 * (2 * bw - 1))  # the pixel (y, x) at (2y, 2x) of the graph's image
    at += 2 * xs
    return lab.reshape(-1)[at].astype(np.int64)
