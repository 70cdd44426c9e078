"""The object library: what recognition matches against.

An :class:`ObjectLibrary` holds, per known object, a :class:`LibraryEntry` (name,
categories, size in metres, shape) and the SIFT features of its learning views: for every
view the keypoints' pixel positions (for geometric verification) and their descriptors.
:meth:`ObjectLibrary.build` makes one from labelled views (an image, the object's mask and
its entry), the way ``kejia objects learn`` does from the simulator's learning instances
(``sim.learning``) or from labelled crops of recordings.

All descriptors sit in one ``(N, 128)`` uint8 array, grouped by object and, within an
object, by view, so that one matrix product compares a query with the whole library.

File form (:meth:`dumps` / :meth:`loads`, ``docs/recognition.md``): the magic line
``KEJIA-OBJECTS/1\\n``, then a zlib stream (level 9) of: a 4-byte little-endian header
length, the header (UTF-8 JSON, sorted keys: format, feature, entries, array shapes), then
the arrays' little-endian bytes in the header's order: ``descriptors`` uint8 ``(N, 128)``,
``points`` uint16 ``(N, 2)`` (pixel coordinates times 8: 1/8 pixel), ``view_of`` uint32
``(N,)``, ``view_entry`` uint16 ``(V,)`` and, when the views had them, ``object_points``
int16 ``(N, 3)`` (each keypoint's surface point in the object's frame, in units of 0.1 mm;
-32768 where unknown: what lets recognition verify a match by the object's 3D pose) and,
when the views had images, ``colours`` uint16 ``(V, COLOUR_BINS)`` (each view's colour
histogram of :mod:`pipeline.perception.colour`, in units of 1/65535: what lets colour
confirm a weak recognition). The same library always gives the same bytes.
The JSON form (:meth:`to_json_dict`) holds the same header with the arrays base64-encoded.
"""

from __future__ import annotations

import base64
import json
import struct
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from pipeline.errors import PipelineError
from pipeline.perception.colour import COLOUR_BINS, COLOUR_SCALE, colour_histogram
from pipeline.perception.features import (
    DESCRIPTOR_SIZE,
    FeatureConfig,
    Features,
    extract_features,
)
from pipeline.perception.index import CoarseIndex, build_index

__all__ = [
    "LIBRARY_FEATURES",
    "LIBRARY_FORMAT",
    "LIBRARY_MAGIC",
    "OBJECT_POINT_SCALE",
    "LabelledView",
    "LibraryEntry",
    "LibraryError",
    "MatchingArrays",
    "ObjectLibrary",
    "sample_points",
    "view_object_points",
]

LIBRARY_FORMAT = "kejia.objects/1"
LIBRARY_MAGIC = b"KEJIA-OBJECTS/1\n"
POINT_SCALE = 8.0  # stored pixel coordinates are multiples of 1/8 pixel
LIBRARY_FEATURES = FeatureConfig(max_features=60)
"""Features kept per learning view: the 60 strongest SIFT keypoints (the shipped library's
size stays a few MB; a query keeps all of its keypoints)."""
_ARRAYS = (("descriptors", np.uint8), ("points", np.uint16), ("view_of", np.uint32),
           ("view_entry", np.uint16), ("object_points", np.int16), ("colours", np.uint16))
_OPTIONAL = frozenset({"object_points", "colours"})  # absent from older libraries
OBJECT_POINT_SCALE = 1e4
"""Stored object-frame coordinates are multiples of 0.1 mm (int16: +-3.2 m)."""
_NO_POINT = -32768  # stored coordinate of an unknown object point


@dataclass(frozen=True, slots=True, eq=False)
class MatchingArrays:
    """What matching needs of a library: ``descriptors`` ``(N, 128)`` float32, their
    squared ``norms``, the start column of each non-empty entry (``starts``) and which
    entry each such segment is (``entries``)."""

    descriptors: np.ndarray
    norms: np.ndarray
    starts: np.ndarray
    entries: np.ndarray
    transposed: np.ndarray
    """``descriptors.T``, contiguous ``(128, N)`` (the fast layout of the matrix product)."""


