"""CoMTask: the objective the controller assembles, against pinocchio and finite differences."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks import CoMTask, InvalidTaskParameter

GAINS = PdGains(kp=10.0, kd=2.0)
WEIGHT = 2.0


def _com_terms(robot: RobotModel, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CoM position, velocity and Jacobian from a separate pinocchio computation."""
    data = robot.model.createData()
    pin.centerOfMass(robot.model, data, q, v)
    jacobian = pin.jacobianCenterOfMass(robot.model, data, q)
    return data.com[0].copy(), data.vcom[0].copy(), jacobian


def test_objective_is_the_weighted_gram_matrix_of_the_com_jacobian(robot, random_state) -> None:
    q, v = random_state(0)
    robot.update(q, v)
    h, _ = CoMTask(WEIGHT, GAINS).compute_qp_objective(robot)
    _, _, jacobian = _com_terms(robot, q, v)
    np.testing.assert_allclose(h, WEIGHT * jacobian.T @ jacobian, atol=3e-15)  # measured 7e-16


def test_target_is_feedforward_plus_pd_minus_the_drift(robot, random_state, time_derivative, target_of,
                                                       stand_command) -> None:
    """b = c_dd_ref + kp (c_ref - c) + kd (c_dot_ref - J v) - J_dot v, J_dot v by finite differences of c_dot."""
    q, v = random_state(1)
    robot.update(q, v)
    com, com_velocity, jacobian = _com_terms(robot, q, v)
    c_ref, cd_ref, cdd_ref = com + [0.01, -0.02, 0.03], np.array([0.1, 0.0, -0.05]), np.array([0.3, -0.2, 0.5])
    task = CoMTask(WEIGHT, GAINS)
    task.apply_command(replace(stand_command(), com_position=c_ref, com_velocity=cd_ref, com_acceleration=cdd_ref))
    _, g = task.compute_qp_objective(robot)
    drift = time_derivative(lambda r: r.com_vel, q, v)
    expected = cdd_ref + GAINS.kp * (c_ref - com) + GAINS.kd * (cd_ref - com_velocity) - drift
    np.testing.assert_allclose(target_of(jacobian, WEIGHT, g), expected, atol=3e-11)  # measured 6e-12


def test_drift_enters_with_a_minus_sign(robot, random_state, time_derivative, target_of) -> None:
    """No gains, no feed-forward: b = -J_dot v (a flipped sign would give +J_dot v)."""
    q, v = random_state(2)
    robot.update(q, v)
    task = CoMTask(WEIGHT, PdGains(kp=0.0, kd=0.0))
    _, g = task.compute_qp_objective(robot)
    drift = time_derivative(lambda r: r.com_vel, q, v)
    assert np.linalg.norm(drift) > 0.1  # measured 0.72 m/s^2, far above the tolerance
    np.testing.assert_allclose(target_of(robot.com_jacobian, WEIGHT, g), -drift, atol=1e-10)  # measured 3e-11


def test_feedforward_acceleration_passes_through_at_rest(robot) -> None:
    """At rest on target only the feed-forward remains: b = c_dd_ref (and g = -w J^T c_dd_ref)."""
    robot.update(robot.q_reference, np.zeros(robot.nv))
    task = CoMTask(WEIGHT, GAINS)
    acceleration = np.array([0.4, -0.3, 0.2])
    task.set_target(robot.com_pos.copy(), np.zeros(3), acceleration)
    _, g = task.compute_qp_objective(robot)
    np.testing.assert_allclose(g, -WEIGHT * robot.com_jacobian.T @ acceleration, atol=1e-15)  # measured 1e-16


def test_negative_weight_raises() -> None:
    with pytest.raises(InvalidTaskParameter):
        CoMTask(-1.0, GAINS)
