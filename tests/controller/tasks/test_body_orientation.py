"""QP tasks: Jacobians against finite differences, objectives, parameter checks."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks import (
    AngularMomentumDamping,
    BodyOrientationTask,
    CoMTask,
    InvalidTaskParameter,
    PostureTask,
    SolePoseTask,
    rpy_reference,
)

GAINS = PdGains(kp=10.0, kd=2.0)




def _state(robot: RobotModel, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = robot.q_reference.copy()
    q[7:] += rng.normal(0.0, 0.1, robot.na)
    return q, rng.normal(0.0, 0.3, robot.nv)


@pytest.mark.parametrize("seed", [0, 1])
def test_orientation_error_is_consistent_with_its_jacobian(robot: RobotModel, seed: int) -> None:
    """d/dt of log3(R_ref R^T) is -J_w v at zero error (target = current rotation)."""
    q, v = _state(robot, seed)
    fid = robot.frame_id("Waist")
    task = BodyOrientationTask(fid, 1.0, GAINS)
    robot.update(q, v, (fid,))
    task.set_target(robot.frame_placement(fid).rotation.copy(), np.zeros(3), np.zeros(3))
    e0 = task.compute_error(robot)
    jac = task.compute_jacobian(robot)
    h = 1e-6
    robot.update(pin.integrate(robot.model, q, v * h), v, (fid,))
    np.testing.assert_allclose((task.compute_error(robot) - e0) / h, -jac @ v, atol=1e-5)


def test_com_task_target_is_pd_plus_feedforward(robot: RobotModel) -> None:
    q, v = _state(robot, 2)
    robot.update(q, v)
    task = CoMTask(2.0, GAINS)
    target = robot.com_pos + np.array([0.01, 0.0, 0.0])
    task.set_target(target, np.zeros(3), np.array([0.0, 0.1, 0.0]))
    a, b = task.residual(robot)
    expected = np.array([0.0, 0.1, 0.0]) + GAINS.kp * (target - robot.com_pos) - GAINS.kd * robot.com_vel - robot.com_drift
    np.testing.assert_allclose(b, expected)
    np.testing.assert_array_equal(a, robot.com_jacobian)
    h, g = task.compute_qp_objective(robot)
    np.testing.assert_allclose(h, 2.0 * a.T @ a)
    np.testing.assert_allclose(g, -2.0 * a.T @ b)


def test_sole_pose_task_drives_error_to_zero_in_one_step(robot: RobotModel) -> None:
    """With v = 0, the least-squares v_dot of the task alone realises the commanded sole acceleration."""
    q, _ = _state(robot, 3)
    v = np.zeros(robot.nv)
    robot.update(q, v)
    task = SolePoseTask(0, 1.0, 1.0, GAINS, GAINS)
    task.active = True
    placement = robot.sole_placement(0)
    task.set_target(placement.translation + np.array([0.0, 0.0, 0.01]), np.zeros(3), np.zeros(3), placement.rotation)
    a, b = task.residual(robot)
    v_dot = np.linalg.lstsq(a, b, rcond=None)[0]
    np.testing.assert_allclose(a @ v_dot, b, atol=1e-9)
    np.testing.assert_allclose(b[:3], [0.0, 0.0, GAINS.kp * 0.01], atol=1e-12)
    task.active = False
    assert not task.row_scales().any()


def test_posture_and_momentum_tasks(robot: RobotModel) -> None:
    q, v = _state(robot, 4)
    robot.update(q, v)
    posture = PostureTask(robot.nv, robot.q_reference, 1.0, GAINS)
    a, b = posture.residual(robot)
    assert a.shape == (robot.na, robot.nv)
    np.testing.assert_allclose(b, GAINS.kp * (robot.q_reference[7:] - q[7:]) - GAINS.kd * v[6:])
    momentum = AngularMomentumDamping(1.0, 5.0)
    a, b = momentum.residual(robot)
    np.testing.assert_allclose(a @ v, robot.centroidal_momentum[3:], atol=1e-9)
    np.testing.assert_allclose(b, -5.0 * robot.centroidal_momentum[3:])


def test_posture_joint_weights_replace_the_uniform_weight(robot: RobotModel) -> None:
    weights = np.linspace(0.0, 2.0, robot.na)
    posture = PostureTask(robot.nv, robot.q_reference, 1.0, GAINS, joint_weights=weights)
    np.testing.assert_allclose(posture.row_scales() ** 2, weights)
    assert PostureTask(robot.nv, robot.q_reference, 0.3, GAINS).row_scales() == pytest.approx(np.sqrt(0.3))
    with pytest.raises(ValueError, match="shape"):
        PostureTask(robot.nv, robot.q_reference, 1.0, GAINS, joint_weights=np.ones(3))
    with pytest.raises(ValueError, match="-1.0"):
        PostureTask(robot.nv, robot.q_reference, 1.0, GAINS, joint_weights=-np.ones(robot.na))


def test_leg_posture_weight_applies_to_the_leg_joints_only(robot: RobotModel) -> None:
    from controller.config import TaskWeights, WbcConfig
    from controller.wbc import WholeBodyController

    wbc = WholeBodyController(robot, WbcConfig(weights=TaskWeights(posture=0.05, leg_posture=0.005)))
    weights = dict(zip(robot.actuated_joint_names, wbc.posture_task.row_scales() ** 2))
    assert weights["LKneeSag"] == pytest.approx(0.005) and weights["RHipLat"] == pytest.approx(0.005)
    assert weights["WaistSag"] == pytest.approx(0.05) and weights["LElbj"] == pytest.approx(0.05)


def test_rpy_reference_rates_match_finite_differences() -> None:
    rng = np.random.default_rng(5)
    rpy, rate, acc = rng.normal(0, 0.3, 3), rng.normal(0, 1.0, 3), rng.normal(0, 2.0, 3)
    h = 1e-6
    r0, w0, wd0 = rpy_reference(rpy, rate, acc)
    r1, w1, _ = rpy_reference(rpy + h * rate + 0.5 * h * h * acc, rate + h * acc, acc)
    np.testing.assert_allclose(pin.log3(r1 @ r0.T) / h, w0, atol=1e-5)
    np.testing.assert_allclose((w1 - w0) / h, wd0, atol=1e-4)


def test_invalid_parameters_raise() -> None:
    with pytest.raises(InvalidTaskParameter):
        CoMTask(-1.0, GAINS)
    with pytest.raises(ValueError):
        PdGains(kp=-1.0, kd=0.0)
