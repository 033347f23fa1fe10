"""Stance-sole no-acceleration constraint with Baumgarte velocity damping:

    J_k v_dot + J_k_dot v = -K_d J_k v       (6 rows per finite foot, 3 per point foot)

The rows of a foot not in contact are zero (0 = 0), which keeps the QP dimension fixed.
"""

from __future__ import annotations

import numpy as np

from controller.constraints.base import ConstraintState, EqualityConstraint
from controller.constraints.layout import ContactLayout
from controller.jit import kernel


class ContactAcceleration(EqualityConstraint):
    """Equality rows of both feet's contact constraints (zero force columns).

    Args:
        layout: QP variable layout.
        damping: Baumgarte velocity gain K_d [1/s].
    """

    def __init__(self, layout: ContactLayout, damping: float) -> None:
        if damping < 0.0:
            raise ValueError("damping must be >= 0")
        super().__init__(layout)
        self.damping = damping
        self.rows_per_foot = r = 3 if layout.point_feet else 6
        self.n_rows = 2 * r
        # of the 6-D sole Jacobian and drift: the linear rows of a point foot (None: all rows, no view per tick)
        self._sole_rows = slice(0, r) if layout.point_feet else None
        self._foot_rows = (slice(0, r), slice(r, 2 * r))
        self._out: tuple[np.ndarray, np.ndarray] | None = None  # the buffers the views below refer to
        self._foot_views: list[tuple[np.ndarray, np.ndarray]] = []
        self._zeroed = [False, False]  # per foot, its rows in the buffers are zero (a swing foot)

    def write_constant(self, a_out: np.ndarray, b_out: np.ndarray) -> None:
        a_out[:, self.layout.nv :] = 0.0

    def _views(self, a_out: np.ndarray, b_out: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per foot its (v_dot columns of A, b) rows in these buffers (made again for other buffers)."""
        if self._out is None or self._out[0] is not a_out or self._out[1] is not b_out:
            a_v = a_out[:, : self.layout.nv]
            self._out = (a_out, b_out)
            self._foot_views = [(a_v[rows], b_out[rows]) for rows in self._foot_rows]
            self._zeroed = [False, False]
        return self._foot_views

    def write(self, state: ConstraintState, a_out: np.ndarray, b_out: np.ndarray) -> None:
        """Write the stance feet's rows; the rows of a swing foot are zeroed when it leaves contact."""
        robot, sole_rows = state.robot, self._sole_rows
        views = self._views(a_out, b_out)  # first: other buffers reset the flags
        zeroed = self._zeroed
        for k, (a_k, b_k) in enumerate(views):
            if state.in_contact[k]:
                zeroed[k] = False
                jac, drift = robot.sole_jacobian(k), robot.sole_drift(k)
                if sole_rows is not None:
                    jac, drift = jac[sole_rows], drift[sole_rows]
                _write_stance_rows(jac, drift, robot.v, self.damping, a_k, b_k)
            elif not zeroed[k]:
                a_k[:] = 0.0
                b_k[:] = 0.0
                zeroed[k] = True


@kernel
def _write_stance_rows(jacobian: np.ndarray, drift: np.ndarray, v: np.ndarray, damping: float, a: np.ndarray,
                       b: np.ndarray) -> None:  # pragma: no cover - compiled
    """A stance foot's rows: A = J and b = -K_d J v - J_dot v."""
    rows, nv = jacobian.shape
    for r in range(rows):
        velocity = 0.0
        for j in range(nv):
            a[r, j] = jacobian[r, j]
            velocity += jacobian[r, j] * v[j]
        b[r] = velocity * -damping - drift[r]
