"""The decorator of the planner's compiled kernels (numba).

A kernel does the element-wise work of a hot path in one call where numpy needs a dozen (each numpy call costs
1-2 us at these sizes, the arithmetic a few ns). Kernels keep IEEE semantics (no fast-math, no fused
multiply-add), so an element-wise kernel gives the bits numpy gives; the matrix products stay numpy's (BLAS), so
a path with a kernel gives the bits of the path without it. The one exception is the least-distance form
(``least_distance.py``), which has no path without its kernels: its products are loops over the factor's profile
and numba's calls of BLAS, whose bits may differ from numpy's in the last place. Compiled code is cached next to
the sources (``__pycache__``): only the first run on a machine compiles. numba checks a cached kernel against its
own source file only, so a kernel calls no kernel of another module (a change there would leave it stale): the few
lines a kernel shares with one elsewhere, such as a NaN-propagating running maximum, are written in each.
"""

from __future__ import annotations

from numba import njit

__all__ = ["kernel"]

kernel = njit(cache=True, nogil=True, error_model="numpy")
"""Compile a function of scalars and numpy arrays (``@kernel``); numpy's error model: a division by zero gives
inf or NaN, as numpy does, never an exception."""
