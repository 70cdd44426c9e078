"""The typed records of perception: sensor input, configuration and the per-frame result.

These are the types the three perception engineers share (``notes/PERCEPTION_CONTRACT``):

- :class:`PinholeCamera`: intrinsics of one camera (pixels), optional plumb-bob distortion;
- :class:`SensorBundle`: one synchronised Kinect frame (registered RGB + depth in metres),
  its calibration and pose in ``base_link``, optionally the 1394 image with its own;
- :class:`PerceptionConfig`: every parameter of the stages, in metres, degrees or the
  documented unit, with documented defaults;
- :class:`PerceptionFrame`: what one frame gave (the KB, the table plane, the objects with
  their boxes and masks, what was rejected and why, per-stage timings).

Conventions: ``base_link`` is REP 103 (x forward, y left, z up, metres); camera frames are
optical (z forward, x right, y down). A pose ``T`` (4x4) maps camera coordinates to
``base_link``: ``p_base = T[:3, :3] @ p_cam + T[:3, 3]``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from pipeline.errors import PipelineError
from pipeline.kb import KnowledgeBase

__all__ = [
    "PerceivedObject",
    "PerceptionConfig",
    "PerceptionError",
    "PerceptionFrame",
    "PinholeCamera",
    "Rejection",
    "SensorBundle",
    "TablePlane",
    "splat_radius",
]

Vec3 = tuple[float, float, float]


class PerceptionError(PipelineError):
    """Perception cannot run on its input (bad sizes, no calibration, invalid values)."""


@dataclass(frozen=True, slots=True)
class PinholeCamera:
    """Pinhole intrinsics in pixels, image ``width`` x ``height``.

    ``distortion`` holds plumb-bob coefficients ``(k1, k2, p1, p2, k3)``; the Kinect's
    registered images are rectified, so zeros (the default) are the usual value.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        vals = (self.fx, self.fy, self.cx, self.cy)
        if not all(np.isfinite(v) for v in vals) or self.fx <= 0 or self.fy <= 0:
            raise PerceptionError(
                f"camera intrinsics must be finite with fx, fy > 0 (got fx={self.fx}, "
                f"fy={self.fy}, cx={self.cx}, cy={self.cy})")
        if self.width <= 0 or self.height <= 0:
            raise PerceptionError(
                f"camera image size must be positive (got {self.width}x{self.height})")

    @classmethod
    def from_k(cls, k: tuple[float, ...] | np.ndarray, width: int, height: int,
               distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)) -> PinholeCamera:
        """From a row-major 3x3 matrix ``K`` (9 values)."""
        kk = np.asarray(k, dtype=np.float64).reshape(-1)
        if kk.size != 9:
            raise PerceptionError(f"camera matrix K needs 9 values, got {kk.size}")
        return cls(float(kk[0]), float(kk[4]), float(kk[2]), float(kk[5]), int(width),
                   int(height), tuple(float(d) for d in distortion))

    @property
    def k(self) -> np.ndarray:
        """The 3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``: the shape of the camera's images."""
        return (self.height, self.width)


@dataclass(frozen=True, slots=True, eq=False)
class SensorBundle:
    """One Kinect frame with what perception needs to place it in ``base_link``.

    ``depth_m`` holds metres along the optical axis, 0 or NaN where there is no reading;
    ``rgb`` is registered to it. ``camera_to_base`` is the Kinect's pose in ``base_link``
    (``None``: the frame is derived from the table plane, z up along its normal, x away
    from the sensor). The 1394 image is optional; with it, recognition uses its view.
    """

    stamp_ns: int
    rgb: np.ndarray
    depth_m: np.ndarray
    camera: PinholeCamera
    camera_to_base: np.ndarray | None
    hires: np.ndarray | None = None
    hires_camera: PinholeCamera | None = None
    hires_to_base: np.ndarray | None = None


def splat_radius(b: SensorBundle) -> int:
    """Pixels each Kinect point covers around its projection in the 1394 image: the
    points are about ``f_1394 / f_kinect`` pixels apart there (at similar distances)."""
    ratio = float(b.hires_camera.fx) / float(b.camera.fx) if b.hires_camera else 1.0
    return max(1, int(np.ceil((ratio - 1) / 2)))


