"""QP variable layout and the contact wrench map J_c^T (against the corner and sole Jacobians)."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ContactLayout, contact_wrench_jacobian_transpose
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


@pytest.mark.parametrize("points_per_foot", [4, 1])
def test_force_slices_split_the_force_variables_by_foot(robot: RobotModel, points_per_foot: int) -> None:
    """The two feet's slices are consecutive blocks of forces_per_foot variables after v_dot, covering all of them."""
    layout = ContactLayout(robot.nv, points_per_foot, robot.mass * 9.81)
    index = np.arange(layout.n)
    left, right = index[layout.force_slice(0)], index[layout.force_slice(1)]
    assert left.size == right.size == layout.forces_per_foot
    np.testing.assert_array_equal(np.concatenate((left, right)), np.arange(robot.nv, layout.n))
    assert layout.normal_indices(0).min() >= left[0] and layout.normal_indices(1).min() >= right[0]


@pytest.mark.parametrize("points_per_foot", [0, 2, 3, 8])
def test_a_layout_of_another_point_count_is_refused(points_per_foot: int) -> None:
    with pytest.raises(ValueError, match="points_per_foot"):
        ContactLayout(29, points_per_foot, 300.0)
