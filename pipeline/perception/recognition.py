"""Object recognition: an object's image region against the object library (Sect. 3.2).

The paper applies SURF matching against the stored features to each segmented piece, takes
the object with the highest match above a threshold, and then drops recognitions whose size
differs too much from the object's. Here (SIFT stands in for SURF):

1. **Features**: SIFT keypoints inside the object's mask
   (:func:`~pipeline.perception.features.extract_features`).
2. **Matching**: per query descriptor, the nearest descriptor of each library object. A
   first, approximate pass goes through the library's coarse index
   (:mod:`pipeline.perception.index`: the query descriptor against the descriptors of
   its nearest cells only); the candidates with the most votes (step 3) are then
   recomputed exactly (the query against all of their descriptors) until the best
   ``candidates`` are all exact. Float32 products, exact on SIFT's integer descriptors,
   and seeded or index-ordered choices: bit-reproducible. ``index_probes=0`` compares
   every query descriptor with every library descriptor (exhaustive).
3. **Ratio test** (Lowe): a query descriptor votes for the object of its nearest
   neighbour when that distance is below ``ratio`` times the distance to the nearest
   descriptor of any *other* object. (A plain second-nearest test would reject most good
   matches: the library holds many views of each object, so the second-nearest descriptor
   is usually the same feature in a neighbouring view.)
4. **Geometric verification**: for the ``candidates`` objects with the most votes, the
   votes are grouped by library view and, for the ``views_per_candidate`` views with the
   most, a RANSAC homography (OpenCV, deterministic) maps the view's keypoints onto the
   query's; the object's score is the largest number of inliers (counted once per query
   keypoint and per library keypoint). Mirrored homographies are refused (print is never
   seen mirrored). When the library knows each keypoint's point on the object (views
   rendered with their object-frame points) and the query's camera intrinsics are given,
   the candidate is also verified by its **3D pose**: every query descriptor is matched
   against the nearest descriptor among *all* the object's views (a partly hidden or
   curved object pools its evidence across views), and a RANSAC PnP (OpenCV EPnP,
   deterministic, the same iterations and threshold) fits the object's pose to these
   2D-3D correspondences; its inliers (in front of the camera, counted once per query
   keypoint and per 2 mm of the object's surface) score the object when they are more than
   the best homography's. A pose has 6 degrees of freedom where a homography has 8, and it
   fits a cylinder's curved label as well as a box's face.
   Only a candidate's voters can pass these ratio tests, so its score is at most its
   votes: verification matches the voters only, and stops at a candidate with fewer votes
   than the second best score so far (it could be neither best nor runner-up).
5. **Decision**: the object with the highest score names the region when the score is at
   least ``min_inliers``. A weaker score, from ``min_colour_inliers`` up, names it only
   when a second, independent cue confirms it: the candidate is strictly ahead of the
   runner-up and it is the library object whose learning views' colours
   (:mod:`pipeline.perception.colour`) are nearest to the region's. Colour never names a
   region alone; otherwise the region stays unknown (``name is None``).
6. **Size filter** (the paper's false-positive filter): with the measured box of the region
   (``measured_size_m``, metres, from the point cloud), the recognition is dropped (name
   ``None``, ``rejected`` says why) when the box's largest extent is outside
   ``[(1 - size_tolerance) L - size_slack_m, (1 + size_tolerance) L + size_slack_m]``,
   ``L`` the library object's largest extent. Only the largest extent is compared: it does
   not depend on the object's orientation (upright, lying, turned) more than the body
   diagonal allows, and an object up to half hidden still passes.

:class:`Recognition` also reports the runner-up and its score, the votes, and why a
candidate was refused. ``docs/recognition.md`` gives the figures.
"""

from __future__ import annotations

import functools
import importlib.resources
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from pipeline.perception.colour import bhattacharyya, colour_histogram
from pipeline.perception.features import FeatureConfig, Features, extract_features
from pipeline.perception.index import dot_t
from pipeline.perception.library import LibraryEntry, LibraryError, ObjectLibrary

__all__ = [
    "LIBRARY_RESOURCE",
    "Recognition",
    "RecognitionConfig",
    "default_library",
    "recognize",
    "recognize_features",
    "size_check",
]

LIBRARY_RESOURCE = "objects.lib"
"""The shipped library of the 25 catalogue objects (package data of this package)."""

