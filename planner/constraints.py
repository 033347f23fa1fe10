"""Constraint families of the NMPC (Section III-D), one small object per family.

Every family returns rows over the whole decision vector X (5):

* inequality families: ``(C, lower, upper)`` with lower <= C X <= upper (infinite entries allowed);
* equality families: ``(A, b, b)`` with A X = b.

The quadratic CoP constraints (17)-(18) are returned linearised at the current SQP iterate X0:
g(X0) + dg/dX(X0) (X - X0) <= 0, i.e. C = dg/dX(X0), upper = C X0 - g(X0).

All positions are relative to the current support foot (see :class:`planner.problem.UpdateData`).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from .config import NmpcConfig, NmpcLimits
from .prediction import PredictionMatrices
from .problem import DecisionLayout, UpdateData

__all__ = [
    "ConstraintFamily",
    "CopConstraint",
    "DcmOffsetConstraint",
    "FootstepRangeConstraint",
    "FootstepRateConstraint",
    "ComHeightBandConstraint",
    "VerticalAccelerationConstraint",
    "BodyAngleConstraint",
    "FlywheelTorqueConstraint",
    "SlackSignConstraint",
    "TerrainHeightEquality",
    "FixedFootstepEquality",
    "FixedHeightEquality",
    "FixedBodyAngleEquality",
    "HardCopEquality",
    "dcm_offset_bounds",
    "build_constraint_families",
]

Rows = tuple[np.ndarray, np.ndarray, np.ndarray]


def dcm_offset_bounds(limits: NmpcLimits, step_period: float, omega0: float, support_left: bool) -> np.ndarray:
    """Bounds (b_x^min, b_x^max, b_y^min, b_y^max) of the DCM offset (10) [m].

    Sagittal, eq. (11): b_x = s_x / (e^{w T} - 1) with s_x the min / max step length.
    Lateral: the paper writes (11) for the forward motion only; with alternating feet the infinity-step
    viable set of the LIP (Khadiv et al., ref. [21]) is b_y = +-w_y / (1 + e^{w T}) for step widths w_y in
    [w_min, w_max], the sign given by the support side: on the left foot the next (right) foot lies to the
    right of the final DCM (b_y > 0), on the right foot to its left (b_y < 0).
    """
    e = math.exp(omega0 * step_period)
    bx_min = limits.step_x_range[0] / (e - 1.0)
    bx_max = limits.step_x_range[1] / (e - 1.0)
    w_min, w_max = limits.step_width_range
    if support_left:
        by_min, by_max = w_min / (1.0 + e), w_max / (1.0 + e)
    else:
        by_min, by_max = -w_max / (1.0 + e), -w_min / (1.0 + e)
    return np.array([bx_min, bx_max, by_min, by_max])


class ConstraintFamily(ABC):
    """A family of constraint rows."""

    #: 'inequality' or 'equality'.
    kind: str = "inequality"
    #: True when the row matrix C never changes (only the bounds do): the assembler copies it once.
    constant_matrix: bool = True

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        self.layout = layout
        self.prediction = prediction
        self.config = config

    @property
    @abstractmethod
    def num_rows(self) -> int:
        """Number of rows (constant for a configuration, so the QP dimensions do not change)."""

    @property
    def depends_on_iterate(self) -> bool:
        """True when the rows change inside the SQP loop (linearised constraints)."""
        return False

    @abstractmethod
    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        """(C, lower, upper) rows of the family at iterate x0."""

    def _zeros(self) -> np.ndarray:
        return np.zeros((self.num_rows, self.layout.size))

    def rows_matrix(self) -> np.ndarray:
        """The constant row matrix C (families with ``constant_matrix``)."""
        if not self.constant_matrix:
            raise ValueError(f"{type(self).__name__} has no constant row matrix")
        return self._c  # type: ignore[attr-defined]


# --------------------------------------------------------------------------------------------
# CoP: soft constraints (9) in the quadratic form (17)-(18), linearised for the SQP
# --------------------------------------------------------------------------------------------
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


# --------------------------------------------------------------------------------------------
# DCM offset (10)-(11)
# --------------------------------------------------------------------------------------------
class DcmOffsetConstraint(ConstraintFamily):
    """b^min <= (c(t_e) + c_dot(t_e) / w0) - d_1 <= b^max, x and y, when the step end t_e is in the horizon.

    The final DCM is taken at the step's end time itself, k_i when the end is on a sample, between two samples
    otherwise (a step period that is not a multiple of dt): rounding the end to a sample would drop the
    constraint whenever the step ends within the first interval."""

    constant_matrix = False

    @property
    def num_rows(self) -> int:
        return 2

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        lay = self.layout
        c = self._zeros()
        lower = np.full(2, -np.inf)
        upper = np.full(2, np.inf)
        if data.schedule.step_end_in_horizon:
            state_row, input_row = self.prediction.dcm_rows_at(data.schedule.time_remaining, data.omega0)
            for axis in (0, 1):  # x, y
                c[axis, lay.acc(axis)] = input_row
                c[axis, lay.step(axis).start] = -1.0
                offset = state_row @ data.x_hat[axis]
                lower[axis] = data.dcm_bounds[2 * axis] - offset
                upper[axis] = data.dcm_bounds[2 * axis + 1] - offset
        return c, lower, upper


# --------------------------------------------------------------------------------------------
# Physical limits
# --------------------------------------------------------------------------------------------
class FootstepRangeConstraint(ConstraintFamily):
    """Each future footstep relative to the previous foot: x in step_x_range, y in the side-dependent width range."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        nf = layout.num_future_steps
        diff = np.eye(nf) - np.eye(nf, k=-1)
        self._c = self._zeros()
        self._c[:nf, layout.step(0)] = diff
        self._c[nf:, layout.step(1)] = diff
        self._c.setflags(write=False)

    @property
    def num_rows(self) -> int:
        return 2 * self.layout.num_future_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        nf = self.layout.num_future_steps
        lim = self.config.limits
        prev_left = data.schedule.step_sides_left[:nf]
        w_min, w_max = lim.step_width_range
        lower = np.concatenate([np.full(nf, lim.step_x_range[0]), np.where(prev_left, -w_max, w_min)])
        upper = np.concatenate([np.full(nf, lim.step_x_range[1]), np.where(prev_left, -w_min, w_max)])
        return self._c, lower, upper