@dataclass(frozen=True, slots=True)
class PerceptionConfig:
    """Every parameter of perception, in metres, degrees or the stated unit.

    Defaults are physical, not tuned to a sensor: they hold for a Kinect-class RGB-D camera
    0.5-2 m from a table, and real table-top clouds.
    """

    # --- input
    min_depth_m: float = 0.3
    """Depth readings nearer than this are dropped (Kinect-class sensors read >= 0.4 m)."""
    max_depth_m: float = 4.0
    """Depth readings farther than this are dropped (noise grows with the square of depth)."""
    # --- table plane
    plane_distance_m: float = 0.01
    """RANSAC inlier distance to the plane (the Kinect's depth noise at ~1.5 m is ~5 mm)."""
    plane_iterations: int = 500
    """RANSAC iterations per plane hypothesis (count)."""
    plane_max_tilt_deg: float = 15.0
    """A plane is the table only when its normal is within this angle of ``base_link`` z
    (with no pose: of the camera's up direction, -y optical, within ``unposed_tilt_deg``)."""
    unposed_tilt_deg: float = 60.0
    """Without a camera pose, how far the table normal may be from the camera's -y axis."""
    table_height_range_m: tuple[float, float] = (0.15, 1.6)
    """With a camera pose: a table top is this high above ``base_link``'s origin (REP 103's
    base is at floor level), which tells a table from the floor."""
    plane_min_points: int = 500
    """A table plane needs at least this many inlier points (count)."""
    plane_max_candidates: int = 4
    """How many planes RANSAC extracts, largest first, looking for a horizontal one."""
    plane_confidence: float = 0.999
    """RANSAC stops drawing planes once an all-inlier draw of the best plane's inliers has
    been made with this probability (unitless; at most ``plane_iterations`` draws)."""
    ransac: str = "numpy"
    """RANSAC implementation (``pipeline.perception.table.PLANE_FITTERS``): ``numpy``
    (single-threaded, the default: open3d's threads cost more than they gain on the
    small subsample, ~4x slower on a loaded 2-core machine) or ``open3d``
    (``segment_plane`` seeded with ``o3d.utility.random.seed``)."""
    seed: int = 0
    """Seed of RANSAC (``o3d.utility.random.seed``) and of every other random choice."""
    # --- objects above the table
    min_height_m: float = 0.008
    """Points at least this high above the table plane can belong to objects."""
    max_height_m: float = 0.6
    """Points higher than this above the table are not table-top objects."""
    table_margin_m: float = 0.0
    """Points must lie inside the table's extent (the smallest rectangle around its
    inliers, seen from above) grown by this."""
    voxel_m: float = 0.005
    """Voxel size of the cloud for clustering (metres)."""
    cluster_distance_m: float = 0.0075
    """Two occupied voxels whose centres are at most this far apart are connected (with
    5 mm voxels: face and edge neighbours), so objects more than about a centimetre apart
    are separate clusters; a Kinect's points are < 5 mm apart up to 2 m."""
    min_cluster_points: int = 60
    """Clusters with fewer points are noise (count of points, before voxelisation)."""
    min_object_size_m: float = 0.02
    """Clusters whose footprint is narrower than this along both horizontal axes are noise
    (slivers of flying pixels at depth edges, which reach up the side of an object)."""
    # --- splitting stacks and touching objects
    layer_bin_m: float = 0.005
    """Bin width of a cluster's height profile (metres)."""
    layer_min_step_m: float = 0.02
    """A horizontal layer boundary: the footprint shrinks by at least this (metres) ..."""
    layer_min_shrink: float = 0.25
    """... and by at least this fraction of its width (unitless)."""
    depth_jump_m: float = 0.02
    """Neighbouring pixels whose depths differ by more than this (plus 2 % of the depth)
    are on different surfaces (a depth discontinuity)."""
    normal_angle_deg: float = 30.0
    """Neighbouring pixels whose normals differ by more than this are on different faces."""
    min_part_points: int = 60
    """A split part must keep at least this many points (count)."""
    # --- recognition
    size_tolerance: float = 0.5
    """The paper's false-positive filter: drop a recognition when a measured extent differs
    from the library's by more than this fraction (unitless)."""
    crop_margin_px: int = 8
    """Pixels around an object's mask in the crop given to recognition."""
    # --- relations
    overlap_margin_m: float = 0.0
    """Relation gating margin (see :mod:`pipeline.perception.relations`)."""
    min_offset_m: float = 0.0
    """Relation minimal centre offset (see :mod:`pipeline.perception.relations`)."""
    relation_temperature_m: float = 0.02
    """Softmax temperature of relation probabilities over gated Eq. 2 scores (metres)."""
    # --- tracking
    track_distance_m: float = 0.03
    """A cluster keeps an object's id when its centroid moved less than this ..."""
    track_size_change: float = 0.3
    """... and its extents changed by less than this fraction (unitless)."""

    def __post_init__(self) -> None:
        for name in ("min_depth_m", "max_depth_m", "plane_distance_m", "voxel_m",
                     "cluster_distance_m", "layer_bin_m", "relation_temperature_m",
                     "track_distance_m"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise PerceptionError(f"PerceptionConfig.{name} must be > 0, got {v}")
        if self.max_depth_m <= self.min_depth_m:
            raise PerceptionError(
                f"PerceptionConfig.max_depth_m ({self.max_depth_m}) must exceed "
                f"min_depth_m ({self.min_depth_m})")
        if not 0 < self.plane_confidence < 1:
            raise PerceptionError("PerceptionConfig.plane_confidence must be in (0, 1), got "
                                  f"{self.plane_confidence}")
        if not 0 < self.plane_max_tilt_deg < 90 or not 0 < self.unposed_tilt_deg < 90:
            raise PerceptionError("PerceptionConfig tilt angles must be in (0, 90) degrees")


@dataclass(frozen=True, slots=True, eq=False)
class TablePlane:
    """The table: plane ``normal . p + offset = 0`` in ``base_link`` (normal up, unit),
    its inliers' extent (axis-aligned in ``base_link``), inlier count and tilt."""

    normal: Vec3
    offset: float
    extent_min: Vec3
    extent_max: Vec3
    inliers: int
    tilt_deg: float
    hull: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """The table's outline on the base_link x-y plane, ``(K, 2)``: the smallest rectangle
    around the inliers."""

    @property
    def height(self) -> float:
        """Height of the plane under the extent's centre (metres)."""
        nx, ny, nz = self.normal
        cx = (self.extent_min[0] + self.extent_max[0]) / 2
        cy = (self.extent_min[1] + self.extent_max[1]) / 2
        return float(-(self.offset + nx * cx + ny * cy) / nz)


@dataclass(frozen=True, slots=True, eq=False)
class PerceivedObject:
    """One object as perceived in a frame.

    ``id`` is the KB id; ``center``/``size`` the axis-aligned box in ``base_link``;
    ``centroid`` the mean of its points; ``mask`` (Kinect image shape, bool) and
    ``hires_mask`` (1394 image shape, or ``None``) the pixels it covers (the 1394 mask is
    computed when first read: ``hires`` holds it, or the function that paints it);
    ``recognition`` the recognition result (``pipeline.perception.recognition.
    Recognition``) or ``None`` when recognition did not run; ``split_by`` says which cue
    separated it from its cluster (``""``: not split).
    """

    id: int
    name: str
    categories: tuple[str, ...]
    center: Vec3
    size: Vec3
    centroid: Vec3
    points: int
    mask: np.ndarray
    hires: np.ndarray | Callable[[], np.ndarray] | None = None
    recognition: Any = None
    confidence: float = 0.0
    split_by: str = ""

    @property
    def hires_mask(self) -> np.ndarray | None:
        """The pixels of the 1394 image the object covers (``None``: no 1394 image)."""
        if callable(self.hires):
            object.__setattr__(self, "hires", self.hires())  # computed once, when read
        return self.hires  # type: ignore[return-value]


@dataclass(frozen=True, slots=True)
class Rejection:
    """Something a stage dropped: the ``stage``, what (``what``: e.g. ``cluster 3``,
    ``plane 1``, ``recognition 'water'``) and why (``reason``, with the values)."""

    stage: str
    what: str
    reason: str


@dataclass(frozen=True, slots=True, eq=False)
class PerceptionFrame:
    """The result of perceiving one frame.

    ``kb`` is the knowledge base; ``relation_probability`` maps ``(relation, a, b)`` to
    the probability of "a REL b" for the pairs in the KB; ``labels`` the per-pixel KB id
    (Kinect image shape, uint16, 0 = none); ``reason`` says why the KB is empty when it is;
    ``timings`` holds seconds per stage (never compared, never golden).
    """

    stamp_ns: int
    kb: KnowledgeBase
    plane: TablePlane | None
    objects: tuple[PerceivedObject, ...]
    rejections: tuple[Rejection, ...]
    labels: np.ndarray
    relation_probability: Mapping[tuple[str, int, int], float] = field(
        default_factory=lambda: MappingProxyType({}))
    frame: str = "base_link"
    """``base_link`` when the camera pose was known; ``table`` when derived from the plane."""
    reason: str = ""
    timings: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
