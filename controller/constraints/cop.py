"""Unilateral contact and CoP-inside-the-sole rows.

With a 3-D force at each of the 4 sole corners, every corner normal force f_z,i >= 0 is exactly
equivalent to the foot's CoP lying inside the sole rectangle (the CoP is the normal-force-weighted
mean of the corners). Rows per point: f_min * load <= f_z,i <= load * F_max; per foot:
0 <= sum_i f_z,i <= load * F_max (F_max = max_normal_force_factor * m g). ``load`` in [0, 1] comes from
the contact schedule and ramps over double support for a smooth force hand-over; a swing foot has
load 0, so its forces (and, through the friction rows, its tangential forces) are zero.
"""

from __future__ import annotations

import numpy as np

from controller.constraints.base import ConstraintState, InequalityConstraint
from controller.constraints.layout import ContactLayout
from controller.jit import kernel


class CopSupportConstraint(InequalityConstraint):
    """Normal-force bounds (unilaterality, CoP in the sole, force hand-over) from ``state.loads``.

    Args:
        layout: QP variable layout.
        max_normal_force_factor: F_max in robot weights [-].
        min_normal_force: per-point lower bound at full load [N].
    """

    def __init__(self, layout: ContactLayout, max_normal_force_factor: float, min_normal_force: float) -> None:
        super().__init__(layout)
        self.max_normal = max_normal_force_factor  # already in units of m g
        self.min_normal = min_normal_force / layout.force_scale
        npf = layout.points_per_foot
        self.n_rows = 2 * npf + 2
        c = np.zeros((self.n_rows, layout.n))
        normals = layout.normal_indices()  # per foot, contiguous blocks of points_per_foot
        c[np.arange(2 * npf), normals] = 1.0
        for k in range(2):
            c[2 * npf + k, normals[k * npf : (k + 1) * npf]] = 1.0
        self._c = c
        self._key: tuple[float, float] | None = None
        self._written: np.ndarray | None = None  # the ``u_out`` buffer the key refers to

    def write_constant(self, c_out: np.ndarray, l_out: np.ndarray, u_out: np.ndarray) -> None:
        c_out[:] = self._c

    def write(self, state: ConstraintState, c_out: np.ndarray, l_out: np.ndarray, u_out: np.ndarray) -> None:
        """Write l and u; nothing is done when the loads are those of the previous call into the same buffers."""
        loads = state.loads
        key = (float(loads[0]), float(loads[1]))
        if key == self._key and u_out is self._written:
            return
        self._key, self._written = key, u_out
        _write_normal_bounds(loads, self.max_normal, self.min_normal, self.layout.points_per_foot, l_out, u_out)


@kernel
def _write_normal_bounds(loads: np.ndarray, max_normal: float, min_normal: float, points_per_foot: int,
                         lower: np.ndarray, upper: np.ndarray) -> None:  # pragma: no cover - compiled
    """Per point load * [min_normal, max_normal], per foot [0, load * max_normal], the loads clipped to [0, 1] (a
    NaN load stays NaN: the controller's finiteness check sees it)."""
    for k in range(2):
        load = loads[k]
        if load < 0.0:
            load = 0.0
        elif load > 1.0:
            load = 1.0
        for i in range(k * points_per_foot, (k + 1) * points_per_foot):
            upper[i] = load * max_normal
            lower[i] = load * min_normal
        upper[2 * points_per_foot + k] = load * max_normal
        lower[2 * points_per_foot + k] = 0.0
