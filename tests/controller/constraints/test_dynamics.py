"""FloatingBaseDynamics: the equality rows the controller writes, against pinocchio's RNEA with the contact forces
as external forces; the floating-base and torque-limit rows of each state, tick after tick."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ConstraintState, ContactLayout, ContactWrenchMap, FloatingBaseDynamics, TorqueLimits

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


def test_rows_and_bounds_follow_each_state(robot, random_state) -> None:
    """The floating-base and torque-limit rows written into the same blocks tick after tick are [M, -J_c^T] and
    -h (floating base), -tau_max - h and tau_max - h (torque limits) of each state: the same arrays with new
    values (the controller's ticks) and other arrays (another state)."""
    layout = ContactLayout(robot.nv, 4, robot.mass * 9.81)
    wrench_map = ContactWrenchMap(robot, layout, MARGIN)
    limits = np.linspace(10.0, 40.0, robot.na)
    base, torques = FloatingBaseDynamics(layout), TorqueLimits(layout, limits)
    a, b = np.zeros((6, layout.n)), np.zeros(6)
    c, lower, upper = np.zeros((robot.na, layout.n)), np.zeros(robot.na), np.zeros(robot.na)
    state = ConstraintState.at(robot, wrench_map)
    other = ConstraintState(robot, 2.0 * robot.mass_matrix, robot.bias_forces + 1.0, -state.jc_t)
    for seed, current in enumerate((state, state, other, state), start=20):
        q, v = random_state(seed)
        robot.update(q, v)
        if current is state:
            wrench_map.compute(robot, out=state.jc_t)  # the same arrays, new values
        base.write(current, a, b)
        torques.write(current, c, lower, upper)
        rows = np.hstack((current.mass_matrix, -current.jc_t))
        np.testing.assert_array_equal(a, rows[:6])
        np.testing.assert_array_equal(b, -current.bias_forces[:6])
        np.testing.assert_array_equal(c, rows[6:])
        np.testing.assert_array_equal(lower, -limits - current.bias_forces[6:])
        np.testing.assert_array_equal(upper, limits - current.bias_forces[6:])
