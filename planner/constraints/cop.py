"""Soft CoP constraints (9) in the quadratic form (17)-(18) of the Appendix, linearised for the SQP.

The rows are returned linearised at the current SQP iterate X0: g(X0) + dg/dX(X0) (X - X0) <= 0, i.e.
C = dg/dX(X0), upper = C X0 - g(X0).
"""

from __future__ import annotations

import numpy as np

from ..config import NmpcConfig
from ..jit import kernel
from ..prediction import PredictionMatrices
from ..problem import DecisionLayout, UpdateData
from .base import ConstraintFamily, Rows

__all__ = ["CopConstraint"]


@kernel
def _cop_rows(x, free_pos, driven_pos, support, region, ppu, ec, gravity, kx, ky, slack_start, with_jacobian,
              value, jac):  # pragma: no cover - compiled (the tests call it through CopConstraint)
    """g(X) of (17) into ``value`` (4 N_h,) and, with ``with_jacobian``, its iterate-dependent derivatives into
    ``jac`` (4 N_h, N_t) (the body-angle columns are constant and left as they are).

    Row block b = 2 axis + side (x upper, x lower, y upper, y lower), sign s = +1 on the upper rows, -1 on the lower
    ones; for sample i of block b, with the CoM c = free_pos + driven_pos (the free response P_ps x_hat and P_pu
    c_dd), the support d = E_c d (``support``), w = g + c_z_dd and e = c_z - d_z:

        u = (c_axis - d_axis) - xi_b - p_b,   g = s (u w - (e c_axis_dd + k theta_dd)),

    k theta_dd = (I_y / m) theta_pitch_dd on x and -(I_x / m) theta_roll_dd on y. The products of the matrices
    come from numpy: every operation here is element-wise, in the order of the formulas, so the bits are those of
    the same formulas in numpy."""
    n = ppu.shape[0]
    nf = ec.shape[1]
    cz = 2 * n
    steps0 = 5 * n
    for axis in range(2):
        for side in range(2):
            s = 1.0 - 2.0 * side
            block = 2 * axis + side
            slack = x[slack_start + 2 * axis + 1 - side]  # xu, xl, yu, yl
            for i in range(n):
                r = block * n + i
                w = gravity + x[cz + i]
                rel = (free_pos[i, axis] + driven_pos[i, axis]) - support[i, axis]
                e = (free_pos[i, 2] + driven_pos[i, 2]) - support[i, 2]
                a = x[axis * n + i]
                angle = ky * x[4 * n + i] if axis == 0 else (-kx) * x[3 * n + i]
                u = (rel - slack) - region[block, i]
                value[r] = s * (u * w - (e * a + angle))
                if not with_jacobian:
                    continue
                own = axis * n
                neg_sa = -s * a  # d/d(c_z_dd) of -e c_dd: -c_dd P_pu, signed
                for j in range(n):
                    jac[r, own + j] = s * (w * ppu[i, j])
                    jac[r, cz + j] = neg_sa * ppu[i, j]
                jac[r, own + i] = s * (w * ppu[i, i] - e)  # d/d(c_dd) of u w - e c_dd
                jac[r, cz + i] = jac[r, cz + i] + s * u  # d(u w)/d(c_z_dd) = u
                for k in range(nf):
                    jac[r, steps0 + axis * nf + k] = w * (-s * ec[i, k])  # d(u w)/d(d) = -w E_c
                    jac[r, steps0 + 2 * nf + k] = neg_sa * (-ec[i, k])  # d/d(d_z) of -e c_dd: +c_dd E_c
                jac[r, slack_start + 2 * axis + 1 - side] = -s * w  # d(u w)/d(xi) = -w


