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
        nv, r = self.layout.nv, self.rows_per_foot
        for k in range(2):
            block = slice(k * r, (k + 1) * r)
            if in_contact[k]:
                jac = robot.sole_jacobian(k)[:r]
                self._a[block, :nv] = jac
                self._b[block] = -robot.sole_drift(k)[:r] - self.damping * (jac @ robot.v)
            else:
                self._a[block, :nv] = 0.0
                self._b[block] = 0.0
        return self._a, self._b