_CHUNK = 256  # query descriptors per matrix product (bounds the memory of the distances)
_POINT_MERGE_M = 0.002
"""Object points closer than this (metres) count once among a pose's inliers (the same
surface feature learnt from several views)."""

Intrinsics = tuple[float, float, float, float]
"""A camera's ``(fx, fy, cx, cy)`` in pixels."""


@dataclass(frozen=True, slots=True)
class RecognitionConfig:
    """Parameters of recognition (counts, unitless ratios, metres, pixels as stated).

    - ``ratio``: Lowe's ratio test on distances (0.8, Lowe 2004);
    - ``candidates``: objects (most votes first) that go to geometric verification;
    - ``views_per_candidate``: library views per candidate that get a RANSAC homography;
    - ``min_view_matches``: votes a view needs before a homography is fitted (>= 4);
    - ``ransac_fraction`` / ``ransac_min_px``: the RANSAC reprojection threshold, this
      fraction of the diagonal of the region's bounding box, at least ``ransac_min_px``
      pixels (3 % of the object's size in the image tolerates the bending of a cylinder's
      label between two views);
    - ``ransac_iterations``: RANSAC's iteration cap;
    - ``min_inliers``: verified matches an object needs to name the region (8: twice the
      four correspondences a homography is fitted from);
    - ``min_colour_inliers``: fewer verified matches, down to this many, name the region
      when colour confirms the candidate (see the module docstring; 5: one more than the
      four correspondences a homography is fitted from, so that at least one match is
      verified beyond a minimal fit; 0 or ``>= min_inliers``: geometry alone decides);
    - ``size_tolerance`` / ``size_slack_m``: the size filter (see the module docstring);
    - ``index_cells`` / ``index_iterations`` / ``index_probes``: the first, approximate
      pass of matching (:mod:`pipeline.perception.index`): the library's descriptors in 64
      cells (1 Lloyd step), each query descriptor compared with those of its 8 nearest
      cells; ``index_probes`` 0 (or >= ``index_cells``) compares it with all of them;
    - ``index_min_descriptors``: libraries with fewer descriptors are always matched
      exhaustively (8192: below that the index does not pay for itself);
    - ``index_min_queries``: a region with fewer descriptors is matched exhaustively too
      (32: the index costs about one small product per cell whatever the query's size,
      which the exhaustive products of so few descriptors undercut);
    - ``features``: SIFT on the query region (all keypoints).
    """

    ratio: float = 0.8
    candidates: int = 3
    views_per_candidate: int = 3
    min_view_matches: int = 6
    ransac_fraction: float = 0.03
    ransac_min_px: float = 3.0
    ransac_iterations: int = 2000
    min_inliers: int = 8
    min_colour_inliers: int = 5
    size_tolerance: float = 0.5
    size_slack_m: float = 0.02
    index_cells: int = 64
    index_iterations: int = 1
    index_probes: int = 8
    index_min_descriptors: int = 8192
    index_min_queries: int = 32
    features: FeatureConfig = field(default_factory=FeatureConfig)

    def __post_init__(self) -> None:
        if not 0 < self.ratio <= 1:
            raise LibraryError(f"RecognitionConfig.ratio must be in (0, 1], got {self.ratio}")
        if self.candidates < 1 or self.views_per_candidate < 1 or self.min_view_matches < 4:
            raise LibraryError("RecognitionConfig: candidates >= 1, views_per_candidate >= 1 "
                               "and min_view_matches >= 4 are required")
        if self.min_inliers < 4 or self.ransac_iterations < 1:
            raise LibraryError("RecognitionConfig: min_inliers >= 4 and ransac_iterations "
                               ">= 1 are required")
        if self.min_colour_inliers != 0 and self.min_colour_inliers < 4:
            raise LibraryError(f"RecognitionConfig.min_colour_inliers must be 0 (off) or "
                               f">= 4, got {self.min_colour_inliers}")
        if not 0 <= self.size_tolerance < 1 or self.size_slack_m < 0:
            raise LibraryError("RecognitionConfig: size_tolerance must be in [0, 1) and "
                               "size_slack_m >= 0")
        if self.ransac_fraction <= 0 or self.ransac_min_px <= 0:
            raise LibraryError("RecognitionConfig: the RANSAC threshold must be positive")
        if (self.index_cells < 1 or self.index_iterations < 0 or self.index_probes < 0
                or self.index_min_descriptors < 0 or self.index_min_queries < 0):
            raise LibraryError(f"RecognitionConfig: index_cells >= 1, index_iterations >= 0, "
                               f"index_probes >= 0, index_min_descriptors >= 0 and "
                               f"index_min_queries >= 0 are required, got "
                               f"{self.index_cells}, {self.index_iterations}, "
                               f"{self.index_probes}, {self.index_min_descriptors}, "
                               f"{self.index_min_queries}")