class FootstepRateConstraint(ConstraintFamily):
    """Change of the next footstep between consecutive updates, rate x dt (inactive at a support switch)."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        self._c = self._zeros()
        self._c[0, layout.step(0).start] = 1.0
        self._c[1, layout.step(1).start] = 1.0
        self._c.setflags(write=False)

    @property
    def num_rows(self) -> int:
        return 2

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        if data.prev_next_step is None or not self.config.strategies.stepping:
            return self._c, np.full(2, -np.inf), np.full(2, np.inf)
        lim = self.config.limits
        dt = self.prediction.dt
        lower = data.prev_next_step + dt * np.array([lim.step_rate_x[0], lim.step_rate_y[0]])
        upper = data.prev_next_step + dt * np.array([lim.step_rate_x[1], lim.step_rate_y[1]])
        return self._c, lower, upper


class ComHeightBandConstraint(ConstraintFamily):
    """c_z within terrain + h_c +- band at every sample."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        self._c = self._zeros()
        self._c[:, layout.acc(2)] = prediction.ppu
        self._c.setflags(write=False)

    @property
    def num_rows(self) -> int:
        return self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        sch = data.schedule
        centre = sch.sample_terrain + sch.com_height - self.prediction.pps @ data.x_hat[2]
        band = self.config.limits.com_height_band
        return self._c, centre - band, centre + band


class VerticalAccelerationConstraint(ConstraintFamily):
    """c_z_dd >= -g (+ margin): the pendulum never loses contact, g + c_z_dd > 0 in (1)."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        self._c = self._zeros()
        self._c[:, layout.acc(2)] = np.eye(n)
        self._c.setflags(write=False)
        self._lower = np.full(n, -config.gravity + config.limits.min_vertical_acc_margin)
        self._upper = np.full(n, np.inf)

    @property
    def num_rows(self) -> int:
        return self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        return self._c, self._lower, self._upper


def _side_bounds(bounds: tuple[float, float], left: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds given for the left support foot, mirrored (-max, -min) on the right foot."""
    lo, hi = bounds
    return np.where(left, lo, -hi), np.where(left, hi, -lo)


