"""Prediction model (planner/prediction.py): the matrices of (2)-(3) and the rows between samples."""

from __future__ import annotations

import numpy as np
import pytest

from planner import prediction_matrices
from planner.prediction import double_integrator


@pytest.mark.parametrize("dt,n", [(0.1, 10), (0.05, 7), (0.2, 1)])
def test_prediction_matrices_match_step_by_step_integration(dt: float, n: int) -> None:
    rng = np.random.default_rng(3)
    p = prediction_matrices(dt, n)
    a, b = double_integrator(dt)
    x_hat = rng.normal(size=2)
    u = rng.normal(size=n)
    state = x_hat.copy()
    pos, vel = [], []
    for k in range(n):  # reference: apply (2) recursively
        state = a @ state + b * u[k]
        pos.append(state[0])
        vel.append(state[1])
    # measured 8.9e-16 (m, m/s)
    np.testing.assert_allclose(p.pps @ x_hat + p.ppu @ u, pos, rtol=0, atol=5e-15)
    np.testing.assert_allclose(p.pvs @ x_hat + p.pvu @ u, vel, rtol=0, atol=5e-15)


def test_prediction_rejects_bad_sizes() -> None:
    with pytest.raises(ValueError, match="horizon_steps"):
        prediction_matrices(0.1, 0)
    with pytest.raises(ValueError, match="dt"):
        prediction_matrices(-0.1, 3)


def test_rows_between_samples_integrate_the_piecewise_constant_accelerations() -> None:
    """rows_at(tau) equals the sample rows at tau = i dt and an exact integration of the inputs in between."""
    dt, n = 0.1, 10
    p = prediction_matrices(dt, n)
    rng = np.random.default_rng(3)
    x0, u = rng.normal(size=2), rng.normal(size=n)
    for i in (1, 4, 10):
        pps, ppu, pvs, pvu = p.rows_at(i * dt)
        np.testing.assert_allclose([pps @ x0 + ppu @ u, pvs @ x0 + pvu @ u],
                                   [p.pps[i - 1] @ x0 + p.ppu[i - 1] @ u, p.pvs[i - 1] @ x0 + p.pvu[i - 1] @ u],
                                   rtol=0, atol=1e-15)  # measured 0
    for tau in (0.05, 0.25, 0.9999):
        pos, vel = x0.copy()
        steps = int(round(tau / 1e-5))
        for k in range(steps):  # explicit integration with the input of the current interval
            a = u[min(int((k * 1e-5) / dt + 1e-9), n - 1)]
            pos += vel * 1e-5 + 0.5 * a * 1e-10
            vel += a * 1e-5
        pps, ppu, pvs, pvu = p.rows_at(tau)
        # round-off of the 1e5 explicit steps: measured 2.5e-12
        np.testing.assert_allclose([pps @ x0 + ppu @ u, pvs @ x0 + pvu @ u], [pos, vel], rtol=0, atol=1e-11)
    with pytest.raises(ValueError, match="tau"):
        p.rows_at(0.0)


def test_dcm_rows_kept_from_the_last_call_are_those_of_the_times_asked() -> None:
    """dcm_rows_at keeps its last rows: alternating times and frequencies give each one's own rows (against the
    DCM of a double integrator driven through the horizon), read-only."""
    dt, n = 0.1, 10
    p = prediction_matrices(dt, n)
    rng = np.random.default_rng(4)
    x_hat, x_dd = rng.normal(size=2), rng.normal(size=n)
    for tau, omega0 in [(0.35, 4.5), (0.35, 4.5), (0.8, 4.5), (0.35, 3.0), (0.35, 4.5)]:
        state_row, input_row = p.dcm_rows_at(tau, omega0)
        j = int(np.ceil(tau / dt)) - 1  # interval containing tau
        pos, vel = x_hat
        for i in range(j):  # exact integration of the piecewise-constant accelerations up to the interval
            pos, vel = pos + vel * dt + 0.5 * x_dd[i] * dt * dt, vel + x_dd[i] * dt
        s = tau - j * dt
        pos, vel = pos + vel * s + 0.5 * x_dd[j] * s * s, vel + x_dd[j] * s
        assert state_row @ x_hat + input_row @ x_dd == pytest.approx(pos + vel / omega0, abs=1e-12)
        assert not state_row.flags.writeable and not input_row.flags.writeable


def test_the_prediction_matrices_are_read_only_and_a_time_past_the_horizon_names_it() -> None:
    """The matrices are shared by every update: none can be written. A time past the horizon is refused with the
    horizon's length N_h dt in the message."""
    p = prediction_matrices(0.1, 10)
    for matrix in (p.pps, p.ppu, p.pvs, p.pvu):
        assert not matrix.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            matrix[0, 0] = 1.0
    with pytest.raises(ValueError, match=r"tau must be in \(0, 1\.0\] s, got 1\.5 s"):
        p.rows_at(1.5)
