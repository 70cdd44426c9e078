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

from sim.atlas import build_atlas, sample_bilinear
from sim.meshes import primitive_mesh
from sim.poses import Pose, Vec3
from sim.primitives import Light as Light  # re-exported: import it from sim
from sim.primitives import Lighting, Material, Primitive, linear_to_srgb, luma, srgb_to_linear
from sim.sensors import LaserModel, PinholeCamera, rotation_matrix
from sim.stage import object_primitives as object_primitives  # re-exported: import from sim
from sim.stage import room_primitives as room_primitives  # re-exported: import from sim

__all__ = ["CameraRender", "LaserRender", "Renderer"]

_BAND_RAYS = 1 << 16  # rays per band of a camera image (the arrays of a band fit in cache)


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
            mesh = primitive_mesh(prim)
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
        self._atlas = build_atlas(materials)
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
        col = sample_bilinear(self._atlas, uv, mat, base + l0.astype(np.int64))
        # blend two levels only where the level of detail is well between them (a cheap
        # trilinear filter: within 0.2 of a level, that level alone is sampled)
        frac = np.clip((frac - 0.2) / 0.6, 0, 1)
        blend = np.flatnonzero(frac > 0)
        if len(blend):
            fb = frac[blend, None]
            upper = sample_bilinear(self._atlas, uv[blend], mat[blend], base[blend]
                                   + l0[blend].astype(np.int64) + 1)
            col[blend] = col[blend] * (1 - fb) + upper * fb
        return col, mat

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
                ir[idx[free]] = luma(albedo[idx[free]])
            elif len(free):
                sampled, _ = self._albedo(self._subset(sub, free), pixel_angle)
                ir[idx[free]] = luma(sampled)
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
