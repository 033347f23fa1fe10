"""FloatingBaseDynamics: the equality rows the controller writes, against pinocchio's RNEA with the contact forces
as external forces."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ConstraintState, ContactLayout, ContactWrenchMap, FloatingBaseDynamics

MARGIN = 0.01


@pytest.mark.parametrize("points_per_foot", [4, 1])
def test_rows_are_the_unactuated_inverse_dynamics(robot, random_state, inverse_dynamics,
                                                  points_per_foot: int) -> None:
    """A x - b = (M v_dot + h - J_c^T f)_base for any x, so A x = b is the floating-base equation of motion."""
    q, v = random_state(10)
    robot.update(q, v)
    layout = ContactLayout(robot.nv, points_per_foot, robot.mass * 9.81)
    state = ConstraintState.at(robot, ContactWrenchMap(robot, layout, MARGIN))
    a, b = FloatingBaseDynamics(layout).compute_qp_constraints(state)
    rng = np.random.default_rng(11)
    for _ in range(3):
        x = np.concatenate((rng.normal(0.0, 5.0, robot.nv), rng.uniform(-0.5, 1.0, layout.n_forces)))
        expected = inverse_dynamics(layout, q, v, x, MARGIN)[:6]
        assert np.abs(expected).max() > 10.0  # measured 180 to 730 N (N m): a sign error in any term shows
        np.testing.assert_allclose(a @ x - b, expected, atol=1e-12)  # measured 2e-13
