"""Reduced-order prediction model, eq. (2)-(3).

Every channel x in {c_x, c_y, c_z, theta_roll, theta_pitch} is a double integrator driven by a
piecewise-constant acceleration over each interval Delta t:

    x_hat(k+1) = A x_hat(k) + B x_dd(k),   A = [[1, dt], [0, 1]],  B = [dt^2 / 2, dt].

Stacking N_h samples gives the prediction matrices of (3):

    x = P_ps x_hat + P_pu x_dd,   x_dot = P_vs x_hat + P_vu x_dd,

where x = [x(k+1) .. x(k+N_h)], x_dd = [x_dd(k+1) .. x_dd(k+N_h)] and x_dd(k+i) is the acceleration
applied during the i-th interval (ending at sample k+i).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .jit import kernel

__all__ = ["PredictionMatrices", "prediction_matrices", "double_integrator"]


def double_integrator(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """A (2, 2) and B (2,) of eq. (2) for the sampling time dt [s]."""
    a = np.array([[1.0, dt], [0.0, 1.0]])
    b = np.array([0.5 * dt * dt, dt])
    return a, b


def _interval(tau: float, dt: float, n: int) -> int:
    """Index of the interval that contains ``tau`` (s after the update), checked to be in (0, N_h dt]."""
    if not 0.0 < tau <= n * dt * (1.0 + 1e-12):
        raise ValueError(f"tau must be in (0, {n * dt!r}] s, got {tau!r} s")
    return min(max(math.ceil(tau / dt - 1e-9) - 1, 0), n - 1)


@kernel
def _advanced_rows(pps, ppu, pvs, pvu, j, s, state_pos, input_pos, state_vel, input_vel):  # pragma: no cover
    """The rows of :meth:`PredictionMatrices.rows_at` at s [s] into interval j, into the four outputs: the state of
    the previous sample (the current state for j = 0) advanced with the acceleration of interval j."""
    n = ppu.shape[0]
    half_ss = 0.5 * s * s
    for k in range(2):
        pos_prev = (1.0 if k == 0 else 0.0) if j == 0 else pps[j - 1, k]
        vel_prev = (0.0 if k == 0 else 1.0) if j == 0 else pvs[j - 1, k]
        state_pos[k] = pos_prev + s * vel_prev
        state_vel[k] = vel_prev
    for k in range(n):
        pos_prev = 0.0 if j == 0 else ppu[j - 1, k]
        vel_prev = 0.0 if j == 0 else pvu[j - 1, k]
        unit = 1.0 if k == j else 0.0
        input_pos[k] = (pos_prev + s * vel_prev) + half_ss * unit
        input_vel[k] = vel_prev + s * unit


@kernel
def _dcm_rows(pps, ppu, pvs, pvu, j, s, omega0):  # pragma: no cover - compiled
    """The rows of :meth:`PredictionMatrices.dcm_rows_at`: :func:`_advanced_rows`, then x + x_dot / omega0."""
    n = ppu.shape[0]
    state_pos, state_vel, input_pos, input_vel = np.empty(2), np.empty(2), np.empty(n), np.empty(n)
    _advanced_rows(pps, ppu, pvs, pvu, j, s, state_pos, input_pos, state_vel, input_vel)
    return state_pos + state_vel / omega0, input_pos + input_vel / omega0


@dataclass(frozen=True)
class PredictionMatrices:
    """P_ps, P_vs (N_h, 2) and P_pu, P_vu (N_h, N_h) of eq. (3)."""

    dt: float
    pps: np.ndarray
    ppu: np.ndarray
    pvs: np.ndarray
    pvu: np.ndarray

    @property
    def horizon_steps(self) -> int:
        return self.ppu.shape[0]

    def rows_at(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Rows (pps, ppu, pvs, pvu) giving position and velocity at time ``tau`` (s) after the update, for any
        tau in (0, N_h dt], also between samples: the state of the previous sample advanced with the acceleration
        of the interval that contains tau. At tau = i dt they are row i - 1 of the matrices."""
        n, dt = self.horizon_steps, self.dt
        j = _interval(tau, dt, n)
        rows = (np.empty(2), np.empty(n), np.empty(2), np.empty(n))  # pps, ppu, pvs, pvu
        _advanced_rows(self.pps, self.ppu, self.pvs, self.pvu, j, tau - j * dt, *rows)
        return rows

    def dcm_rows_at(self, tau: float, omega0: float) -> tuple[np.ndarray, np.ndarray]:
        """Rows (state (2,), input (N_h,)) of the DCM x + x_dot / omega0 at time ``tau`` (see :meth:`rows_at`):
        dcm = state @ x_hat + input @ x_dd for one channel. Read-only; the last ones are kept (an update asks for
        them twice: the DCM constraint (10) and the plan's final DCM offset)."""
        last = self.__dict__.get("_last_dcm_rows")
        if last is not None and last[0] == (tau, omega0):
            return last[1]
        j = _interval(tau, self.dt, self.horizon_steps)
        rows = _dcm_rows(self.pps, self.ppu, self.pvs, self.pvu, j, tau - j * self.dt, omega0)
        for row in rows:
            row.setflags(write=False)
        object.__setattr__(self, "_last_dcm_rows", ((tau, omega0), rows))  # a cache, not a field: frozen holds
        return rows


def prediction_matrices(dt: float, horizon_steps: int) -> PredictionMatrices:
    """Prediction matrices obtained by applying (2) recursively.

    Row i of [P_ps | P_pu] is the first row of A^(i+1) and of A^(i-j) B; this closed form of the
    recursion is computed without a Python loop over the horizon.
    """
    if horizon_steps < 1:
        raise ValueError(f"horizon_steps must be >= 1, got {horizon_steps!r}")
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    n = int(horizon_steps)
    i = np.arange(n)[:, None]
    j = np.arange(n)[None, :]
    lower = (j <= i).astype(float)
    # position after i+1 intervals from the input of interval j: dt^2 (i - j + 1/2) for j <= i
    ppu = lower * (dt * dt) * (i - j + 0.5)
    pvu = lower * dt
    steps = np.arange(1, n + 1, dtype=float)
    pps = np.column_stack([np.ones(n), steps * dt])
    pvs = np.column_stack([np.zeros(n), np.ones(n)])
    for m in (pps, ppu, pvs, pvu):
        m.setflags(write=False)
    return PredictionMatrices(dt=float(dt), pps=pps, ppu=ppu, pvs=pvs, pvu=pvu)
