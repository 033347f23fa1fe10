"""Soft CoP constraints (9) in the quadratic form (17)-(18) of the Appendix, linearised for the SQP.

The rows are returned linearised at the current SQP iterate X0: g(X0) + dg/dX(X0) (X - X0) <= 0, i.e.
C = dg/dX(X0), upper = C X0 - g(X0).
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import as_strided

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
        self._gravity = config.gravity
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
        self._acc_end = 5 * n  # X[:acc_end]: the accelerations of the five channels
        self._steps = layout.all_steps
        self._slacks = layout.slacks
        self._views(layout)
        self._buffers(n, layout.num_future_steps)
        #: the update data of the cached free CoM response, CoP region and signed E_c below (one update, all SQP
        #: iterations)
        self._data: UpdateData | None = None
        self._free_pos = np.zeros((n, 3))
        self._single_region = self._full(self._bounds.reshape(2, 2, 1), n)  # the constant CoP region, (2, 2, N_h)
        self._region = self._single_region
        self._neg_ec = np.zeros((n, layout.num_future_steps))  # -E_c
        self._side_ec = np.zeros((2, n, layout.num_future_steps))  # -E_c on the upper rows, +E_c on the lower ones

    @staticmethod
    def _full(factor: np.ndarray, n: int) -> np.ndarray:
        """A constant factor repeated over the N_h samples (its last axis): numpy multiplies a full array faster than
        one it broadcasts along the innermost axis, with the same result."""
        return np.ascontiguousarray(np.broadcast_to(factor, factor.shape[:-1] + (n,)))

    def _block_view(self, col_start: int, axis_col_step: int, side_col_step: int, width: int) -> np.ndarray:
        """(2, 2, N_h, width) writable view of the Jacobian: entries (row i of block (axis, side), column
        ``col_start + axis * axis_col_step + side * side_col_step + j``), j < width."""
        n, nt = self._jac.shape[0] // 4, self._jac.shape[1]
        item = self._jac.itemsize
        strides = ((2 * n * nt + axis_col_step) * item, (n * nt + side_col_step) * item, nt * item, item)
        base = self._jac.reshape(-1)[col_start:]
        return as_strided(base, shape=(2, 2, n, width), strides=strides, writeable=True)

    def _views(self, layout: DecisionLayout) -> None:
        """Views of the iterate-dependent Jacobian entries, written in place by :meth:`_evaluate`.

        ``blocks[axis, side]`` are the rows of one axis (x, y) and side (upper, lower), N_h each."""
        n = layout.horizon_steps
        nt = layout.size
        nf = layout.num_future_steps
        blocks = self._jac.reshape(2, 2, n, nt)
        self._own = self._block_view(layout.acc(0).start, n, 0, n)  # d/d(c_x_dd) of the x rows, d/d(c_y_dd) of y
        self._vert = blocks[:, :, :, layout.acc(2)]  # d/d(c_z_dd)
        c0 = layout.acc(2).start
        self._vert_diag = self._jac.reshape(4, n * nt)[:, c0 :: nt + 1][:, :n]  # entries (i, c_z_dd(i)) of each block
        self._horiz = self._block_view(layout.step(0).start, nf, 0, nf)  # d/d(d_x) of the x rows, d/d(d_y) of y
        self._height = blocks[:, :, :, layout.step(2)]  # d/d(d_z)
        # entries (i, xi of the block): xu, xl, yu, yl = s0 + 1, s0, s0 + 3, s0 + 2 (see ``_slack_cols``)
        self._slack_entries = self._block_view(int(self._slack_cols[0]), 2, -1, 1)[..., 0]
        self._base = np.zeros((n, n))  # (g + c_z_dd) P_pu - diag(c_z - d_z): d/d(c_dd) of an upper row
        self._base_diag = self._base.reshape(-1)[:: n + 1]
        self._vert_sign = self._full(-self._sign.reshape(2, 2, 1)[:1], n)  # d/d(c_z_dd) of -e c_dd: -c_dd P_pu, upper
        self._horiz_sign = -self._sign_pair  # d(u w)/d(d) = -w E_c on the upper rows
        self._slack_sign = self._full(-self._sign.reshape(2, 2, 1), n)  # d(u w)/d(xi) = -w on the upper rows
        self._row_sign = self._full(self._sign, n)  # (4, N_h): +1 on the upper rows, -1 on the lower ones
        self._value_sign = self._full(self._side_sign, n)  # the same over (axis, side, sample)

    def _buffers(self, n: int, nf: int) -> None:
        """Work arrays of :meth:`_evaluate`, allocated once."""
        self._u = np.zeros((2, 2, n))
        self._value = np.zeros((2, 2, n))
        self._vert_acc = np.zeros((2, 2, n))  # horizontal accelerations signed as d/d(c_z_dd) of each row block

    @property
    def num_rows(self) -> int:
        return 4 * self.layout.horizon_steps

    @property
    def depends_on_iterate(self) -> bool:
        return True

    def _prepare(self, data: UpdateData) -> None:
        """The parts that do not change within an update: free CoM response P_ps x_hat, the CoP region and the signed
        footstep mapping E_c."""
        if data is self._data:
            return
        self._free_pos = self.prediction.pps @ data.x_hat[:3].T  # (N, 3)
        self._region = self._single_region if data.cop_bounds is None else data.cop_bounds.reshape(2, 2, -1)
        ec = data.schedule.E_c
        np.negative(ec, out=self._neg_ec)
        np.multiply(self._horiz_sign, ec, out=self._side_ec)
        self._data = data

    def _evaluate(self, data: UpdateData, x: np.ndarray, with_jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """(g(X), dg/dX(X) or None); both are buffers of the family, overwritten by the next call."""
        self._prepare(data)
        ec = data.schedule.E_c
        acc = x[: self._acc_end].reshape(5, -1)
        steps = x[self._steps].reshape(3, -1)
        pos = self._free_pos + self.prediction.ppu @ acc[:3].T  # (N, 3): c_x, c_y, c_z
        rel = (pos - ec @ steps.T).T  # (3, N): CoM minus the support of each sample (current support = origin)
        w = self._gravity + acc[2]
        e = rel[2]
        acc_xy = acc[:2]
        # u = c - d - (p_bound + xi) for the four row blocks: (x, y) x (upper, lower)
        slack = x[self._slacks].reshape(2, 2)[:, ::-1]  # (xu, xl), (yu, yl)
        u = self._u
        np.subtract(rel[:2, None, :], slack[:, :, None], out=u)
        np.subtract(u, self._region, out=u)
        m = e * acc_xy + self._angle_gain * acc[4:2:-1]  # (2, N): m_x, m_y (pitch in x, roll in y)
        value = self._value
        np.multiply(u, w, out=value)
        np.subtract(value, m[:, None, :], out=value)
        np.multiply(self._value_sign, value, out=value)
        if not with_jacobian:
            return value.reshape(-1), None
        self._write_jacobian(w, e, acc_xy)
        return value.reshape(-1), self._jac

    def _write_jacobian(self, w: np.ndarray, e: np.ndarray, acc_xy: np.ndarray) -> None:
        """The iterate-dependent Jacobian entries, from w = g + c_z_dd, e = c_z - d_z, the horizontal
        accelerations and u (in ``self._u``). A sign (+-1) multiplies exactly, so where it is applied (to a factor
        or to the product) does not change a bit."""
        ppu = self.prediction.ppu
        base = self._base
        np.multiply(w[:, None], ppu, out=base)
        np.subtract(self._base_diag, e, out=self._base_diag)  # d/d(c_dd) of u w - e c_dd
        np.multiply(self._sign_pair, base, out=self._own)  # upper rows +base, lower rows -base
        vert_acc = self._vert_acc
        np.multiply(self._vert_sign, acc_xy[:, None, :], out=vert_acc)  # -c_dd on the upper rows
        np.multiply(vert_acc[..., None], ppu, out=self._vert)  # d/d(c_z_dd) of -e c_dd: -c_dd P_pu, upper rows
        np.add(self._vert_diag, self._row_sign * self._u.reshape(4, -1), out=self._vert_diag)  # d(u w)/d(c_z_dd) = u
        np.multiply(w[:, None], self._side_ec, out=self._horiz)  # d(u w)/d(d) = -w E_c on the upper rows
        np.multiply(vert_acc[..., None], self._neg_ec, out=self._height)  # d/d(d_z) of -e c_dd: +c_dd E_c, upper
        np.multiply(self._slack_sign, w, out=self._slack_entries)

    def value(self, data: UpdateData, x: np.ndarray) -> np.ndarray:
        """g(X) (4 N_h,), the exact (nonlinear) constraint value; feasible where <= 0."""
        return self._evaluate(data, x, with_jacobian=False)[0].copy()

    def jacobian(self, data: UpdateData, x: np.ndarray) -> np.ndarray:
        """dg/dX (4 N_h, Nt) at X (a copy)."""
        return self._evaluate(data, x, with_jacobian=True)[1].copy()  # type: ignore[union-attr]

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        value, jac = self._evaluate(data, x0, with_jacobian=True)
        assert jac is not None
        upper = jac @ x0 - value
        return jac, self._lower, upper
