"""Floating-base (unactuated) rows of the equations of motion as equalities:

    M_u v_dot + h_u - J_c,u^T f = 0        (6 rows)
"""

from __future__ import annotations

import numpy as np

from controller.constraints.base import ConstraintState, EqualityConstraint
from controller.constraints.layout import ContactLayout

_DynamicsViews = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""M[rows], J_c^T[rows], h[rows], out[:, :nv], out[:, nv:]."""


class DynamicsRows:
    """Writes ``rows`` of the equations of motion M v_dot + h - J_c^T f over x: [M, -J_c^T] into a block (shared
    by the floating-base and the torque-limit rows).

    The views of the state's arrays and of the block are kept while those are the same objects (the controller's
    are, tick after tick: a tick then makes no views).

    Args:
        rows: the rows of M, h and J_c^T.
    """

    def __init__(self, rows: slice) -> None:
        self.rows = rows
        self._sources: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._views: _DynamicsViews | None = None

    def _bind(self, state: ConstraintState, out: np.ndarray) -> _DynamicsViews:
        """The views of the state's arrays and of ``out``, made again when any of them is another object."""
        sources = self._sources
        if (self._views is None or sources is None or sources[0] is not state.mass_matrix
                or sources[1] is not state.jc_t or sources[2] is not state.bias_forces or sources[3] is not out):
            nv, rows = state.mass_matrix.shape[0], self.rows
            self._sources = (state.mass_matrix, state.jc_t, state.bias_forces, out)
            self._views = (state.mass_matrix[rows], state.jc_t[rows], state.bias_forces[rows], out[:, :nv],
                           out[:, nv:])
        return self._views

    def write(self, state: ConstraintState, out: np.ndarray) -> np.ndarray:
        """Write the rows of [M, -J_c^T] into ``out`` (n_rows, n); return the rows of h (a view)."""
        mass_rows, jc_t_rows, bias_rows, out_v, out_f = self._bind(state, out)
        np.copyto(out_v, mass_rows)
        np.negative(jc_t_rows, out=out_f)
        return bias_rows


class FloatingBaseDynamics(EqualityConstraint):
    """Equality rows of the 6 unactuated dynamics equations: [M_u, -J_c,u^T] x = -h_u."""

    n_rows = 6
    _ROWS = slice(0, 6)

    def __init__(self, layout: ContactLayout) -> None:
        super().__init__(layout)
        self._dynamics_rows = DynamicsRows(self._ROWS)

    def write(self, state: ConstraintState, a_out: np.ndarray, b_out: np.ndarray) -> None:
        np.negative(self._dynamics_rows.write(state, a_out), out=b_out)
