from __future__ import annotations

import numpy as np

from pipeline.perception.tracking import Track, Tracker, paper_order


def test_paper_order_rows_back_to_front_left_to_right_stacks_top_down() -> None:
    # Table 1's layout (base_link: x forward, y left): back row x=0.88, front row x=0.68
    centers = np.array([[0.68, -0.195, 0.795], [0.88, 0.0, 0.805], [0.68, 0.195, 0.83],
                        [0.88, 0.13, 0.86], [0.88, 0.0, 0.92], [0.68, 0.065, 0.865],
                        [0.88, -0.13, 0.82], [0.68, -0.065, 0.84]])
    sizes = np.array([[0.08, 0.08, 0.09], [0.085, 0.085, 0.11], [0.05, 0.1, 0.16],
                      [0.075, 0.075, 0.22], [0.075, 0.08, 0.12], [0.075, 0.075, 0.23],
                      [0.07, 0.08, 0.14], [0.08, 0.08, 0.18]])
    order = paper_order(centers, sizes)
    # amsa, ice tea (on top), porridge, acid milk, pretz, water, chip, sauce
    assert order == [3, 4, 1, 6, 2, 5, 7, 0]


def test_tracker_keeps_ids_of_objects_that_stay() -> None:
    t = Tracker(0.03, 0.3)
    t.update([Track(1, np.array([0.8, 0.0, 0.8]), np.array([0.1, 0.1, 0.1]), "a", (), 1.0),
              Track(2, np.array([0.8, 0.3, 0.8]), np.array([0.1, 0.1, 0.1]), "b", (), 1.0)])
    m = t.match(np.array([[0.81, 0.3, 0.8], [0.5, -0.3, 0.8], [0.8, 0.0, 0.8]]),
                np.array([[0.1, 0.1, 0.1], [0.1, 0.1, 0.1], [0.1, 0.1, 0.3]]))
    assert m[0] is not None and m[0].id == 2
    assert m[1] is None  # new
    assert m[2] is None  # changed size: not the same object
    assert t.next_ids(2) == [3, 4]
