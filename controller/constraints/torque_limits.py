"""Actuated rows of the equations of motion as torque-limit inequalities (tau is eliminated):

    tau = M_a v_dot + h_a - J_c,a^T f,    -tau_max <= tau <= tau_max
"""

from __future__ import annotations

import numpy as np

from controller.constraints.base import ConstraintState, InequalityConstraint
from controller.constraints.dynamics import write_dynamics_rows
from controller.constraints.layout import ContactLayout


class TorqueLimits(InequalityConstraint):
    """Inequality rows -tau_max - h_a <= [M_a, -J_c,a^T] x <= tau_max - h_a. The torques of a solution x are
    C x + h_a.

    Args:
        layout: QP variable layout.
        torque_limits: (nv - 6,) [N m], already including any safety margin.
    """

    def __init__(self, layout: ContactLayout, torque_limits: np.ndarray) -> None:
        super().__init__(layout)
        self.torque_limits = np.asarray(torque_limits, float).copy()
        self._negative_limits = -self.torque_limits
        self.n_rows = layout.nv - 6

    def write(self, state: ConstraintState, c_out: np.ndarray, l_out: np.ndarray, u_out: np.ndarray) -> None:
        write_dynamics_rows(state.mass_matrix, state.jc_t, state.bias_forces, 6, self._negative_limits,
                            self.torque_limits, c_out, l_out, u_out)