class LibraryError(PipelineError):
    """An object library is malformed (bad file, unknown object, inconsistent arrays)."""


@dataclass(frozen=True, slots=True)
class LibraryEntry:
    """One known object: ``size_m`` is its extent along its own x, y, z (metres; bottles and
    cans ``(diameter, diameter, height)``), ``shape`` e.g. ``box``, ``can``, ``bottle``."""

    name: str
    categories: tuple[str, ...]
    size_m: tuple[float, float, float]
    shape: str

    def __post_init__(self) -> None:
        if not self.name:
            raise LibraryError("a library entry needs a name")
        if len(self.size_m) != 3 or not all(np.isfinite(v) and v > 0 for v in self.size_m):
            raise LibraryError(f"library entry {self.name!r}: size_m must be three positive "
                               f"metres, got {self.size_m}")


class LabelledView(Protocol):
    """A learning view: the object's entry fields, an ``(H, W, 3)`` uint8 RGB ``image`` and
    the object's ``(H, W)`` bool ``mask`` (``sim.learning.LearningInstance`` is one)."""

    @property
    def name(self) -> str: ...
    @property
    def categories(self) -> tuple[str, ...]: ...
    @property
    def size_m(self) -> tuple[float, float, float]: ...
    @property
    def shape(self) -> str: ...
    @property
    def image(self) -> np.ndarray: ...
    @property
    def mask(self) -> np.ndarray: ...


def view_object_points(view: Any) -> np.ndarray | None:
    """A view's ``object_points`` (``(H, W, 3)`` object-frame metres, NaN off the object),
    or ``None`` when it has none (a labelled crop of a recording)."""
    pts = getattr(view, "object_points", None)
    return None if pts is None else np.asarray(pts, np.float32)


def sample_points(object_points: np.ndarray | None, points: np.ndarray) -> np.ndarray:
    """The object-frame point under each keypoint (``(N, 2)`` pixel ``x, y``): ``(N, 3)``
    float32, NaN without ``object_points``."""
    n = len(points)
    if object_points is None:
        return np.full((n, 3), np.nan, np.float32)
    h, w = object_points.shape[:2]
    xy = np.floor(np.asarray(points, np.float64) + 0.5).astype(np.int64)
    x, y = np.clip(xy[:, 0], 0, w - 1), np.clip(xy[:, 1], 0, h - 1)
    return np.ascontiguousarray(object_points[y, x], dtype=np.float32).reshape(n, 3)