class BodyAngleConstraint(ConstraintFamily):
    """Body roll (side dependent) and pitch bounds at every sample and at every interval midpoint.

    With piecewise-constant angular accelerations of up to torque / I (hundreds of rad/s^2) the angle can
    peak between two samples; the midpoint rows (state of the previous sample advanced by dt / 2) bound it
    there too. Row order: roll at samples, roll at midpoints, pitch at samples, pitch at midpoints.
    """

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        p = prediction
        half = 0.5 * p.dt
        ppu_prev = np.vstack([np.zeros((1, n)), p.ppu[:-1]])
        pvu_prev = np.vstack([np.zeros((1, n)), p.pvu[:-1]])
        ppu_mid = ppu_prev + half * pvu_prev + 0.5 * half * half * np.eye(n)
        pps_prev = np.vstack([[1.0, 0.0], p.pps[:-1]])
        pvs_prev = np.vstack([[0.0, 1.0], p.pvs[:-1]])
        self._pps_all = np.vstack([p.pps, pps_prev + half * pvs_prev])  # (2N, 2)
        rows = np.vstack([p.ppu, ppu_mid])
        self._c = self._zeros()
        self._c[: 2 * n, layout.acc(3)] = rows
        self._c[2 * n :, layout.acc(4)] = rows
        self._c.setflags(write=False)

    @property
    def num_rows(self) -> int:
        return 4 * self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        lim = self.config.limits
        left = data.schedule.sample_left
        left2 = np.concatenate([left, left])  # a midpoint belongs to the interval of its sample
        roll_lo, roll_hi = _side_bounds(lim.roll_range, left2)
        free_r = self._pps_all @ data.x_hat[3]
        free_p = self._pps_all @ data.x_hat[4]
        lower = np.concatenate([roll_lo - free_r, lim.pitch_range[0] - free_p])
        upper = np.concatenate([roll_hi - free_r, lim.pitch_range[1] - free_p])
        return self._c, lower, upper


class FlywheelTorqueConstraint(ConstraintFamily):
    """Flywheel torque limits as angular-acceleration bounds torque / I (roll side dependent)."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        self._c = self._zeros()
        self._c[:n, layout.acc(3)] = np.eye(n)
        self._c[n:, layout.acc(4)] = np.eye(n)
        self._c.setflags(write=False)

    @property
    def num_rows(self) -> int:
        return 2 * self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        lim = self.config.limits
        n = self.layout.horizon_steps
        roll_lo, roll_hi = _side_bounds(lim.roll_torque_range, data.schedule.sample_left)
        ix, iy = self.config.inertia_x, self.config.inertia_y
        lower = np.concatenate([roll_lo / ix, np.full(n, lim.pitch_torque_range[0] / iy)])
        upper = np.concatenate([roll_hi / ix, np.full(n, lim.pitch_torque_range[1] / iy)])
        return self._c, lower, upper


class SlackSignConstraint(ConstraintFamily):
    """Slacks only enlarge the CoP region (9): xi_xl, xi_yl <= 0 <= xi_xu, xi_yu."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        self._c = self._zeros()
        self._c[np.arange(4), np.arange(layout.slacks.start, layout.slacks.stop)] = 1.0
        self._c.setflags(write=False)
        self._lower = np.array([-np.inf, 0.0, -np.inf, 0.0])
        self._upper = np.array([0.0, np.inf, 0.0, np.inf])

    @property
    def num_rows(self) -> int:
        return 4

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        return self._c, self._lower, self._upper


# --------------------------------------------------------------------------------------------
# Equalities (terrain and strategy switches)
# --------------------------------------------------------------------------------------------
class _SelectionEquality(ConstraintFamily):
    kind = "equality"

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        self._c = self._zeros()
        self._fill(self._c)
        self._c.setflags(write=False)

    def _fill(self, c: np.ndarray) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    @abstractmethod
    def target(self, data: UpdateData) -> np.ndarray:
        """Right-hand side b."""

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        b = self.target(data)
        return self._c, b, b


class TerrainHeightEquality(_SelectionEquality):
    """d_z of every future step equals its terrain height."""

    @property
    def num_rows(self) -> int:
        return self.layout.num_future_steps

    def _fill(self, c: np.ndarray) -> None:
        c[:, self.layout.step(2)] = np.eye(self.layout.num_future_steps)

    def target(self, data: UpdateData) -> np.ndarray:
        return data.schedule.future_terrain


