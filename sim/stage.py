"""A scene as the renderer sees it: the primitives and materials of its objects, of the
table and of the room, and its lighting.

Objects get their procedural label textures (:mod:`sim.textures`), a Blinn-Phong gloss
and a near-infrared reflectance; the furniture and the room get procedural wood, tile and
paint textures with fixed seeds (they are part of the world, not of the noise), so that
every session of a scene shows the same surfaces.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sim.poses import Pose
from sim.primitives import Light, Lighting, Material, Primitive, luma, srgb_to_linear
from sim.scene import SceneSpec
from sim.world import LightingSpec, ObjectSpec

__all__ = [
    "DARK_IR_REFLECTANCE",
    "MATTE_REFLECTANCE",
    "SPECULAR_REFLECTANCE",
    "lighting_from_spec",
    "mean_reflectance",
    "object_primitives",
    "room_primitives",
    "scene_primitives",
]

SPECULAR_REFLECTANCE = 0.55  # Blinn-Phong k_s of metal and glass ("specular" objects)
MATTE_REFLECTANCE = 0.04  # the slight gloss of printed cardboard and plastic
DARK_IR_REFLECTANCE = 0.03  # near-infrared reflectance of "dark" objects (black plastic)


def mean_reflectance(texture: np.ndarray) -> float:
    """The mean relative luminance (linear) of an sRGB texture: a surface's reflectance."""
    lin = srgb_to_linear(np.asarray(texture, np.float32) / 255.0)
    return float(luma(lin.reshape(-1, 3)).mean())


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
