"""The ray-casting renderer of the simulated KeJia (open3d ``RaycastingScene``).

The world is a set of :class:`Primitive` s (boxes, cylinders, bottles, thin planes), each a
triangle mesh with a pose in ``base_link``, a :class:`Material` and an instance id (0 for
the room and the furniture). Every triangle corner carries a texture coordinate and a
normal, so that a hit's barycentric coordinates give, with no per-object branching, the
interpolated normal and the (u, v) of the texture. Textures are mip-mapped and sampled
trilinearly, the level of detail following each hit's footprint (distance, incidence and
the angle a pixel covers), so that distant patterns do not alias.

Colour is shaded in linear light (sRGB textures are linearised first): ambient plus, for
each light that the hit point sees (shadow rays), Lambert's cosine term, plus a
Blinn-Phong highlight on specular materials; the result is gamma-encoded back to sRGB.
Colour images may be supersampled (``supersample`` x ``supersample`` rays per pixel, box
filtered: anti-aliased silhouettes); depth, the instance mask and the surface attributes
the noise models need come from one ray through each pixel centre. ``docs/simulator.md``
gives the equations.

Everything here is noise-free and deterministic: objects are static during a session, so
a session renders each sensor once and :mod:`sim.noise` draws per-frame noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from recorder.samples import Vec3
from sim.scene import LightingSpec, ObjectSpec, Pose, SceneSpec
from sim.sensors import LaserModel, PinholeCamera, rotation_matrix

__all__ = [
    "CameraRender",
    "LaserRender",
    "Light",
    "Lighting",
    "Material",
    "Primitive",
    "Renderer",
    "lighting_from_spec",
    "linear_to_srgb",
    "mean_reflectance",
    "object_primitives",
    "room_primitives",
    "scene_primitives",
    "srgb_to_linear",
]

SHAPES = ("box", "cylinder", "bottle", "plane")
_BAND_RAYS = 1 << 16  # rays per band of a camera image (the arrays of a band fit in cache)
_SEGMENTS = 48  # facets around a cylinder; smooth normals hide them in the shading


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


@dataclass(frozen=True, slots=True, eq=False)
class CameraRender:
    """The noise-free render of one camera.

    ``color`` is ``(H, W, 3)`` float32 sRGB in [0, 255] (not yet quantised); ``depth`` the
    z-depth along the optical axis in metres (inf where nothing is hit); ``instance`` the
    uint16 instance ids; ``cos_incidence`` the cosine between the viewing ray and the surface
    normal; ``ir_reflectance`` and ``specular`` the surface's; ``points`` the hit points in
    ``base_link`` (nan where nothing is hit).
    """

    camera: PinholeCamera
    pose: Pose
    color: np.ndarray
    depth: np.ndarray
    instance: np.ndarray
    cos_incidence: np.ndarray
    ir_reflectance: np.ndarray
    specular: np.ndarray
    points: np.ndarray


@dataclass(frozen=True, slots=True, eq=False)
class LaserRender:
    """The noise-free render of one scan: ranges in metres (inf = no return within range)."""

    model: LaserModel
    pose: Pose
    ranges: np.ndarray
    cos_incidence: np.ndarray
    ir_reflectance: np.ndarray
    instance: np.ndarray


# ------------------------------------------------------------------------- meshes


@dataclass(slots=True)
class _Mesh:
    vertices: np.ndarray  # (V, 3) local
    triangles: np.ndarray  # (M, 3) int
    corner_uv: np.ndarray  # (M, 3, 2)
    corner_normals: np.ndarray  # (M, 3, 3) local
    part: np.ndarray  # (M,) index into the primitive's materials
    uv_metric: np.ndarray  # (M,) bool: uv in metres (divided by the tile size when tiled)


def _empty_mesh() -> _Mesh:
    return _Mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros((0, 3, 2)),
                 np.zeros((0, 3, 3)), np.zeros(0, np.int64), np.zeros(0, bool))


def _concat(meshes: Sequence[_Mesh]) -> _Mesh:
    out = _empty_mesh()
    offset = 0
    tris = []
    for m in meshes:
        tris.append(m.triangles + offset)
        offset += len(m.vertices)
    out.vertices = np.concatenate([m.vertices for m in meshes])
    out.triangles = np.concatenate(tris)
    out.corner_uv = np.concatenate([m.corner_uv for m in meshes])
    out.corner_normals = np.concatenate([m.corner_normals for m in meshes])
    out.part = np.concatenate([m.part for m in meshes])
    out.uv_metric = np.concatenate([m.uv_metric for m in meshes])
    return out


def _quad(center: np.ndarray, right: np.ndarray, up: np.ndarray, width: float, height: float,
          part: int = 0, metric: bool = False) -> _Mesh:
    """A rectangle seen from the side its normal ``right x up`` points to; the texture's
    u runs along ``right``, its v downwards (against ``up``)."""
    normal = np.cross(right, up)
    hw, hh = width / 2, height / 2
    corners = np.array([center - right * hw + up * hh, center + right * hw + up * hh,
                        center + right * hw - up * hh, center - right * hw - up * hh])
    if metric:  # texture coordinates in metres along the face (for tiled materials)
        uv = np.array([[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]])
    else:
        uv = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    # counter-clockwise seen from the normal's side
    tri = np.array([[0, 2, 1], [0, 3, 2]])
    return _Mesh(corners, tri, uv[tri], np.broadcast_to(normal, (2, 3, 3)).copy(),
                 np.full(2, part), np.full(2, metric))


def _box_mesh(size: Vec3, metric: bool) -> _Mesh:
    sx, sy, sz = (s / 2 for s in size)
    ex, ey, ez = np.eye(3)
    faces = [
        # outward normal, right (as seen from outside, up = +z for the sides), up
        (-ex * sx, -ey, ez, 2 * sy, 2 * sz),  # front: faces the robot
        (ex * sx, ey, ez, 2 * sy, 2 * sz),  # back
        (ey * sy, -ex, ez, 2 * sx, 2 * sz),  # left side
        (-ey * sy, ex, ez, 2 * sx, 2 * sz),  # right side
        (ez * sz, -ey, ex, 2 * sy, 2 * sx),  # top: reads upright from the robot
        (-ez * sz, -ey, -ex, 2 * sy, 2 * sx),  # bottom
    ]
    return _concat([_quad(c, r, u, w, h, 0, metric) for c, r, u, w, h in faces])


def _lathe_mesh(profile: Sequence[tuple[float, float, int]], rx: float, ry: float,
                v_ranges: dict[int, tuple[float, float]], cap_parts: tuple[int, int]) -> _Mesh:
    """A solid of revolution about local z.

    ``profile`` is a list of ``(z, relative radius, part)`` rings from bottom to top; the band
    between ring i and i+1 belongs to ring i+1's part. The label of each part is wrapped once
    around (u = angle / 2 pi, u = 0.5 facing -x, i.e. the robot) with v spanning the part's
    ``v_ranges`` z interval top to bottom. Caps (parts ``cap_parts``: bottom, top) close the
    solid.
    """
    n = _SEGMENTS
    phi = np.linspace(0.0, 2 * np.pi, n + 1)  # duplicated seam column for the texture
    cos, sin = np.cos(phi), np.sin(phi)
    zs = np.array([p[0] for p in profile])
    rs = np.array([p[1] for p in profile])
    meshes: list[_Mesh] = []
    for i in range(len(profile) - 1):
        part = profile[i + 1][2]
        z0, z1, r0, r1 = zs[i], zs[i + 1], rs[i], rs[i + 1]
        if z1 <= z0:
            continue
        lo, hi = v_ranges[part]
        # slope of the band: the normal leans up where the radius shrinks
        dz, dr = z1 - z0, r1 - r0
        ring0 = np.stack([rx * r0 * cos, ry * r0 * sin, np.full(n + 1, z0)], axis=-1)
        ring1 = np.stack([rx * r1 * cos, ry * r1 * sin, np.full(n + 1, z1)], axis=-1)
        # normal of an elliptic cylinder: (cos/rx, sin/ry) in the plane, tilted by the slope
        nrm = np.stack([cos / rx, sin / ry, np.zeros(n + 1)], axis=-1)
        nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
        tilt = -dr * max(rx, ry) / math.hypot(dz, dr * max(rx, ry))
        nrm = nrm * math.sqrt(max(0.0, 1 - tilt * tilt)) + np.array([0.0, 0.0, tilt])
        u = (phi - np.pi) / (2 * np.pi) + 0.5
        v0, v1 = (hi - z0) / (hi - lo), (hi - z1) / (hi - lo)
        verts = np.concatenate([ring0, ring1])
        a = np.arange(n)
        tri = np.concatenate([np.stack([a, a + 1, n + 1 + a + 1], -1),
                              np.stack([a, n + 1 + a + 1, n + 1 + a], -1)])
        uv_all = np.concatenate([np.stack([u, np.full(n + 1, v0)], -1),
                                 np.stack([u, np.full(n + 1, v1)], -1)])
        nrm_all = np.concatenate([nrm, nrm])
        meshes.append(_Mesh(verts, tri, uv_all[tri], nrm_all[tri], np.full(len(tri), part),
                            np.zeros(len(tri), bool)))
    for z, r, part, up in ((zs[0], rs[0], cap_parts[0], False),
                           (zs[-1], rs[-1], cap_parts[1], True)):
        if r <= 0:
            continue
        ring = np.stack([rx * r * cos[:-1], ry * r * sin[:-1], np.full(n, z)], axis=-1)
        verts = np.concatenate([[[0.0, 0.0, z]], ring])
        a = np.arange(n)
        tri = np.stack([np.zeros(n, int), 1 + a, 1 + (a + 1) % n], -1)
        if not up:
            tri = tri[:, [0, 2, 1]]
        # planar mapping of the cap onto the texture's centre, read from the robot's side
        uv_v = np.stack([0.5 - verts[:, 1] / (2 * rx * r + 1e-12) * 0.5,
                         0.5 - verts[:, 0] / (2 * ry * r + 1e-12) * 0.5], -1)
        normal = np.array([0.0, 0.0, 1.0 if up else -1.0])
        meshes.append(_Mesh(verts, tri, uv_v[tri], np.broadcast_to(normal, (n, 3, 3)).copy(),
                            np.full(n, part), np.zeros(n, bool)))
    return _concat(meshes)


def _bottle_profile(height: float) -> tuple[list[tuple[float, float, int]],
                                            dict[int, tuple[float, float]]]:
    from sim.textures import BOTTLE_LABEL_FRACTION  # the label covers the body

    h = height
    z = -h / 2
    body_top = z + BOTTLE_LABEL_FRACTION * h
    shoulder_top, neck_top = z + 0.80 * h, z + 0.90 * h
    profile = [(z, 1.0, 0), (body_top, 1.0, 0), (shoulder_top, 0.42, 1), (neck_top, 0.36, 1),
               (neck_top, 0.42, 2), (z + h, 0.42, 2)]
    v_ranges = {0: (z, body_top), 1: (body_top, neck_top), 2: (neck_top, z + h)}
    return profile, v_ranges


def _primitive_mesh(p: Primitive) -> _Mesh:
    sx, sy, sz = p.size
    metric = p.materials[0].tile is not None
    if p.shape == "box":
        return _box_mesh(p.size, metric)
    if p.shape == "plane":
        return _quad(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), sx, sy, 0,
                     metric)
    if p.shape == "cylinder":
        prof = [(-sz / 2, 1.0, 0), (sz / 2, 1.0, 0)]
        return _lathe_mesh(prof, sx / 2, sy / 2, {0: (-sz / 2, sz / 2)}, (1, 1))
    profile, v_ranges = _bottle_profile(sz)
    return _lathe_mesh(profile, sx / 2, sy / 2, v_ranges, (1, 2))


# ------------------------------------------------------------------------- renderer


@dataclass(slots=True)
class _Hits:
    t: np.ndarray  # (N,) hit parameter (inf = none)
    hit: np.ndarray  # (N,) bool
    tri: np.ndarray  # (N,) global triangle index (0 where no hit)
    bary: np.ndarray  # (N, 2)
    points: np.ndarray  # (N, 3) world
    normals: np.ndarray  # (N, 3) world, unit, facing the ray's origin
    cos: np.ndarray  # (N,) cosine of the incidence angle (0 where no hit)
    distance: np.ndarray  # (N,) ray length to the hit in metres
    view: np.ndarray  # (N, 3) unit vector from the hit back to the ray's origin


@dataclass(slots=True)
class _TextureAtlas:
    """Every material's mip-mapped texture in one flat texel array.

    Level ``l`` of material ``k`` is entry ``level_base[k] + l``; each entry is stored with
    a one-texel border (wrapped for tiled materials, replicated for stretched ones), so that
    bilinear filtering never needs a modulo.
    """

    texels: np.ndarray  # (T, 3) float32 linear RGB
    entry_offset: np.ndarray  # (E,) int64 offset of the padded level
    entry_width: np.ndarray  # (E,) int64 unpadded width
    entry_height: np.ndarray  # (E,) int64
    level_base: np.ndarray  # (K,) int64
    levels: np.ndarray  # (K,) int64
    tiled: np.ndarray  # (K,) bool
    specular: np.ndarray  # (K,) float32
    shininess: np.ndarray  # (K,) float32
    ir: np.ndarray  # (K,) float32 (nan = from the texture)


def _mip_levels(lin: np.ndarray) -> list[np.ndarray]:
    """The box-filtered pyramid of a linear-light image, down to a single texel."""
    out = [lin]
    while max(out[-1].shape[:2]) > 1:
        img = out[-1]
        h, w = img.shape[:2]
        if h > 1:
            img = img[: h // 2 * 2]
            img = 0.5 * (img[0::2] + img[1::2])
        if w > 1:
            img = img[:, : w // 2 * 2]
            img = 0.5 * (img[:, 0::2] + img[:, 1::2])
        out.append(img.astype(np.float32))
    return out


class Renderer:
    """Ray-casts a static set of primitives under fixed lighting.

    Build it once per scene; :meth:`render_camera` and :meth:`render_laser` are pure
    functions of their arguments (the same inputs give bit-identical outputs).
    """

    def __init__(self, primitives: Sequence[Primitive], lighting: Lighting | None = None) -> None:
        import open3d as o3d  # heavy; imported where rendering starts

        if not primitives:
            raise ValueError("a scene needs at least one primitive to render")
        self.primitives = tuple(primitives)
        self.lighting = lighting if lighting is not None else Lighting()
        self._o3d = o3d
        self._scene = o3d.t.geometry.RaycastingScene(nthreads=0)
        materials: list[Material] = []
        mat_index: dict[int, int] = {}
        uvs, normals, tri_mat, tri_inst, tri_metric, areas = [], [], [], [], [], []
        tri_offset: list[int] = []
        count = 0
        for prim in self.primitives:
            mesh = _primitive_mesh(prim)
            rot = rotation_matrix(prim.pose)
            pos = np.asarray(prim.pose.position, dtype=float)
            verts = mesh.vertices @ rot.T + pos
            gid = self._scene.add_triangles(
                self._tensor(verts.astype(np.float32)),
                self._tensor(mesh.triangles.astype(np.uint32)))
            if gid != len(tri_offset):  # open3d numbers geometries 0, 1, 2, ...
                raise RuntimeError(f"unexpected geometry id {gid} from open3d")
            tri_offset.append(count)
            count += len(mesh.triangles)
            idx = []
            for m in prim.materials:
                if id(m) not in mat_index:
                    mat_index[id(m)] = len(materials)
                    materials.append(m)
                idx.append(mat_index[id(m)])
            part = np.minimum(mesh.part, len(idx) - 1)
            tri_mat.append(np.asarray(idx)[part])
            tri_inst.append(np.full(len(mesh.triangles), prim.instance_id, np.uint16))
            tri_metric.append(mesh.uv_metric)
            uvs.append(mesh.corner_uv)
            normals.append(mesh.corner_normals @ rot.T)
            tv = verts[mesh.triangles]
            areas.append(0.5 * np.linalg.norm(np.cross(tv[:, 1] - tv[:, 0], tv[:, 2] - tv[:, 0]),
                                              axis=-1))
        self._tri_offset = np.asarray(tri_offset, dtype=np.int64)
        self._corner_uv = np.concatenate(uvs).astype(np.float32)
        self._corner_normals = np.concatenate(normals).astype(np.float32)
        spread = np.ptp(self._corner_normals, axis=1).max(axis=1)
        self._tri_smooth = spread > 1e-6
        face = self._corner_normals.mean(axis=1)
        self._face_normals = (face / np.linalg.norm(face, axis=1, keepdims=True)
                              ).astype(np.float32)
        self._tri_mat = np.concatenate(tri_mat).astype(np.int64)
        # metric texture coordinates of tiled materials become repeats of the tile
        tile = np.asarray([m.tile or 1.0 for m in materials])[self._tri_mat]
        metric = np.concatenate(tri_metric)
        self._corner_uv[metric] /= tile[metric, None, None].astype(np.float32)
        self._tri_inst = np.concatenate(tri_inst)
        self._atlas = self._build_atlas(materials)
        # texels per metre of each triangle at mip level 0 (for the level of detail)
        cu = self._corner_uv.astype(np.float64)
        uv_area = 0.5 * np.abs((cu[:, 1, 0] - cu[:, 0, 0]) * (cu[:, 2, 1] - cu[:, 0, 1])
                               - (cu[:, 2, 0] - cu[:, 0, 0]) * (cu[:, 1, 1] - cu[:, 0, 1]))
        e0 = self._atlas.level_base[self._tri_mat]
        texels = uv_area * self._atlas.entry_width[e0] * self._atlas.entry_height[e0]
        self._tri_density = np.sqrt(texels / np.maximum(np.concatenate(areas), 1e-12)
                                    ).astype(np.float32)
        self._invalid = self._scene.INVALID_ID

    def _tensor(self, a: np.ndarray) -> Any:
        return self._o3d.core.Tensor.from_numpy(np.ascontiguousarray(a))

    @staticmethod
    def _build_atlas(materials: Sequence[Material]) -> _TextureAtlas:
        flat: list[np.ndarray] = []
        offs: list[int] = []
        ws: list[int] = []
        hs: list[int] = []
        base: list[int] = []
        nlev: list[int] = []
        off = 0
        for m in materials:
            lin = srgb_to_linear(m.texture.astype(np.float32) / 255.0)
            levels = _mip_levels(lin)
            base.append(len(offs))
            nlev.append(len(levels))
            for lev in levels:
                h, w = lev.shape[:2]
                padded = np.pad(lev, ((1, 1), (1, 1), (0, 0)),
                                mode="wrap" if m.tile is not None else "edge")
                flat.append(padded.reshape(-1, 3))
                offs.append(off)
                ws.append(w)
                hs.append(h)
                off += (h + 2) * (w + 2)
        return _TextureAtlas(
            texels=np.ascontiguousarray(np.concatenate(flat), dtype=np.float32),
            entry_offset=np.asarray(offs, np.int64), entry_width=np.asarray(ws, np.int64),
            entry_height=np.asarray(hs, np.int64), level_base=np.asarray(base, np.int64),
            levels=np.asarray(nlev, np.int64),
            tiled=np.asarray([m.tile is not None for m in materials]),
            specular=np.asarray([m.specular for m in materials], np.float32),
            shininess=np.asarray([m.shininess for m in materials], np.float32),
            ir=np.asarray([np.nan if m.ir_reflectance is None else m.ir_reflectance
                           for m in materials], np.float32))

    # ----------------------------------------------------------------- ray casting

    def _cast(self, origins: np.ndarray, directions: np.ndarray) -> _Hits:
        dirs = np.ascontiguousarray(directions.reshape(-1, 3), dtype=np.float32)
        orig = np.broadcast_to(np.asarray(origins, np.float32), dirs.shape)
        rays = np.concatenate([orig, dirs], axis=-1)
        out = self._scene.cast_rays(self._tensor(rays), nthreads=0)
        t = out["t_hit"].numpy()
        gid = out["geometry_ids"].numpy()
        hit = (gid != self._invalid) & np.isfinite(t)
        safe_gid = np.where(hit, gid, 0).astype(np.int64)
        prim = np.where(hit, out["primitive_ids"].numpy(), 0).astype(np.int64)
        tri = np.where(hit, self._tri_offset[safe_gid] + prim, 0)
        bary = out["primitive_uvs"].numpy()
        t = np.where(hit, t, np.float32(np.inf)).astype(np.float32)
        points = orig + dirs * np.where(hit, t, np.float32(np.nan))[:, None]
        w = np.empty((len(t), 3), np.float32)
        w[:, 1:] = bary
        w[:, 0] = 1 - bary[:, 0] - bary[:, 1]
        # flat faces: the triangle's normal; curved ones: interpolate the corner normals
        nrm = np.take(self._face_normals, tri, axis=0)
        smooth = np.flatnonzero(np.take(self._tri_smooth, tri) & hit)
        if len(smooth):
            st = tri[smooth]
            cn = np.take(self._corner_normals.reshape(-1, 9), st, axis=0)
            ws = w[smooth]
            sn = cn[:, 0:3] * ws[:, 0:1] + cn[:, 3:6] * ws[:, 1:2] + cn[:, 6:9] * ws[:, 2:3]
            sn /= np.maximum(np.sqrt(np.einsum("nc,nc->n", sn, sn)), 1e-12)[:, None]
            nrm[smooth] = sn
        # face the viewer (thin planes are seen from both sides)
        flip = np.einsum("nc,nc->n", nrm, dirs) > 0
        nrm[flip] = -nrm[flip]
        unit = dirs / np.sqrt(np.einsum("nc,nc->n", dirs, dirs))[:, None]
        cos = np.where(hit, -np.einsum("nc,nc->n", nrm, unit), 0).astype(np.float32)
        dist = t * np.sqrt(np.einsum("nc,nc->n", dirs, dirs))
        return _Hits(t=t, hit=hit, tri=tri, bary=w, points=points, normals=nrm, cos=cos,
                     distance=dist, view=-unit)

    def _subset(self, h: _Hits, idx: np.ndarray) -> _Hits:
        if len(idx) == len(h.t):  # every ray hit (a closed room): nothing to select
            return h
        return _Hits(h.t[idx], h.hit[idx], h.tri[idx], h.bary[idx], h.points[idx],
                     h.normals[idx], h.cos[idx], h.distance[idx], h.view[idx])

    def _uv(self, h: _Hits) -> tuple[np.ndarray, np.ndarray]:
        cu = np.take(self._corner_uv.reshape(-1, 6), h.tri, axis=0)
        w = h.bary
        uv = cu[:, 0:2] * w[:, 0:1] + cu[:, 2:4] * w[:, 1:2] + cu[:, 4:6] * w[:, 2:3]
        return uv, np.take(self._tri_mat, h.tri)

    def _albedo(self, h: _Hits, pixel_angle: float) -> tuple[np.ndarray, np.ndarray]:
        """Trilinearly filtered texture colour (linear RGB) of the hits, and their materials.

        ``pixel_angle`` is the angle one sample covers (1 / focal length); with the hit
        distance and incidence it gives the surface footprint and the mip level.
        """
        uv, mat = self._uv(h)
        a = self._atlas
        footprint = h.distance * np.float32(pixel_angle) / np.sqrt(np.maximum(h.cos, 0.05))
        lod = np.log2(np.maximum(footprint * np.take(self._tri_density, h.tri), 1e-6))
        top = (np.take(a.levels, mat) - 1).astype(np.float32)
        lod = np.clip(lod, 0, top)
        l0 = np.floor(lod)
        frac = lod - l0
        base = np.take(a.level_base, mat)
        col = self._bilinear(uv, mat, base + l0.astype(np.int64))
        # blend two levels only where the level of detail is well between them (a cheap
        # trilinear filter: within 0.2 of a level, that level alone is sampled)
        frac = np.clip((frac - 0.2) / 0.6, 0, 1)
        blend = np.flatnonzero(frac > 0)
        if len(blend):
            fb = frac[blend, None]
            upper = self._bilinear(uv[blend], mat[blend], base[blend]
                                   + l0[blend].astype(np.int64) + 1)
            col[blend] = col[blend] * (1 - fb) + upper * fb
        return col, mat

    def _bilinear(self, uv: np.ndarray, mat: np.ndarray, entry: np.ndarray) -> np.ndarray:
        a = self._atlas
        w = np.take(a.entry_width, entry)
        hgt = np.take(a.entry_height, entry)
        wf, hf = w.astype(np.float32), hgt.astype(np.float32)
        # stretched textures clamp to their border texels, tiled ones repeat
        tiled = np.take(a.tiled, mat)
        u = np.where(tiled, uv[:, 0], np.clip(uv[:, 0], 0.5 / wf, 1 - 0.5 / wf))
        v = np.where(tiled, uv[:, 1], np.clip(uv[:, 1], 0.5 / hf, 1 - 0.5 / hf))
        u = u - np.floor(u)
        v = v - np.floor(v)
        x = u * wf - 0.5
        y = v * hf - 0.5
        x0 = np.floor(x)
        y0 = np.floor(y)
        fx = (x - x0)[:, None]
        fy = (y - y0)[:, None]
        stride = w + 2
        i00 = np.take(a.entry_offset, entry) + (y0.astype(np.int64) + 1) * stride \
            + x0.astype(np.int64) + 1
        t = a.texels
        top = np.take(t, i00, axis=0) * (1 - fx) + np.take(t, i00 + 1, axis=0) * fx
        i10 = i00 + stride
        bot = np.take(t, i10, axis=0) * (1 - fx) + np.take(t, i10 + 1, axis=0) * fx
        return top * (1 - fy) + bot * fy

    def _shade(self, h: _Hits, pixel_angle: float) -> tuple[np.ndarray, np.ndarray]:
        """Linear RGB of every ray (the background colour where nothing is hit) and the
        albedo (linear RGB, 0 where nothing is hit)."""
        lt = self.lighting
        bg = srgb_to_linear(np.asarray(lt.background, np.float32) / 255.0)
        out = np.broadcast_to(bg, (len(h.t), 3)).copy()
        albedo_all = np.zeros((len(h.t), 3), np.float32)
        idx = np.flatnonzero(h.hit)
        if len(idx) == 0:
            return out, albedo_all
        sub = self._subset(h, idx)
        albedo, mat = self._albedo(sub, pixel_angle)
        albedo_all[idx] = albedo
        n = sub.normals
        p = sub.points
        view = sub.view
        ks = self._atlas.specular[mat]
        shiny = np.flatnonzero(ks > 0)
        irradiance = np.full((len(idx), 3), np.float32(lt.ambient), np.float32)
        highlight = np.zeros((len(idx), 3), np.float32)
        eps = np.float32(1e-4)
        for light in lt.lights:
            if light.position is not None:
                to_l = np.asarray(light.position, np.float32) - p
                dist = np.sqrt(np.einsum("nc,nc->n", to_l, to_l))
                ldir = to_l / dist[:, None]
                power = (light.intensity * (light.reference_distance
                                            / np.maximum(dist, 1e-3)) ** 2).astype(np.float32)
            else:
                d = -np.asarray(light.direction, np.float32)
                ldir = np.broadcast_to(d / np.linalg.norm(d), p.shape)
                power = np.full(len(p), light.intensity, np.float32)
            ndl = np.einsum("nc,nc->n", n, ldir)
            lit = ndl > 0
            if light.shadows and lit.any():
                li = np.flatnonzero(lit)
                origin = p[li] + n[li] * eps
                if light.position is not None:  # t = 1 at the light: occluders before it
                    seg = np.asarray(light.position, np.float32) - origin
                    tfar = 1.0 - 1e-4
                else:
                    seg = ldir[li]
                    tfar = float(np.inf)
                rays = np.concatenate([origin, seg], -1).astype(np.float32)
                occ = self._scene.test_occlusions(self._tensor(rays), tnear=0.0,
                                                  tfar=tfar, nthreads=0).numpy()
                lit[li[occ]] = False
            tint = np.asarray(light.color, np.float32)
            irradiance += (np.where(lit, ndl, 0) * power)[:, None] * tint
            if len(shiny):
                half = ldir[shiny] + view[shiny]
                half /= np.maximum(np.sqrt(np.einsum("nc,nc->n", half, half)), 1e-12)[:, None]
                ndh = np.clip(np.einsum("nc,nc->n", n[shiny], half), 0, 1)
                spec = ks[shiny] * ndh ** self._atlas.shininess[mat[shiny]] * power[shiny]
                highlight[shiny] += np.where(lit[shiny], spec, 0)[:, None] * tint
        out[idx] = (albedo * irradiance + highlight) * np.float32(lt.exposure)
        return out, albedo_all

    def _surface(self, h: _Hits, pixel_angle: float, albedo: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Per ray: near-infrared reflectance and specular reflectance (0 where no hit);
        ``albedo`` (per ray, from :meth:`_shade`) saves sampling the textures again."""
        ir = np.zeros(len(h.t), np.float32)
        spec = np.zeros(len(h.t), np.float32)
        idx = np.flatnonzero(h.hit)
        if len(idx):
            sub = self._subset(h, idx)
            mat = np.take(self._tri_mat, sub.tri)
            fixed = self._atlas.ir[mat]
            ir[idx] = fixed
            free = np.flatnonzero(np.isnan(fixed))
            if len(free) and albedo is not None:
                ir[idx[free]] = _luma(albedo[idx[free]])
            elif len(free):
                sampled, _ = self._albedo(self._subset(sub, free), pixel_angle)
                ir[idx[free]] = _luma(sampled)
            spec[idx] = self._atlas.specular[mat]
        return ir, spec

    # ----------------------------------------------------------------- sensors

    def render_camera(self, camera: PinholeCamera, pose: Pose, supersample: int = 2
                      ) -> CameraRender:
        """Render ``camera`` at ``pose`` (its optical frame in ``base_link``).

        The image is rendered in bands of rows (the arrays of a band stay in the CPU's
        caches); every ray is independent, so the result does not depend on the banding.
        """
        if supersample < 1:
            raise ValueError(f"supersample must be >= 1, got {supersample}")
        rot = rotation_matrix(pose).astype(np.float32)
        origin = np.asarray(pose.position, dtype=np.float32)
        hh, ww = camera.height, camera.width
        angle = 1.0 / math.sqrt(camera.fx * camera.fy)
        dirs = (camera.ray_directions() @ rot.T).astype(np.float32)
        dirs_s = None
        if supersample > 1:
            dirs_s = (camera.scaled(supersample).ray_directions() @ rot.T).astype(np.float32)
        color = np.empty((hh, ww, 3), np.float32)
        depth = np.empty((hh, ww), np.float32)
        inst = np.empty((hh, ww), np.uint16)
        cos = np.empty((hh, ww), np.float32)
        ir = np.empty((hh, ww), np.float32)
        spec = np.empty((hh, ww), np.float32)
        points = np.empty((hh, ww, 3), np.float32)
        band = max(1, _BAND_RAYS // (ww * supersample * supersample))
        for y0 in range(0, hh, band):
            y1 = min(hh, y0 + band)
            h = self._cast(origin, dirs[y0:y1].reshape(-1, 3))
            if dirs_s is None:
                lin, albedo = self._shade(h, angle)
                ir_b, spec_b = self._surface(h, angle, albedo)
            else:
                ir_b, spec_b = self._surface(h, angle)
                ss = supersample
                hs = self._cast(origin, dirs_s[y0 * ss:y1 * ss].reshape(-1, 3))
                lin, _ = self._shade(hs, angle / ss)
                lin = lin.reshape(y1 - y0, ss, ww, ss, 3).mean(axis=(1, 3))
            rows = y1 - y0
            color[y0:y1] = linear_to_srgb(lin.reshape(rows, ww, 3)) * np.float32(255.0)
            depth[y0:y1] = h.t.reshape(rows, ww)
            inst[y0:y1] = np.where(h.hit, np.take(self._tri_inst, h.tri), 0).reshape(rows, ww)
            cos[y0:y1] = h.cos.reshape(rows, ww)
            ir[y0:y1] = ir_b.reshape(rows, ww)
            spec[y0:y1] = spec_b.reshape(rows, ww)
            points[y0:y1] = h.points.reshape(rows, ww, 3)
        return CameraRender(camera=camera, pose=pose, color=color, depth=depth, instance=inst,
                            cos_incidence=cos, ir_reflectance=ir, specular=spec, points=points)

    def visible_from(self, points: np.ndarray, origin: Vec3, tolerance: float = 2e-3
                     ) -> np.ndarray:
        """Whether each point (``(..., 3)``, nan = none) is seen from ``origin`` unoccluded.

        Used for the Kinect's projector and infrared camera: a point the projected pattern
        does not reach, or the infrared camera does not see, has no depth (the "shadow").
        """
        p = np.asarray(points, dtype=np.float64)
        shape = p.shape[:-1]
        flat = p.reshape(-1, 3)
        ok = np.isfinite(flat).all(axis=-1)
        out = np.zeros(len(flat), bool)
        idx = np.flatnonzero(ok)
        if len(idx) == 0:
            return out.reshape(shape)
        o = np.asarray(origin, dtype=np.float64)
        d = flat[idx] - o  # unnormalised: t = 1 at the point
        length = np.linalg.norm(d, axis=-1)
        rays = np.concatenate([np.broadcast_to(o, d.shape), d], -1).astype(np.float32)
        t = self._scene.cast_rays(self._tensor(rays), nthreads=0)["t_hit"].numpy()
        out[idx] = t >= 1.0 - tolerance / np.maximum(length, 1e-9)
        return out.reshape(shape)

    def render_laser(self, model: LaserModel, pose: Pose) -> LaserRender:
        """Render a planar scan from ``pose`` (the laser frame in ``base_link``)."""
        dirs = model.ray_directions() @ rotation_matrix(pose).T.astype(np.float32)
        h = self._cast(np.asarray(pose.position, dtype=np.float32), dirs)
        ir, _ = self._surface(h, model.angle_increment)
        ok = h.hit & (h.distance >= model.range_min) & (h.distance <= model.range_max)
        rng = np.where(ok, h.distance, np.inf).astype(np.float32)
        inst = np.where(h.hit, np.take(self._tri_inst, h.tri), 0).astype(np.uint16)
        return LaserRender(model=model, pose=pose, ranges=rng, cos_incidence=h.cos,
                           ir_reflectance=ir, instance=inst)


def _luma(rgb_linear: np.ndarray) -> np.ndarray:
    """Relative luminance (Rec. 709 weights) of linear RGB."""
    return (rgb_linear @ np.array([0.2126, 0.7152, 0.0722], np.float32)).astype(np.float32)


# ------------------------------------------------------------------------- the scene's world

SPECULAR_REFLECTANCE = 0.55  # Blinn-Phong k_s of metal and glass ("specular" objects)
MATTE_REFLECTANCE = 0.04  # the slight gloss of printed cardboard and plastic
DARK_IR_REFLECTANCE = 0.03  # near-infrared reflectance of "dark" objects (black plastic)


def mean_reflectance(texture: np.ndarray) -> float:
    """The mean relative luminance (linear) of an sRGB texture: a surface's reflectance."""
    lin = srgb_to_linear(np.asarray(texture, np.float32) / 255.0)
    return float(_luma(lin.reshape(-1, 3)).mean())


def lighting_from_spec(spec: LightingSpec) -> Lighting:
    """The scene's directional light and ambient term."""
    return Lighting(ambient=spec.ambient,
                    lights=(Light(intensity=spec.intensity, direction=spec.direction),))


def _tint(rgb: Sequence[int], towards: int, amount: float) -> tuple[int, int, int]:
    r, g, b = (round(c + (towards - c) * amount) for c in rgb)
    return (r, g, b)


def object_primitives(scene: SceneSpec) -> list[Primitive]:
    """One primitive per object of ``scene``, at its resolved pose, with its label texture."""
    from sim.textures import object_texture

    out = []
    for r in scene.resolved_objects():
        o: ObjectSpec = r.spec
        ks = SPECULAR_REFLECTANCE if o.specular else MATTE_REFLECTANCE
        shin = 60.0 if o.specular else 12.0
        texture = object_texture(o)
        # near-infrared reflectance: printing inks are mostly transparent in the near
        # infrared, so a label reflects about its average; "dark" objects absorb it
        ir = DARK_IR_REFLECTANCE if o.dark else mean_reflectance(texture)
        label = Material(texture, specular=ks, shininess=shin, ir_reflectance=ir)
        pose = Pose(tuple(r.position), tuple(r.rotation))  # type: ignore[arg-type]
        main = o.colors[0]
        if o.shape == "box":
            prim = Primitive("box", o.size, pose, (label,), o.id, o.name)
        elif o.shape == "can":  # printed side, bare metal top and bottom
            metal = Material.uniform((176, 176, 180), specular=0.6, shininess=50.0,
                                     ir_reflectance=DARK_IR_REFLECTANCE if o.dark else 0.5)
            prim = Primitive("cylinder", o.size, pose, (label, metal), o.id, o.name)
        else:  # bottle: label on the body, plastic or glass shoulder and neck, a cap
            # glass (specular) takes the label's dominant colour, plastic a light tint
            neck_rgb = _tint(main, 0, 0.2) if o.specular else _tint(o.colors[-1], 235, 0.5)
            plastic = Material.uniform(neck_rgb, specular=max(ks, 0.2), shininess=40.0,
                                       ir_reflectance=ir)
            cap = Material.uniform(_tint(main, 0, 0.15), specular=0.1, shininess=20.0,
                                   ir_reflectance=ir)
            prim = Primitive("bottle", o.size, pose, (label, plastic, cap), o.id, o.name)
        out.append(prim)
    return out


def room_primitives(scene: SceneSpec) -> list[Primitive]:
    """The table (top and four legs), the floor, the four walls and the ceiling."""
    t, room = scene.table, scene.room
    def mat(texture: np.ndarray, **kw: float) -> Material:
        return Material(texture, ir_reflectance=mean_reflectance(texture), **kw)

    wood = mat(_wood_texture(t.color), tile=0.5, specular=0.08, shininess=20.0)
    leg_wood = mat(_wood_texture(_tint(t.color, 0, 0.25), seed=2), tile=0.5)
    floor = mat(_tile_texture(room.floor_color), tile=1.0)
    wall = mat(_paint_texture(room.wall_color), tile=1.0)
    ceiling = mat(_paint_texture(_tint(room.wall_color, 255, 0.4), seed=5), tile=1.0)
    cx, cy = t.center
    top_z = t.height - t.thickness / 2
    prims = [Primitive("box", (t.size[0], t.size[1], t.thickness), Pose((cx, cy, top_z)),
                       (wood,), 0, "table top")]
    leg_h = t.height - t.thickness
    for k, (lx, ly) in enumerate(t.leg_centers()):
        prims.append(Primitive("box", (t.leg_size, t.leg_size, leg_h),
                               Pose((lx, ly, leg_h / 2)), (leg_wood,), 0, f"table leg {k}"))
    (x0, x1), (y0, y1) = room.x_range, room.y_range
    rx, ry = room.center
    sx, sy, hz, wt = room.size[0], room.size[1], room.height, room.wall_thickness
    prims.append(Primitive("plane", (sx, sy, 0.0), Pose((rx, ry, 0.0)), (floor,), 0, "floor"))
    prims.append(Primitive("plane", (sx, sy, 0.0), Pose((rx, ry, hz)), (ceiling,), 0,
                           "ceiling"))
    for name, size, pos in (
            ("wall front", (wt, sy + 2 * wt, hz), (x1 + wt / 2, ry, hz / 2)),
            ("wall back", (wt, sy + 2 * wt, hz), (x0 - wt / 2, ry, hz / 2)),
            ("wall left", (sx, wt, hz), (rx, y1 + wt / 2, hz / 2)),
            ("wall right", (sx, wt, hz), (rx, y0 - wt / 2, hz / 2))):
        prims.append(Primitive("box", size, Pose(pos), (wall,), 0, name))  # type: ignore[arg-type]
    return prims


def scene_primitives(scene: SceneSpec) -> list[Primitive]:
    """Everything the sensors of ``scene`` can see."""
    return room_primitives(scene) + object_primitives(scene)


# Procedural textures of the furniture and the room: fixed seeds (they are part of the
# world, not of the noise), so that every session of a scene shows the same surfaces.

def _smooth_noise(shape: tuple[int, int], cells: int, rng: np.random.Generator) -> np.ndarray:
    """Tileable value noise in [0, 1]: a random ``cells`` x ``cells`` lattice, bicubic-like
    smooth interpolation with wrap-around."""
    h, w = shape
    lattice = rng.random((cells, cells))
    y = np.arange(h) * cells / h
    x = np.arange(w) * cells / w
    y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
    fy, fx = y - y0, x - x0
    fy, fx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)
    y1, x1 = (y0 + 1) % cells, (x0 + 1) % cells
    a = lattice[np.ix_(y0, x0)] * (1 - fx) + lattice[np.ix_(y0, x1)] * fx
    b = lattice[np.ix_(y1, x0)] * (1 - fx) + lattice[np.ix_(y1, x1)] * fx
    return a * (1 - fy[:, None]) + b * fy[:, None]


