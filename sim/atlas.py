"""The renderer's texture atlas: every material's mip-mapped texture in one texel array.

Textures are linearised (sRGB to linear light), box-filtered down to a single texel, and
each level stored with a one-texel border (wrapped for tiled materials, replicated for
stretched ones), so that bilinear filtering never needs a modulo.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.primitives import Material, srgb_to_linear

__all__ = ["TextureAtlas", "build_atlas", "mip_levels", "sample_bilinear"]


@dataclass(slots=True)
class TextureAtlas:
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


def mip_levels(lin: np.ndarray) -> list[np.ndarray]:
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


def build_atlas(materials: Sequence[Material]) -> TextureAtlas:
    """The mip-mapped textures of ``materials`` (in that order) in one atlas."""
    flat: list[np.ndarray] = []
    offs: list[int] = []
    ws: list[int] = []
    hs: list[int] = []
    base: list[int] = []
    nlev: list[int] = []
    off = 0
    for m in materials:
        lin = srgb_to_linear(m.texture.astype(np.float32) / 255.0)
        levels = mip_levels(lin)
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
    return TextureAtlas(
        texels=np.ascontiguousarray(np.concatenate(flat), dtype=np.float32),
        entry_offset=np.asarray(offs, np.int64), entry_width=np.asarray(ws, np.int64),
        entry_height=np.asarray(hs, np.int64), level_base=np.asarray(base, np.int64),
        levels=np.asarray(nlev, np.int64),
        tiled=np.asarray([m.tile is not None for m in materials]),
        specular=np.asarray([m.specular for m in materials], np.float32),
        shininess=np.asarray([m.shininess for m in materials], np.float32),
        ir=np.asarray([np.nan if m.ir_reflectance is None else m.ir_reflectance
                       for m in materials], np.float32))


def sample_bilinear(a: TextureAtlas, uv: np.ndarray, mat: np.ndarray, entry: np.ndarray
                    ) -> np.ndarray:
    """Bilinearly filtered texels (linear RGB) at ``uv`` of atlas entries ``entry``
    (materials ``mat``): tiled materials repeat, stretched ones clamp to their border."""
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