class CopConstraint(ConstraintFamily):
    """Soft CoP constraints (9) multiplied by (g + c_z_dd) > 0, eq. (17), for every horizon sample.

    Row blocks (N_h rows each): x upper, x lower, y upper, y lower. With u = c - d - (p_bound + xi) and
    e = c_z - d_z, the x upper rows read g = u (g + c_z_dd) - e c_x_dd - (I_y / m) theta_pitch_dd <= 0 and
    the lower rows are the negated expressions with the lower bound and slack; y uses +(I_x / m) theta_roll_dd.
    All bilinear products (CoM position x c_z_dd, c_z x c_x_dd, footstep x c_z_dd, footstep height x
    c_x_dd, slack x c_z_dd) are kept. The element-wise work is one compiled kernel (:func:`_cop_rows`).
    """

    constant_matrix = False

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        self._jac = np.zeros((4 * n, layout.size))
        eye = np.eye(n)
        self._kx = config.inertia_x / config.mass
        self._ky = config.inertia_y / config.mass
        ar, ap = layout.acc(3), layout.acc(4)
        # constant angle columns
        self._jac[0:n, ap] = -self._ky * eye
        self._jac[n : 2 * n, ap] = self._ky * eye
        self._jac[2 * n : 3 * n, ar] = self._kx * eye
        self._jac[3 * n : 4 * n, ar] = -self._kx * eye
        (pxmin, pxmax), (pymin, pymax) = config.effective_cop_bounds
        self._gravity = config.gravity
        self._acc_end = 5 * n  # X[:acc_end]: the accelerations of the five channels
        self._steps = layout.all_steps
        self._slacks = layout.slacks
        self._lower = np.full(4 * n, -np.inf)
        self._lower.setflags(write=False)
        #: the constant CoP region of every sample (x upper, x lower, y upper, y lower), (4, N_h)
        self._single_region = np.repeat(np.array([[pxmax], [pxmin], [pymax], [pymin]]), n, axis=1)
        self._single_region.setflags(write=False)
        self._region = self._single_region
        # work arrays, allocated once
        self._value = np.zeros(4 * n)
        self._upper = np.zeros(4 * n)
        self._driven_pos = np.zeros((n, 3))
        self._support = np.zeros((n, 3))
        #: the update data of the cached free CoM response and CoP region below (one update, all SQP iterations)
        self._data: UpdateData | None = None
        self._free_pos = np.zeros((n, 3))

    @property
    def num_rows(self) -> int:
        return 4 * self.layout.horizon_steps

    @property
    def depends_on_iterate(self) -> bool:
        return True

    def _prepare(self, data: UpdateData) -> None:
        """The parts that do not change within an update: the free CoM response P_ps x_hat and the CoP region."""
        if data is self._data:
            return
        self._free_pos = self.prediction.pps @ data.x_hat[:3].T  # (N, 3)
        self._region = self._single_region if data.cop_bounds is None else np.ascontiguousarray(data.cop_bounds)
        self._data = data

    def _evaluate(self, data: UpdateData, x: np.ndarray, with_jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """(g(X), dg/dX(X) or None); both are buffers of the family, overwritten by the next call."""
        self._prepare(data)
        acc = x[: self._acc_end].reshape(5, -1)
        steps = x[self._steps].reshape(3, -1)
        np.matmul(self.prediction.ppu, acc[:3].T, out=self._driven_pos)  # (N, 3): P_pu c_dd of c_x, c_y, c_z
        np.matmul(data.schedule.E_c, steps.T, out=self._support)  # (N, 3): the support of each sample
        _cop_rows(x, self._free_pos, self._driven_pos, self._support, self._region, self.prediction.ppu,
                  data.schedule.E_c, self._gravity, self._kx, self._ky, self._slacks.start, with_jacobian,
                  self._value, self._jac)
        return self._value, (self._jac if with_jacobian else None)

    def value(self, data: UpdateData, x: np.ndarray) -> np.ndarray:
        """g(X) (4 N_h,), the exact (nonlinear) constraint value; feasible where <= 0."""
        return self._evaluate(data, x, with_jacobian=False)[0].copy()

    def jacobian(self, data: UpdateData, x: np.ndarray) -> np.ndarray:
        """dg/dX (4 N_h, Nt) at X (a copy)."""
        return self._evaluate(data, x, with_jacobian=True)[1].copy()  # type: ignore[union-attr]

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        value, jac = self._evaluate(data, x0, with_jacobian=True)
        assert jac is not None
        upper = jac.dot(x0) - value
        return jac, self._lower, upper
