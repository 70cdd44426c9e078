"""A coarse index of an object library's descriptors: the first, approximate pass of matching.

Recognition needs, for every query descriptor, its nearest descriptor in each library object
(the object-wise ratio test, ``recognition.py``). Comparing a query with the whole library
costs a matrix product with every library descriptor; :class:`CoarseIndex` is an *inverted
file* (Sivic & Zisserman 2003; Jegou et al. 2011): the library's descriptors are
partitioned into ``cells`` cells around centres, and a query descriptor is compared only
with the descriptors of its ``probes`` nearest cells. What it returns is, per query
descriptor and object, the smallest squared distance among the probed descriptors (an upper
bound of the true nearest distance; ``inf`` for an object with none there); recognition
then recomputes the few best candidate objects exactly.

Everything is exact integer arithmetic in float32 (SIFT descriptors are integers in
[0, 255]; every partial sum stays below 2**24) and every choice is seeded or broken by
index, so the index, and what it returns, are the same bytes on every run and machine:

- the initial centres are ``cells`` library descriptors drawn by NumPy's PCG64 generator
  seeded with ``seed`` (portable across platforms);
- each of ``iterations`` Lloyd steps moves a centre to the *rounded* mean of its cell
  (integers again), then every descriptor goes to its nearest centre (ties: the lower
  index);
- a query's cells are its ``probes`` nearest centres (ties: the lower index).

Defaults (``recognition.RecognitionConfig``): 64 cells, 1 Lloyd step, 8 probes: an
eighth of the library is compared with each query descriptor. Building the index of the
shipped library (45,819 descriptors) costs two distance passes of the library against 64
centres, once per library object (:meth:`ObjectLibrary.coarse_index` caches it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CoarseIndex", "build_index", "dot", "dot_t"]


def dot_t(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b.T`` in float32 (``(m, d)`` and ``(n, d)``), exact on integer descriptors.

    Products of 16 rows or more go through OpenCV's ``gemm``, not NumPy's BLAS: OpenBLAS
    spreads products above about 10**6 multiply-adds over its threads, whose spinning costs
    up to a hundred times the product's CPU time on a loaded machine, and OpenCV's
    single-threaded kernel does not. Fewer rows (where OpenCV's kernel is slow) go through
    NumPy in column blocks small enough (at most 2**19 multiply-adds) for OpenBLAS to stay
    on one thread. On SIFT's integer descriptors every partial sum is an exact integer, so
    the result is the same bytes whatever the kernel."""
    return _gemm(a, b, transposed=True)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` in float32 (``(m, d)`` and ``(d, n)``; see :func:`dot_t`)."""
    return _gemm(a, b, transposed=False)


_SMALL_ROWS = 16
_ONE_THREAD_MADDS = 1 << 19


def _gemm(a: np.ndarray, b: np.ndarray, transposed: bool) -> np.ndarray:
    m, k = a.shape
    n = b.shape[0] if transposed else b.shape[1]
    if m == 0 or n == 0:
        return np.zeros((m, n), np.float32)
    if m < _SMALL_ROWS:
        step = max(1, _ONE_THREAD_MADDS // max(1, m * k))
        out = np.empty((m, n), np.float32)
        for s in range(0, n, step):
            part = b[s:s + step].T if transposed else b[:, s:s + step]
            np.matmul(a, part, out=out[:, s:s + step])
        return out
    import cv2

    return np.asarray(cv2.gemm(np.ascontiguousarray(a, np.float32),  # type: ignore[call-overload]
                               np.ascontiguousarray(b, np.float32), 1.0, None, 0.0,
                               flags=cv2.GEMM_2_T if transposed else 0))


@dataclass(frozen=True, slots=True, eq=False)
class CoarseIndex:
    """The cells of a library's descriptors (see the module docstring).

    ``centres`` ``(C, 128)`` float32 (integers), ``centre_norms`` their squared norms;
    ``members`` the library indices sorted by cell (then by index, so by object within a
    cell), cell ``c`` holding ``members[bounds[c]:bounds[c + 1]]``; ``cell_blocks`` each
    cell's ``(129, m)`` float32 block: its descriptors transposed and times -2, then a
    row of their squared norms (a query ``[q, 1]`` times it is ``|l|^2 - 2 q.l``, exact:
    every partial sum is an integer of magnitude below 2**24); ``cell_norms`` the members'
    squared norms, ``cell_entries`` their objects.
    """

    centres: np.ndarray
    centre_norms: np.ndarray
    members: np.ndarray
    bounds: np.ndarray
    cell_blocks: tuple[np.ndarray, ...]
    cell_norms: np.ndarray
    cell_entries: np.ndarray
    entries: int
    segments: tuple[tuple[np.ndarray, np.ndarray], ...]
    """Per cell: where each object's members start within the cell, and which objects."""

    @property
    def cells(self) -> int:
        return len(self.centres)

    def probe(self, query: np.ndarray, probes: int) -> np.ndarray:
        """The ``probes`` nearest cells of each query descriptor (``(Q, P)``, nearest first,
        ties by index); ``query`` ``(Q, 128)`` float32."""
        p = min(probes, self.cells)
        g = dot_t(query, self.centres)
        g *= np.float32(-2.0)
        g += self.centre_norms[None, :]
        return np.argsort(g, axis=1, kind="stable")[:, :p]

    def per_entry(self, query: np.ndarray, query_norms: np.ndarray, probes: int,
                  excluded: np.ndarray | None = None) -> np.ndarray:
        """``(Q, E)`` float32: per query descriptor and object, the smallest squared distance
        to the object's descriptors in the query's probed cells (``inf``: none there).
        ``excluded`` (bool per library descriptor) leaves descriptors out."""
        n = len(query)
        out = np.full((n, self.entries), np.inf, np.float32)
        if n == 0 or self.cells == 0:
            return out
        cells = self.probe(query, probes)
        augmented = np.empty((n, query.shape[1] + 1), np.float32)
        augmented[:, :-1] = query
        augmented[:, -1] = 1.0
        flat = cells.ravel()
        order = np.argsort(flat, kind="stable")
        rows_by_cell = (order // cells.shape[1]).astype(np.intp)
        starts = np.searchsorted(flat[order], np.arange(self.cells + 1))
        for c in np.flatnonzero(np.diff(starts)):
            lo, hi = int(self.bounds[c]), int(self.bounds[c + 1])
            if hi == lo:
                continue
            rows = rows_by_cell[starts[c]:starts[c + 1]]
            g = dot(augmented[rows], self.cell_blocks[c])
            if excluded is not None:
                g[:, excluded[self.members[lo:hi]]] = np.inf
            seg, cols = self.segments[c]
            mins = np.minimum.reduceat(g, seg, axis=1)
            mins += query_norms[rows, None]
            sel = rows[:, None], cols[None, :]
            out[sel] = np.minimum(out[sel], mins)
        return out


def build_index(descriptors: np.ndarray, entry_of: np.ndarray, entries: int, cells: int,
                iterations: int = 1, seed: int = 0) -> CoarseIndex:
    """The inverted file of ``descriptors`` (``(N, 128)`` float32 integers, grouped by
    object; ``entry_of`` each one's object among ``entries``) with at most ``cells`` cells
    (see the module docstring)."""
    d = np.ascontiguousarray(descriptors, np.float32)
    n = len(d)
    c = max(0, min(int(cells), n))
    if c == 0:
        empty = np.zeros(0, np.intp)
        dim = d.shape[1] if d.ndim == 2 else 128
        return CoarseIndex(np.zeros((0, dim), np.float32), np.zeros(0, np.float32), empty,
                           np.zeros(1, np.intp), (), np.zeros(0, np.float32), empty, entries,
                           ())
    rng = np.random.Generator(np.random.PCG64(seed))
    centres = d[np.sort(rng.choice(n, c, replace=False))].copy()
    assign = _assign(d, centres)
    for _ in range(max(0, int(iterations))):
        counts = np.bincount(assign, minlength=c)
        filled = np.flatnonzero(counts)
        if n < 65793:  # float32 sums of integers below 2**24 are exact
            onehot = np.zeros((c, n), np.float32)
            onehot[assign, np.arange(n)] = 1.0
            sums = dot(onehot, d)[filled]
        else:
            sums = np.zeros((c, d.shape[1]))
            np.add.at(sums, assign, d)
            sums = sums[filled]
        centres[filled] = np.rint(sums / counts[filled, None]).astype(np.float32)
        assign = _assign(d, centres)
    members = np.argsort(assign, kind="stable").astype(np.intp)  # by cell, then by index
    bounds = np.searchsorted(assign[members], np.arange(c + 1)).astype(np.intp)
    cell_e = np.asarray(entry_of, np.intp)[members]
    norms = np.einsum("ij,ij->i", d, d)[members]
    blocks, segments = [], []
    for k in range(c):
        lo, hi = int(bounds[k]), int(bounds[k + 1])
        block = np.empty((d.shape[1] + 1, hi - lo), np.float32)
        block[:-1] = d[members[lo:hi]].T * np.float32(-2.0)
        block[-1] = norms[lo:hi]
        blocks.append(block)
        ent = cell_e[lo:hi]
        seg = np.flatnonzero(np.concatenate(([True], ent[1:] != ent[:-1]))) if len(ent) \
            else np.zeros(0, np.intp)
        segments.append((seg, ent[seg]))
    return CoarseIndex(centres, np.einsum("ij,ij->i", centres, centres), members, bounds,
                       tuple(blocks), norms, cell_e, entries, tuple(segments))


def _assign(d: np.ndarray, centres: np.ndarray, chunk: int = 8192) -> np.ndarray:
    """The nearest centre of each descriptor (ties: the lower index)."""
    cn = np.einsum("ij,ij->i", centres, centres)
    out = np.empty(len(d), np.intp)
    for s in range(0, len(d), chunk):
        g = dot_t(d[s:s + chunk], centres)
        g *= np.float32(-2.0)
        g += cn[None, :]
        out[s:s + chunk] = np.argmin(g, axis=1)
    return out