class ObjectLibrary:
    """Known objects and the features of their learning views (see the module docstring).

    ``descriptors`` ``(N, 128)`` uint8, ``points`` ``(N, 2)`` float32 pixel positions in
    their view, ``view_of`` ``(N,)`` the view of each descriptor, ``view_entry`` ``(V,)``
    the entry of each view, ``object_points`` ``(N, 3)`` float32 each keypoint's point in
    the object's frame (metres, NaN where unknown), ``colours`` ``(V, COLOUR_BINS)``
    float32 each view's colour histogram (``None`` when the views had none). Descriptors
    must be grouped by entry (non-decreasing ``view_entry[view_of]``). Read-only once built.
    """

    __slots__ = ("_by_name", "_indexes", "_matching", "colours", "descriptors", "entries",
                 "entry_of", "entry_start", "object_points", "points", "view_entry",
                 "view_of")

    def __init__(self, entries: Sequence[LibraryEntry], descriptors: np.ndarray,
                 points: np.ndarray, view_of: np.ndarray, view_entry: np.ndarray,
                 object_points: np.ndarray | None = None,
                 colours: np.ndarray | None = None) -> None:
        self.entries = tuple(entries)
        self._by_name = {e.name: i for i, e in enumerate(self.entries)}
        if len(self._by_name) != len(self.entries):
            raise LibraryError("library entries must have distinct names")
        d = np.ascontiguousarray(descriptors, dtype=np.uint8).reshape(-1, DESCRIPTOR_SIZE)
        p = np.ascontiguousarray(points, dtype=np.float32).reshape(-1, 2)
        vo = np.ascontiguousarray(view_of, dtype=np.int64).reshape(-1)
        ve = np.ascontiguousarray(view_entry, dtype=np.int64).reshape(-1)
        xyz = (np.full((len(d), 3), np.nan, np.float32) if object_points is None else
               np.ascontiguousarray(object_points, dtype=np.float32).reshape(-1, 3))
        if not len(d) == len(p) == len(vo) == len(xyz):
            raise LibraryError(f"library arrays disagree: {len(d)} descriptors, {len(p)} "
                               f"points, {len(vo)} view indices, {len(xyz)} object points")
        if len(vo) and (vo.min() < 0 or vo.max() >= len(ve)):
            raise LibraryError(f"library view indices must lie in [0, {len(ve)})")
        if len(ve) and (ve.min() < 0 or ve.max() >= len(self.entries)):
            raise LibraryError(f"library view entries must lie in [0, {len(self.entries)})")
        col = None
        if colours is not None:
            col = np.ascontiguousarray(colours, dtype=np.float32)
            if col.shape != (len(ve), COLOUR_BINS):
                raise LibraryError(f"library colours must be ({len(ve)}, {COLOUR_BINS}) (a "
                                   f"histogram per view), got {col.shape}")
            col.flags.writeable = False
        entry_of = ve[vo] if len(vo) else np.zeros(0, np.int64)
        if len(entry_of) > 1 and np.any(np.diff(entry_of) < 0):
            raise LibraryError("library descriptors must be grouped by entry")
        for a in (d, p, vo, ve, entry_of, xyz):
            a.flags.writeable = False
        self.descriptors, self.points, self.view_of, self.view_entry = d, p, vo, ve
        self.object_points = xyz
        self.colours = col
        self.entry_of = entry_of
        # where each entry's descriptors start (entries without any start where the next does)
        self.entry_start = np.searchsorted(entry_of, np.arange(len(self.entries) + 1))
        self._matching: MatchingArrays | None = None
        self._indexes: dict[tuple[int, int, int], CoarseIndex] = {}

    def matching_arrays(self) -> MatchingArrays:
        """The descriptors as float32 with their squared norms, and where each entry's
        descriptors start (computed once, on first use)."""
        if self._matching is None:
            d = self.descriptors.astype(np.float32)
            starts = self.entry_start[:-1]
            nonempty = np.flatnonzero(self.entry_start[1:] > starts)
            self._matching = MatchingArrays(d, np.einsum("ij,ij->i", d, d),
                                            starts[nonempty].astype(np.intp), nonempty,
                                            np.ascontiguousarray(d.T))
        return self._matching

    def coarse_index(self, cells: int, iterations: int = 1, seed: int = 0) -> CoarseIndex:
        """The inverted file of the descriptors (:mod:`pipeline.perception.index`) with
        ``cells`` cells, ``iterations`` Lloyd steps and initial centres drawn with
        ``seed``: built on first use, then kept with the library."""
        key = (int(cells), int(iterations), int(seed))
        index = self._indexes.get(key)
        if index is None:
            mat = self.matching_arrays()
            index = build_index(mat.descriptors, self.entry_of, len(self.entries), *key)
            self._indexes[key] = index
        return index

    # ----------------------------------------------------------------- queries
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.entries)

    def entry(self, name: str) -> LibraryEntry:
        try:
            return self.entries[self._by_name[name]]
        except KeyError:
            raise LibraryError(f"no object {name!r} in the library (known: "
                               f"{', '.join(self.names)})") from None

    def index(self, name: str) -> int:
        self.entry(name)
        return self._by_name[name]

    @property
    def view_count(self) -> int:
        return len(self.view_entry)

    def __len__(self) -> int:
        return len(self.descriptors)

    def __repr__(self) -> str:
        return (f"ObjectLibrary({len(self.entries)} objects, {self.view_count} views, "
                f"{len(self)} descriptors)")

    def without_views(self, views: Iterable[int]) -> ObjectLibrary:
        """The library without the given views (leave-one-out evaluation); view indices
        are renumbered, entries kept."""
        drop = np.zeros(self.view_count, bool)
        drop[list(views)] = True
        keep_views = np.flatnonzero(~drop)
        renumber = np.full(self.view_count, -1, np.int64)
        renumber[keep_views] = np.arange(len(keep_views))
        keep = ~drop[self.view_of]
        return ObjectLibrary(self.entries, self.descriptors[keep], self.points[keep],
                             renumber[self.view_of[keep]], self.view_entry[keep_views],
                             self.object_points[keep],
                             None if self.colours is None else self.colours[keep_views])

    # ----------------------------------------------------------------- building
    @classmethod
    def build(cls, views: Iterable[LabelledView], features: FeatureConfig | None = None
              ) -> ObjectLibrary:
        """A library from labelled views: entries in order of first appearance; each view's
        features by :func:`~pipeline.perception.features.extract_features` (``features``
        defaults to :data:`LIBRARY_FEATURES`) and its colour histogram
        (:func:`~pipeline.perception.colour.colour_histogram` of the masked image)."""
        cfg = features or LIBRARY_FEATURES

        def parts(v: LabelledView) -> tuple[LibraryEntry, Features, np.ndarray, np.ndarray]:
            f = extract_features(v.image, v.mask, cfg)
            return (_entry_of(v), f, sample_points(view_object_points(v), f.points),
                    colour_histogram(v.image, v.mask))

        return cls.from_features(parts(v) for v in views)

    @classmethod
    def from_features(cls, views: Iterable[
            tuple[LibraryEntry, Features] | tuple[LibraryEntry, Features, np.ndarray]
            | tuple[LibraryEntry, Features, np.ndarray, np.ndarray | None]],
                      ) -> ObjectLibrary:
        """A library from each view's entry and features (already extracted), optionally
        with each keypoint's object-frame point (``(N, 3)`` metres, NaN unknown) and the
        view's colour histogram (``(COLOUR_BINS,)``; the library has colours only when
        every view has one)."""
        entries: list[LibraryEntry] = []
        index: dict[str, int] = {}
        per_entry: dict[int, list[tuple[Features, np.ndarray, np.ndarray | None]]] = {}
        for view in views:
            e, f = view[0], view[1]
            xyz = view[2] if len(view) > 2 else sample_points(None, f.points)  # type: ignore[misc]
            colour = view[3] if len(view) > 3 else None  # type: ignore[misc]
            if e.name not in index:
                index[e.name] = len(entries)
                entries.append(e)
            elif entries[index[e.name]] != e:
                raise LibraryError(f"views of {e.name!r} disagree on its entry: "
                                   f"{entries[index[e.name]]} and {e}")
            per_entry.setdefault(index[e.name], []).append((f, xyz, colour))
        descs: list[np.ndarray] = []
        pts: list[np.ndarray] = []
        obj: list[np.ndarray] = []
        view_of: list[np.ndarray] = []
        view_entry: list[int] = []
        colours: list[np.ndarray | None] = []
        for k in range(len(entries)):
            for f, xyz, colour in per_entry.get(k, []):
                colours.append(colour)
                view_of.append(np.full(len(f), len(view_entry), np.int64))
                view_entry.append(k)
                descs.append(f.descriptors)
                pts.append(_quantise(f.points))
                obj.append(_quantise_xyz(xyz))
        if not view_entry:
            raise LibraryError("a library needs at least one learning view")
        col = (None if any(c is None for c in colours) else
               np.stack([_quantise_colour(c) for c in colours if c is not None]))
        return cls(entries, np.concatenate(descs), np.concatenate(pts),
                   np.concatenate(view_of), np.asarray(view_entry, np.int64),
                   np.concatenate(obj), col)

    # ----------------------------------------------------------------- serialisation
    def _header(self) -> dict[str, Any]:
        return {
            "format": LIBRARY_FORMAT,
            "feature": "opencv-sift-uint8",
            "point_scale": POINT_SCALE,
            "entries": [{"name": e.name, "categories": list(e.categories),
                         "size_m": [float(v) for v in e.size_m], "shape": e.shape}
                        for e in self.entries],
            "arrays": {name: [int(n) for n in a.shape] for name, a in self._arrays()},
        }

    def _arrays(self) -> list[tuple[str, np.ndarray]]:
        """The stored arrays in file order (``object_points`` only when some are known)."""
        pts = np.rint(self.points * POINT_SCALE).astype("<u2")
        out = [("descriptors", self.descriptors), ("points", pts),
               ("view_of", self.view_of.astype("<u4")),
               ("view_entry", self.view_entry.astype("<u2"))]
        xyz = self.object_points
        if np.isfinite(xyz).any():
            q = np.where(np.isfinite(xyz), np.rint(np.nan_to_num(xyz) * OBJECT_POINT_SCALE),
                         _NO_POINT)
            out.append(("object_points", q.astype("<i2")))
        if self.colours is not None:
            out.append(("colours", np.rint(self.colours.astype(np.float64) * COLOUR_SCALE)
                        .astype("<u2")))
        return out

    def dumps(self) -> bytes:
        """The file form (deterministic bytes; see the module docstring)."""
        header = json.dumps(self._header(), sort_keys=True, separators=(",", ":")).encode()
        body = b"".join([struct.pack("<I", len(header)), header,
                         *(np.ascontiguousarray(a).tobytes() for _, a in self._arrays())])
        return LIBRARY_MAGIC + zlib.compress(body, 9)

    @classmethod
    def loads(cls, data: bytes) -> ObjectLibrary:
        if not data.startswith(LIBRARY_MAGIC):
            raise LibraryError(f"not an object library: it does not start with "
                               f"{LIBRARY_MAGIC!r}")
        try:
            body = zlib.decompress(data[len(LIBRARY_MAGIC):])
            (n,) = struct.unpack_from("<I", body, 0)
            header = json.loads(body[4:4 + n].decode("utf-8"))
        except (zlib.error, struct.error, UnicodeDecodeError, ValueError) as err:
            raise LibraryError(f"object library is damaged: {err}") from err
        shapes = _check_header(header)
        arrays: list[np.ndarray | None] = []
        offset = 4 + n
        for name, dtype in _ARRAYS:
            if name not in shapes:
                arrays.append(None)
                continue
            shape = shapes[name]
            count = int(np.prod(shape))
            size = count * np.dtype(dtype).itemsize
            if offset + size > len(body):
                raise LibraryError(f"object library is truncated in array {name!r}")
            arrays.append(np.frombuffer(body, np.dtype(dtype).newbyteorder("<"), count,
                                        offset).reshape(shape))
            offset += size
        return cls._from_parts(header, arrays)

    def to_json_dict(self) -> dict[str, Any]:
        """The header plus every array base64-encoded (little-endian), under ``data``."""
        out = self._header()
        out["data"] = {name: base64.b64encode(np.ascontiguousarray(a).tobytes()).decode()
                       for name, a in self._arrays()}
        return out

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any]) -> ObjectLibrary:
        shapes = _check_header(data)
        raw = data.get("data")
        if not isinstance(raw, Mapping):
            raise LibraryError("object library JSON needs a 'data' object with the arrays")
        arrays: list[np.ndarray | None] = []
        for name, dtype in _ARRAYS:
            if name not in shapes:
                arrays.append(None)
                continue
            try:
                buf = base64.b64decode(raw[name], validate=True)
                arrays.append(np.frombuffer(buf, np.dtype(dtype).newbyteorder("<"))
                              .reshape(shapes[name]))
            except (KeyError, TypeError, ValueError) as err:
                raise LibraryError(f"object library JSON: array {name!r} is missing or "
                                   f"malformed ({err})") from err
        return cls._from_parts(data, arrays)

    @classmethod
    def _from_parts(cls, header: Mapping[str, Any], arrays: Sequence[np.ndarray | None],
                    ) -> ObjectLibrary:
        try:
            entries = [LibraryEntry(str(e["name"]), tuple(str(c) for c in e["categories"]),
                                    (float(e["size_m"][0]), float(e["size_m"][1]),
                                     float(e["size_m"][2])), str(e["shape"]))
                       for e in header["entries"]]
        except (KeyError, TypeError, IndexError, ValueError) as err:
            raise LibraryError(f"object library entries are malformed: {err!r}") from err
        desc, pts, view_of, view_entry, obj, colours = arrays
        assert desc is not None and pts is not None and view_of is not None \
            and view_entry is not None
        xyz = None
        if obj is not None:
            xyz = np.where(obj == _NO_POINT, np.nan,
                           obj.astype(np.float32) / np.float32(OBJECT_POINT_SCALE))
        col = (None if colours is None else
               (colours.astype(np.float64) / COLOUR_SCALE).astype(np.float32))
        return cls(entries, desc, pts.astype(np.float32) / np.float32(POINT_SCALE),
                   view_of.astype(np.int64), view_entry.astype(np.int64), xyz, col)


