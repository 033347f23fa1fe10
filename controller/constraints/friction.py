"""Linearised friction (flat ground, world z normal), per foot:

    |f_x| <= mu_l F_z,  |f_y| <= mu_l F_z,   mu_l = mu / sqrt(2) (inner pyramid of the cone),
    |tau_z| <= mu_l r_t F_z                  (finite feet; r_t: torsional friction radius)

with F_z the foot's total normal force (sum of the corner normals for finite feet), as rows
f_x - mu_l F_z <= 0, f_x + mu_l F_z >= 0, ... The rows are constant: written once.
"""

from __future__ import annotations

import numpy as np

from controller.constraints.base import INF, ConstraintState, InequalityConstraint
from controller.constraints.layout import ContactLayout


class FrictionPyramid(InequalityConstraint):
    """Constant inequality rows l <= C x <= u of the friction pyramids.

    Args:
        layout: QP variable layout.
        friction_coefficient: Coulomb coefficient mu [-].
        torsional_radius: lever arm of the torsional friction bound (finite feet) [m].
    """

    def __init__(self, layout: ContactLayout, friction_coefficient: float, torsional_radius: float = 0.0) -> None:
        if friction_coefficient <= 0.0:
            raise ValueError("friction coefficient must be > 0")
        super().__init__(layout)
        self.mu = friction_coefficient
        self.torsional_radius = torsional_radius
        self.rows_per_foot = 4 if layout.point_feet else 6
        self.n_rows = 2 * self.rows_per_foot

    def write_constant(self, c_out: np.ndarray, l_out: np.ndarray, u_out: np.ndarray) -> None:
        layout = self.layout
        mu_l = self.mu / np.sqrt(2.0)
        c_out[:] = 0.0
        for k in range(2):
            normals = layout.normal_indices(k)
            limited = [(i, mu_l) for i in layout.tangential_indices(k)]
            torsion = layout.torsion_index(k)
            if torsion is not None:
                limited.append((torsion, mu_l * self.torsional_radius))
            for j, (index, coefficient) in enumerate(limited):
                r = k * self.rows_per_foot + 2 * j
                c_out[r, index], c_out[r, normals] = 1.0, -coefficient
                l_out[r], u_out[r] = -INF, 0.0
                c_out[r + 1, index], c_out[r + 1, normals] = 1.0, coefficient
                l_out[r + 1], u_out[r + 1] = 0.0, INF

    def write(self, state: ConstraintState, c_out: np.ndarray, l_out: np.ndarray, u_out: np.ndarray) -> None:
        """Nothing changes per tick."""
