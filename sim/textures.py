"""Procedural label textures: a distinct, feature-rich image per object.

Each object gets a packaging-like label drawn from its name, base colours and
``texture_seed``: a background gradient in the dominant colour, label bands, a field of
random shapes (discs, rings, polygons, stars, chevrons), a fine pattern, the printed name
(``cv2.putText``), a smaller brand line and a barcode. The same object and seed always
give the same pixels (the random generator is seeded from a CRC of the name, not from
Python's salted ``hash``), and different objects give images that ORB/SIFT feature
matching tells apart, which is what the recognition stage of the pipeline relies on.

Mapping contract with the renderer (:mod:`sim.render`): a box shows the whole
texture on each face (stretched to the face), so the texture has the aspect of the front
face (width ``size[1]`` by height ``size[2]``); a can or bottle wraps it once around its
side with the texture's horizontal centre (u = 0.5) facing the robot, so the texture has
the aspect of the unrolled side (``pi * diameter`` by the label height) and its main
panel (name, logo) is centred horizontally.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from sim.objects import CATALOGUE, RGB, Shape
from sim.world import ObjectSpec

__all__ = [
    "BOTTLE_LABEL_FRACTION",
    "DEFAULT_PX_PER_M",
    "TextureSpec",
    "catalogue_textures",
    "object_texture",
    "texture_size",
]

DEFAULT_PX_PER_M = 2500.0  # 2.5 px/mm: finer than the 1394 camera sees a label at 1 m
BOTTLE_LABEL_FRACTION = 0.62  # a bottle's label covers its body, the lower 62 % of it
_MIN_SIDE = 96  # px; tiny objects still get a texture rich enough to match


@dataclass(frozen=True, slots=True)
class TextureSpec:
    """What a label texture is made from (an object's name, look and seed)."""

    name: str
    shape: Shape
    size: tuple[float, float, float]
    colors: tuple[RGB, ...]
    seed: int = 0

    @classmethod
    def of(cls, obj: ObjectSpec) -> TextureSpec:
        return cls(obj.name, Shape(obj.shape), obj.size, obj.colors, obj.texture_seed)


def texture_size(shape: Shape, size: Sequence[float],
                 px_per_m: float = DEFAULT_PX_PER_M) -> tuple[int, int]:
    """``(width, height)`` in pixels of the texture of an object of ``shape`` and ``size``."""
    if shape is Shape.BOX:
        w_m, h_m = size[1], size[2]
    else:
        label_h = size[2] * (BOTTLE_LABEL_FRACTION if shape is Shape.BOTTLE else 1.0)
        w_m, h_m = math.pi * size[0], label_h
    w, h = max(_MIN_SIDE, round(w_m * px_per_m)), max(_MIN_SIDE, round(h_m * px_per_m))
    return w, h


def object_texture(obj: ObjectSpec | TextureSpec,
                   px_per_m: float = DEFAULT_PX_PER_M) -> np.ndarray:
    """The ``(H, W, 3)`` uint8 RGB label texture of ``obj`` (deterministic)."""
    spec = obj if isinstance(obj, TextureSpec) else TextureSpec.of(obj)
    w, h = texture_size(spec.shape, spec.size, px_per_m)
    seed = [zlib.crc32(spec.name.encode("utf-8")), spec.seed & 0xFFFFFFFF]
    rng = np.random.default_rng(seed)
    palette = _palette(spec.colors, rng)
    img = _background(w, h, palette, rng)
    _bands(img, palette, rng)
    _pattern(img, palette, rng)
    # The main panel (where the name is) faces the robot: the centre of a wrapped label.
    if spec.shape is Shape.BOX:
        panel = (0, 0, w, h)
    else:
        pw = int(0.38 * w)  # about +-70 degrees around the front: what a camera reads
        panel = ((w - pw) // 2, 0, pw, h)
    _photo(img, palette, rng)
    _shapes(img, palette, rng, (0, 0, w, h), count=_shape_count(w, h, rng))
    _logo(img, palette, rng, panel)
    _name(img, spec.name, palette, rng, panel)
    _brand_line(img, spec.name, palette, rng, panel)
    _barcode(img, rng, (0, 0, w, h), spec.shape)
    return img


def catalogue_textures(px_per_m: float = DEFAULT_PX_PER_M,
                       names: Sequence[str] | None = None) -> Mapping[str, np.ndarray]:
    """The texture of every catalogue object (``texture_seed`` 0), by name."""
    out = {}
    for name in names if names is not None else list(CATALOGUE):
        m = CATALOGUE[name]
        out[name] = object_texture(TextureSpec(m.name, m.shape, m.size, m.colors), px_per_m)
    return out


# ---------------------------------------------------------------------------- drawing
def _bgr(c: Sequence[int]) -> tuple[int, int, int]:
    # cv2 draws into our RGB array: the tuple order is just channel order, keep it RGB.
    return (int(c[0]), int(c[1]), int(c[2]))


def _luma(c: Sequence[int]) -> float:
    return 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]


def _palette(colors: Sequence[RGB], rng: np.random.Generator) -> list[RGB]:
    base = [tuple(int(v) for v in c) for c in colors]
    # Derived tones so that one- or two-colour objects still get contrast.
    extra: list[RGB] = []
    for c in base[:2]:
        k = rng.uniform(0.35, 0.6)
        extra.append(tuple(int(v * k) for v in c))  # type: ignore[arg-type]
        extra.append(tuple(int(v + (255 - v) * k) for v in c))  # type: ignore[arg-type]
    extra += [(255, 255, 255), (20, 20, 20)]
    return base + extra  # type: ignore[return-value]


def _contrast(bg: Sequence[int], palette: Sequence[RGB]) -> RGB:
    return max(palette, key=lambda c: abs(_luma(c) - _luma(bg)))


def _background(w: int, h: int, palette: Sequence[RGB], rng: np.random.Generator) -> np.ndarray:
    c0 = np.array(palette[0], dtype=np.float32)
    c1 = np.array(palette[len(palette) - 4 if len(palette) > 4 else 0], dtype=np.float32)
    angle = rng.uniform(0, 2 * math.pi)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    t = (math.cos(angle) * xx / w + math.sin(angle) * yy / h)
    t = (t - t.min()) / max(float(t.max() - t.min()), 1e-6)
    mix = 0.25 * t[..., None]
    img = c0 * (1 - mix) + c1 * mix
    return np.clip(img, 0, 255).astype(np.uint8)


def _bands(img: np.ndarray, palette: Sequence[RGB], rng: np.random.Generator) -> None:
    h, w = img.shape[:2]
    n = int(rng.integers(1, 4))
    for _ in range(n):
        y = int(rng.uniform(0.0, 0.9) * h)
        bh = max(3, int(rng.uniform(0.04, 0.14) * h))
        color = palette[int(rng.integers(1, len(palette)))]
        if rng.random() < 0.5:
            cv2.rectangle(img, (0, y), (w - 1, min(h - 1, y + bh)), _bgr(color), -1)
        else:  # a wavy band
            amp, per = rng.uniform(0.01, 0.04) * h, rng.uniform(0.15, 0.5) * w
            xs = np.arange(0, w + 8, 8)
            top = y + amp * np.sin(2 * math.pi * xs / per)
            pts = np.concatenate([np.stack([xs, top], -1), np.stack([xs[::-1], top[::-1] + bh],
                                                                     -1)])
            cv2.fillPoly(img, [pts.astype(np.int32)], _bgr(color), lineType=cv2.LINE_AA)


def _pattern(img: np.ndarray, palette: Sequence[RGB], rng: np.random.Generator) -> None:
    """A fine repetitive pattern over part of the label (dots, hatching or a checker)."""
    h, w = img.shape[:2]
    kind = int(rng.integers(0, 3))
    y0, y1 = sorted(int(v * h) for v in rng.uniform(0, 1, 2))
    if y1 - y0 < h // 6:
        y0, y1 = max(0, y0 - h // 6), min(h, y1 + h // 6)
    color = _bgr(palette[int(rng.integers(0, len(palette)))])
    step = int(rng.integers(8, 16))
    if kind == 0:  # dots, jittered in place and size so no two labels share the grid
        for y in range(y0, y1, step):
            for x in range((y // step % 2) * step // 2, w, step):
                jx, jy = rng.integers(-step // 4, step // 4 + 1, 2)
                r = int(rng.integers(1, max(2, step // 3)))
                cv2.circle(img, (int(x + jx), int(y + jy)), r, color, -1, cv2.LINE_AA)
    elif kind == 1:
        for x in range(-h, w, step):
            cv2.line(img, (x, y1), (x + (y1 - y0), y0), color, 1, cv2.LINE_AA)
    else:
        for y in range(y0, y1, step):
            for x in range(((y - y0) // step % 2) * step, w, 2 * step):
                cv2.rectangle(img, (x, y), (x + step - 1, min(y1, y + step) - 1), color, -1)


def _photo(img: np.ndarray, palette: Sequence[RGB], rng: np.random.Generator) -> None:
    """A "product photo": multi-octave smooth noise, colour-mapped through the palette,
    in a soft-edged patch. It is unique to the seed and full of blob-like features."""
    h, w = img.shape[:2]
    pw, ph = int(w * rng.uniform(0.35, 0.6)), int(h * rng.uniform(0.3, 0.5))
    px, py = int(rng.uniform(0, w - pw)), int(rng.uniform(0, h - ph))
    field = np.zeros((ph, pw), np.float32)
    for octave in range(4):
        cells = 3 * 2 ** octave
        grid = rng.random((cells + 1, cells + 1)).astype(np.float32)
        field += cv2.resize(grid, (pw, ph), interpolation=cv2.INTER_CUBIC) / 2 ** octave
    field = (field - field.min()) / max(float(field.max() - field.min()), 1e-6)
    cols = np.array([palette[int(i)] for i in rng.permutation(len(palette))[:4]], np.float32)
    idx = field * (len(cols) - 1)
    lo = np.floor(idx).astype(int).clip(0, len(cols) - 2)
    frac = (idx - lo)[..., None]
    patch = cols[lo] * (1 - frac) + cols[lo + 1] * frac
    yy, xx = np.mgrid[0:ph, 0:pw].astype(np.float32)
    edge = np.minimum.reduce([xx, yy, pw - 1 - xx, ph - 1 - yy]) / max(4.0, 0.08 * min(pw, ph))
    alpha = np.clip(edge, 0, 1)[..., None]
    roi = img[py:py + ph, px:px + pw].astype(np.float32)
    img[py:py + ph, px:px + pw] = np.clip(roi * (1 - alpha) + patch * alpha, 0, 255).astype(
        np.uint8)


def _shape_count(w: int, h: int, rng: np.random.Generator) -> int:
    return int(rng.integers(10, 18) + (w * h) / 12000)


def _shapes(img: np.ndarray, palette: Sequence[RGB], rng: np.random.Generator,
            rect: tuple[int, int, int, int], count: int) -> None:
    x0, y0, rw, rh = rect
    scale = min(rw, rh)
    for _ in range(count):
        cx, cy = int(x0 + rng.uniform(0, rw)), int(y0 + rng.uniform(0, rh))
        r = max(3, int(rng.uniform(0.03, 0.12) * scale))
        color = _bgr(palette[int(rng.integers(0, len(palette)))])
        kind = int(rng.integers(0, 5))
        if kind == 0:
            cv2.circle(img, (cx, cy), r, color, -1, cv2.LINE_AA)
        elif kind == 1:
            cv2.circle(img, (cx, cy), r, color, max(2, r // 4), cv2.LINE_AA)
        elif kind == 2:  # an irregular polygon
            k = int(rng.integers(3, 7))
            ang = np.sort(rng.uniform(0, 2 * math.pi, k))
            rad = r * rng.uniform(0.5, 1.0, k)
            pts = np.stack([cx + rad * np.cos(ang), cy + rad * np.sin(ang)], -1)
            cv2.fillPoly(img, [pts.astype(np.int32)], color, cv2.LINE_AA)
        elif kind == 3:  # a star
            k = int(rng.integers(4, 8))
            ang = np.arange(2 * k) * math.pi / k + rng.uniform(0, math.pi)
            rad = np.where(np.arange(2 * k) % 2 == 0, r, r * 0.45)
            pts = np.stack([cx + rad * np.cos(ang), cy + rad * np.sin(ang)], -1)
            cv2.fillPoly(img, [pts.astype(np.int32)], color, cv2.LINE_AA)
        else:  # a chevron
            t = max(2, r // 3)
            pts = np.array([[cx - r, cy - r // 2], [cx, cy + r // 2], [cx + r, cy - r // 2]])
            cv2.polylines(img, [pts.astype(np.int32)], False, color, t, cv2.LINE_AA)


def _logo(img: np.ndarray, palette: Sequence[RGB], rng: np.random.Generator,
          panel: tuple[int, int, int, int]) -> None:
    """A composite emblem (concentric shapes) in the upper part of the main panel."""
    x0, y0, pw, ph = panel
    cx = int(x0 + pw * rng.uniform(0.3, 0.7))
    cy = int(y0 + ph * rng.uniform(0.12, 0.3))
    r = max(6, int(min(pw, ph) * rng.uniform(0.12, 0.2)))
    cols = [palette[int(i)] for i in rng.permutation(len(palette))[:3]]
    cv2.circle(img, (cx, cy), r, _bgr(cols[0]), -1, cv2.LINE_AA)
    k = int(rng.integers(3, 9))
    ang = np.arange(k) * 2 * math.pi / k + rng.uniform(0, math.pi)
    pts = np.stack([cx + 0.75 * r * np.cos(ang), cy + 0.75 * r * np.sin(ang)], -1)
    cv2.fillPoly(img, [pts.astype(np.int32)], _bgr(cols[1]), cv2.LINE_AA)
    cv2.circle(img, (cx, cy), max(2, r // 3), _bgr(cols[2]), -1, cv2.LINE_AA)
    cv2.circle(img, (cx, cy), r, _bgr(_contrast(cols[0], palette)), max(1, r // 10),
               cv2.LINE_AA)


_FONTS = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_TRIPLEX,
          cv2.FONT_HERSHEY_COMPLEX)


def _fit_text(text: str, font: int, max_w: int, max_h: int, thickness: int) -> float:
    (tw, th), base = cv2.getTextSize(text, font, 1.0, thickness)
    return max(0.2, min(max_w / max(tw, 1), max_h / max(th + base, 1)))


def _name(img: np.ndarray, name: str, palette: Sequence[RGB], rng: np.random.Generator,
          panel: tuple[int, int, int, int]) -> None:
    x0, y0, pw, ph = panel
    words = name.upper().split()
    font = _FONTS[int(rng.integers(0, len(_FONTS)))]
    # One line per word when the panel is tall and narrow, otherwise a single line.
    lines = words if (len(words) > 1 and ph > pw) else [" ".join(words)]
    area_top = y0 + int(0.40 * ph)
    line_h = int(0.32 * ph / len(lines))
    thick = max(1, int(line_h / 14))
    cy = area_top
    for line in lines:
        s = _fit_text(line, font, int(0.88 * pw), line_h, thick)
        (tw, th), base = cv2.getTextSize(line, font, s, thick)
        x = x0 + (pw - tw) // 2
        y = cy + th
        # a plate behind the name keeps it legible on any background
        plate = palette[int(rng.integers(0, len(palette)))]
        ink = _contrast(plate, palette)
        # Draw on a plate of its own, then shear it: every object's lettering differs.
        bw, bh = tw + 8, th + base + 6
        canvas = np.empty((bh, bw, 3), np.uint8)
        canvas[:] = plate
        cv2.putText(canvas, line, (4, th + 3), font, s, _bgr(ink), thick, cv2.LINE_AA)
        shear = float(rng.uniform(-0.25, 0.25))
        m = np.array([[1.0, shear, -shear * bh / 2], [0.0, 1.0, 0.0]], np.float32)
        box = cv2.warpAffine(canvas, m, (bw, bh), flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_REPLICATE)
        top, left = max(0, cy - 3), max(0, x - 4)
        sub = img[top:top + bh, left:left + bw]
        sub[:] = box[:sub.shape[0], :sub.shape[1]]
        cy = y + base + 6


def _brand_line(img: np.ndarray, name: str, palette: Sequence[RGB], rng: np.random.Generator,
                panel: tuple[int, int, int, int]) -> None:
    x0, y0, pw, ph = panel
    letters = "ABCDEFGHJKLMNPQRSTUVWXYZ"
    brand = "".join(letters[int(i)] for i in rng.integers(0, len(letters), 5))
    text = f"{brand} {int(rng.integers(100, 999))}g"
    font = _FONTS[int(rng.integers(0, len(_FONTS)))]
    s = _fit_text(text, font, int(0.6 * pw), max(8, int(0.07 * ph)), 1)
    (tw, _th), _ = cv2.getTextSize(text, font, s, 1)
    y = y0 + int(0.80 * ph)
    bg = img[min(img.shape[0] - 1, y), min(img.shape[1] - 1, x0 + pw // 2)]
    ink = _contrast(tuple(int(v) for v in bg), palette)
    cv2.putText(img, text, (x0 + (pw - tw) // 2, y), font, s, _bgr(ink), max(1, int(s * 1.5)),
                cv2.LINE_AA)


def _barcode(img: np.ndarray, rng: np.random.Generator, rect: tuple[int, int, int, int],
             shape: Shape) -> None:
    x0, y0, rw, rh = rect
    bw, bh = max(24, int(0.18 * rw)), max(12, int(0.12 * rh))
    # On a wrapped label the barcode sits at the back (the seam), on a box in a corner.
    bx = x0 + (2 if shape is not Shape.BOX else int(rng.uniform(0.05, 0.95) * (rw - bw)))
    by = y0 + rh - bh - 4
    cv2.rectangle(img, (bx, by), (bx + bw, by + bh), (255, 255, 255), -1)
    x = bx + 2
    while x < bx + bw - 2:
        t = int(rng.integers(1, 4))
        if rng.random() < 0.55:
            cv2.rectangle(img, (x, by + 2), (min(bx + bw - 2, x + t - 1), by + bh - 2),
                          (0, 0, 0), -1)
        x += t
