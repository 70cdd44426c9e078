"""The sensor noise models: statistics as modelled, determinism, missing readings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim import NoiseSpec
from sim import noise as nz

QUIET = NoiseSpec(edge_dropout=0.0, dark_dropout=0.0, specular_dropout=0.0, grazing_dropout=0.0,
                  random_dropout=0.0)


def _flat_base(z: float, noise: NoiseSpec, shape: tuple[int, int] = (48, 48),
               ir: float = 0.5, specular: float = 0.0, cos: float = 1.0) -> nz.KinectDepthBase:
    return nz.prepare_kinect_depth(
        np.full(shape, z, np.float32), np.full(shape, cos, np.float32),
        np.full(shape, ir, np.float32), np.full(shape, specular, np.float32),
        np.ones(shape, bool), (0.5, 4.5), noise)


def _temporal_std(base: nz.KinectDepthBase, frames: int = 40) -> float:
    stack = np.stack([nz.kinect_depth(base, np.random.default_rng([0, 0, i])) for i in
                      range(frames)]).astype(np.float64)
    return float(stack.std(axis=0).mean())


def _model_std_mm(z: float, noise: NoiseSpec) -> float:
    """sigma(z) with the variance of the disparity lattice and of the 1 mm rounding."""
    sigma = noise.depth_sigma_coeff * z * z
    step = noise.depth_step_coeff * z * z
    return 1000 * math.sqrt(sigma ** 2 + step ** 2 / 12 + 0.001 ** 2 / 12)


def test_standard_normal_is_deterministic_and_standard() -> None:
    a = nz.standard_normal(np.random.default_rng(5), (200_000,))
    b = nz.standard_normal(np.random.default_rng(5), (200_000,))
    assert a.dtype == np.float32
    np.testing.assert_array_equal(a, b)
    assert abs(float(a.mean())) < 0.01
    assert abs(float(a.std()) - 1.0) < 0.01
    assert abs(float((np.abs(a) < 1).mean()) - 0.6827) < 0.005
    assert not np.array_equal(a, nz.standard_normal(np.random.default_rng(6), (200_000,)))


def test_axial_noise_grows_with_the_square_of_depth() -> None:
    s1 = _temporal_std(_flat_base(1.0, QUIET))
    s2 = _temporal_std(_flat_base(2.0, QUIET))
    assert s1 == pytest.approx(_model_std_mm(1.0, QUIET), rel=0.12)
    assert s2 == pytest.approx(_model_std_mm(2.0, QUIET), rel=0.12)
    assert s2 / s1 == pytest.approx(_model_std_mm(2.0, QUIET) / _model_std_mm(1.0, QUIET),
                                    rel=0.15)
    assert 3.3 < s2 / s1 < 4.6  # quadratic, not linear


def test_depth_noise_is_unbiased() -> None:
    base = _flat_base(1.5, QUIET)
    mean = np.mean([nz.kinect_depth(base, np.random.default_rng(i)).mean() for i in range(20)])
    assert mean == pytest.approx(1500, abs=1.0)


def test_disparity_lattice_step_grows_with_depth_squared() -> None:
    c = 2.85e-3
    z = np.linspace(0.8, 4.0, 20000, dtype=np.float32)
    q = nz.quantize_disparity(z, c)
    for zc in (1.0, 2.0, 3.0):
        levels = np.unique(q[(q > zc - 0.05) & (q < zc + 0.05)])
        step = float(np.median(np.diff(levels)))
        assert step == pytest.approx(c * zc * zc, rel=0.05)
    assert np.all(np.abs(q - z) <= c * z * z * 0.51 + 1e-6)
    np.testing.assert_array_equal(nz.quantize_disparity(z, 0.0), z)


def test_millimetres_and_range_limits() -> None:
    z = np.array([0.3, 0.5, 1.2344, 1.2346, 4.5, 4.6, np.inf, np.nan], np.float32)
    mm = nz.depth_to_millimetres(z, (0.5, 4.5))
    assert mm.dtype == np.uint16
    assert mm.tolist() == [0, 500, 1234, 1235, 4500, 0, 0, 0]


def test_noise_disabled_gives_exact_depth() -> None:
    off = NoiseSpec(enabled=False)
    base = _flat_base(1.2345, off)
    frame = nz.kinect_depth(base, np.random.default_rng(1))
    assert np.all(frame == 1234) or np.all(frame == 1235)


def test_depth_edges_mark_a_band_on_both_sides_of_a_jump() -> None:
    z = np.full((10, 20), 2.0, np.float32)
    z[:, 10:] = 1.0
    e = nz.depth_edges(z, 0.03, 2)
    assert e[:, 9].tolist() == [1] * 10 and e[:, 10].tolist() == [1] * 10
    assert e[:, 8].tolist() == [2] * 10 and e[:, 11].tolist() == [2] * 10
    assert not e[:, :8].any() and not e[:, 12:].any()
    assert not nz.depth_edges(np.full((5, 5), 1.0, np.float32), 0.03, 2).any()


def test_missing_probability_per_cause() -> None:
    spec = NoiseSpec(random_dropout=0.0)
    shape = (1, 1)

    def p(edges: int = 0, cos: float = 1.0, ir: float = 0.5, spec_k: float = 0.0) -> float:
        return float(nz.missing_probability(
            np.full(shape, edges, np.uint8), np.full(shape, cos, np.float32),
            np.full(shape, ir, np.float32), np.full(shape, spec_k, np.float32), spec)[0, 0])

    assert p() == 0.0
    assert p(edges=1) == pytest.approx(spec.edge_dropout)
    assert 0 < p(edges=2) < p(edges=1)
    assert p(ir=0.02) == pytest.approx(spec.dark_dropout)
    assert p(ir=0.2) == 0.0
    assert p(spec_k=0.6, cos=1.0) == pytest.approx(spec.specular_dropout)  # mirror
    assert p(spec_k=0.6, cos=math.cos(math.radians(70))) == pytest.approx(spec.specular_dropout)
    assert p(spec_k=0.6, cos=math.cos(math.radians(35))) < spec.specular_dropout
    assert p(cos=math.cos(math.radians(85))) == pytest.approx(spec.grazing_dropout)
    both = p(edges=1, ir=0.02)
    assert both == pytest.approx(1 - (1 - spec.edge_dropout) * (1 - spec.dark_dropout))


def test_dark_surfaces_lose_readings_at_the_modelled_rate() -> None:
    spec = NoiseSpec(random_dropout=0.0)
    dark = _flat_base(1.0, spec, ir=0.02)
    bright = _flat_base(1.0, spec, ir=0.5)
    rng = np.random.default_rng(3)
    assert (nz.kinect_depth(dark, rng) == 0).mean() == pytest.approx(spec.dark_dropout, abs=0.05)
    assert (nz.kinect_depth(bright, rng) == 0).mean() == 0.0


def test_shadowed_pixels_have_no_depth() -> None:
    shape = (8, 8)
    visible = np.ones(shape, bool)
    visible[:, :3] = False
    base = nz.prepare_kinect_depth(np.full(shape, 1.0, np.float32), np.ones(shape, np.float32),
                                   np.full(shape, 0.5, np.float32), np.zeros(shape, np.float32),
                                   visible, (0.5, 4.5), QUIET)
    frame = nz.kinect_depth(base, np.random.default_rng(0))
    assert np.all(frame[:, :3] == 0)
    assert np.all(frame[:, 4:] > 0)


def test_kinect_depth_frames_depend_only_on_their_generator() -> None:
    base = _flat_base(1.0, NoiseSpec())
    a = nz.kinect_depth(base, np.random.default_rng([1, 0, 7]))
    b = nz.kinect_depth(base, np.random.default_rng([1, 0, 7]))
    c = nz.kinect_depth(base, np.random.default_rng([2, 0, 7]))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_gaussian_blur_keeps_flat_images_and_smooths_steps() -> None:
    flat = np.full((20, 30, 3), 77.0, np.float32)
    np.testing.assert_allclose(nz.gaussian_blur(flat, 0.7), flat, atol=1e-4)
    step = np.zeros((20, 30), np.float32)
    step[:, 15:] = 100
    out = nz.gaussian_blur(step, 0.7)
    assert 0 < out[5, 14] < 50 < out[5, 15] < 100
    assert out.sum() == pytest.approx(step.sum(), rel=1e-3)
    np.testing.assert_array_equal(nz.gaussian_blur(step, 0.0), step)


def test_color_noise_level_and_shot_noise() -> None:
    grey = np.full((100, 100, 3), 128.0, np.float32)
    bright = np.full((100, 100, 3), 230.0, np.float32)
    rng = np.random.default_rng(0)
    g = nz.color_noise(nz.prepare_color(grey, 2.0, 0.0), rng).astype(float)
    b = nz.color_noise(nz.prepare_color(bright, 2.0, 0.0), rng).astype(float)
    assert g.mean() == pytest.approx(128, abs=0.1)
    assert g.std() == pytest.approx(math.sqrt(2.0 ** 2 + 1 / 12), rel=0.1)
    assert b.std() > g.std() * 1.1  # shot noise grows with the signal
    off = nz.color_noise(nz.prepare_color(grey, 2.0, 0.7, enabled=False), rng)
    assert np.all(off == 128)


def test_laser_noise_dropouts_and_grazing() -> None:
    spec = NoiseSpec()
    n = 20000
    ranges = np.full(n, 3.0, np.float32)
    ranges[:100] = np.inf
    cos = np.ones(n, np.float32)
    out = nz.laser_noise(ranges, cos, spec, np.random.default_rng(0), 0.1, 30.0)
    assert np.all(np.isinf(out[:100]))
    finite = out[np.isfinite(out)]
    assert float(finite.std()) == pytest.approx(spec.laser_sigma_m, rel=0.05)
    assert float(finite.mean()) == pytest.approx(3.0, abs=1e-3)
    assert (~np.isfinite(out[100:])).mean() == pytest.approx(spec.laser_dropout, abs=0.002)
    grazing = nz.laser_noise(ranges, np.full(n, math.cos(math.radians(85)), np.float32), spec,
                             np.random.default_rng(0), 0.1, 30.0)
    assert (~np.isfinite(grazing[100:])).mean() == pytest.approx(spec.grazing_dropout, abs=0.02)
    far = nz.laser_noise(np.full(10, 40.0, np.float32), np.ones(10, np.float32), spec,
                         np.random.default_rng(0), 0.1, 30.0)
    assert np.all(np.isinf(far))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.3, 8.0), min_size=1, max_size=50),
       st.floats(1e-3, 5e-3))
def test_disparity_lattice_properties(zs: list[float], coeff: float) -> None:
    z = np.asarray(zs, np.float32)
    q = nz.quantize_disparity(z, coeff)
    # on the lattice: snapping again does not move a depth (beyond float rounding)
    np.testing.assert_allclose(nz.quantize_disparity(q, coeff), q, rtol=1e-6)
    # never further than half the local step (about coeff * z**2), and monotone
    far = np.maximum(z, q)
    assert np.all(np.abs(q - z) <= 0.5 * coeff * far * far * 1.05 + 1e-6)
    order = np.argsort(z, kind="stable")
    assert np.all(np.diff(q[order]) >= 0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 10.0, allow_nan=False), min_size=1, max_size=50))
def test_millimetres_properties(zs: list[float]) -> None:
    z = np.asarray(zs, np.float32)
    mm = nz.depth_to_millimetres(z, (0.5, 4.5))
    inside = (z >= 0.5) & (z <= 4.5)
    assert np.all(mm[~inside] == 0)
    assert np.all(np.abs(mm[inside].astype(float) - z[inside] * 1000.0) <= 0.5 + 1e-3)
