"""IPF model (planner/ipf_model.py): CoP (1), DCM, and the exact integrator of the IPF plant."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import cop, dcm, natural_frequency
from planner.ipf_model import integrate_constant_acceleration


def test_cop_formula_hand_computed() -> None:
    # c = (0.1, -0.05, 0.5), d_z = 0.02, c_dd = (1.0, -2.0, 0.19), theta_dd = (3.0, -4.0), m = 10, I = 0.2, g = 9.81
    p = cop(
        np.array([0.1, -0.05, 0.5]), np.array([1.0, -2.0, 0.19]), np.array([3.0, -4.0]), 0.02,
        mass=10.0, inertia_x=0.2, inertia_y=0.2, gravity=9.81,
    )
    # g + z_dd = 10.0; height = 0.48
    px = 0.1 - 0.48 * 1.0 / 10.0 - 0.2 * (-4.0) / (10.0 * 10.0)  # = 0.1 - 0.048 + 0.008 = 0.06
    py = -0.05 - 0.48 * (-2.0) / 10.0 + 0.2 * 3.0 / (10.0 * 10.0)  # = -0.05 + 0.096 + 0.006 = 0.052
    np.testing.assert_allclose(p, [px, py], rtol=0, atol=1e-16)  # the same arithmetic: measured 0
    np.testing.assert_allclose(p, [0.06, 0.052], rtol=0, atol=1e-15)  # decimal round-off: measured 6.9e-18 m


def test_cop_of_static_pendulum_is_below_com() -> None:
    p = cop(np.array([[0.3, 0.2, 1.0]]), np.zeros((1, 3)), np.zeros((1, 2)), 0.0,
            mass=30.0, inertia_x=0.3, inertia_y=0.3, gravity=9.81)
    np.testing.assert_array_equal(p, [[0.3, 0.2]])


def test_dcm_hand_computed() -> None:
    w = natural_frequency(9.81, 0.981)  # sqrt(10)
    assert w == pytest.approx(math.sqrt(10.0))
    com_vel = np.array([math.sqrt(10.0), -math.sqrt(10.0), 5.0])
    np.testing.assert_allclose(dcm(np.array([0.1, 0.2, 0.9]), com_vel, w), [1.1, -0.8], rtol=0, atol=1e-15)


def test_integrator_is_exact_for_piecewise_constant_accelerations() -> None:
    # two substeps of h = 0.5 s from x = 1 m, v = 2 m/s with a = 4 then -2 m/s^2 (hand computed):
    # after 1: v = 2 + 2 = 4, x = 1 + 1 + 0.5 = 2.5; after 2: v = 4 - 1 = 3, x = 2.5 + 2 - 0.25 = 4.25
    pos, vel = integrate_constant_acceleration(np.array([1.0]), np.array([2.0]), np.array([[4.0], [-2.0]]), 0.5)
    np.testing.assert_allclose(pos[:, 0], [2.5, 4.25], rtol=0, atol=1e-15)
    np.testing.assert_allclose(vel[:, 0], [4.0, 3.0], rtol=0, atol=1e-15)
