"""QP constraint rows: contact wrench map, friction pyramid, CoP/unilateral bounds, torque rows."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import (
    ContactLayout,
    CopSupportConstraint,
    FloatingBaseDynamics,
    FrictionPyramid,
    TorqueLimits,
    contact_wrench_jacobian_transpose,
)
from controller.robot_model import RobotModel
from sim.scene import ROBOT_XML


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    r = RobotModel.from_mjcf(ROBOT_XML)
    rng = np.random.default_rng(0)
    q = r.q_reference.copy()
    q[7:] += rng.normal(0.0, 0.2, r.na)
    r.update(q, rng.normal(0.0, 0.3, r.nv))
    return r


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_contact_map_matches_corner_and_sole_jacobians(robot: RobotModel, margin: float) -> None:
    layout = ContactLayout(robot.nv, 4, 2.0)
    jc_t = contact_wrench_jacobian_transpose(robot, layout, margin)
    expected = []
    for k in range(2):
        jac = robot.sole_jacobian(k)
        for r in robot.corner_offsets_world(k, margin):
            expected.append((jac[:3] - _skew(r) @ jac[3:])[2][:, None])  # corner velocity along z
        expected += [jac[0][:, None], jac[1][:, None], jac[5][:, None]]
    np.testing.assert_allclose(jc_t, 2.0 * np.hstack(expected), atol=1e-12)


def test_foot_wrench_of_corner_normals_has_the_cop_moment(robot: RobotModel) -> None:
    """The generalized force of the variables equals that of the equivalent sole wrench."""
    layout = ContactLayout(robot.nv, 4, 1.0)
    jc_t = contact_wrench_jacobian_transpose(robot, layout)
    f_hat = np.zeros(layout.n_forces)
    f_hat[:4] = [1.0, 2.0, 3.0, 4.0]
    f_hat[4:7] = [0.3, -0.2, 0.05]
    r = robot.corner_offsets_world(0)
    force = np.array([0.3, -0.2, 10.0])
    moment = np.cross(r, np.outer(f_hat[:4], [0.0, 0.0, 1.0])).sum(axis=0) + [0.0, 0.0, 0.05]
    wrench_map = robot.sole_jacobian(0).T @ np.concatenate((force, moment))
    np.testing.assert_allclose(jc_t @ f_hat, wrench_map, atol=1e-10)
    np.testing.assert_allclose(layout.foot_wrenches(f_hat)[0], [0.3, -0.2, 10.0, 0.05])


def test_point_feet_map_is_linear_jacobian(robot: RobotModel) -> None:
    layout = ContactLayout(robot.nv, 1, 1.0)
    jc_t = contact_wrench_jacobian_transpose(robot, layout)
    np.testing.assert_allclose(jc_t[:, :3], robot.sole_jacobian(0)[:3].T)


def test_friction_pyramid_rows() -> None:
    layout = ContactLayout(6, 1, 1.0)
    c, lower, upper = FrictionPyramid(layout, 0.5).rows()
    mu_l = 0.5 / np.sqrt(2.0)
    inside = np.zeros(layout.n)
    inside[6:9] = [0.9 * mu_l, -0.9 * mu_l, 1.0]
    outside = inside.copy()
    outside[6] = 1.1 * mu_l
    assert np.all((c @ inside >= lower) & (c @ inside <= upper))
    assert not np.all((c @ outside >= lower) & (c @ outside <= upper))


def test_finite_foot_friction_and_torsion_rows() -> None:
    layout = ContactLayout(6, 4, 1.0)
    c, lower, upper = FrictionPyramid(layout, 0.5, torsional_radius=0.05).rows()
    mu_l = 0.5 / np.sqrt(2.0)
    x = np.zeros(layout.n)
    x[6:10] = 0.25  # total normal 1
    x[10:13] = [0.9 * mu_l, 0.9 * mu_l, 0.9 * mu_l * 0.05]
    assert np.all((c @ x >= lower) & (c @ x <= upper))
    x[12] = 1.1 * mu_l * 0.05
    assert not np.all((c @ x >= lower) & (c @ x <= upper))


def test_corner_forces_put_the_cop_inside_the_sole(robot: RobotModel) -> None:
    """Non-negative corner normal forces <=> CoP inside the (margin-shrunk) sole rectangle."""
    rng = np.random.default_rng(3)
    corners = robot.sole_corners_local[0]
    for _ in range(100):
        fz = rng.uniform(0.0, 1.0, 4)
        cop = fz @ corners / fz.sum()
        assert abs(cop[0]) <= robot.soles[0].half_length + 1e-12
        assert abs(cop[1]) <= robot.soles[0].half_width + 1e-12
    layout = ContactLayout(robot.nv, 4, 1.0)
    cop_rows = CopSupportConstraint(layout, 2.0, 0.0)
    c, lower, upper = cop_rows.rows(np.array([1.0, 0.0]))
    assert c.shape == (10, layout.n)
    np.testing.assert_array_equal(np.flatnonzero(c[:4].sum(axis=0)), layout.normal_indices(0))
    np.testing.assert_allclose(upper[:4], 2.0)
    np.testing.assert_allclose(upper[4:8], 0.0)  # unloaded foot: no normal force
    np.testing.assert_allclose(lower, 0.0)


def test_dynamics_and_torque_rows_reproduce_inverse_dynamics(robot: RobotModel) -> None:
    layout = ContactLayout(robot.nv, 4, 1.0)
    jc_t = contact_wrench_jacobian_transpose(robot, layout)
    rng = np.random.default_rng(4)
    x = rng.normal(size=layout.n)
    m, h = robot.mass_matrix, robot.bias_forces
    a, b = FloatingBaseDynamics(layout).rows(m, h, jc_t)
    np.testing.assert_allclose(a @ x - b, (m @ x[: robot.nv] + h - jc_t @ x[robot.nv :])[:6], atol=1e-9)
    limits = np.full(robot.na, 10.0)
    c, lower, upper = TorqueLimits(layout, limits).rows(m, h, jc_t)
    tau = TorqueLimits.torques(m, h, jc_t, x[: robot.nv], x[robot.nv :])
    np.testing.assert_allclose(c @ x - lower, tau + 10.0, atol=1e-9)
    np.testing.assert_allclose(upper - c @ x, 10.0 - tau, atol=1e-9)