def _to_image(base: Sequence[int], shade: np.ndarray) -> np.ndarray:
    img = np.asarray(base, float)[None, None, :] * shade[..., None]
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _wood_texture(color: Sequence[int], size: int = 256, seed: int = 1) -> np.ndarray:
    """Wood grain along u (the table's x): wavy growth rings and fine streaks."""
    rng = np.random.default_rng([0x600D, seed])
    warp = _smooth_noise((size, size), 4, rng)
    v = np.arange(size)[:, None] / size
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (9 * v + 1.6 * warp))
    streaks = _smooth_noise((size, size), 64, rng)
    shade = 0.82 + 0.16 * rings ** 3 + 0.10 * (streaks - 0.5)
    return _to_image(color, shade)


def _tile_texture(color: Sequence[int], size: int = 256, tiles: int = 2, seed: int = 3
                  ) -> np.ndarray:
    """Floor tiles with grout lines and a speckled surface (``tiles`` per texture side)."""
    rng = np.random.default_rng([0x7113, seed])
    shade = 0.92 + 0.10 * _smooth_noise((size, size), 16, rng) \
        + 0.10 * (rng.random((size, size)) - 0.5)
    cell = size // tiles
    for k in range(tiles):  # each tile a slightly different shade
        for j in range(tiles):
            shade[k * cell:(k + 1) * cell, j * cell:(j + 1) * cell] *= 0.94 + 0.1 * rng.random()
    grout = np.zeros(size, bool)
    for k in range(tiles):
        grout[k * cell: k * cell + 3] = True
    shade[grout, :] = 0.55
    shade[:, grout] = 0.55
    return _to_image(color, shade)


def _paint_texture(color: Sequence[int], size: int = 128, seed: int = 4) -> np.ndarray:
    """Matte paint: low-frequency blotches and a faint roller texture."""
    rng = np.random.default_rng([0x9A17, seed])
    shade = 0.95 + 0.06 * _smooth_noise((size, size), 4, rng) \
        + 0.04 * (_smooth_noise((size, size), 32, rng) - 0.5)
    return _to_image(color, shade)