@dataclass(frozen=True, slots=True)
class Recognition:
    """What recognition made of one region.

    ``name`` is the recognised object (``None``: unknown) with its ``categories``;
    ``score`` the verified matches (homography inliers) of the best candidate, named or
    not, ``candidate`` its name; ``runner_up`` / ``runner_up_score`` the next best;
    ``rejected`` why the best candidate did not name the region (``None`` when it did);
    ``votes`` the query descriptors that passed the ratio test for the best candidate, of
    ``features`` keypoints in the region; ``colour_confirmed`` whether the name rests on
    fewer than ``min_inliers`` verified matches confirmed by colour.
    """

    name: str | None
    categories: tuple[str, ...]
    score: float
    runner_up: str | None
    runner_up_score: float
    rejected: str | None
    candidate: str | None = None
    votes: int = 0
    features: int = 0
    colour_confirmed: bool = False

    @property
    def known(self) -> bool:
        return self.name is not None


@dataclass(frozen=True, slots=True)
class _Candidate:
    entry: int
    votes: int
    score: int


def recognize(library: ObjectLibrary, image: np.ndarray, mask: np.ndarray,
              measured_size_m: tuple[float, float, float] | None = None,
              config: RecognitionConfig | None = None, *,
              camera: Intrinsics | None = None) -> Recognition:
    """Recognise the object in ``mask`` (``(H, W)`` bool) of ``image`` (``(H, W, 3)`` uint8
    RGB, e.g. the 1394 image or a crop of it) against ``library``; ``measured_size_m`` is
    the region's measured box (metres, any axis order) for the size filter, ``None`` to
    skip it; ``camera`` the image's ``(fx, fy, cx, cy)`` (pixels), which lets matches be
    verified by the object's 3D pose (``None``: by homographies only). The region's colour
    histogram goes with its features when the library has colours."""
    cfg = config or RecognitionConfig()
    feats = extract_features(image, mask, cfg.features)
    m = np.asarray(mask, dtype=bool)
    rows, cols = np.flatnonzero(m.any(axis=1)), np.flatnonzero(m.any(axis=0))
    diag = math.hypot(rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1) if len(rows) else 0.0
    colour = colour_histogram(image, m) if library.colours is not None else None
    return recognize_features(library, feats, diag, measured_size_m, cfg, camera=camera,
                              colour=colour)


