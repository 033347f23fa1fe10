"""The scaled QP of one SQP step (the QCQP (13) of the Appendix with the CoP rows (17) linearised).

The rows are written into buffers allocated once: the rows that stay fixed during an update once per update
(their matrices once for good when constant), the iterate-dependent (linearised) rows at every SQP iteration.

Scaling: Jacobi scaling X = D Y with D = diag(H)^(-1/2) gives the scaled Hessian a unit diagonal, which removes
the 1e1..1e9 spread of the weights (without it ProxQP stalls or is inaccurate); every constraint row is then
divided by its infinity norm.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np

from .constraints import ConstraintFamily
from .jit import kernel
from .problem import UpdateData
from .qp_solvers import QpProblem

_HESSIAN_TOKENS = itertools.count()
"""Identities of Hessians: a new one per assembly, never reused (an ``id()`` can be, once its array is freed)."""

__all__ = ["QpAssembler", "RELAXED_BOUND"]

RELAXED_BOUND = 1e20
"""Bound written into the relaxed state rows of a retried QP (ProxQP reads it as inf)."""


@kernel
def _copy_scaled_rows(rows, lower, upper, start, c, l, u, c_scaled, inv_norm, var_scale):  # pragma: no cover
    """Rows ``start..`` of the buffers from a family's (rows, lower, upper), with their scaled copy (C D, each row
    divided by its infinity norm, a zero row by 1) and the inverse norms: the inequality rows, and the equality rows
    (their l and u both b). A NaN entry makes its row's norm NaN, as numpy's maximum does."""
    for r in range(rows.shape[0]):
        row = start + r
        l[row] = lower[r]
        u[row] = upper[r]
        norm = 0.0
        for j in range(rows.shape[1]):
            c[row, j] = rows[r, j]
            scaled = rows[r, j] * var_scale[j]
            c_scaled[row, j] = scaled
            magnitude = abs(scaled)
            if magnitude > norm or np.isnan(magnitude):  # a NaN stays: neither test passes after it
                norm = magnitude
        if norm == 0.0:
            norm = 1.0
        inverse = 1.0 / norm
        inv_norm[row] = inverse
        for j in range(rows.shape[1]):
            c_scaled[row, j] = c_scaled[row, j] * inverse


@kernel
def _scaled_step(bounds, cx, c_inv_norm, b, ax, a_inv_norm, gradient, var_scale, lower, upper, b_scaled,
                 g_scaled):  # pragma: no cover - compiled
    """(lower, upper, b, g) of the scaled QP of a step at X0, from the products C X0 and A X0, into the last four:
    (bound - C X0) and (b - A X0) divided by their row's norm, and the gradient times D."""
    for i in range(cx.size):
        lower[i] = (bounds[0, i] - cx[i]) * c_inv_norm[i]
        upper[i] = (bounds[1, i] - cx[i]) * c_inv_norm[i]
    for i in range(ax.size):
        b_scaled[i] = (b[i] - ax[i]) * a_inv_norm[i]
    for j in range(gradient.size):
        g_scaled[j] = gradient[j] * var_scale[j]


def _row_slices(families: list[ConstraintFamily]) -> list[slice]:
    out, start = [], 0
    for fam in families:
        out.append(slice(start, start + fam.num_rows))
        start += fam.num_rows
    return out


