"""Floating-base (unactuated) rows of the equations of motion as equalities:

    M_u v_dot + h_u - J_c,u^T f = 0        (6 rows)
"""

from __future__ import annotations

import numpy as np

from controller.constraints.layout import ContactLayout


def write_equations_of_motion(mass_matrix: np.ndarray, jc_t: np.ndarray, out: np.ndarray) -> None:
    """Write [M, -J_c^T] (nv, nv + n_f) into ``out``: its first 6 rows are the floating-base equality
    rows, the others the torque rows of :class:`~controller.constraints.torque_limits.TorqueLimits`."""
    nv = mass_matrix.shape[0]
    out[:, :nv] = mass_matrix
    np.negative(jc_t, out=out[:, nv:])


class FloatingBaseDynamics:
    """Equality rows of the 6 unactuated dynamics equations."""

    n_rows = 6

    def __init__(self, layout: ContactLayout) -> None:
        self.layout = layout
        self._a = np.zeros((6, layout.n))
        self._b = np.zeros(6)

    def rows(self, mass_matrix: np.ndarray, bias: np.ndarray, jc_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) with A x = b; jc_t is J_c^T (nv, n_f) of the normalised forces."""
        nv = self.layout.nv
        self._a[:, :nv] = mass_matrix[:6]
        self._a[:, nv:] = -jc_t[:6]
        self.write_rhs(bias, self._b)
        return self._a, self._b

    @staticmethod
    def write_rhs(bias: np.ndarray, out: np.ndarray) -> None:
        """Write b = -h_u (6,) into ``out`` (the rows are the first 6 of :func:`write_equations_of_motion`)."""
        np.negative(bias[:6], out=out)
