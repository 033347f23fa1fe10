"""Linearised friction (flat ground, world z normal), per foot:

    |f_x| <= mu_l F_z,  |f_y| <= mu_l F_z,   mu_l = mu / sqrt(2) (inner pyramid of the cone),
    |tau_z| <= mu_l r_t F_z                  (finite feet; r_t: torsional friction radius)

with F_z the foot's total normal force (sum of the corner normals for finite feet), as rows
f_x - mu_l F_z <= 0, f_x + mu_l F_z >= 0, ... The rows are constant and built once.
"""

from __future__ import annotations

import numpy as np

from controller.constraints.layout import ContactLayout

INF = 1.0e20
"""ProxQP's representation of an absent bound."""


class FrictionPyramid:
    """Constant inequality rows l <= C x <= u of the friction pyramids.

    Args:
        layout: QP variable layout.
        friction_coefficient: Coulomb coefficient mu [-].
        torsional_radius: lever arm of the torsional friction bound (finite feet) [m].
    """

    def __init__(self, layout: ContactLayout, friction_coefficient: float, torsional_radius: float = 0.0) -> None:
        if friction_coefficient <= 0.0:
            raise ValueError("friction coefficient must be > 0")
        self.mu = friction_coefficient
        mu_l = friction_coefficient / np.sqrt(2.0)
        rows_per_foot = 4 if layout.point_feet else 6
        self.n_rows = 2 * rows_per_foot
        c = np.zeros((self.n_rows, layout.n))
        lower = np.zeros(self.n_rows)
        upper = np.zeros(self.n_rows)
        for k in range(2):
            normals = layout.normal_indices(k)
            tangential = list(layout.tangential_indices(k))
            torsion = layout.torsion_index(k)
            limited = [(i, mu_l) for i in tangential]
            if torsion is not None:
                limited.append((torsion, mu_l * torsional_radius))
            for j, (index, coefficient) in enumerate(limited):
                r = k * rows_per_foot + 2 * j
                c[r, index], c[r, normals] = 1.0, -coefficient
                lower[r], upper[r] = -INF, 0.0
                c[r + 1, index], c[r + 1, normals] = 1.0, coefficient
                lower[r + 1], upper[r + 1] = 0.0, INF
        self._c, self._l, self._u = c, lower, upper

    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(C, l, u)."""
        return self._c, self._l, self._u
