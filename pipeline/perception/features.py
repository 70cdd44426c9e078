"""Local image features of an object's region: SIFT keypoints and descriptors.

OpenCV's SIFT (``cv2.SIFT_create``) stands in for the paper's SURF, which is not in
OpenCV's free build. :func:`extract_features` runs it on the bounding box of an object's
mask (plus a margin) in a grey-level version of the image, keeping keypoints only inside the
mask shrunk by ``FeatureConfig.mask_erosion_px`` (a keypoint on the silhouette describes the
background as much as the object). Keypoints are ordered by decreasing response (ties by
position), so that ``max_features`` keeps the strongest, deterministically.

Descriptors are stored as ``uint8``: OpenCV's SIFT descriptors are integers in [0, 255]
(normalised to 512 and saturated), so nothing is lost, a descriptor takes 128 bytes, and
squared distances computed in float32 from them are exact (every partial sum is an integer
below 2**24), whatever the order of summation: matching is bit-reproducible on any machine.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from pipeline.errors import PipelineError

__all__ = ["DESCRIPTOR_SIZE", "FeatureConfig", "FeatureError", "Features", "extract_features"]

DESCRIPTOR_SIZE = 128


class FeatureError(PipelineError):
    """The image or mask given to feature extraction is malformed."""


@dataclass(frozen=True, slots=True)
class FeatureConfig:
    """SIFT parameters (OpenCV's defaults, Lowe 2004) and the region handling.

    - ``contrast_threshold``, ``edge_threshold``, ``sigma``, ``octave_layers``: SIFT's;
    - ``max_features``: the strongest keypoints kept (0: all);
    - ``mask_erosion_px``: keypoints must lie this many pixels inside the mask;
    - ``margin_px``: pixels around the mask's bounding box included in the crop (SIFT's
      scale space needs context around a keypoint);
    - ``min_region_px``: a region whose mask's bounding box is narrower or lower than this
      has no features (too small to describe).
    """

    contrast_threshold: float = 0.04
    edge_threshold: float = 10.0
    sigma: float = 1.6
    octave_layers: int = 3
    max_features: int = 0
    mask_erosion_px: int = 2
    margin_px: int = 8
    min_region_px: int = 12

    def __post_init__(self) -> None:
        if self.max_features < 0 or self.mask_erosion_px < 0 or self.margin_px < 0:
            raise FeatureError("FeatureConfig: max_features, mask_erosion_px and margin_px "
                               "must be >= 0")
        if self.octave_layers < 1 or self.sigma <= 0 or self.contrast_threshold < 0:
            raise FeatureError("FeatureConfig: octave_layers >= 1, sigma > 0 and "
                               "contrast_threshold >= 0 are required")


@dataclass(frozen=True, slots=True, eq=False)
class Features:
    """Keypoints of one region: ``points`` ``(N, 2)`` float32 pixel coordinates ``(x, y)``
    in the given image, ``responses`` ``(N,)`` float32, ``descriptors`` ``(N, 128)`` uint8."""

    points: np.ndarray
    responses: np.ndarray
    descriptors: np.ndarray

    def __len__(self) -> int:
        return len(self.points)

    @classmethod
    def empty(cls) -> Features:
        return cls(np.zeros((0, 2), np.float32), np.zeros(0, np.float32),
                   np.zeros((0, DESCRIPTOR_SIZE), np.uint8))


def _grey(image: np.ndarray) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 3:
        if img.dtype != np.uint8:
            img = np.clip(img, 0, 255).astype(np.uint8)
        return cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2GRAY)
    if img.ndim == 2:
        return np.clip(img, 0, 255).astype(np.uint8) if img.dtype != np.uint8 else img
    raise FeatureError(f"an image must be (H, W, 3) RGB or (H, W) grey, got shape {img.shape}")


def extract_features(image: np.ndarray, mask: np.ndarray | None = None,
                     config: FeatureConfig | None = None) -> Features:
    """SIFT features of the region ``mask`` (``(H, W)`` bool, the image's shape; ``None``:
    the whole image) of ``image`` (``(H, W, 3)`` uint8 RGB or ``(H, W)`` grey)."""
    cfg = config or FeatureConfig()
    grey = _grey(image)
    h, w = grey.shape
    if mask is None:
        region = np.ones((h, w), bool)
    else:
        region = np.asarray(mask, dtype=bool)
        if region.shape != (h, w):
            raise FeatureError(f"the mask's shape {region.shape} differs from the image's "
                               f"{(h, w)}")
    rows = np.flatnonzero(region.any(axis=1))
    cols = np.flatnonzero(region.any(axis=0))
    if len(rows) == 0:
        return Features.empty()
    if rows[-1] - rows[0] + 1 < cfg.min_region_px or cols[-1] - cols[0] + 1 < cfg.min_region_px:
        return Features.empty()
    m = cfg.margin_px
    y0, y1 = max(0, int(rows[0]) - m), min(h, int(rows[-1]) + 1 + m)
    x0, x1 = max(0, int(cols[0]) - m), min(w, int(cols[-1]) + 1 + m)
    crop = np.ascontiguousarray(grey[y0:y1, x0:x1])
    keep: np.ndarray = region[y0:y1, x0:x1].astype(np.uint8) * np.uint8(255)
    if cfg.mask_erosion_px and mask is not None:
        k = 2 * cfg.mask_erosion_px + 1
        keep = cv2.erode(keep, np.ones((k, k), np.uint8), borderType=cv2.BORDER_CONSTANT,
                         borderValue=0)
    if not keep.any():
        return Features.empty()
    sift = cv2.SIFT_create(  # type: ignore[attr-defined]
        nfeatures=0, nOctaveLayers=cfg.octave_layers, contrastThreshold=cfg.contrast_threshold,
        edgeThreshold=cfg.edge_threshold, sigma=cfg.sigma)
    keypoints, desc = sift.detectAndCompute(crop, keep)
    if desc is None or not keypoints:
        return Features.empty()
    pts = np.array([kp.pt for kp in keypoints], dtype=np.float32).reshape(-1, 2)
    resp = np.array([kp.response for kp in keypoints], dtype=np.float32)
    angle = np.array([kp.angle for kp in keypoints], dtype=np.float32)
    d = np.clip(np.rint(desc), 0, 255).astype(np.uint8)
    # strongest first; ties broken by position, then by orientation and descriptor bytes:
    # SIFT gives one keypoint per dominant orientation at the same place with the same
    # response, in an order that OpenCV's threads may change (deterministic only so)
    order = np.lexsort((*d.T[::-1], angle, pts[:, 0], pts[:, 1], -resp))
    if cfg.max_features:
        order = order[: cfg.max_features]
    pts = pts[order] + np.array([x0, y0], np.float32)
    return Features(np.ascontiguousarray(pts), np.ascontiguousarray(resp[order]),
                    np.ascontiguousarray(d[order]))
