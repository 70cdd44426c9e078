"""The pieces of one surface cut apart by a nearer object (pipeline.perception.occlusion)."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.perception.occlusion import OcclusionConfig, occluded_pieces

H, W = 60, 80
F = 525.0  # focal length (pixels): 12 cm at 1 m is 63 px


def _scene(gap_depth: float | None, right_depth: float = 1.0, right_top: float = 0.10,
           gap: tuple[int, int] = (30, 40)):
    """A box front at 1 m (columns 10..60, rows 10..40) whose columns ``gap`` show
    ``gap_depth`` (None: no reading); the right piece at ``right_depth`` and
    ``right_top`` high. Returns (clusters, points, depth, support)."""
    depth = np.full((H, W), np.nan, np.float32)
    height = np.zeros((H, W), np.float32)
    depth[10:40, 10:60] = 1.0
    depth[10:40, gap[1]:60] = right_depth
    height[10:40, 10:60] = np.linspace(0.10, 0.0, 30)[:, None]
    height[10:40, gap[1]:60] = np.linspace(right_top, 0.0, 30)[:, None]
    depth[10:40, gap[0]:gap[1]] = np.nan if gap_depth is None else gap_depth
    ys, xs = np.mgrid[0:H, 0:W]
    points = np.stack([xs * 0.002, ys * 0.002, height], axis=-1).reshape(-1, 3)
    flat = np.arange(H * W).reshape(H, W)
    left = flat[10:40, 10:gap[0]].reshape(-1)
    right = flat[10:40, gap[1]:60].reshape(-1)
    return [np.sort(left), np.sort(right)], points.astype(np.float32), depth, np.zeros(2)


def _joined(clusters, points, depth, support, **kw) -> bool:
    cfg = OcclusionConfig(**kw) if kw else None
    lab = occluded_pieces(clusters, points, depth, F, 0.02, support, cfg)
    return bool(lab[0] == lab[1])


def test_pieces_either_side_of_a_nearer_object_are_one() -> None:
    assert _joined(*_scene(gap_depth=0.8))  # a bottle 20 cm nearer hides the middle


def test_pieces_either_side_of_a_gap_without_readings_are_one() -> None:
    assert _joined(*_scene(gap_depth=None))  # a dark print returns no depth


@pytest.mark.parametrize("gap_depth", [1.0, 1.3])
def test_a_gap_that_is_seen_separates(gap_depth: float) -> None:
    # the same depth between them (something seen there, not hidden) or farther (the
    # table or the wall behind: the two are apart)
    assert not _joined(*_scene(gap_depth=gap_depth))


def test_pieces_at_different_depths_are_two() -> None:
    assert not _joined(*_scene(gap_depth=0.8, right_depth=1.1))


def test_pieces_of_different_heights_are_two() -> None:
    assert not _joined(*_scene(gap_depth=0.8, right_top=0.14))


def test_a_gap_wider_than_the_limit_separates() -> None:
    # 10 columns at 1 m with f = 525 px: 1.9 cm hidden
    clusters, points, depth, support = _scene(gap_depth=0.8)
    assert _joined(clusters, points, depth, support, max_gap_m=0.025)
    assert not _joined(clusters, points, depth, support, max_gap_m=0.015)


def test_too_few_facing_rows_do_not_join() -> None:
    clusters, points, depth, support = _scene(gap_depth=0.8)
    depth[10:36, 30:40] = 1.3  # the gap is seen (the table) on all rows but four
    assert _joined(clusters, points, depth, support, min_row_fraction=0.1)
    assert not _joined(clusters, points, depth, support)
    assert not _joined(clusters, points, depth, support, min_row_fraction=0.1, min_rows=5)


def test_small_pieces_take_no_part_and_labels_are_group_roots() -> None:
    clusters, points, depth, support = _scene(gap_depth=0.8)
    lab = occluded_pieces(clusters, points, depth, F, 0.02, support,
                          OcclusionConfig(min_piece_points=len(clusters[1]) + 1))
    assert lab.tolist() == [0, 1]
    flat = np.arange(H * W).reshape(H, W)
    third = np.sort(flat[45:50, 10:20].reshape(-1))  # elsewhere, unrelated
    depth[45:50, 10:20] = 1.0
    lab = occluded_pieces([third, *clusters], points, depth, F, 0.02, np.zeros(3))
    assert lab.tolist() == [0, 1, 1]
    assert occluded_pieces([], points, depth, F, 0.02, np.zeros(0)).tolist() == []
