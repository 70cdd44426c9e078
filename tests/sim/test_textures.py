"""Procedural textures: deterministic, distinct, and told apart by feature matching."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest

from sim import ObjectSpec
from sim.objects import CATALOGUE, Shape
from sim.textures import (
    TextureSpec,
    catalogue_textures,
    object_texture,
    texture_size,
)

PX_PER_M = 1200.0  # coarser than the default (about what the 1394 camera resolves at 0.9 m)


@pytest.fixture(scope="module")
def textures() -> dict[str, np.ndarray]:
    return dict(catalogue_textures(PX_PER_M))


def test_deterministic_and_seeded() -> None:
    obj = ObjectSpec.from_model("porridge", 3, (0.8, 0.0))
    a, b = object_texture(obj), object_texture(obj)
    assert a.dtype == np.uint8 and a.ndim == 3 and a.shape[2] == 3
    assert a.tobytes() == b.tobytes()
    # the id and the position do not change the look; the texture seed does
    assert object_texture(replace(obj, id=9, position=(0.7, 0.1))).tobytes() == a.tobytes()
    assert object_texture(replace(obj, texture_seed=1)).tobytes() != a.tobytes()


def test_sizes_follow_the_mapping_contract() -> None:
    box = CATALOGUE["cereal"]
    w, h = texture_size(box.shape, box.size, 1000.0)
    assert (w, h) == (round(box.size[1] * 1000), round(box.size[2] * 1000))
    can = CATALOGUE["porridge"]
    w, h = texture_size(can.shape, can.size, 1000.0)
    assert w == round(math.pi * can.size[0] * 1000) and h == round(can.size[2] * 1000)
    tiny = TextureSpec("crumb", Shape.BOX, (0.01, 0.01, 0.01), ((1, 2, 3),))
    assert min(object_texture(tiny, 1000.0).shape[:2]) >= 96


def test_all_distinct_and_rich(textures: dict[str, np.ndarray]) -> None:
    assert len(textures) == 25
    digests = {t.tobytes() for t in textures.values()}
    assert len(digests) == 25
    for name, t in textures.items():
        gray = cv2.cvtColor(t, cv2.COLOR_RGB2GRAY)
        assert gray.std() > 20, name  # not a flat label
        packed = (t[..., 0].astype(np.int32) << 16) | (t[..., 1].astype(np.int32) << 8) | t[..., 2]
        assert len(np.unique(packed)) > 50, name


def _warp(gray: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    h, w = gray.shape
    m = cv2.getRotationMatrix2D((w / 2, h / 2), float(rng.uniform(-10, 10)),
                                float(rng.uniform(0.8, 0.95)))
    m[0, 1] += float(rng.uniform(-0.05, 0.05))  # a little shear
    out = cv2.warpAffine(gray, m, (w, h), flags=cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=128)
    return np.clip(out + rng.normal(0, 3, out.shape), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("detector", ["orb", "sift"])
def test_feature_matching_identifies_every_object(textures: dict[str, np.ndarray],
                                                  detector: str) -> None:
    cv2.setRNGSeed(0)
    det = (cv2.ORB_create(nfeatures=400) if detector == "orb"
           else cv2.SIFT_create(nfeatures=200))
    matcher = cv2.BFMatcher(cv2.NORM_HAMMING if detector == "orb" else cv2.NORM_L2)
    names = list(textures)
    grays = [cv2.cvtColor(textures[n], cv2.COLOR_RGB2GRAY) for n in names]
    models = [det.detectAndCompute(g, None) for g in grays]
    rng = np.random.default_rng(1)
    for i, name in enumerate(names):
        kp, des = det.detectAndCompute(_warp(grays[i], rng), None)
        inliers = []
        for mkp, mdes in models:
            pairs = matcher.knnMatch(des, mdes, k=2)
            good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < 0.75 * p[1].distance]
            if len(good) < 4:
                inliers.append(0)
                continue
            src = np.float32([kp[m.queryIdx].pt for m in good])
            dst = np.float32([mkp[m.trainIdx].pt for m in good])
            _, mask = cv2.estimateAffine2D(src, dst, ransacReprojThreshold=4.0)
            inliers.append(0 if mask is None else int(mask.sum()))
        ranked = np.argsort(inliers)[::-1]
        best, second = inliers[ranked[0]], inliers[ranked[1]]
        assert names[ranked[0]] == name, (name, names[ranked[0]], inliers)
        assert best >= 15 and best >= 3 * max(second, 1), (name, best, second)