def _entry_of(v: LabelledView) -> LibraryEntry:
    return LibraryEntry(v.name, tuple(v.categories),
                        (float(v.size_m[0]), float(v.size_m[1]), float(v.size_m[2])),
                        str(v.shape))


def _quantise(points: np.ndarray) -> np.ndarray:
    """Pixel positions rounded to the stored 1/8 pixel (so a loaded library equals the built
    one exactly)."""
    p = np.asarray(points, np.float32)
    if len(p) and (p.min() < 0 or p.max() * POINT_SCALE > 65535):
        raise LibraryError("learning views must be smaller than 8191 pixels")
    return (np.rint(p * POINT_SCALE) / POINT_SCALE).astype(np.float32)


def _quantise_xyz(xyz: np.ndarray) -> np.ndarray:
    """Object-frame points rounded to the stored 0.1 mm (NaN stays NaN)."""
    p = np.asarray(xyz, np.float32).reshape(-1, 3)
    known = np.isfinite(p)
    if np.any(np.abs(p[known]) * OBJECT_POINT_SCALE > 32767):
        raise LibraryError("object points must lie within 3.2 m of the object's centre")
    q = (np.rint(p * OBJECT_POINT_SCALE) / OBJECT_POINT_SCALE).astype(np.float32)
    # one NaN and no -0.0 (as a loaded library's, whose coordinates are integers)
    return np.where(known, q + np.float32(0.0), np.float32(np.nan))


