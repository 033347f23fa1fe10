"""SolePoseTask: the objective the controller assembles, against pinocchio and finite differences; which
rows a swing, a stance and a point-foot stance sole contribute."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from controller.config import PdGains
from controller.robot_model import LWA, RobotModel
from controller.tasks import SolePoseTask

POSITION_GAINS, ORIENTATION_GAINS = PdGains(kp=40.0, kd=4.0), PdGains(kp=20.0, kd=3.0)
POSITION_WEIGHT, ORIENTATION_WEIGHT = 10.0, 3.0
ROW_WEIGHTS = np.repeat([POSITION_WEIGHT, ORIENTATION_WEIGHT], 3)


def _swing_task(sole: int, stance_orientation: bool = False) -> SolePoseTask:
    task = SolePoseTask(sole, POSITION_WEIGHT, ORIENTATION_WEIGHT, POSITION_GAINS, ORIENTATION_GAINS,
                        stance_orientation=stance_orientation)
    task.active = True
    return task


def _sole_terms(robot: RobotModel, q: np.ndarray, v: np.ndarray, sole: int) -> tuple[pin.SE3, np.ndarray, np.ndarray]:
    """Sole placement, LOCAL_WORLD_ALIGNED velocity and Jacobian from a separate pinocchio computation."""
    fid = robot.sole_ids[sole]
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, v)
    pin.updateFramePlacements(robot.model, data)
    velocity = pin.getFrameVelocity(robot.model, data, fid, LWA).vector.copy()
    return data.oMf[fid].copy(), velocity, pin.computeFrameJacobian(robot.model, data, q, fid, LWA)


@pytest.mark.parametrize("sole", [0, 1])
def test_target_is_pd_plus_feedforward_minus_the_drift(robot, random_state, time_derivative, target_of,
                                                       sole: int) -> None:
    """b = [a_ref + kp (p_ref - p) + kd (v_ref - v); kp log3(R_ref R^T) - kd w] - J_dot v, J_dot v by finite
    differences of the sole velocity; H = J^T W J."""
    q, v = random_state(3 + sole)
    robot.update(q, v)
    placement, velocity, jacobian = _sole_terms(robot, q, v, sole)
    p_ref = placement.translation + [0.02, -0.01, 0.03]
    v_ref, a_ref = np.array([0.1, 0.2, -0.1]), np.array([1.0, -0.5, 2.0])
    r_ref = pin.exp3(np.array([0.0, 0.1, -0.05])) @ placement.rotation
    task = _swing_task(sole)
    task.set_target(p_ref, v_ref, a_ref, r_ref)
    h, g = task.compute_qp_objective(robot)
    np.testing.assert_allclose(h, jacobian.T @ (ROW_WEIGHTS[:, None] * jacobian), atol=5e-15)  # measured 2e-15
    drift = time_derivative(lambda r: r.sole_velocity(sole), q, v)
    assert np.linalg.norm(drift) > 0.5  # measured 1.2 and 1.6 (m/s^2, rad/s^2), far above the tolerance
    linear = a_ref + POSITION_GAINS.kp * (p_ref - placement.translation) + POSITION_GAINS.kd * (v_ref - velocity[:3])
    angular = ORIENTATION_GAINS.kp * pin.log3(r_ref @ placement.rotation.T) - ORIENTATION_GAINS.kd * velocity[3:]
    expected = np.concatenate((linear, angular)) - drift
    np.testing.assert_allclose(target_of(jacobian, ROW_WEIGHTS, g), expected, atol=2e-10)  # measured 5e-11


def test_rotation_error_is_log3_of_target_times_current_transposed(robot, random_state, target_of) -> None:
    q, _ = random_state(5)
    v = np.zeros(robot.nv)
    robot.update(q, v)
    delta = np.array([-0.04, 0.02, 0.06])
    task = _swing_task(0)
    target = pin.exp3(delta) @ robot.sole_rotation(0)
    task.set_target(robot.sole_translation(0).copy(), np.zeros(3), np.zeros(3), target)
    _, g = task.compute_qp_objective(robot)
    b = target_of(robot.sole_jacobian(0), ROW_WEIGHTS, g)
    expected = np.concatenate((np.zeros(3), ORIENTATION_GAINS.kp * delta))
    np.testing.assert_allclose(b, expected, atol=2e-14)  # measured 4e-15


def test_command_activates_the_swing_sole_with_the_lift_off_weight_scale(robot, stand_command) -> None:
    robot.update(robot.q_reference, np.zeros(robot.nv))
    cmd = replace(stand_command(in_contact=(True, False), loads=(1.0, 0.0)), swing_weight_scale=(1.0, 4.0))
    stance, swing = _swing_task(0), _swing_task(1)
    stance.apply_command(cmd)
    swing.apply_command(cmd)
    assert not stance.is_active()
    assert swing.is_active()
    np.testing.assert_allclose(swing.row_scales() ** 2, 4.0 * ROW_WEIGHTS, rtol=1e-14)  # measured 2e-16
    swing.apply_command(replace(cmd, swing_weight_scale=(1.0, 1.0)))
    np.testing.assert_allclose(swing.row_scales() ** 2, ROW_WEIGHTS, rtol=1e-14)  # measured 2e-16
    jacobian = robot.sole_jacobian(1)
    h, _ = swing.compute_qp_objective(robot)
    np.testing.assert_allclose(h, jacobian.T @ (ROW_WEIGHTS[:, None] * jacobian), atol=5e-15)  # measured 2e-15


def test_point_foot_stance_keeps_only_the_orientation_rows(robot, stand_command) -> None:
    robot.update(robot.q_reference, np.zeros(robot.nv))
    task = _swing_task(0, stance_orientation=True)
    task.apply_command(stand_command())
    h, _ = task.compute_qp_objective(robot)
    angular = robot.sole_jacobian(0)[3:]
    np.testing.assert_allclose(h, ORIENTATION_WEIGHT * angular.T @ angular, atol=5e-15)  # measured 9e-16
