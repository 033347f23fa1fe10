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
        nf = layout.num_future_steps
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
        # flat indices of the iterate-dependent Jacobian entries, in the order values are produced below
        rows4 = np.arange(4 * n).reshape(4, n)  # row blocks: x upper, x lower, y upper, y lower

        def block(per_block_cols: list[slice]) -> np.ndarray:
            out = []
            for r, cs in zip(rows4, per_block_cols):
                cidx = np.arange(cs.start, cs.stop)
                out.append((r[:, None] * nt + cidx[None, :]).ravel())
            return np.concatenate(out)

        own = [layout.acc(0), layout.acc(0), layout.acc(1), layout.acc(1)]
        vert = [layout.acc(2)] * 4
        horiz = [layout.step(0), layout.step(0), layout.step(1), layout.step(1)]
        height = [layout.step(2)] * 4
        s0 = layout.slacks.start
        slack_cols = np.array([s0 + 1, s0 + 0, s0 + 3, s0 + 2])  # xu, xl, yu, yl
        self._flat = np.concatenate(
            [block(own), block(vert), block(horiz), block(height), (rows4 * nt + slack_cols[:, None]).ravel()]
        )
        self._diag = np.arange(n)
        self._nf = nf
        self._jac_flat = self._jac.reshape(-1)  # view
        sizes = [4 * n * n, 4 * n * n, 4 * n * nf, 4 * n * nf, 4 * n]
        self._vals = np.zeros(sum(sizes))
        offs = np.cumsum([0] + sizes)
        self._v_own = self._vals[offs[0] : offs[1]].reshape(4, n, n)
        self._v_vert = self._vals[offs[1] : offs[2]].reshape(4, n, n)
        self._v_horiz = self._vals[offs[2] : offs[3]].reshape(4, n, nf)
        self._v_height = self._vals[offs[3] : offs[4]].reshape(4, n, nf)
        self._v_slack = self._vals[offs[4] : offs[5]].reshape(4, n)
        self._neg_sign = -self._sign

    @property
    def num_rows(self) -> int:
        return 4 * self.layout.horizon_steps

    @property
    def depends_on_iterate(self) -> bool:
        return True

    def _evaluate(self, data: UpdateData, x: np.ndarray, with_jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        lay = self.layout
        n = lay.horizon_steps
        nf = self._nf
        p = self.prediction
        ec = data.schedule.E_c
        acc = x[: 5 * n].reshape(5, n)
        steps = x[5 * n : 5 * n + 3 * nf].reshape(3, nf)
        xl, xu, yl, yu = x[lay.slacks]
        pos = p.pps @ data.x_hat[:3].T + p.ppu @ acc[:3].T  # (N, 3): c_x, c_y, c_z
        sup = ec @ steps.T  # (N, 3): support of each sample (current support = origin)
        ax, ay, az = acc[0], acc[1], acc[2]
        w = self.config.gravity + az
        e = pos[:, 2] - sup[:, 2]
        rx = pos[:, 0] - sup[:, 0]
        ry = pos[:, 1] - sup[:, 1]
        # u for the four row blocks: x upper, x lower, y upper, y lower
        bounds = self._bounds if data.cop_bounds is None else data.cop_bounds
        u = np.stack([rx - xu, rx - xl, ry - yu, ry - yl]) - bounds
        m = np.stack([e * ax + self._ky * acc[4], e * ay - self._kx * acc[3]])
        value = (self._sign * (u * w - m[[0, 0, 1, 1]])).ravel()
        if not with_jacobian:
            return value, None
        ppu = p.ppu
        d = self._diag
        own, vert, horiz, height = self._v_own, self._v_vert, self._v_horiz, self._v_height
        np.multiply(w[:, None], ppu, out=own[0])
        own[0, d, d] -= e  # d/d(c_dd) of u w - e c_dd
        np.negative(own[0], out=own[1])
        own[2] = own[0]
        own[3] = own[1]
        np.multiply(ax[:, None], ppu, out=vert[1])
        np.negative(vert[1], out=vert[0])
        np.multiply(ay[:, None], ppu, out=vert[3])
        np.negative(vert[3], out=vert[2])
        vert[:, d, d] += self._sign * u  # d(u w)/d(c_z_dd) = u on the diagonal
        np.multiply(w[:, None], ec, out=horiz[1])
        np.negative(horiz[1], out=horiz[0])
        horiz[2] = horiz[0]
        horiz[3] = horiz[1]
        np.multiply(ax[:, None], ec, out=height[0])
        np.negative(height[0], out=height[1])
        np.multiply(ay[:, None], ec, out=height[2])
        np.negative(height[2], out=height[3])
        np.multiply(self._neg_sign, w, out=self._v_slack)
        jac = self._jac
        self._jac_flat[self._flat] = self._vals
        return value, jac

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
        return jac, np.full(value.size, -np.inf), upper
