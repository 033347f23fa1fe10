"""A QP in least-distance form, kept up to date row by row: what a dual active-set solver works on.

The QP  min 1/2 x^T H x + g^T x  s.t.  A x = b,  l <= C x <= u  becomes, with H = R^T R (R upper triangular),
x = R^-1 (y - v) and v = R^-T g,

    min 1/2 |y|^2  s.t.  M_A y = b + M_A v,  l + M_C v <= M_C y <= u + M_C v,   M = [A; C] R^-1.

A dual active-set solver (DAQP) forms M itself at every update, one triangular product per row (0.6-1.3 us a row
for the NMPC's 134 rows, 85-90 % of its QP: ``docs/speed.md``). Between the SQP iterations of an NMPC update only
the CoP rows (17) change, so :class:`LeastDistanceForm` keeps M and transforms only the rows that differ from the
ones it last saw; the solver is then handed M with H = I and no linear term, for which DAQP forms nothing (its
diagonal-Hessian path). The solution is mapped back by :meth:`LeastDistanceForm.solution`.

The products with R^-1 run over each row's profile, its first to last non-zero column, and skip the zero entries
of the rows they multiply: the NMPC's Hessian is block-diagonal (a block of 10 per channel, the steps and slacks
diagonal), so R^-1 has 285 non-zeros of 3600, and a row of (17) some 10 of 60. Each product adds the terms of the
dense product that are not zero, in their order.
"""

from __future__ import annotations

import numpy as np

from .jit import kernel

__all__ = ["LeastDistanceForm", "inverse_upper_factor"]


@kernel
def _row_profiles(r_inv, first, last):  # pragma: no cover - compiled
    """Each row k of R^-1: its first and one-past-last non-zero column into ``first[k]`` and ``last[k]`` (0 and 0
    for a zero row). A NaN entry counts as non-zero. R^-1 of a block-diagonal Hessian is block-diagonal: a row's
    profile is the rest of its block (the NMPC's: a block of 10 per channel, the steps and slacks diagonal)."""
    n = r_inv.shape[0]
    for k in range(n):
        lo, hi = 0, 0
        for j in range(n - 1, -1, -1):
            if r_inv[k, j] != 0.0:
                if hi == 0:
                    hi = j + 1
                lo = j
        first[k], last[k] = lo, hi


@kernel
def _times_factor(row, r_inv, first, last, out):  # pragma: no cover - compiled
    """out = row R^-1 over the rows' profiles: the non-zero entries of ``row`` each add their row of R^-1, in the
    order of the entries (a dense product's terms, without its zero ones). A NaN entry reaches its profile."""
    for j in range(out.size):
        out[j] = 0.0
    for k in range(row.size):
        value = row[k]
        if value != 0.0:
            for j in range(first[k], last[k]):
                out[j] += value * r_inv[k, j]


@kernel
def _factor_times(r_inv, first, last, v, out):  # pragma: no cover - compiled
    """out = R^-1 v over the rows' profiles."""
    for k in range(out.size):
        total = 0.0
        for j in range(first[k], last[k]):
            total += r_inv[k, j] * v[j]
        out[k] = total


@kernel
def _transform_changed_rows(rows, start, seen, r_inv, first, last, m):  # pragma: no cover - compiled
    """Rows ``start..`` of ``seen`` and ``m`` from ``rows``: the rows that differ from their copy in ``seen`` are
    copied there and transformed, m_i = row_i R^-1 (:func:`_times_factor`). The number of rows transformed. A NaN
    entry always differs, so its row is transformed (and its NaN reaches m)."""
    n = rows.shape[1]
    count = 0
    for r in range(rows.shape[0]):
        differs = False
        for j in range(n):  # no early exit: the comparison of a whole row vectorises
            differs |= rows[r, j] != seen[start + r, j]
        if differs:
            seen[start + r] = rows[r]
            _times_factor(rows[r], r_inv, first, last, m[start + r])
            count += 1
    return count


@kernel
def _load(a, b, c, l, u, g, seen, r_inv, first, last, m, v, h_inv_g, shift, lower,
          upper):  # pragma: no cover - compiled
    """The least-distance form of the QP (a, b, c, l, u, g) on the factor R^-1 (with its rows' profiles) into m,
    v = R^-T g, H^-1 g = R^-1 v and the bounds: b (both bounds of an equality), l and u, each shifted by its row
    times H^-1 g (= M v, from the sparse rows as given, into ``shift``); infinite bounds stay infinite. The number
    of rows transformed."""
    n_eq = b.size
    count = (_transform_changed_rows(a, 0, seen, r_inv, first, last, m)
             + _transform_changed_rows(c, n_eq, seen, r_inv, first, last, m))
    _times_factor(g, r_inv, first, last, v)
    _factor_times(r_inv, first, last, v, h_inv_g)
    np.dot(a, h_inv_g, shift[:n_eq])
    np.dot(c, h_inv_g, shift[n_eq:])
    for i in range(n_eq):
        lower[i] = b[i] + shift[i]
        upper[i] = b[i] + shift[i]
    for i in range(l.size):
        lower[n_eq + i] = l[i] + shift[n_eq + i]
        upper[n_eq + i] = u[i] + shift[n_eq + i]
    return count


@kernel
def _solution(r_inv, first, last, y, h_inv_g):  # pragma: no cover - compiled
    """x = R^-1 y - H^-1 g, a new array."""
    x = np.empty(y.size)
    _factor_times(r_inv, first, last, y, x)
    for k in range(x.size):
        x[k] -= h_inv_g[k]
    return x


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
        """The least-distance form's Hessian (its linear term is zero)."""
        self._seen = np.full((n_eq + n_in, n), np.nan)  # NaN differs from everything: the first load transforms all
        self._r_inv = np.zeros((n, n))
        self._profiles = (np.zeros(n, np.int64), np.zeros(n, np.int64))
        """The first and one-past-last non-zero column of each row of R^-1 (:func:`_row_profiles`)."""
        self._v = np.zeros(n)
        self._h_inv_g = np.zeros(n)  # H^-1 g = R^-1 v, so that M v = [A; C] H^-1 g
        self._shift = np.zeros(n_eq + n_in)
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
        _row_profiles(self._r_inv, *self._profiles)
        self._seen[:] = np.nan
        self._hessian_id = hessian_id
        return True

    def load(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray, u: np.ndarray,
             g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, lower, upper) of the QP with rows (a, c), bounds (b; l, u) and gradient g, on the last factor."""
        self.rows_transformed = _load(a, b, c, l, u, g, self._seen, self._r_inv, *self._profiles, self.rows, self._v,
                                      self._h_inv_g, self._shift, self.lower, self.upper)
        return self.rows, self.lower, self.upper

    def solution(self, y: np.ndarray) -> np.ndarray:
        """x = R^-1 (y - v) of the last load's QP from the least-distance form's solution y (a new array)."""
        return _solution(self._r_inv, *self._profiles, y, self._h_inv_g)
