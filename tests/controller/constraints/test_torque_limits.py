"""TorqueLimits: the inequality rows the controller writes, against pinocchio's RNEA with the contact forces as
external forces."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ConstraintState, ContactLayout, ContactWrenchMap, TorqueLimits

MARGIN = 0.01


@pytest.mark.parametrize("points_per_foot", [4, 1])
def test_rows_bound_the_actuated_inverse_dynamics(robot, random_state, inverse_dynamics, points_per_foot: int) -> None:
    """C x - l = tau + tau_max and u - C x = tau_max - tau with tau = (M v_dot + h - J_c^T f)_joints."""
    q, v = random_state(12)
    robot.update(q, v)
    layout = ContactLayout(robot.nv, points_per_foot, robot.mass * 9.81)
    limits = np.linspace(10.0, 50.0, robot.na)
    state = ConstraintState.at(robot, ContactWrenchMap(robot, layout, MARGIN))
    c, lower, upper = TorqueLimits(layout, limits).compute_qp_constraints(state)
    rng = np.random.default_rng(13)
    for _ in range(3):
        x = np.concatenate((rng.normal(0.0, 5.0, robot.nv), rng.uniform(-0.5, 1.0, layout.n_forces)))
        tau = inverse_dynamics(layout, q, v, x, MARGIN)[6:]
        assert np.abs(tau).max() > 10.0  # measured 80 to 200 N m: a sign error in any term shows
        np.testing.assert_allclose(c @ x - lower, tau + limits, atol=3e-13)  # measured 6e-14
        np.testing.assert_allclose(upper - c @ x, limits - tau, atol=3e-13)  # measured 6e-14
