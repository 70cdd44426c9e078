"""Sensor noise models of the simulated KeJia: Kinect v1 depth, colour cameras, the laser.

Every random function takes an explicit :class:`numpy.random.Generator`; nothing here keeps
state. A session renders each sensor once, noise-free (:mod:`sim.render`), then
*prepares* what does not change between frames (per-pixel noise levels, the probability of
a missing depth reading, the optical blur) and draws each frame's noise from a generator
seeded with ``(scene seed, sensor index, frame index)``: frames do not depend on the order
they are produced in. The models and their sources are written down in
``docs/simulator.md``; the parameters come from :class:`sim.rig.NoiseSpec`.

Kinect depth (z along the optical axis, metres):

1. axial noise, Gaussian with ``sigma(z, theta) = c * z**2 + 1e-4 / sqrt(z) * theta**2 /
   (pi/2 - theta)**2`` (the quadratic term of Khoshelham and Elberink 2012, ``c`` =
   1.425e-3 /m; the incidence term of Nguyen, Izadi and Lovell 2012);
2. lateral noise at depth edges: a border pixel takes the depth of a random neighbour;
3. disparity quantisation: the Kinect measures disparity in 1/8 pixel steps, so depth falls
   on the lattice ``z = K / n`` (``n`` an integer, ``K = 1 / step_coeff``), whose step
   ``z**2 / K`` grows with the square of the depth; then rounding to whole millimetres;
4. missing readings (0): where the projector's pattern or the infrared camera's view is
   occluded (the shadow beside foreground objects), outside the range (0.5-4.5 m), and at
   random with a per-pixel probability from depth edges, dark (low near-infrared
   reflectance) and specular surfaces at mirror or grazing angles, and grazing incidence.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from sim.rig import NoiseSpec

__all__ = [
    "ColorNoiseBase",
    "KinectDepthBase",
    "axial_sigma",
    "color_noise",
    "depth_edges",
    "depth_to_millimetres",
    "gaussian_blur",
    "kinect_depth",
    "laser_noise",
    "missing_probability",
    "prepare_color",
    "prepare_kinect_depth",
    "quantize_disparity",
    "shot_noise_sigma",
    "standard_normal",
    "uniform16",
]

SPECULAR_MIN = 0.3  # Blinn-Phong k_s from which a surface counts as specular (metal, glass)
MIRROR_ANGLE_DEG = 15.0  # within this of the mirror direction the infrared camera saturates
SPECULAR_GRAZING_DEG = 55.0  # beyond this a specular surface reflects the pattern away
DARK_FULL = 0.03  # near-infrared reflectance at and below which ``dark_dropout`` applies fully
DARK_NONE = 0.10  # ... and above which a surface is not dark at all
LATERAL_SIGMA_PX = 0.8  # Nguyen et al. 2012: lateral noise of about 0.8 px at depth edges
KINECT_BLUR_PX = 0.7  # optical blur + demosaicing of the Kinect's Bayer colour camera
CAMERA1394_BLUR_PX = 0.5  # a sharper machine-vision lens and sensor
READ_NOISE_FRACTION = 0.3  # share of the noise variance at mid-grey that is read noise



@functools.cache
def _normal_lut() -> np.ndarray:
    """The inverse normal CDF at the centres of 65536 equal-probability bins (a constant)."""
    lut = np.array([NormalDist().inv_cdf((k + 0.5) / 65536) for k in range(65536)],
                   dtype=np.float32)
    lut.flags.writeable = False
    return lut


def standard_normal(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Standard normal float32 deviates, about three times faster than ``rng.standard_normal``.

    Each deviate is the inverse normal CDF at one of 65536 equally likely levels, indexed by
    16 random bits of ``rng`` (a discretised normal: the distribution is exact to 1/65536 in
    probability, truncated beyond 4.3 sigma).
    """
    n = math.prod(shape)
    codes = np.frombuffer(rng.bytes(2 * n), dtype=np.uint16)
    return _normal_lut()[codes].reshape(shape)


