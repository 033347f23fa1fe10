"""Contact rows and force bookkeeping not covered elsewhere: a point foot's stance rows are its 3 linear rows only
(it may rotate about its contact), the wrenches of both feet from the force variables (finite and point feet),
and the friction pyramid's default torsional radius (no yaw moment)."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ConstraintState, ContactAcceleration, ContactLayout, ContactWrenchMap
from controller.constraints import FrictionPyramid


def test_point_foot_stance_rows_are_the_linear_sole_rows(robot, random_state) -> None:
    q, v = random_state(21)
    robot.update(q, v)
    layout = ContactLayout(robot.nv, 1, robot.mass * 9.81)
    constraint = ContactAcceleration(layout, 10.0)
    a, _ = constraint.compute_qp_constraints(ConstraintState.at(robot, ContactWrenchMap(robot, layout)))
    assert constraint.rows_per_foot == 3 and a.shape == (6, layout.n)
    np.testing.assert_array_equal(a[:, : robot.nv], np.vstack([robot.sole_jacobian(k)[:3] for k in range(2)]))


@pytest.mark.parametrize("points_per_foot", [4, 1])
def test_foot_wrenches_of_both_feet(points_per_foot: int) -> None:
    scale = 300.0
    layout = ContactLayout(30, points_per_foot, scale)
    f_hat = np.random.default_rng(4).normal(size=layout.n_forces)
    expected = np.zeros((2, 4))
    for k in range(2):
        f = f_hat[layout.force_slice(k).start - layout.nv :][: layout.forces_per_foot]
        if points_per_foot == 1:
            expected[k, :3] = f  # (f_x, f_y, f_z), no yaw moment
        else:
            expected[k] = [f[4], f[5], f[:4].sum(), f[6]]  # corner normals, then (f_x, f_y, tau_z)
    np.testing.assert_allclose(layout.foot_wrenches(f_hat), scale * expected, rtol=1e-15, atol=1e-13)
    matrix = layout.wrench_matrix()  # the one matrix of the layout, kept by the controller
    assert matrix is ContactLayout(30, points_per_foot, scale).wrench_matrix() and not matrix.flags.writeable
    np.testing.assert_array_equal((matrix @ f_hat).reshape(2, 4), layout.foot_wrenches(f_hat))


def test_friction_pyramid_default_allows_no_yaw_moment() -> None:
    layout = ContactLayout(30, 4, 300.0)
    c, lower, upper = np.zeros((12, layout.n)), np.zeros(12), np.zeros(12)
    FrictionPyramid(layout, 0.8).write_constant(c, lower, upper)
    x = np.zeros(layout.n)
    x[layout.normal_indices(0)] = 0.25  # the left foot carries the weight
    assert np.all((lower <= c @ x) & (c @ x <= upper))
    x[layout.torsion_index(0)] = 1e-6
    assert not np.all((lower <= c @ x) & (c @ x <= upper))
