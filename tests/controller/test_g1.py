"""The controller is not tied to COMAN: a double-support standing QP on the Unitree G1 (Pinocchio only)."""

from __future__ import annotations

import numpy as np
import pytest

from controller.g1 import G1_WBC_CONFIG, g1_robot
from controller.wbc import WbcCommand, WholeBodyController


@pytest.fixture(scope="module")
def solved():
    robot = g1_robot()
    wbc = WholeBodyController(robot, G1_WBC_CONFIG)
    q, v = robot.q_reference.copy(), np.zeros(robot.nv)
    robot.update(q, v)
    com = robot.com_pos.copy()
    soles = np.stack([robot.sole_placement(k).translation for k in range(2)])
    rotations = np.stack([robot.sole_placement(k).rotation for k in range(2)])
    z3, z23 = np.zeros(3), np.zeros((2, 3))
    # ask for a CoM acceleration so the QP has to work (forward and sideways)
    cmd = WbcCommand(com + np.array([0.01, 0.005, 0.0]), z3, z3, z3, z3, z3, (True, True), np.ones(2), soles, z23,
                     z23, rotations, z3)
    out = wbc.step(q, v, cmd)
    return robot, wbc, out, q, v


def test_g1_qp_solves(solved) -> None:
    robot, wbc, out, _, _ = solved
    assert out.ok, out.status
    assert robot.mass == pytest.approx(33.34, abs=0.05)
    assert np.all(np.isfinite(out.tau))


def test_g1_floating_base_dynamics_and_contacts_hold(solved) -> None:
    robot, wbc, out, q, v = solved
    m, h = robot.mass_matrix, robot.bias_forces
    jc_t = wbc.wrench_map.compute(robot)
    f_hat = out.force_variables
    residual = m @ out.v_dot + h - jc_t @ f_hat
    np.testing.assert_allclose(residual[:6], 0.0, atol=1e-3)
    np.testing.assert_allclose(residual[6:], out.tau, atol=1e-3)
    for k in range(2):
        acc = robot.sole_jacobian(k) @ out.v_dot + robot.sole_drift(k)
        np.testing.assert_allclose(acc, 0.0, atol=1e-4)
    # the weight is carried by the feet
    assert out.foot_forces[:, 2].sum() == pytest.approx(robot.mass * 9.81, rel=0.05)


def test_g1_friction_unilateral_and_torque_limits_hold(solved) -> None:
    robot, wbc, out, _, _ = solved
    mu_l = wbc.config.contact.friction_coefficient / np.sqrt(2.0)
    radius = wbc.config.contact.torsional_friction_radius
    tol = 1e-3
    corner_normals = out.force_variables[wbc.layout.normal_indices() - robot.nv] * wbc.layout.force_scale
    assert np.all(corner_normals >= -tol)
    for fx, fy, fz, tz in out.foot_wrenches:
        assert fz > 0.0
        assert abs(fx) <= mu_l * fz + tol and abs(fy) <= mu_l * fz + tol
        assert abs(tz) <= mu_l * radius * fz + tol
    assert np.all(np.abs(out.tau) <= robot.torque_limits * wbc.config.torque_limit_margin + tol)
