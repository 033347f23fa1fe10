"""Actuated rows of the equations of motion as torque-limit inequalities (tau is eliminated):

    tau = M_a v_dot + h_a - J_c,a^T f,    -tau_max <= tau <= tau_max
"""

from __future__ import annotations

import numpy as np

from controller.constraints.layout import ContactLayout


class TorqueLimits:
    """Inequality rows of the actuated torques.

    Args:
        layout: QP variable layout.
        torque_limits: (nv - 6,) [N m], already including any safety margin.
    """

    def __init__(self, layout: ContactLayout, torque_limits: np.ndarray) -> None:
        self.layout = layout
        self.torque_limits = np.asarray(torque_limits, float).copy()
        self._negative_limits = -self.torque_limits
        self.n_rows = layout.nv - 6
        self._c = np.zeros((self.n_rows, layout.n))
        self._l = np.zeros(self.n_rows)
        self._u = np.zeros(self.n_rows)

    def rows(
        self, mass_matrix: np.ndarray, bias: np.ndarray, jc_t: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(C, l, u) with l <= C x <= u."""
        nv = self.layout.nv
        self._c[:, :nv] = mass_matrix[6:]
        self._c[:, nv:] = -jc_t[6:]
        self.write_bounds(bias, self._l, self._u)
        return self._c, self._l, self._u

    def write_bounds(self, bias: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        """Write l = -tau_max - h_a and u = tau_max - h_a (the rows are the actuated rows of
        :func:`~controller.constraints.dynamics.write_equations_of_motion`)."""
        np.subtract(self._negative_limits, bias[6:], out=lower)
        np.subtract(self.torque_limits, bias[6:], out=upper)

    @staticmethod
    def torques(
        mass_matrix: np.ndarray, bias: np.ndarray, jc_t: np.ndarray, v_dot: np.ndarray, forces: np.ndarray
    ) -> np.ndarray:
        """tau = M_a v_dot + h_a - J_c,a^T f_hat."""
        return mass_matrix[6:] @ v_dot + bias[6:] - jc_t[6:] @ forces
