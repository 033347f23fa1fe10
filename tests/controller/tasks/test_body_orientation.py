"""BodyOrientationTask: the objective the controller assembles, against pinocchio and finite differences;
the body-angle references (rpy_reference) and the level mode."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from controller.config import PdGains
from controller.robot_model import LWA, RobotModel
from controller.tasks import BodyOrientationTask, rpy_reference

GAINS = PdGains(kp=10.0, kd=2.0)
WEIGHT = 3.0


def _frame_terms(robot: RobotModel, q: np.ndarray, v: np.ndarray, fid: int) -> tuple[np.ndarray, ...]:
    """World rotation, angular velocity and angular Jacobian of a frame from a separate pinocchio computation."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, v)
    pin.updateFramePlacements(robot.model, data)
    jacobian = pin.computeFrameJacobian(robot.model, data, q, fid, LWA)[3:]
    omega = pin.getFrameVelocity(robot.model, data, fid, LWA).angular
    return data.oMf[fid].rotation.copy(), omega.copy(), jacobian


def test_objective_is_the_weighted_gram_matrix_of_the_angular_jacobian(robot, random_state) -> None:
    fid = robot.frame_id("Waist")
    q, v = random_state(0)
    robot.update(q, v, (fid,))
    h, _ = BodyOrientationTask(fid, WEIGHT, GAINS).compute_qp_objective(robot)
    _, _, jacobian = _frame_terms(robot, q, v, fid)
    np.testing.assert_allclose(h, WEIGHT * jacobian.T @ jacobian, atol=3e-15)  # measured 9e-16


def test_rotation_error_is_log3_of_target_times_current_transposed(robot, random_state, target_of) -> None:
    """At rest, a target rotated by exp3(delta) (world axes) from the current rotation asks for kp delta."""
    fid = robot.frame_id("DWYTorso")
    q, _ = random_state(1)
    v = np.zeros(robot.nv)
    robot.update(q, v, (fid,))
    delta, feedforward = np.array([0.05, -0.03, 0.02]), np.array([0.5, 0.0, -0.2])
    task = BodyOrientationTask(fid, WEIGHT, GAINS)
    task.set_target(pin.exp3(delta) @ robot.frame_rotation(fid), np.zeros(3), feedforward)
    _, g = task.compute_qp_objective(robot)
    b = target_of(robot.frame_angular_jacobian(fid), WEIGHT, g)
    np.testing.assert_allclose(b, feedforward + GAINS.kp * delta, atol=2e-15)  # measured 4e-16


def test_target_has_damping_and_minus_the_drift(robot, random_state, time_derivative, target_of) -> None:
    """b = w_dot_ref + kp log3(R_ref R^T) + kd (w_ref - w) - J_w_dot v, J_w_dot v by finite differences of w
    (of the torso: the pelvis, the floating base, has no angular drift)."""
    fid = robot.frame_id("DWYTorso")
    q, v = random_state(2)
    robot.update(q, v, (fid,))
    rotation, omega, jacobian = _frame_terms(robot, q, v, fid)
    r_ref, w_ref, wd_ref = pin.exp3(np.array([0.1, 0.0, -0.05])) @ rotation, np.array([0.2, -0.1, 0.0]), np.ones(3)
    task = BodyOrientationTask(fid, WEIGHT, GAINS)
    task.set_target(r_ref, w_ref, wd_ref)
    _, g = task.compute_qp_objective(robot)
    drift = time_derivative(lambda r: r.frame_angular_jacobian(fid) @ r.v, q, v, frames=(fid,))
    assert np.linalg.norm(drift) > 0.1  # measured 0.45 rad/s^2, far above the tolerance
    expected = wd_ref + GAINS.kp * pin.log3(r_ref @ rotation.T) + GAINS.kd * (w_ref - omega) - drift
    np.testing.assert_allclose(target_of(jacobian, WEIGHT, g), expected, atol=5e-11)  # measured 1e-11


def test_rpy_reference_rates_match_finite_differences() -> None:
    rng = np.random.default_rng(5)
    rpy, rate, acc = rng.normal(0, 0.3, 3), rng.normal(0, 1.0, 3), rng.normal(0, 2.0, 3)
    h = 1e-6
    r0, w0, wd0 = rpy_reference(rpy, rate, acc)
    r1, w1, _ = rpy_reference(rpy + h * rate + 0.5 * h * h * acc, rate + h * acc, acc)
    np.testing.assert_allclose(pin.log3(r1 @ r0.T) / h, w0, atol=1e-5)
    np.testing.assert_allclose((w1 - w0) / h, wd0, atol=1e-4)


def test_rpy_reference_rotation_is_pinocchios_rpy_matrix() -> None:
    rng = np.random.default_rng(11)
    for rpy in rng.normal(0.0, 1.0, (20, 3)):
        rotation, _, _ = rpy_reference(rpy, np.zeros(3), np.zeros(3))
        np.testing.assert_allclose(rotation, pin.rpy.rpyToMatrix(*rpy), rtol=0, atol=1e-15)


def test_command_sets_the_body_angles_or_only_their_yaw_when_level(robot, stand_command) -> None:
    robot.update(robot.q_reference, np.zeros(robot.nv))
    fid = robot.frame_id("Waist")
    body, level = BodyOrientationTask(fid, WEIGHT, GAINS), BodyOrientationTask(fid, WEIGHT, GAINS, level=True)
    rpy, rate, acc = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.4, -0.3]), np.array([1.0, -2.0, 3.0])
    cmd = replace(stand_command(), body_rpy=rpy, body_rpy_rate=rate, body_rpy_acceleration=acc)
    for _ in range(2):  # the same command again: the same targets
        body.apply_command(cmd)
        level.apply_command(cmd)
        for actual, expected in zip((body.rotation, body.angular_velocity, body.angular_acceleration),
                                    rpy_reference(rpy, rate, acc)):
            np.testing.assert_allclose(actual, expected, atol=1e-15)
        np.testing.assert_allclose(level.rotation, pin.rpy.rpyToMatrix(0.0, 0.0, 0.3), atol=1e-15)
        np.testing.assert_allclose(level.angular_velocity, [0.0, 0.0, -0.3], atol=1e-15)
        np.testing.assert_allclose(level.angular_acceleration, [0.0, 0.0, 3.0], atol=1e-15)
        body.apply_command(replace(cmd, body_rpy=-rpy))  # a different command changes the target
        np.testing.assert_allclose(body.rotation, rpy_reference(-rpy, rate, acc)[0], atol=1e-15)
    assert body.frames == (fid,)