def recognize_features(library: ObjectLibrary, feats: Features, region_diagonal_px: float,
                       measured_size_m: tuple[float, float, float] | None = None,
                       config: RecognitionConfig | None = None, *,
                       exclude_view: int | None = None,
                       camera: Intrinsics | None = None,
                       colour: np.ndarray | None = None) -> Recognition:
    """:func:`recognize` on features already extracted (``region_diagonal_px``: the
    diagonal of the region's bounding box, for the RANSAC threshold; ``camera`` the
    intrinsics of the features' pixel coordinates; ``colour`` the region's colour
    histogram, :func:`~pipeline.perception.colour.colour_histogram`, which may confirm a
    weak match: ``None``, or a library without colours, leaves geometry alone to decide).
    ``exclude_view`` leaves one library view out (leave-one-out evaluation without
    copying the library)."""
    cfg = config or RecognitionConfig()
    n = len(feats)
    if n == 0 or len(library) == 0:
        why = "no features in the region" if n == 0 else "the library is empty"
        return Recognition(None, (), 0.0, None, 0.0, why, features=n)
    excluded = None if exclude_view is None else library.view_of == exclude_view
    q = feats.descriptors.astype(np.float32)
    qn = np.einsum("ij,ij->i", q, q)
    per_entry = _first_pass(library, q, qn, cfg, excluded)
    blocks: dict[int, np.ndarray] = {}
    while True:  # the best candidates' columns exact, until the best candidates are stable
        best_entry, passed = _ratio_test(per_entry, cfg.ratio)
        votes = np.bincount(best_entry[passed], minlength=len(library.entries))
        order = sorted(np.flatnonzero(votes), key=lambda k: (-int(votes[k]), int(k)))
        todo = [int(k) for k in order[: cfg.candidates] if int(k) not in blocks]
        if not todo:
            break
        for t in todo:
            blocks[t] = block = _entry_distances(library, q, qn, t, excluded)
            per_entry[:, t] = block.min(axis=1) if block.shape[1] else np.inf
    if not votes.any():
        return Recognition(None, (), 0.0, None, 0.0,
                           f"no match passed the ratio test ({cfg.ratio})", features=n)
    threshold = max(cfg.ransac_min_px, cfg.ransac_fraction * region_diagonal_px)
    cands: list[_Candidate] = []
    for k in order[: cfg.candidates]:
        if len(cands) >= 2 and votes[k] < sorted(c.score for c in cands)[-2]:
            break  # a score is at most the votes: neither this nor a later one is in the top 2
        voters = np.flatnonzero(passed & (best_entry == k))
        cands.append(_Candidate(int(k), int(votes[k]),
                                _verify(library, feats, int(k), voters, blocks[int(k)],
                                        per_entry, threshold, cfg, excluded, camera)))
    cands.sort(key=lambda c: (-c.score, -c.votes, c.entry))
    best = cands[0]
    entry = library.entries[best.entry]
    second = cands[1] if len(cands) > 1 else None
    ru_name = library.entries[second.entry].name if second else None
    ru_score = float(second.score) if second else 0.0

    weak = best.score < cfg.min_inliers

    def result(name: str | None, rejected: str | None) -> Recognition:
        cats = entry.categories if name is not None else ()
        return Recognition(name, cats, float(best.score), ru_name, ru_score, rejected,
                           candidate=entry.name, votes=best.votes, features=n,
                           colour_confirmed=name is not None and weak)

    if weak:
        why = (f"geometry: the best candidate {entry.name!r} has {best.score} verified "
               f"match{'es' if best.score != 1 else ''} (fewer than {cfg.min_inliers})")
        if not 0 < cfg.min_colour_inliers <= best.score or colour is None \
                or library.colours is None:
            return result(None, why)
        if best.score <= ru_score:
            return result(None, f"{why}, tied with {ru_name!r}")
        nearest = _colour_nearest(library, colour, exclude_view)
        if nearest != best.entry:
            return result(None, f"{why}, and the nearest colours are those of "
                                f"{library.entries[nearest].name!r}")
    if measured_size_m is not None:
        misfit = size_check(entry, measured_size_m, cfg)
        if misfit is not None:
            return result(None, misfit)
    return result(entry.name, None)


def size_check(entry: LibraryEntry, measured_size_m: tuple[float, float, float],
               config: RecognitionConfig | None = None) -> str | None:
    """Why ``measured_size_m`` does not fit ``entry`` (the size filter), ``None`` if it does."""
    cfg = config or RecognitionConfig()
    values = [float(v) for v in measured_size_m]
    measured = max(values) if all(math.isfinite(v) for v in values) else math.nan
    known = max(entry.size_m)
    lo = (1 - cfg.size_tolerance) * known - cfg.size_slack_m
    hi = (1 + cfg.size_tolerance) * known + cfg.size_slack_m
    if not math.isfinite(measured) or not lo <= measured <= hi:
        return (f"size: the measured largest extent {measured:.3f} m is outside "
                f"[{lo:.3f}, {hi:.3f}] m for {entry.name!r} (largest extent {known:.3f} m)")
    return None


def _colour_nearest(library: ObjectLibrary, colour: np.ndarray,
                    exclude_view: int | None = None) -> int:
    """The entry whose learning views' colours are nearest to ``colour``: the largest
    Bhattacharyya coefficient over each entry's views (ties: the first entry)."""
    assert library.colours is not None
    bc = bhattacharyya(colour, library.colours)
    if exclude_view is not None:
        bc[exclude_view] = -np.inf
    per_entry = np.full(len(library.entries), -np.inf)
    np.maximum.at(per_entry, library.view_entry, bc)
    return int(np.argmax(per_entry))


# ---------------------------------------------------------------------------- matching

