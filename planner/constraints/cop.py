"""Soft CoP constraints (9) in the quadratic form (17)-(18) of the Appendix, linearised for the SQP.

The rows are returned linearised at the current SQP iterate X0: g(X0) + dg/dX(X0) (X - X0) <= 0, i.e.
C = dg/dX(X0), upper = C X0 - g(X0).
"""

from __future__ import annotations

import numpy as np

from ..config import NmpcConfig
from ..prediction import PredictionMatrices
from ..problem import DecisionLayout, UpdateData
from .base import ConstraintFamily, Rows

__all__ = ["CopConstraint"]


class CopConstraint(ConstraintFamily):
    """Soft CoP constraints (9) multiplied by (g + c_z_dd) > 0, eq. (17), for every horizon sample.

    Row blocks (N_h rows each): x upper, x lower, y upper, y lower. With u = c - d - (p_bound + xi) and
    e = c_z - d_z, the x upper rows read g = u (g + c_z_dd) - e c_x_dd - (I_y / m) theta_pitch_dd <= 0 and
    the lower rows are the negated expressions with the lower bound and slack; y uses +(I_x / m) theta_roll_dd.
    All bilinear products (CoM position x c_z_dd, c_z x c_x_dd, footstep x c_z_dd, footstep height x
    c_x_dd, slack x c_z_dd) are kept.
    """

    constant_matrix = False

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        nt = layout.size
        self._jac = np.zeros((4 * n, nt))
        eye = np.eye(n)
        kx = config.inertia_x / config.mass
        ky = config.inertia_y / config.mass
        ar, ap = layout.acc(3), layout.acc(4)
        # constant angle columns
        self._jac[0:n, ap] = -ky * eye
        self._jac[n : 2 * n, ap] = ky * eye
        self._jac[2 * n : 3 * n, ar] = kx * eye
        self._jac[3 * n : 4 * n, ar] = -kx * eye
        (self._pxmin, self._pxmax), (self._pymin, self._pymax) = config.effective_cop_bounds
        self._kx, self._ky = kx, ky
        self._bounds = np.array([self._pxmax, self._pxmin, self._pymax, self._pymin])[:, None]
        self._sign = np.array([1.0, -1.0, 1.0, -1.0])[:, None]
        self._sign_pair = np.array([1.0, -1.0])[:, None, None]  # (upper, lower) rows of one axis
        self._side_sign = self._sign_pair.reshape(1, 2, 1)  # the same over (axis, side, sample)
        #: moment arms of the body angles in m_x, m_y: (I_y / m) theta_pitch_dd, -(I_x / m) theta_roll_dd
        self._angle_gain = np.array([[ky], [-kx]])
        s0 = layout.slacks.start
        self._slack_cols = np.array([s0 + 1, s0 + 0, s0 + 3, s0 + 2])  # xu, xl, yu, yl: the slack of each row block
        self._lower = np.full(4 * n, -np.inf)
        self._lower.setflags(write=False)
        self._views(layout)

    def _views(self, layout: DecisionLayout) -> None:
        """Views of the iterate-dependent Jacobian entries, written in place by :meth:`_evaluate`.

        ``blocks[axis, side]`` are the rows of one axis (x, y) and side (upper, lower), N_h each."""
        n = layout.horizon_steps
        nt = layout.size
        blocks = self._jac.reshape(2, 2, n, nt)
        self._own = (blocks[0, :, :, layout.acc(0)], blocks[1, :, :, layout.acc(1)])  # d/d(c_x_dd), d/d(c_y_dd)
        self._vert = blocks[:, :, :, layout.acc(2)]  # d/d(c_z_dd)
        c0 = layout.acc(2).start
        self._vert_diag = self._jac.reshape(4, n * nt)[:, c0 :: nt + 1][:, :n]  # entries (i, c_z_dd(i)) of each block
        self._horiz = (blocks[0, :, :, layout.step(0)], blocks[1, :, :, layout.step(1)])  # d/d(d_x), d/d(d_y)
        self._height = blocks[:, :, :, layout.step(2)]  # d/d(d_z)
        rows = np.arange(4 * n).reshape(4, n)
        self._slack_flat = (rows * nt + self._slack_cols[:, None]).ravel()  # entries (i, xi of the block)
        self._base = np.zeros((n, n))  # (g + c_z_dd) P_pu - diag(c_z - d_z): d/d(c_dd) of an upper row
        self._base_diag = self._base.reshape(-1)[:: n + 1]
        self._slack_vals = np.zeros((4, n))
        self._vert_sign = -self._sign.reshape(2, 2, 1, 1)[:1]  # d/d(c_z_dd) of -e c_dd: -c_dd P_pu, upper rows
        self._height_sign = self._sign.reshape(2, 2, 1, 1)[:1]  # d/d(d_z) of -e c_dd: +c_dd E_c, upper rows

    @property
    def num_rows(self) -> int:
        return 4 * self.layout.horizon_steps

    @property
    def depends_on_iterate(self) -> bool:
        return True

    def _evaluate(self, data: UpdateData, x: np.ndarray, with_jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        n = self.layout.horizon_steps
        nf = self.layout.num_future_steps
        p = self.prediction
        ec = data.schedule.E_c
        acc = x[: 5 * n].reshape(5, n)
        steps = x[5 * n : 5 * n + 3 * nf].reshape(3, nf)
        pos = p.pps @ data.x_hat[:3].T + p.ppu @ acc[:3].T  # (N, 3): c_x, c_y, c_z
        rel = (pos - ec @ steps.T).T  # (3, N): CoM minus the support of each sample (current support = origin)
        w = self.config.gravity + acc[2]
        e = rel[2]
        acc_xy = acc[:2]
        # u = c - d - (p_bound + xi) for the four row blocks: (x, y) x (upper, lower)
        bounds = self._bounds if data.cop_bounds is None else data.cop_bounds
        slack = x[self.layout.slacks].reshape(2, 2)[:, ::-1]  # (xu, xl), (yu, yl)
        u = rel[:2, None, :] - slack[:, :, None] - bounds.reshape(2, 2, -1)
        m = e * acc_xy + self._angle_gain * acc[4:2:-1]  # (2, N): m_x, m_y (pitch in x, roll in y)
        value = (self._side_sign * (u * w - m[:, None, :])).ravel()
        if not with_jacobian:
            return value, None
        u = u.reshape(4, -1)
        ppu = p.ppu
        base = self._base
        np.multiply(w[:, None], ppu, out=base)
        np.subtract(self._base_diag, e, out=self._base_diag)  # d/d(c_dd) of u w - e c_dd
        for own in self._own:  # upper rows +base, lower rows -base
            np.multiply(self._sign_pair, base, out=own)
        np.multiply(self._vert_sign, (acc_xy[:, :, None] * ppu)[:, None], out=self._vert)
        np.add(self._vert_diag, self._sign * u, out=self._vert_diag)  # d(u w)/d(c_z_dd) = u on the diagonal
        w_ec = w[:, None] * ec
        for horiz in self._horiz:  # d(u w)/d(d) = -w E_c on the upper rows
            np.multiply(-self._sign_pair, w_ec, out=horiz)
        np.multiply(self._height_sign, (acc_xy[:, :, None] * ec)[:, None], out=self._height)
        np.multiply(-self._sign, w, out=self._slack_vals)
        self._jac.put(self._slack_flat, self._slack_vals)
        return value, self._jac

    def value(self, data: UpdateData, x: np.ndarray) -> np.ndarray:
        """g(X) (4 N_h,), the exact (nonlinear) constraint value; feasible where <= 0."""
        return self._evaluate(data, x, with_jacobian=False)[0]

    def jacobian(self, data: UpdateData, x: np.ndarray) -> np.ndarray:
        """dg/dX (4 N_h, Nt) at X (a copy)."""
        return self._evaluate(data, x, with_jacobian=True)[1].copy()  # type: ignore[union-attr]

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        value, jac = self._evaluate(data, x0, with_jacobian=True)
        assert jac is not None
        upper = jac @ x0 - value
        return jac, self._lower, upper