def _quantise_colour(colour: np.ndarray) -> np.ndarray:
    """A colour histogram rounded to the stored 1/65535 (as a loaded library's)."""
    c = np.asarray(colour, np.float64).reshape(-1)
    if len(c) != COLOUR_BINS or not np.all(np.isfinite(c)) or c.min() < 0 or c.max() > 1:
        raise LibraryError(f"a view's colour histogram must be {COLOUR_BINS} fractions in "
                           f"[0, 1]")
    return ((np.rint(c * COLOUR_SCALE) / COLOUR_SCALE).astype(np.float32))


def _check_header(header: Any) -> dict[str, tuple[int, ...]]:
    if not isinstance(header, Mapping) or header.get("format") != LIBRARY_FORMAT:
        fmt = header.get("format") if isinstance(header, Mapping) else None
        raise LibraryError(f"unsupported object library format {fmt!r} (expected "
                           f"{LIBRARY_FORMAT!r})")
    shapes = header.get("arrays")
    if not isinstance(shapes, Mapping) or not isinstance(header.get("entries"), list):
        raise LibraryError("object library header needs 'entries' and 'arrays'")
    if float(header.get("point_scale", POINT_SCALE)) != POINT_SCALE:
        raise LibraryError(f"object library point_scale must be {POINT_SCALE}")
    out = {}
    for name, _ in _ARRAYS:
        shape = shapes.get(name)
        if shape is None and name in _OPTIONAL:
            continue
        if not isinstance(shape, list) or not all(isinstance(v, int) and v >= 0 for v in shape):
            raise LibraryError(f"object library header: array {name!r} has no valid shape")
        out[name] = tuple(shape)
    return out
