"""What the renderer draws: solids (:class:`Primitive`) with :class:`Material` s, lit by
:class:`Lighting`, and the sRGB colour-space conversions of its shading.

A primitive is a box, an upright cylinder, a bottle or a thin plane, posed in
``base_link``, with an instance id (0 for the room and the furniture) that the instance
mask shows. :mod:`sim.stage` builds the primitives of a scene; :mod:`sim.render` casts
rays at them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.poses import Pose, Vec3

__all__ = [
    "SHAPES",
    "Light",
    "Lighting",
    "Material",
    "Primitive",
    "linear_to_srgb",
    "luma",
    "srgb_to_linear",
]

SHAPES = ("box", "cylinder", "bottle", "plane")


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] to linear light (IEC 61966-2-1)."""
    c = np.asarray(c, dtype=np.float32)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] to sRGB-encoded values in [0, 1] (clipped)."""
    c = np.clip(np.asarray(c, dtype=np.float32), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92,
                    1.055 * np.power(c, 1 / 2.4) - 0.055).astype(np.float32)


@dataclass(frozen=True, slots=True, eq=False)
class Material:
    """How a surface looks.

    ``texture`` is an ``(H, W, 3)`` uint8 sRGB image. With ``tile`` (metres per texture
    repeat) it is repeated over the surface (wood, floor, wall paint); without it, it is
    stretched over each face (a box's faces, a can's label wrapped once around).
    ``specular`` is the Blinn-Phong reflectance (0 = matte), ``shininess`` its exponent.
    ``ir_reflectance`` is the reflectance at the Kinect's and the laser's near-infrared
    wavelength; ``None`` takes the texture's luminance.
    """

    texture: np.ndarray
    tile: float | None = None
    specular: float = 0.0
    shininess: float = 40.0
    ir_reflectance: float | None = None

    def __post_init__(self) -> None:
        t = self.texture
        if t.ndim != 3 or t.shape[2] != 3 or t.dtype != np.uint8 or min(t.shape[:2]) < 1:
            raise ValueError(f"a texture must be an (H, W, 3) uint8 image, got {t.shape} "
                             f"{t.dtype}")
        if self.tile is not None and self.tile <= 0:
            raise ValueError(f"texture tile size must be positive, got {self.tile}")

    @classmethod
    def uniform(cls, rgb: tuple[int, int, int], **kwargs: float | None) -> Material:
        """A single-colour material."""
        return cls(np.array(rgb, dtype=np.uint8).reshape(1, 1, 3), **kwargs)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True, eq=False)
class Primitive:
    """One solid of the scene, posed in ``base_link`` (its origin is its bounding-box centre).

    ``size`` is the full extent along the local x, y, z axes (z up). Shapes: ``box``;
    ``cylinder`` (upright, elliptic if x and y differ); ``bottle`` (a cylinder body, a
    tapered shoulder, a neck and a cap; ``materials`` may give the label, the plastic of
    shoulder and neck, and the cap); ``plane`` (the local x-y rectangle, facing +z, for
    floor, walls and ceiling). ``materials`` holds one material, or for a bottle up to
    three (label, neck, cap; missing ones repeat the last). ``instance_id`` is what the
    instance mask shows (0 = not an object).
    """

    shape: str
    size: Vec3
    pose: Pose
    materials: tuple[Material, ...]
    instance_id: int = 0
    name: str = ""

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"unknown shape {self.shape!r} (known: {', '.join(SHAPES)})")
        if any(s <= 0 for s in self.size[:2]) or (self.shape != "plane" and self.size[2] <= 0):
            raise ValueError(f"{self.name or self.shape}: size must be positive, got {self.size}")
        if not self.materials:
            raise ValueError(f"{self.name or self.shape}: at least one material is needed")
        if not 0 <= self.instance_id <= 65535:
            raise ValueError(f"instance id must fit in uint16, got {self.instance_id}")


@dataclass(frozen=True, slots=True)
class Light:
    """A light: a point light at ``position`` or, when it is ``None``, a directional light
    shining along ``direction`` (from the light towards the scene). ``intensity`` is the
    linear irradiance on a surface facing it (at ``reference_distance`` for a point light,
    falling off with the inverse square), ``color`` its linear RGB tint."""

    intensity: float = 1.0
    position: Vec3 | None = None
    direction: Vec3 = (0.0, 0.0, -1.0)
    color: Vec3 = (1.0, 1.0, 1.0)
    reference_distance: float = 1.5
    shadows: bool = True


@dataclass(frozen=True, slots=True)
class Lighting:
    """Ambient light (linear, relative to full white) plus a few lights; ``exposure`` scales
    the linear image before gamma encoding."""

    ambient: float = 0.25
    lights: tuple[Light, ...] = (Light(intensity=0.8, position=(1.0, 0.4, 2.4)),)
    exposure: float = 1.0
    background: tuple[int, int, int] = (40, 40, 45)


def luma(rgb_linear: np.ndarray) -> np.ndarray:
    """Relative luminance (Rec. 709 weights) of linear RGB."""
    return (rgb_linear @ np.array([0.2126, 0.7152, 0.0722], np.float32)).astype(np.float32)
