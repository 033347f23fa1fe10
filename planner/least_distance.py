"""A QP in least-distance form, kept up to date row by row: what a dual active-set solver works on.

The QP  min 1/2 x^T H x + g^T x  s.t.  A x = b,  l <= C x <= u  becomes, with H = R^T R (R upper triangular),
x = R^-1 (y - v) and v = R^-T g,

    min 1/2 |y|^2  s.t.  M_A y = b + M_A v,  l + M_C v <= M_C y <= u + M_C v,   M = [A; C] R^-1.

A dual active-set solver (DAQP) forms M itself at every update, one triangular product per row (0.6-1.3 us a row
for the NMPC's 134 rows, 85-90 % of its QP: ``docs/speed.md``). Between the SQP iterations of an NMPC update only
the CoP rows (17) change, so :class:`LeastDistanceForm` keeps M and transforms only the rows that differ from the
ones it last saw, in one matrix product; the solver is then handed M with H = I, for which DAQP forms nothing (its
diagonal-Hessian path). The solution is mapped back by :meth:`LeastDistanceForm.solution`.
"""

from __future__ import annotations

import numpy as np

from .jit import kernel

__all__ = ["LeastDistanceForm", "inverse_upper_factor"]


@kernel
def _transform_changed_rows(rows, start, seen, r_inv, m, scratch_index, scratch_rows,
                            scratch_products):  # pragma: no cover - compiled
    """Rows ``start..`` of ``seen`` and ``m`` from ``rows``: the rows that differ from their copy in ``seen`` are
    copied there and transformed, m_i = row_i R^-1, in one matrix product (numba's BLAS call) on the scratch
    buffers (their row index, the rows, the products). The number of rows transformed. A NaN entry always differs,
    so its row is transformed (and its NaNs reach m)."""
    n = rows.shape[1]
    count = 0
    for r in range(rows.shape[0]):
        differs = False
        for j in range(n):  # no early exit: the comparison of a whole row vectorises
            differs |= rows[r, j] != seen[start + r, j]
        if differs:
            scratch_index[count] = start + r
            scratch_rows[count] = rows[r]
            seen[start + r] = rows[r]
            count += 1
    np.dot(scratch_rows[:count], r_inv, scratch_products[:count])
    for t in range(count):
        m[scratch_index[t]] = scratch_products[t]
    return count


@kernel
def _load(a, b, c, l, u, g, seen, r_inv, m, scratch_index, scratch_rows, scratch_products, v, h_inv_g, shift, lower,
          upper):  # pragma: no cover - compiled
    """The least-distance form of the QP (a, b, c, l, u, g) on the factor R^-1 into m, v = R^-T g, H^-1 g = R^-1 v
    and the bounds: b (both bounds of an equality), l and u, each shifted by its row times H^-1 g (= M v, from the
    sparse rows as given, into ``shift``); infinite bounds stay infinite. The number of rows transformed."""
    n_eq = b.size
    count = (_transform_changed_rows(a, 0, seen, r_inv, m, scratch_index, scratch_rows, scratch_products)
             + _transform_changed_rows(c, n_eq, seen, r_inv, m, scratch_index, scratch_rows, scratch_products))
    np.dot(g, r_inv, v)
    np.dot(r_inv, v, h_inv_g)
    np.dot(a, h_inv_g, shift[:n_eq])
    np.dot(c, h_inv_g, shift[n_eq:])
    for i in range(n_eq):
        lower[i] = b[i] + shift[i]
        upper[i] = b[i] + shift[i]
    for i in range(l.size):
        lower[n_eq + i] = l[i] + shift[n_eq + i]
        upper[n_eq + i] = u[i] + shift[n_eq + i]
    return count


def inverse_upper_factor(hessian: np.ndarray) -> np.ndarray | None:
    """R^-1 of the upper-triangular Cholesky factor R of ``hessian`` (H = R^T R), or None when H is not positive
    definite: the factor the least-distance form and quadprog's routine both take."""
    try:
        chol = np.linalg.cholesky(hessian)  # H = L L^T: R = L^T
    except np.linalg.LinAlgError:
        return None
    return np.linalg.inv(chol.T)


class LeastDistanceForm:
    """The least-distance form of QPs that share their dimensions (see the module docstring).

    :meth:`load` takes a QP's data and returns its rows M and bounds; only rows that changed since the previous
    load are transformed again, and R^-1 is factored again only when the Hessian's identity (``hessian_id``)
    changes, or is None. :meth:`solution` maps a solution y back to x. The arrays it returns are its own buffers,
    overwritten by the next load.
    """

    def __init__(self, n: int, n_eq: int, n_in: int) -> None:
        self.dims = (n, n_eq, n_in)
        self.rows = np.zeros((n_eq + n_in, n))
        """M = [A; C] R^-1 of the last load."""
        self.lower, self.upper = np.zeros(n_eq + n_in), np.zeros(n_eq + n_in)
        self.identity = np.eye(n)
        """The least-distance form's Hessian."""
        self.zero_gradient = np.zeros(n)
        self._seen = np.full((n_eq + n_in, n), np.nan)  # NaN differs from everything: the first load transforms all
        self._r_inv = np.zeros((n, n))
        self._v = np.zeros(n)
        self._h_inv_g = np.zeros(n)  # H^-1 g = R^-1 v, so that M v = [A; C] H^-1 g
        self._shift = np.zeros(n_eq + n_in)
        self._scratch = (np.zeros(n_eq + n_in, np.int64), np.zeros((n_eq + n_in, n)), np.zeros((n_eq + n_in, n)))
        """The changed rows' indices, copies and products (the kernel's buffers)."""
        self._hessian_id: int | None = None
        self.rows_transformed = 0
        """How many rows the last load transformed."""

    def factor(self, hessian: np.ndarray, hessian_id: int | None) -> bool:
        """R^-1 of ``hessian`` unless ``hessian_id`` is that of the factored one; False when it is not positive
        definite. A new factor transforms every row at the next load."""
        if hessian_id is not None and hessian_id == self._hessian_id:
            return True
        r_inv = inverse_upper_factor(hessian)
        if r_inv is None:
            self._hessian_id = None
            return False
        self._r_inv[:] = r_inv
        self._seen[:] = np.nan
        self._hessian_id = hessian_id
        return True

    def load(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray, u: np.ndarray,
             g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, lower, upper) of the QP with rows (a, c), bounds (b; l, u) and gradient g, on the last factor."""
        self.rows_transformed = _load(a, b, c, l, u, g, self._seen, self._r_inv, self.rows, *self._scratch, self._v,
                                      self._h_inv_g, self._shift, self.lower, self.upper)
        return self.rows, self.lower, self.upper

    def solution(self, y: np.ndarray) -> np.ndarray:
        """x = R^-1 (y - v) of the last load's QP from the least-distance form's solution y."""
        x = self._r_inv @ y
        x -= self._h_inv_g
        return x
