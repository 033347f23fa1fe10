"""Stance-sole no-acceleration constraint with Baumgarte velocity damping:

    J_k v_dot + J_k_dot v = -K_d J_k v       (6 rows per finite foot, 3 per point foot)

The rows of a foot not in contact are zero (0 = 0), which keeps the QP dimension fixed.
"""

from __future__ import annotations

import numpy as np

from controller.constraints.layout import ContactLayout
from controller.robot_model import RobotModel


class ContactAcceleration:
    """Equality rows of both feet's contact constraints.

    Args:
        layout: QP variable layout.
        damping: Baumgarte velocity gain K_d [1/s].
    """

    def __init__(self, layout: ContactLayout, damping: float) -> None:
        if damping < 0.0:
            raise ValueError("damping must be >= 0")
        self.layout = layout
        self.damping = damping
        self.rows_per_foot = 3 if layout.point_feet else 6
        self.n_rows = 2 * self.rows_per_foot
        self._a = np.zeros((self.n_rows, layout.n))
        self._b = np.zeros(self.n_rows)

    def rows(self, robot: RobotModel, in_contact: tuple[bool, bool]) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) with A x = b."""
        self.write_rows(robot, in_contact, self._a[:, : self.layout.nv], self._b)
        return self._a, self._b

    def write_rows(self, robot: RobotModel, in_contact: tuple[bool, bool], a_out: np.ndarray, b_out: np.ndarray) -> None:
        """Write the v_dot columns of A (n_rows, nv) and b (n_rows,) into ``a_out``, ``b_out``
        (the force columns of these rows are zero)."""
        r = self.rows_per_foot
        for k in range(2):
            a_k, b_k = a_out[k * r : (k + 1) * r], b_out[k * r : (k + 1) * r]
            if in_contact[k]:
                jac = robot.sole_jacobian(k)[:r]
                a_k[:] = jac
                # b = -J_dot v - K_d J v
                np.matmul(jac, robot.v, out=b_k)
                b_k *= -self.damping
                b_k -= robot.sole_drift(k)[:r]
            else:
                a_k[:] = 0.0
                b_k[:] = 0.0