def _first_pass(library: ObjectLibrary, q: np.ndarray, qn: np.ndarray,
                cfg: RecognitionConfig, excluded: np.ndarray | None) -> np.ndarray:
    """Per query descriptor, the squared distance to the nearest descriptor of every entry
    (``(Q, E)``): through the library's coarse index (upper bounds, ``inf`` where the
    probed cells hold none of an entry), or exhaustively (exact) when the index is off
    (``index_probes`` 0 or at least ``index_cells``), the library is smaller than
    ``index_min_descriptors`` or the query than ``index_min_queries``."""
    if (cfg.index_probes == 0 or cfg.index_probes >= cfg.index_cells
            or len(library) < cfg.index_min_descriptors or len(q) < cfg.index_min_queries):
        return _exhaustive(library, q, qn, excluded)
    index = library.coarse_index(cfg.index_cells, cfg.index_iterations)
    return index.per_entry(q, qn, cfg.index_probes, excluded)


def _exhaustive(library: ObjectLibrary, q: np.ndarray, qn: np.ndarray,
                excluded: np.ndarray | None = None) -> np.ndarray:
    """The exact ``(Q, E)`` squared distances to every entry's nearest descriptor (``inf``
    for entries without descriptors): every query against every library descriptor."""
    mat = library.matching_arrays()
    per_entry = np.full((len(q), len(library.entries)), np.inf, np.float32)
    for s in range(0, len(q), _CHUNK):
        # query-major (chunk, N): |l|^2 - 2 q.l, the minimum per entry, then + |q|^2
        g = dot_t(q[s:s + _CHUNK], mat.descriptors)
        g *= np.float32(-2.0)
        g += mat.norms[None, :]
        if excluded is not None:
            g[:, excluded] = np.inf
        per_entry[s:s + _CHUNK, mat.entries] = (np.minimum.reduceat(g, mat.starts, axis=1)
                                                + qn[s:s + _CHUNK, None])
    return per_entry