def uniform16(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Uniform integers in [0, 65536) as uint16 (compare with ``p * 65536``)."""
    n = math.prod(shape)
    return np.frombuffer(rng.bytes(2 * n), dtype=np.uint16).reshape(shape)


# ----------------------------------------------------------------------------- depth


def axial_sigma(z: np.ndarray, cos_incidence: np.ndarray | None, coeff: float) -> np.ndarray:
    """Axial standard deviation (metres) at z-depth ``z`` and incidence ``acos(cos)``."""
    z = np.asarray(z, dtype=np.float32)
    sigma = np.float32(coeff) * z * z
    if cos_incidence is not None:
        theta = np.arccos(np.clip(cos_incidence, 0.0, 1.0)).astype(np.float32)
        theta = np.minimum(theta, np.float32(math.radians(89.0)))
        ratio = theta / (np.float32(math.pi / 2) - theta)
        sigma = sigma + np.float32(1e-4) / np.sqrt(np.maximum(z, 1e-3)) * ratio * ratio
    return sigma.astype(np.float32)


def quantize_disparity(z: np.ndarray, step_coeff: float) -> np.ndarray:
    """Snap depths to the disparity lattice ``K / n`` with ``K = 1 / step_coeff``.

    The step between neighbouring depths is ``step_coeff * z**2`` (2.9 mm at 1 m, 11 mm at
    2 m, 58 mm at 4.5 m for the default 2.85e-3 /m); ``step_coeff = 0`` returns ``z``.
    """
    z = np.asarray(z, dtype=np.float32)
    if step_coeff <= 0:
        return z
    k = np.float32(1.0 / step_coeff)
    with np.errstate(divide="ignore", invalid="ignore"):
        n = np.rint(k / z)
        return np.where(n > 0, k / n, np.float32(np.inf)).astype(np.float32)


def depth_to_millimetres(z: np.ndarray, depth_range: tuple[float, float],
                         quantum_m: float = 0.001) -> np.ndarray:
    """uint16 millimetres rounded to ``quantum_m``; 0 outside ``depth_range`` or where not
    finite."""
    z = np.asarray(z, dtype=np.float32)
    near, far = depth_range
    q = max(quantum_m, 1e-6)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(z) & (z >= near) & (z <= far)
        mm = np.rint(np.where(ok, z, 0) / np.float32(q)) * np.float32(q * 1000.0)
    return np.clip(np.rint(mm), 0, 65535).astype(np.uint16)


def depth_edges(z: np.ndarray, threshold_m: float, width_px: int) -> np.ndarray:
    """``(H, W)`` uint8 distance (1 = at the jump) to the nearest depth jump larger than
    ``threshold_m`` between 4-neighbours, up to ``width_px``; 0 = not near an edge.

    Both sides of a jump count (the jagged border and the background next to it); pixels
    with no depth count as a jump to infinity.
    """
    z = np.where(np.isfinite(z), z, np.float32(1e6)).astype(np.float32)
    jump = np.zeros(z.shape, bool)
    dy = np.abs(np.diff(z, axis=0)) > threshold_m
    dx = np.abs(np.diff(z, axis=1)) > threshold_m
    jump[:-1] |= dy
    jump[1:] |= dy
    jump[:, :-1] |= dx
    jump[:, 1:] |= dx
    out = np.zeros(z.shape, np.uint8)
    if width_px <= 0:
        return out
    out[jump] = 1
    front = jump
    for d in range(2, width_px + 1):
        grown = front.copy()
        grown[1:] |= front[:-1]
        grown[:-1] |= front[1:]
        grown[:, 1:] |= front[:, :-1]
        grown[:, :-1] |= front[:, 1:]
        new = grown & (out == 0)
        out[new] = d
        front = grown
    return out


def missing_probability(edges: np.ndarray, cos_incidence: np.ndarray,
                        ir_reflectance: np.ndarray, specular: np.ndarray,
                        noise: NoiseSpec) -> np.ndarray:
    """Per-pixel probability (float32) that the Kinect returns no depth.

    Independent causes combine as ``1 - prod(1 - p_i)``: depth edges (``edge_dropout`` at
    the jump, falling linearly to the band's outer pixel), dark surfaces (``dark_dropout``
    below a near-infrared reflectance of 0.03, fading out by 0.10), specular surfaces
    within 15 deg of the mirror direction or beyond 55 deg (``specular_dropout``; a third of
    it in between), incidence beyond ``grazing_angle_deg`` (``grazing_dropout``) and
    ``random_dropout`` everywhere.
    """
    keep = np.full(edges.shape, 1.0 - noise.random_dropout, np.float32)
    width = max(noise.edge_width_px, 1)
    band = edges > 0
    p_edge = noise.edge_dropout * (1.0 - (edges.astype(np.float32) - 1.0) / width)
    keep *= np.where(band, 1.0 - p_edge, 1.0).astype(np.float32)
    dark = np.clip((DARK_NONE - ir_reflectance) / (DARK_NONE - DARK_FULL), 0.0, 1.0)
    keep *= (1.0 - noise.dark_dropout * dark).astype(np.float32)
    theta = np.degrees(np.arccos(np.clip(cos_incidence, 0.0, 1.0)))
    shiny = specular >= SPECULAR_MIN
    extreme = (theta < MIRROR_ANGLE_DEG) | (theta > SPECULAR_GRAZING_DEG)
    p_spec = np.where(shiny, np.where(extreme, noise.specular_dropout,
                                      noise.specular_dropout / 3), 0.0)
    keep *= (1.0 - p_spec).astype(np.float32)
    keep *= np.where(theta > noise.grazing_angle_deg, 1.0 - noise.grazing_dropout,
                     1.0).astype(np.float32)
    return (1.0 - keep).astype(np.float32)


@dataclass(frozen=True, slots=True, eq=False)
class KinectDepthBase:
    """What the per-frame depth noise starts from (see :func:`prepare_kinect_depth`).

    ``z`` is the noise-free z-depth (inf = no reading possible: nothing hit, or the
    projector/infrared shadow), ``sigma`` the axial standard deviation per pixel,
    ``missing`` the uint16 threshold of a random missing reading (``p * 65536``), and
    ``edge_index`` / ``edge_neighbours`` the flat indices of the edge band and of their
    eight neighbours (lateral noise).
    """

    z: np.ndarray
    sigma: np.ndarray
    missing: np.ndarray
    edge_index: np.ndarray
    edge_neighbours: np.ndarray
    depth_range: tuple[float, float]
    noise: NoiseSpec


def prepare_kinect_depth(z: np.ndarray, cos_incidence: np.ndarray,
                         ir_reflectance: np.ndarray, specular: np.ndarray,
                         visible: np.ndarray, depth_range: tuple[float, float],
                         noise: NoiseSpec) -> KinectDepthBase:
    """Precompute the static part of the Kinect depth model for one rendered view.

    ``visible`` marks the pixels whose surface point both the infrared projector and the
    infrared camera see; the others have no depth. With ``noise.enabled`` false the
    sensor is ideal: every pixel in range has its exact depth in millimetres.
    """
    z = np.asarray(z, dtype=np.float32)
    h, w = z.shape
    if not noise.enabled:
        empty = np.zeros(0, np.int64)
        return KinectDepthBase(z, np.zeros_like(z), np.zeros(z.shape, np.uint16), empty,
                               np.zeros((0, 8), np.int64), depth_range, noise)
    zv = np.where(visible, z, np.float32(np.inf)).astype(np.float32)
    sigma = axial_sigma(np.where(np.isfinite(zv), zv, 1.0), cos_incidence,
                        noise.depth_sigma_coeff)
    edges = depth_edges(zv, noise.edge_threshold_m, noise.edge_width_px)
    p = missing_probability(edges, cos_incidence, ir_reflectance, specular, noise)
    missing = np.clip(np.rint(p * 65536.0), 0, 65535).astype(np.uint16)
    band = np.flatnonzero((edges == 1).ravel())
    ys, xs = np.divmod(band, w)
    offs = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]
    nb = np.stack([np.clip(ys + dy, 0, h - 1) * w + np.clip(xs + dx, 0, w - 1)
                   for dy, dx in offs], axis=-1)
    return KinectDepthBase(zv, sigma, missing, band, nb, depth_range, noise)


def kinect_depth(base: KinectDepthBase, rng: np.random.Generator) -> np.ndarray:
    """One noisy Kinect depth frame: ``(H, W)`` uint16 millimetres, 0 = no reading."""
    nz = base.noise
    if not nz.enabled:
        return depth_to_millimetres(base.z, base.depth_range, nz.depth_quantum_m)
    shape = base.z.shape
    flat = base.z.ravel().copy()
    if len(base.edge_index):
        # lateral noise: with probability erf-like in LATERAL_SIGMA_PX, an edge pixel
        # shows a neighbour's depth (the border moves by a pixel, frame to frame)
        p_move = min(1.0, LATERAL_SIGMA_PX / 1.6)
        move = rng.random(len(base.edge_index)) < p_move
        pick = rng.integers(0, 8, len(base.edge_index))
        src = base.edge_neighbours[np.arange(len(base.edge_index)), pick]
        flat[base.edge_index[move]] = base.z.ravel()[src[move]]
    z = flat.reshape(shape)
    noisy = z + base.sigma * standard_normal(rng, shape)
    noisy = quantize_disparity(noisy, nz.depth_step_coeff)
    mm = depth_to_millimetres(noisy, base.depth_range, nz.depth_quantum_m)
    mm[uniform16(rng, shape) < base.missing] = 0
    return mm


# ----------------------------------------------------------------------------- colour


def gaussian_blur(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """Separable Gaussian blur of an ``(H, W)`` or ``(H, W, C)`` float image (edges
    replicated); ``sigma_px <= 0`` returns a float32 copy."""
    img = np.asarray(image, dtype=np.float32)
    if sigma_px <= 0:
        return img.copy()
    r = max(1, math.ceil(3 * sigma_px))
    x = np.arange(-r, r + 1, dtype=np.float64)
    k = np.exp(-0.5 * (x / sigma_px) ** 2)
    k = (k / k.sum()).astype(np.float32)
    out = img
    for axis in (0, 1):
        pad = [(0, 0)] * img.ndim
        pad[axis] = (r, r)
        padded = np.pad(out, pad, mode="edge")
        n = out.shape[axis]
        acc = np.zeros_like(out)
        for i, wgt in enumerate(k):
            acc += wgt * np.take(padded, np.arange(i, i + n), axis=axis)
        out = acc
    return out


_SUBLEVELS = 4  # the noise-free image is kept to a quarter of an 8-bit level


@dataclass(frozen=True, slots=True, eq=False)
class ColorNoiseBase:
    """A blurred noise-free colour image, ready for per-frame noise.

    ``image`` is the blurred image (float32, [0, 255]); ``index`` its value in quarter
    levels times 256 (uint32); ``table`` maps ``index + code`` (``code`` = 8 random bits)
    to the noisy 8-bit value, i.e. ``round(I + sigma(I) * z_code)`` with ``z_code`` the
    normal quantile at ``(code + 0.5) / 256``: one table lookup per pixel and frame.
    """

    image: np.ndarray
    index: np.ndarray
    table: np.ndarray
    sigma: float
    enabled: bool


def shot_noise_sigma(level: np.ndarray, sigma: float) -> np.ndarray:
    """Standard deviation (8-bit levels) of the noise at intensity ``level``: read noise plus
    shot noise, ``var(I) = sigma**2 * (r + (1 - r) * I / 128)`` with ``r = 0.3`` (so that
    ``sigma`` is the value at mid-grey)."""
    r = READ_NOISE_FRACTION
    lv = np.clip(np.asarray(level, dtype=np.float64), 0, 255)
    return np.asarray(sigma * np.sqrt(r + (1 - r) * lv / 128.0))


def prepare_color(image: np.ndarray, sigma: float, blur_px: float, enabled: bool = True
                  ) -> ColorNoiseBase:
    """Blur (optics) a rendered colour image and tabulate its noise (:func:`shot_noise_sigma`).

    ``sigma`` is ``NoiseSpec.rgb_sigma`` or ``camera_1394_sigma``.
    """
    img = np.asarray(image, dtype=np.float32)
    blurred = gaussian_blur(img, blur_px) if enabled else img
    q = np.rint(np.clip(blurred, 0, 255) * _SUBLEVELS).astype(np.uint32)
    levels = np.arange(255 * _SUBLEVELS + 1) / _SUBLEVELS
    z = np.array([NormalDist().inv_cdf((c + 0.5) / 256) for c in range(256)])
    amp = shot_noise_sigma(levels, sigma) if enabled else np.zeros_like(levels)
    table = np.clip(np.rint(levels[:, None] + amp[:, None] * z[None, :]), 0, 255)
    return ColorNoiseBase(blurred, q * np.uint32(256), table.astype(np.uint8).ravel(), sigma,
                          enabled)


def color_noise(base: ColorNoiseBase, rng: np.random.Generator) -> np.ndarray:
    """One noisy frame: ``(H, W, 3)`` uint8 RGB (8 random bits per pixel and channel)."""
    if not base.enabled:
        return np.clip(np.rint(base.image), 0, 255).astype(np.uint8)
    codes = np.frombuffer(rng.bytes(base.index.size), dtype=np.uint8).reshape(base.index.shape)
    return np.take(base.table, base.index + codes)


# ----------------------------------------------------------------------------- laser


def laser_noise(ranges: np.ndarray, cos_incidence: np.ndarray, noise: NoiseSpec,
                rng: np.random.Generator, range_min: float, range_max: float) -> np.ndarray:
    """One noisy scan: Gaussian range noise (``laser_sigma_m``), random missing returns
    (``laser_dropout``), missing returns at incidence beyond ``grazing_angle_deg`` (with
    ``grazing_dropout``); no return (and beyond ``range_max``) is ``inf``."""
    r = np.asarray(ranges, dtype=np.float32)
    if not noise.enabled:
        return np.where((r >= range_min) & (r <= range_max), r, np.inf).astype(np.float32)
    n = len(r)
    noisy = r + np.float32(noise.laser_sigma_m) * rng.standard_normal(n, dtype=np.float32)
    theta = np.degrees(np.arccos(np.clip(cos_incidence, 0.0, 1.0)))
    p = np.where(theta > noise.grazing_angle_deg,
                 1 - (1 - noise.grazing_dropout) * (1 - noise.laser_dropout),
                 noise.laser_dropout)
    drop = rng.random(n) < p
    ok = np.isfinite(r) & ~drop & (noisy >= range_min) & (noisy <= range_max)
    return np.where(ok, noisy, np.inf).astype(np.float32)
