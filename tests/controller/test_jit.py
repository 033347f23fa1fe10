"""controller.jit: the shared finiteness kernel of the per-tick health checks."""

from __future__ import annotations

import numpy as np

from controller.jit import all_finite


def test_all_finite_flags_any_nan_or_infinity() -> None:
    values = np.full(40, 1e308)  # finite entries whose sum overflows are finite data
    assert all_finite(values) and all_finite(np.zeros(0))
    for bad in (np.nan, np.inf, -np.inf):
        for index in (0, 17, 39):
            broken = values.copy()
            broken[index] = bad
            assert not all_finite(broken)