class FixedFootstepEquality(_SelectionEquality):
    """Stepping strategy off: footsteps (x, y) equal the reference."""

    @property
    def num_rows(self) -> int:
        return 2 * self.layout.num_future_steps

    def _fill(self, c: np.ndarray) -> None:
        nf = self.layout.num_future_steps
        c[:nf, self.layout.step(0)] = np.eye(nf)
        c[nf:, self.layout.step(1)] = np.eye(nf)

    def target(self, data: UpdateData) -> np.ndarray:
        return np.concatenate([data.step_ref[:, 0], data.step_ref[:, 1]])


class _HeldChannelEquality(_SelectionEquality):
    """A switched-off channel follows its reference with fixed second-order dynamics instead of being optimised.

    For every interval i the acceleration is set by the state at its start (PD towards the reference):
    x_dd_i = -w^2 (x_{i-1} - x_ref_{i-1}) - 2 w x_dot_{i-1}, with w = ``config.held_channel_frequency``.
    Linear in the decision vector and always feasible, also when the measured state is off the reference
    (holding the channel exactly at its reference from a moving state is not).
    """

    channels: tuple[int, ...] = ()

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        n = layout.horizon_steps
        w = config.held_channel_frequency
        self._kp, self._kd = w * w, 2.0 * w
        # state at the start of each interval: row 0 is the current state, row i the prediction of sample i
        self._prev_pu = np.vstack([np.zeros((1, n)), prediction.ppu[:-1]])
        self._prev_vu = np.vstack([np.zeros((1, n)), prediction.pvu[:-1]])
        self._prev_ps = np.vstack([[1.0, 0.0], prediction.pps[:-1]])
        self._prev_vs = np.vstack([[0.0, 1.0], prediction.pvs[:-1]])
        super().__init__(layout, prediction, config)

    @property
    def num_rows(self) -> int:
        return len(self.channels) * self.layout.horizon_steps

    def _fill(self, c: np.ndarray) -> None:
        n = self.layout.horizon_steps
        block = np.eye(n) + self._kp * self._prev_pu + self._kd * self._prev_vu
        for row, channel in enumerate(self.channels):
            c[row * n : (row + 1) * n, self.layout.acc(channel)] = block

    def _reference(self, data: UpdateData, channel: int) -> np.ndarray:
        return np.zeros(self.layout.horizon_steps)

    def target(self, data: UpdateData) -> np.ndarray:
        parts = []
        for channel in self.channels:
            reference = self._reference(data, channel)
            reference_prev = np.concatenate([[reference[0]], reference[:-1]])
            state = data.x_hat[channel]
            parts.append(-self._kp * (self._prev_ps @ state - reference_prev) - self._kd * (self._prev_vs @ state))
        return np.concatenate(parts)


class FixedHeightEquality(_HeldChannelEquality):
    """Height strategy off: the CoM height follows its reference (6) with fixed dynamics (no height variation)."""

    channels = (2,)

    def _reference(self, data: UpdateData, channel: int) -> np.ndarray:
        return data.refs[2]


class FixedBodyAngleEquality(_HeldChannelEquality):
    """Hip strategy off: body roll and pitch return to zero with fixed dynamics (no upper-body rotation)."""

    channels = (3, 4)


class HardCopEquality(_SelectionEquality):
    """Hard CoP constraints: the four slacks are zero."""

    @property
    def num_rows(self) -> int:
        return 4

    def _fill(self, c: np.ndarray) -> None:
        c[np.arange(4), np.arange(self.layout.slacks.start, self.layout.slacks.stop)] = 1.0

    def target(self, data: UpdateData) -> np.ndarray:
        return np.zeros(4)


def build_constraint_families(
    layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig
) -> list[ConstraintFamily]:
    """All families active for ``config`` (strategy switches and hard-CoP mode add equalities)."""
    args = (layout, prediction, config)
    families: list[ConstraintFamily] = [
        CopConstraint(*args),
        DcmOffsetConstraint(*args),
        FootstepRangeConstraint(*args),
        FootstepRateConstraint(*args),
        ComHeightBandConstraint(*args),
        VerticalAccelerationConstraint(*args),
        BodyAngleConstraint(*args),
        FlywheelTorqueConstraint(*args),
        SlackSignConstraint(*args),
        TerrainHeightEquality(*args),
    ]
    s = config.strategies
    if not s.stepping:
        families.append(FixedFootstepEquality(*args))
    if not s.height:
        families.append(FixedHeightEquality(*args))
    if not s.hip:
        families.append(FixedBodyAngleEquality(*args))
    if config.hard_cop:
        families.append(HardCopEquality(*args))
    return families
