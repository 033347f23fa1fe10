"""FloatingBaseDynamics: the equality rows the controller writes, against pinocchio's RNEA with the contact forces
as external forces."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ConstraintState, ContactLayout, ContactWrenchMap, FloatingBaseDynamics
from controller.constraints.dynamics import DynamicsRows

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


def test_kept_views_follow_new_values_and_new_arrays(robot, random_state) -> None:
    """DynamicsRows keeps its views: the same state arrays with new values (the controller's ticks) and other
    arrays (another state) both give the rows [M, -J_c^T] and h of the state."""
    layout = ContactLayout(robot.nv, 4, robot.mass * 9.81)
    wrench_map = ContactWrenchMap(robot, layout, MARGIN)
    rows, out = DynamicsRows(slice(0, 6)), np.zeros((6, layout.n))
    state = ConstraintState.at(robot, wrench_map)
    other = ConstraintState(robot, 2.0 * robot.mass_matrix, robot.bias_forces + 1.0, -state.jc_t)
    for seed, current in enumerate((state, state, other, state), start=20):
        q, v = random_state(seed)
        robot.update(q, v)
        if current is state:
            wrench_map.compute(robot, out=state.jc_t)  # the same arrays, new values
        bias = rows.write(current, out)
        np.testing.assert_array_equal(out, np.hstack((current.mass_matrix[:6], -current.jc_t[:6])))
        np.testing.assert_array_equal(bias, current.bias_forces[:6])


def test_kept_views_are_made_again_when_any_one_source_is_another_array(robot, random_state) -> None:
    """Each of the four sources alone (M, J_c^T, h, the block written) being another array makes new views."""
    q, v = random_state(30)
    robot.update(q, v)
    layout = ContactLayout(robot.nv, 4, robot.mass * 9.81)
    state = ConstraintState.at(robot, ContactWrenchMap(robot, layout, MARGIN))
    mass, jc_t, bias = state.mass_matrix, state.jc_t, state.bias_forces
    variants = (
        ConstraintState(robot, 2.0 * mass, bias, jc_t),
        ConstraintState(robot, mass, bias, 3.0 * jc_t),
        ConstraintState(robot, mass, bias + 1.0, jc_t),
    )
    rows, out, other_out = DynamicsRows(slice(0, 6)), np.zeros((6, layout.n)), np.zeros((6, layout.n))
    rows.write(state, out)
    for current in variants:
        bias_rows = rows.write(current, out)
        np.testing.assert_array_equal(out, np.hstack((current.mass_matrix[:6], -current.jc_t[:6])))
        np.testing.assert_array_equal(bias_rows, current.bias_forces[:6])
        rows.write(state, out)  # back to the first state before the next one-source change
    rows.write(state, other_out)
    np.testing.assert_array_equal(other_out, np.hstack((mass[:6], -jc_t[:6])))
