from __future__ import annotations

import numpy as np

from pipeline.perception.segment import (
    connected_components,
    depth_edge_parts,
    euclidean_clusters,
    relabel,
)


def test_connected_components_chain_and_isolated() -> None:
    lab = connected_components(6, np.array([0, 1, 4]), np.array([1, 2, 3]))
    assert lab.tolist() == [0, 0, 0, 3, 3, 5]


def test_relabel_in_order_of_first_appearance() -> None:
    out, k = relabel(np.array([7, 3, 7, 9]))
    assert out.tolist() == [0, 1, 0, 2] and k == 3


def test_euclidean_clusters_gap_decides() -> None:
    rng = np.random.default_rng(1)
    a = rng.uniform(0, 0.05, (3000, 3))
    b = rng.uniform(0, 0.05, (3000, 3)) + np.array([0.08, 0, 0])  # 3 cm gap
    lab, k = euclidean_clusters(np.vstack([a, b]), 0.005, 0.012)
    assert k == 2 and len(set(lab[:3000])) == 1 and len(set(lab[3000:])) == 1
    lab, k = euclidean_clusters(np.vstack([a, b]), 0.005, 0.05)  # gap bridged
    assert k == 1


def test_depth_edges_separate_surfaces() -> None:
    depth = np.full((10, 10), 1.0, np.float32)
    depth[:, 5:] = 1.2  # a 20 cm step
    lab, k = depth_edge_parts(np.arange(100), depth, 0.02)
    assert k == 2 and len(set(lab.reshape(10, 10)[:, :5].ravel())) == 1


def test_clusters_are_numbered_in_order_of_their_first_point() -> None:
    rng = np.random.default_rng(5)
    centres = rng.uniform(0, 1, (12, 3))
    pts = centres[rng.integers(0, 12, 3000)] + rng.normal(0, 0.004, (3000, 3))
    lab, k = euclidean_clusters(pts, 0.005, 0.0075)
    _, first = np.unique(lab, return_index=True)
    assert k == len(first) and k >= 12
    assert np.array_equal(np.sort(first), first)  # label j first appears before j + 1
    assert set(lab.tolist()) == set(range(k))
