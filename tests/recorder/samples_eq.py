"""Field-by-field equality of samples (their numpy arrays compared by value)."""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np


def assert_same(a: Any, b: Any, *, approx: frozenset[str] = frozenset(),
                image_tolerance: float = 0.0) -> None:
    """``a`` and ``b`` are the same sample; ``approx`` fields compare to 1e-9 relative;
    images compare to a mean absolute error of ``image_tolerance`` (0: exactly)."""
    assert type(a) is type(b), (type(a), type(b))
    for f in fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape and x.dtype == y.dtype, (f.name, x.shape, y.shape)
            if image_tolerance and f.name == "data":
                err = np.abs(x.astype(np.float64) - y.astype(np.float64)).mean()
                assert err <= image_tolerance, (f.name, err)
            else:
                assert np.array_equal(x, y, equal_nan=True), f.name
        elif f.name in approx:
            assert math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12), (f.name, x, y)
        else:
            assert x == y, (f.name, x, y)
