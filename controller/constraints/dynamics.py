"""Floating-base (unactuated) rows of the equations of motion as equalities:

    M_u v_dot + h_u - J_c,u^T f = 0        (6 rows)
"""

from __future__ import annotations

import numpy as np

from controller.constraints.base import ConstraintState, EqualityConstraint
from controller.constraints.layout import ContactLayout
from controller.jit import kernel


@kernel
def write_dynamics_rows(mass_matrix: np.ndarray, jc_t: np.ndarray, bias_forces: np.ndarray, start: int,
                        lower_offset: np.ndarray, upper_offset: np.ndarray, out: np.ndarray, lower: np.ndarray,
                        upper: np.ndarray) -> None:  # pragma: no cover - compiled
    """Rows ``start`` .. ``start + len(out)`` of the equations of motion M v_dot + h - J_c^T f over x: [M, -J_c^T]
    into ``out``, and their bounds ``lower = lower_offset - h``, ``upper = upper_offset - h`` (shared by the
    floating-base rows, offsets 0, and the torque-limit rows, offsets -+tau_max)."""
    nv, n_forces = mass_matrix.shape[0], jc_t.shape[1]
    for r in range(out.shape[0]):
        row = start + r
        for j in range(nv):
            out[r, j] = mass_matrix[row, j]
        for j in range(n_forces):
            out[r, nv + j] = -jc_t[row, j]
        lower[r] = lower_offset[r] - bias_forces[row]
        upper[r] = upper_offset[r] - bias_forces[row]


class FloatingBaseDynamics(EqualityConstraint):
    """Equality rows of the 6 unactuated dynamics equations: [M_u, -J_c,u^T] x = -h_u."""

    n_rows = 6

    def __init__(self, layout: ContactLayout) -> None:
        super().__init__(layout)
        self._zero = np.zeros(self.n_rows)

    def write(self, state: ConstraintState, a_out: np.ndarray, b_out: np.ndarray) -> None:
        # an equality: both bounds, 0 - h, are its right-hand side b
        write_dynamics_rows(state.mass_matrix, state.jc_t, state.bias_forces, 0, self._zero, self._zero, a_out, b_out,
                            b_out)
