"""Triangle meshes of the renderer's primitives, with texture coordinates and normals.

Every triangle corner carries a texture coordinate and a normal, so that a hit's
barycentric coordinates give, with no per-object branching, the interpolated normal and
the (u, v) of the texture (:mod:`sim.render`). Meshes are in the primitive's local frame
(origin at its bounding-box centre, z up).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.poses import Vec3
from sim.primitives import Primitive

__all__ = ["Mesh", "primitive_mesh"]

_SEGMENTS = 48  # facets around a cylinder; smooth normals hide them in the shading


@dataclass(slots=True)
class Mesh:
    """A triangle mesh and the per-corner attributes the renderer interpolates."""

    vertices: np.ndarray  # (V, 3) local
    triangles: np.ndarray  # (M, 3) int
    corner_uv: np.ndarray  # (M, 3, 2)
    corner_normals: np.ndarray  # (M, 3, 3) local
    part: np.ndarray  # (M,) index into the primitive's materials
    uv_metric: np.ndarray  # (M,) bool: uv in metres (divided by the tile size when tiled)


def _empty_mesh() -> Mesh:
    return Mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros((0, 3, 2)),
                 np.zeros((0, 3, 3)), np.zeros(0, np.int64), np.zeros(0, bool))


def _concat(meshes: Sequence[Mesh]) -> Mesh:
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
          part: int = 0, metric: bool = False) -> Mesh:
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
    return Mesh(corners, tri, uv[tri], np.broadcast_to(normal, (2, 3, 3)).copy(),
                 np.full(2, part), np.full(2, metric))


def _box_mesh(size: Vec3, metric: bool) -> Mesh:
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
                v_ranges: dict[int, tuple[float, float]], cap_parts: tuple[int, int]) -> Mesh:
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
    meshes: list[Mesh] = []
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
        meshes.append(Mesh(verts, tri, uv_all[tri], nrm_all[tri], np.full(len(tri), part),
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
        meshes.append(Mesh(verts, tri, uv_v[tri], np.broadcast_to(normal, (n, 3, 3)).copy(),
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


def primitive_mesh(p: Primitive) -> Mesh:
    """The local-frame mesh of ``p``."""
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
