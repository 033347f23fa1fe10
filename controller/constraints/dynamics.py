"""Floating-base (unactuated) rows of the equations of motion as equalities:

    M_u v_dot + h_u - J_c,u^T f = 0        (6 rows)
"""

from __future__ import annotations

import numpy as np

from controller.constraints.base import ConstraintState, EqualityConstraint


def write_dynamics_rows(state: ConstraintState, rows: slice, out: np.ndarray) -> None:
    """Write the ``rows`` of [M, -J_c^T] into ``out``: rows of the equations of motion M v_dot + h - J_c^T f
    over x (shared by the floating-base and the torque-limit rows)."""
    nv = state.mass_matrix.shape[0]
    out[:, :nv] = state.mass_matrix[rows]
    np.negative(state.jc_t[rows], out=out[:, nv:])


class FloatingBaseDynamics(EqualityConstraint):
    """Equality rows of the 6 unactuated dynamics equations: [M_u, -J_c,u^T] x = -h_u."""

    n_rows = 6
    _ROWS = slice(0, 6)

    def write(self, state: ConstraintState, a_out: np.ndarray, b_out: np.ndarray) -> None:
        write_dynamics_rows(state, self._ROWS, a_out)
        np.negative(state.bias_forces[self._ROWS], out=b_out)
