"""Prediction matrices (2)-(3), CoP (1), DCM and the DCM offset bounds (11)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import NmpcLimits, cop, dcm, dcm_offset_bounds, natural_frequency, prediction_matrices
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
    np.testing.assert_allclose(p.pps @ x_hat + p.ppu @ u, pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p.pvs @ x_hat + p.pvu @ u, vel, rtol=0, atol=1e-12)


def test_prediction_rejects_bad_sizes() -> None:
    with pytest.raises(ValueError, match="horizon_steps"):
        prediction_matrices(0.1, 0)
    with pytest.raises(ValueError, match="dt"):
        prediction_matrices(-0.1, 3)


def test_cop_formula_hand_computed() -> None:
    # c = (0.1, -0.05, 0.5), d_z = 0.02, c_dd = (1.0, -2.0, 0.19), theta_dd = (3.0, -4.0), m = 10, I = 0.2, g = 9.81
    p = cop(
        np.array([0.1, -0.05, 0.5]), np.array([1.0, -2.0, 0.19]), np.array([3.0, -4.0]), 0.02,
        mass=10.0, inertia_x=0.2, inertia_y=0.2, gravity=9.81,
    )
    # g + z_dd = 10.0; height = 0.48
    px = 0.1 - 0.48 * 1.0 / 10.0 - 0.2 * (-4.0) / (10.0 * 10.0)  # = 0.1 - 0.048 + 0.008 = 0.06
    py = -0.05 - 0.48 * (-2.0) / 10.0 + 0.2 * 3.0 / (10.0 * 10.0)  # = -0.05 + 0.096 + 0.006 = 0.052
    np.testing.assert_allclose(p, [px, py], atol=1e-15)
    np.testing.assert_allclose(p, [0.06, 0.052], atol=1e-12)


def test_cop_of_static_pendulum_is_below_com() -> None:
    p = cop(np.array([[0.3, 0.2, 1.0]]), np.zeros((1, 3)), np.zeros((1, 2)), 0.0,
            mass=30.0, inertia_x=0.3, inertia_y=0.3, gravity=9.81)
    np.testing.assert_allclose(p, [[0.3, 0.2]])


def test_dcm_hand_computed() -> None:
    w = natural_frequency(9.81, 0.981)  # sqrt(10)
    assert w == pytest.approx(math.sqrt(10.0))
    np.testing.assert_allclose(dcm(np.array([0.1, 0.2, 0.9]), np.array([math.sqrt(10.0), -math.sqrt(10.0), 5.0]), w), [1.1, -0.8])


def test_dcm_offset_bounds_hand_computed() -> None:
    limits = NmpcLimits(step_x_range=(-0.2, 0.3), step_width_range=(0.1, 0.3))
    omega, period = 2.0, math.log(3.0) / 2.0  # e^{wT} = 3
    b_left = dcm_offset_bounds(limits, period, omega, support_left=True)
    # (11): s / (e^{wT} - 1) = s / 2; lateral w / (1 + e^{wT}) = w / 4
    np.testing.assert_allclose(b_left, [-0.1, 0.15, 0.025, 0.075])
    b_right = dcm_offset_bounds(limits, period, omega, support_left=False)
    np.testing.assert_allclose(b_right, [-0.1, 0.15, -0.075, -0.025])


def test_dcm_bounds_contain_the_periodic_gait_offset() -> None:
    # the nominal LIP gait (0.15 m steps, 0.145 m width) must be inside the bounds, else walking is infeasible
    omega = natural_frequency(9.81, 0.47)
    t = 0.8
    e = math.exp(omega * t)
    b = dcm_offset_bounds(NmpcLimits(), t, omega, support_left=True)
    assert b[0] < 0.15 / (e - 1.0) < b[1]
    assert b[2] < 0.145 / (1.0 + e) < b[3]


def test_rows_between_samples_integrate_the_piecewise_constant_accelerations() -> None:
    """rows_at(tau) equals the sample rows at tau = i dt and an exact integration of the inputs in between."""
    from planner.prediction import prediction_matrices

    dt, n = 0.1, 10
    p = prediction_matrices(dt, n)
    rng = np.random.default_rng(3)
    x0, u = rng.normal(size=2), rng.normal(size=n)
    for i in (1, 4, 10):
        pps, ppu, pvs, pvu = p.rows_at(i * dt)
        np.testing.assert_allclose([pps @ x0 + ppu @ u, pvs @ x0 + pvu @ u],
                                   [p.pps[i - 1] @ x0 + p.ppu[i - 1] @ u, p.pvs[i - 1] @ x0 + p.pvu[i - 1] @ u])
    for tau in (0.05, 0.25, 0.9999):
        pos, vel = x0.copy()
        steps = int(round(tau / 1e-5))
        for k in range(steps):  # explicit integration with the input of the current interval
            a = u[min(int((k * 1e-5) / dt + 1e-9), n - 1)]
            pos += vel * 1e-5 + 0.5 * a * 1e-10
            vel += a * 1e-5
        pps, ppu, pvs, pvu = p.rows_at(tau)
        np.testing.assert_allclose([pps @ x0 + ppu @ u, pvs @ x0 + pvu @ u], [pos, vel], atol=1e-6)
    with pytest.raises(ValueError, match="tau"):
        p.rows_at(0.0)
