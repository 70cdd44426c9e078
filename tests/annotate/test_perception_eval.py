"""Leave-one-out evaluation of recognition, on synthetic textured views (no rendering)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from annotate.perception_eval import Counts, format_counts_table, loocv
from annotate.perception_scenes import SceneEvalResult, format_scene_table, plot_sweep


@dataclass(frozen=True)
class _View:
    name: str
    categories: tuple[str, ...]
    size_m: tuple[float, float, float]
    shape: str
    image: np.ndarray
    mask: np.ndarray


def _texture(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = np.zeros((160, 160, 3), np.float32)
    for cells in (5, 10, 20, 40):
        img += cv2.resize(rng.random((cells, cells, 3)).astype(np.float32), (160, 160),
                          interpolation=cv2.INTER_CUBIC) / cells ** 0.5
    img = (img - img.min()) / (img.max() - img.min())
    return (img * 255).astype(np.uint8)


def _views(n_objects: int, per_object: int) -> list[_View]:
    out = []
    rng = np.random.default_rng(99)
    for k in range(n_objects):
        tex = _texture(k)
        for _ in range(per_object):
            a = cv2.getRotationMatrix2D((80, 80), float(rng.uniform(-15, 15)),
                                        float(rng.uniform(0.9, 1.1)))
            a[:, 2] += 20
            img = np.full((200, 200, 3), 90, np.uint8)
            cv2.warpAffine(tex, a, (200, 200), img, borderMode=cv2.BORDER_TRANSPARENT)
            mask = cv2.warpAffine(np.full((160, 160), 255, np.uint8), a, (200, 200)) > 128
            out.append(_View(f"object {k}", ("thing",), (0.1, 0.1, 0.1 + 0.05 * k), "box",
                             img, mask))
    return out


def test_counts() -> None:
    c = Counts(757, 31, 794)  # the paper's RCO row
    assert round(c.precision, 2) == 0.96 and round(c.recall, 2) == 0.95
    assert round(c.f1, 3) == 0.957  # the paper prints 0.95 (from the rounded P and R)
    assert Counts() + c == c
    assert Counts().precision == 1.0 and Counts().f1 == 1.0


def test_loocv_on_synthetic_views() -> None:
    views = _views(3, 4)
    ticks = []
    result = loocv(views, tick=ticks.append)
    assert len(ticks) == 12
    assert result.counts.total == 12
    assert result.counts.tp >= 11 and result.counts.fp == 0, result.mistakes
    assert sorted(result.per_object) == ["object 0", "object 1", "object 2"]
    assert sum(c.total for c in result.per_object.values()) == 12


def test_loocv_leaves_the_view_out() -> None:
    # one view per object: with its own view left out, nothing can be recognised
    result = loocv(_views(3, 1))
    assert result.counts.tp == 0 and result.counts.fp == 0
    assert all(given is None for _, given, _ in result.mistakes)


def test_tables_and_plot() -> None:
    text = format_counts_table([("RCO", Counts(757, 31, 794))])
    assert text.splitlines()[1].split()[1:] == ["757", "31", "794", "0.96", "0.95", "0.96"]
    r = SceneEvalResult(2, 10, 9, 8, 8, 10, 0, Counts(8, 0, 10), Counts(20, 1, 21))
    assert "0.900" in format_scene_table([("default", r)])
    png = plot_sweep([("noise x0", r), ("noise x1", r), ("clutter 3", r), ("occlusion 0", r)])
    assert png.startswith(b"\x89PNG")
