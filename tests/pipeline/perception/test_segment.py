from __future__ import annotations

import numpy as np

from pipeline.perception.segment import (
    connected_components,
    depth_edge_components,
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


def test_depth_edge_components_respect_clusters_and_edges() -> None:
    # one surface in two clusters (left, right) and a step inside the right one
    depth = np.full((6, 8), 1.0, np.float32)
    depth[3:, 4:] = 1.3
    depth[0, 0] = np.nan  # no reading: a pixel of its own
    pix = np.arange(48)
    group = (pix % 8 >= 4).astype(np.int64)
    lab = depth_edge_components(pix, group, depth, 0.02).reshape(6, 8)
    left, top_right, bottom_right = lab[1, 1], lab[0, 5], lab[5, 5]
    assert len({left, top_right, bottom_right}) == 3
    assert (lab[1:, :4] == left).all() and (lab[:3, 4:] == top_right).all()
    assert (lab[3:, 4:] == bottom_right).all() and lab[0, 0] not in (left, top_right)
    # a subset of pixels: neighbours outside it do not connect
    sub = np.array([0 * 8 + 6, 1 * 8 + 6, 2 * 8 + 6, 4 * 8 + 6])
    lab2 = depth_edge_components(sub, np.zeros(4, np.int64), depth, 0.02)
    assert lab2[0] == lab2[1] == lab2[2] != lab2[3]


def test_small_and_sparse_component_paths_agree() -> None:
    # the union-find of small graphs and scipy's path give the same labels: a graph just
    # above the small bound, and the same graph cut to the bound
    from pipeline.perception import segment

    rng = np.random.default_rng(3)
    n = segment.SMALL_GRAPH + 1
    u, v = rng.integers(0, n, 40), rng.integers(0, n, 40)
    sparse = connected_components(n, u, v)
    keep = (u < n - 1) & (v < n - 1)
    small = connected_components(n - 1, u[keep], v[keep])
    ref = segment._small_components(n, u.tolist(), v.tolist())
    assert sparse.tolist() == ref.tolist()
    assert small.tolist() == segment._small_components(
        n - 1, u[keep].tolist(), v[keep].tolist()).tolist()
    assert all(sparse[i] <= i for i in range(n))  # a label is its component's first node


def test_euclidean_clusters_lookup_and_search_agree(monkeypatch) -> None:
    from pipeline.perception import segment

    rng = np.random.default_rng(4)
    pts = np.vstack([rng.uniform(0, 0.05, (800, 3)), rng.uniform(0, 0.05, (800, 3)) + 0.1,
                     rng.uniform(0, 0.3, (300, 3))])
    lut = euclidean_clusters(pts, 0.005, 0.0075)
    monkeypatch.setattr(segment, "LOOKUP_MAX_CELLS", 0)  # force the binary search
    search = euclidean_clusters(pts, 0.005, 0.0075)
    assert lut[1] == search[1] > 2 and np.array_equal(lut[0], search[0])


def test_clusters_keep_their_labels_when_a_far_point_widens_the_grid() -> None:
    # a point 100 m away makes the grid too large for int32 codes and a lookup table: the
    # wide codes and the binary search give the same clusters as the narrow ones
    rng = np.random.default_rng(7)
    centres = rng.uniform(0, 0.5, (8, 3))
    pts = (centres[rng.integers(0, 8, 2000)] + rng.normal(0, 0.003, (2000, 3))).astype(
        np.float32)
    lab, k = euclidean_clusters(pts, 0.005, 0.0075)
    far = np.vstack([pts, np.array([[100.0, 100.0, 10.0]], np.float32)])
    lab2, k2 = euclidean_clusters(far, 0.005, 0.0075)
    assert k2 == k + 1 and np.array_equal(lab2[:-1], lab) and lab2[-1] == k