def _ratio_test(per_entry: np.ndarray, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Per query descriptor: the entry of its nearest descriptor, and whether it passes the
    object-wise ratio test (nearer than ``ratio`` times the nearest of any other entry)."""
    best = np.argmin(per_entry, axis=1)
    if per_entry.shape[1] > 1:
        two = np.partition(per_entry, 1, axis=1)
        passed = two[:, 0] < np.float32(ratio * ratio) * two[:, 1]
    else:  # one object: nothing to tell apart
        passed = np.ones(len(per_entry), bool)
    return best, passed


def _entry_distances(library: ObjectLibrary, q: np.ndarray, qn: np.ndarray, entry: int,
                     excluded: np.ndarray | None) -> np.ndarray:
    """The exact squared distances ``(Q, n)`` of the queries to ``entry``'s ``n``
    descriptors (``inf`` for excluded ones)."""
    mat = library.matching_arrays()
    lo, hi = int(library.entry_start[entry]), int(library.entry_start[entry + 1])
    d2 = dot_t(q, mat.descriptors[lo:hi])
    d2 *= np.float32(-2.0)
    d2 += mat.norms[None, lo:hi]
    d2 += qn[:, None]
    if excluded is not None:
        d2[:, excluded[lo:hi]] = np.inf
    return d2


def _verify(library: ObjectLibrary, feats: Features, entry: int, voters: np.ndarray,
            block: np.ndarray, per_entry: np.ndarray, threshold: float,
            cfg: RecognitionConfig, excluded: np.ndarray | None = None,
            camera: Intrinsics | None = None) -> int:
    """The most verified matches between the query and ``entry``: the inliers of its 3D
    pose, or of a RANSAC homography onto one of its views.

    ``block`` holds the exact squared distances of every query descriptor to ``entry``'s
    descriptors, so ``per_entry[:, entry]`` is exact. The views tried are those holding
    the nearest descriptors of the most ``voters``; every query descriptor is matched anew
    against each such view, and kept when it is nearer than ``ratio`` times its distance to
    every other object. Only voters can be kept so: another descriptor is nearer to some
    other object than to any of ``entry``'s, or fails the ratio test against it. So the
    matching is done on the voters' rows only, and fewer than ``min_view_matches`` voters
    verify nothing.
    """
    if len(voters) < cfg.min_view_matches:
        return 0  # no pose nor homography can have enough matches
    lo, hi = int(library.entry_start[entry]), int(library.entry_start[entry + 1])
    sub = block[voters]
    view_of = library.view_of[lo:hi]
    views = view_of[np.argmin(sub, axis=1)]
    uniq, counts = np.unique(views, return_counts=True)
    order = sorted(range(len(uniq)), key=lambda i: (-int(counts[i]), int(uniq[i])))
    others = np.delete(per_entry[voters], entry, axis=1)
    d_other = (others.min(axis=1) if others.shape[1]
               else np.full(len(voters), np.inf, np.float32))
    limit = np.float32(cfg.ratio * cfg.ratio) * d_other
    best = 0
    if camera is not None:
        best = _verify_pose(library, feats, entry, voters, sub, limit, threshold, cfg,
                            excluded, camera)
    for i in order[: cfg.views_per_candidate]:
        cols = np.flatnonzero(view_of == uniq[i])
        dv = sub[:, cols]
        nn = np.argmin(dv, axis=1)
        ok = dv[np.arange(len(voters)), nn] < limit
        if ok.sum() < max(cfg.min_view_matches, best + 1):
            continue
        qi = voters[ok]
        li = lo + cols[nn[ok]]
        h, inl = cv2.findHomography(library.points[li].astype(np.float64),
                                    feats.points[qi].astype(np.float64), cv2.RANSAC,
                                    threshold, maxIters=cfg.ransac_iterations,
                                    confidence=0.995)
        if h is None or inl is None or np.linalg.det(h[:2, :2]) * h[2, 2] <= 0:
            continue  # no fit, or a mirrored / degenerate one
        good = inl.ravel().astype(bool)
        best = max(best, min(len(np.unique(li[good])), len(np.unique(qi[good]))))
    return best


def _verify_pose(library: ObjectLibrary, feats: Features, entry: int, voters: np.ndarray,
                 sub: np.ndarray, limit: np.ndarray, threshold: float, cfg: RecognitionConfig,
                 excluded: np.ndarray | None, camera: Intrinsics) -> int:
    """The inliers of the object's 3D pose (RANSAC PnP) fitted to the query keypoints and
    the object-frame points of their nearest descriptors among *all* of the object's views
    (each kept when nearer than ``ratio`` times its distance to every other object);
    ``sub`` the voters' exact squared distances to the entry's descriptors."""
    lo, hi = int(library.entry_start[entry]), int(library.entry_start[entry + 1])
    known = np.isfinite(library.object_points[lo:hi, 0])
    if excluded is not None:
        known &= ~excluded[lo:hi]
    cols = np.flatnonzero(known)
    if len(cols) < cfg.min_view_matches:
        return 0
    dv = sub[:, cols] if len(cols) < hi - lo else sub
    nn = np.argmin(dv, axis=1)
    ok = dv[np.arange(len(voters)), nn] < limit
    if ok.sum() < cfg.min_view_matches:
        return 0
    qi = voters[ok]
    li = lo + cols[nn[ok]]
    fx, fy, cx, cy = (float(v) for v in camera)
    k = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    obj = library.object_points[li].astype(np.float64)
    img = feats.points[qi].astype(np.float64)
    try:
        found, rvec, tvec, inl = cv2.solvePnPRansac(
            obj, img, k, None, iterationsCount=cfg.ransac_iterations,
            reprojectionError=threshold, confidence=0.995, flags=cv2.SOLVEPNP_EPNP)
    except cv2.error:
        return 0
    if not found or inl is None or len(inl) < 4:
        return 0
    good = inl.ravel()
    rot, _ = cv2.Rodrigues(rvec)
    depth = (obj[good] @ rot.T + tvec.ravel())[:, 2]
    if tvec.ravel()[2] <= 0 or np.any(depth <= 0):
        return 0  # behind the camera: no physical pose
    pts3 = np.round(obj[good] / _POINT_MERGE_M).astype(np.int64)
    return min(len(np.unique(qi[good])), len(np.unique(pts3, axis=0)))


@functools.cache
def default_library() -> ObjectLibrary:
    """The shipped library of the 25 catalogue objects (``objects.lib``, built by
    ``kejia objects learn`` with its defaults), read once."""
    try:
        data = importlib.resources.files("pipeline.perception").joinpath(
            LIBRARY_RESOURCE).read_bytes()
    except OSError as err:
        raise LibraryError(f"the shipped object library {LIBRARY_RESOURCE} is missing "
                           f"(rebuild it: kejia objects learn -o "
                           f"pipeline/perception/{LIBRARY_RESOURCE})") from err
    return ObjectLibrary.loads(data)
