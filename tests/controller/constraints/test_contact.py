"""ContactAcceleration: the equality rows the controller writes, against finite differences of the sole velocity."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ConstraintState, ContactAcceleration, ContactLayout, ContactWrenchMap

DAMPING = 20.0


@pytest.mark.parametrize("points_per_foot", [4, 1])
@pytest.mark.parametrize("in_contact", [(True, True), (True, False), (False, True)])
def test_residual_is_the_damped_stance_sole_acceleration(robot, random_state, time_derivative, points_per_foot: int,
                                                         in_contact: tuple[bool, bool]) -> None:
    """A x - b = a_sole + K_d v_sole (d/dt of the sole velocity along v_dot, by finite differences) for a stance
    foot, 0 = 0 for a swing foot; the force variables do not enter. Point feet: the linear rows only."""
    q, v = random_state(14)
    robot.update(q, v)
    layout = ContactLayout(robot.nv, points_per_foot, robot.mass * 9.81)
    constraint = ContactAcceleration(layout, DAMPING)
    a, b = constraint.compute_qp_constraints(ConstraintState.at(robot, ContactWrenchMap(robot, layout), in_contact))
    rng = np.random.default_rng(15)
    v_dot = rng.normal(0.0, 3.0, robot.nv)
    x = np.concatenate((v_dot, rng.normal(size=layout.n_forces)))
    rows = constraint.rows_per_foot
    for k in range(2):
        residual = (a @ x - b)[k * rows : (k + 1) * rows]
        if not in_contact[k]:
            assert not a[k * rows : (k + 1) * rows].any() and not b[k * rows : (k + 1) * rows].any()
            continue
        acceleration = time_derivative(lambda r: r.sole_velocity(k), q, v, a=v_dot)[:rows]
        velocity = robot.sole_velocity(k)[:rows]
        np.testing.assert_allclose(residual, acceleration + DAMPING * velocity, atol=5e-9)  # measured 2e-9
    assert not a[:, robot.nv :].any()


def test_negative_damping_raises(robot) -> None:
    with pytest.raises(ValueError):
        ContactAcceleration(ContactLayout(robot.nv, 4, 1.0), -1.0)


@pytest.mark.parametrize("points_per_foot", [4, 1])
@pytest.mark.parametrize("sequence", [[(True, True), (True, False), (True, False), (True, True), (False, True)],
                                      [(False, True), (False, True), (True, True), (True, False)]],
                         ids=["both-down-first", "left-swinging-first"])
def test_rows_written_into_the_same_buffers_over_contact_changes_match_fresh_ones(robot, random_state,
                                                                                  points_per_foot: int,
                                                                                  sequence) -> None:
    """The controller's path (one pair of buffers, a swing foot's rows zeroed once when it leaves contact) gives the
    rows of a fresh write at every tick of a contact sequence, states changing, from buffers that held garbage (NaN):
    a foot swinging at the first write is zeroed too."""
    layout = ContactLayout(robot.nv, points_per_foot, robot.mass * 9.81)
    constraint = ContactAcceleration(layout, DAMPING)
    wrench_map = ContactWrenchMap(robot, layout)
    a_out, b_out = np.full((constraint.n_rows, layout.n), np.nan), np.full(constraint.n_rows, np.nan)
    constraint.write_constant(a_out, b_out)
    for seed, in_contact in enumerate(sequence):
        q, v = random_state(30 + seed)
        robot.update(q, v)
        state = ConstraintState.at(robot, wrench_map, in_contact)
        constraint.write(state, a_out, b_out)
        a, b = ContactAcceleration(layout, DAMPING).compute_qp_constraints(state)
        np.testing.assert_array_equal(a_out, a)
        np.testing.assert_array_equal(b_out, b)


def test_a_swing_foot_is_zeroed_in_other_buffers_at_their_first_write(robot, random_state) -> None:
    """Rows written into a second pair of buffers, which held garbage, while a foot swings: its rows are zero at the
    first write into them, not one write later."""
    layout = ContactLayout(robot.nv, 4, robot.mass * 9.81)
    constraint = ContactAcceleration(layout, DAMPING)
    q, v = random_state(40)
    robot.update(q, v)
    state = ConstraintState.at(robot, ContactWrenchMap(robot, layout), (False, True))
    expected = ContactAcceleration(layout, DAMPING).compute_qp_constraints(state)
    for _ in range(2):  # each pair written twice: the swing foot zeroed at the first write, then left alone
        buffers = np.full((constraint.n_rows, layout.n), np.nan), np.full(constraint.n_rows, np.nan)
        constraint.write_constant(*buffers)
        for _ in range(2):
            constraint.write(state, *buffers)
            np.testing.assert_array_equal(buffers[0], expected[0])
            np.testing.assert_array_equal(buffers[1], expected[1])