class QpAssembler:
    """Assembles the scaled QP in Y (Delta X = D Y) of an SQP step at the iterate X0.

    Args:
        families: the constraint families (equalities and inequalities, any order).
        hessian: (Nt, Nt) constant Hessian of the cost (4).
        relaxable: inequality families whose rows :meth:`relaxed` drops for a retry of an infeasible QP.
    """

    def __init__(
        self, families: list[ConstraintFamily], hessian: np.ndarray, relaxable: tuple[type, ...] = ()
    ) -> None:
        self.equalities: list[ConstraintFamily] = [f for f in families if f.kind == "equality"]
        ineq = [f for f in families if f.kind != "equality"]
        # iterate-dependent (linearised) rows first, so the constant block below them is written once per update
        self.inequalities: list[ConstraintFamily] = sorted(ineq, key=lambda f: not f.depends_on_iterate)
        nt = hessian.shape[0]
        self.hessian = hessian
        self._var_scale = 1.0 / np.sqrt(np.diag(hessian))
        self._hessian_scaled = hessian * np.outer(self._var_scale, self._var_scale)
        self._hessian_scaled.setflags(write=False)
        self._hessian_token = next(_HESSIAN_TOKENS)
        self._eq_slices = _row_slices(self.equalities)
        self._in_slices = _row_slices(self.inequalities)
        self._eq_rows = list(zip(self.equalities, self._eq_slices))
        in_rows = list(zip(self.inequalities, self._in_slices))
        self._iterate_in_rows = [(fam, sl) for fam, sl in in_rows if fam.depends_on_iterate]
        self._constant_in_rows = [(fam, sl) for fam, sl in in_rows if not fam.depends_on_iterate]
        relax = [sl for fam, sl in zip(self.inequalities, self._in_slices) if isinstance(fam, relaxable)]
        self._relaxable_rows = np.concatenate([np.arange(sl.start, sl.stop) for sl in relax]) if relax else None
        self._n_eq = sum(f.num_rows for f in self.equalities)
        self._n_in = sum(f.num_rows for f in self.inequalities)
        self._a = np.zeros((self._n_eq, nt))
        self._b = np.zeros(self._n_eq)
        self._c = np.zeros((self._n_in, nt))
        self._bounds = np.zeros((2, self._n_in))  # lower, upper
        self._l, self._u = self._bounds
        self._c_scaled = np.zeros((self._n_in, nt))
        self._c_inv_norm = np.ones(self._n_in)
        self._a_scaled = np.zeros((self._n_eq, nt))
        self._a_inv_norm = np.ones(self._n_eq)
        self._constant_rows_ready = False
        #: the scaled step's lower and upper bounds, equality targets and gradient (the problem's, overwritten by the
        #: next step, as its row matrices are)
        self._step_data = (np.zeros(self._n_in), np.zeros(self._n_in), np.zeros(self._n_eq), np.zeros(nt))

    @property
    def can_relax(self) -> bool:
        """True when some rows can be dropped for a retry (:meth:`relaxed`)."""
        return self._relaxable_rows is not None

    def assemble_constant_rows(self, data: UpdateData, x0: np.ndarray) -> None:
        """Rows that stay fixed during the SQP loop of this update (matrices copied once if constant)."""
        ready = self._constant_rows_ready
        for fam, sl in self._eq_rows:
            c, lo, _ = fam.rows(data, x0)
            if ready and fam.constant_matrix:
                self._b[sl] = lo
            else:  # the targets b are both "bounds" of an equality row
                _copy_scaled_rows(c, lo, lo, sl.start, self._a, self._b, self._b, self._a_scaled, self._a_inv_norm,
                                  self._var_scale)
        for fam, sl in self._constant_in_rows:
            c, lo, hi = fam.rows(data, x0)
            if ready and fam.constant_matrix:
                self._l[sl] = lo
                self._u[sl] = hi
            else:
                _copy_scaled_rows(c, lo, hi, sl.start, self._c, self._l, self._u, self._c_scaled, self._c_inv_norm,
                                  self._var_scale)
        self._constant_rows_ready = True

    def assemble_iterate_rows(self, data: UpdateData, x0: np.ndarray) -> None:
        """Rows linearised at the iterate x0 (the CoP rows (17))."""
        for fam, sl in self._iterate_in_rows:
            c, lo, hi = fam.rows(data, x0)
            _copy_scaled_rows(c, lo, hi, sl.start, self._c, self._l, self._u, self._c_scaled, self._c_inv_norm,
                              self._var_scale)

    def step_problem(self, x0: np.ndarray, gradient: np.ndarray) -> QpProblem:
        """Scaled QP for the SQP step at iterate x0 (``gradient`` = H x0 + h of the cost), after the row assembly.

        The unknown is Y with Delta X = D Y; :meth:`unscale` maps the QP solution back to Delta X. The problem's arrays
        are the assembler's: the next assembly overwrites them (a problem kept for later is copied).
        """
        lower, upper, b_s, g_s = self._step_data
        _scaled_step(self._bounds, self._c.dot(x0), self._c_inv_norm, self._b, self._a.dot(x0), self._a_inv_norm, gradient,
                     self._var_scale, lower, upper, b_s, g_s)
        return QpProblem(
            H=self._hessian_scaled, g=g_s, A=self._a_scaled, b=b_s, C=self._c_scaled, l=lower, u=upper,
            hessian_id=self._hessian_token,
        )

    def relaxed(self, problem: QpProblem) -> QpProblem:
        """A copy of ``problem`` without the rows of the relaxable families (their bounds set to +-inf)."""
        if self._relaxable_rows is None:
            raise ValueError("no relaxable constraint family in this QP")
        out = replace(problem, l=problem.l.copy(), u=problem.u.copy())
        out.l[self._relaxable_rows] = -RELAXED_BOUND
        out.u[self._relaxable_rows] = RELAXED_BOUND
        return out

    def unscale(self, y: np.ndarray) -> np.ndarray:
        """Delta X from the solution Y of :meth:`step_problem`."""
        return self._var_scale * y
