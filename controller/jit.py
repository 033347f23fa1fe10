"""The decorator of the whole-body controller's compiled kernels (numba).

A kernel does the element-wise work of one QP term's per-tick path in one call where numpy needs several (a small
numpy call costs 1-3 us inside the 1 kHz tick, the arithmetic a few ns). Kernels keep IEEE semantics (no
fast-math, no fused multiply-add) and evaluate each expression in numpy's order, so a kernel gives the bits
numpy gives; the matrix products stay numpy's (BLAS). Compiled code is cached next to the sources
(``__pycache__``): only the first run on a machine compiles. numba checks a cached kernel against its own source
file only, so a kernel calls no kernel of another module (a change there would leave it stale).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["all_finite", "kernel"]

kernel = njit(cache=True, nogil=True, error_model="numpy")
"""Compile a function of scalars and numpy arrays (``@kernel``); numpy's error model: a division by zero gives
inf or NaN, as numpy does, never an exception."""


@kernel
def all_finite(values: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Every entry of the vector ``values`` finite (no NaN, no infinity): the per-tick health checks, one call
    where numpy needs a reduction and a test (a finite sum would also flag finite entries whose sum overflows)."""
    for value in values:
        if not math.isfinite(value):
            return False
    return True
