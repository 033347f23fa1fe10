"""The arm swing task (an option of the hip strategy, off in the closed loop: docs/tuning.md): the shoulder joints
follow the body angles at their ratios, a roll lifts one arm only, and the flywheel derived with the arms adds
their inertia and keeps them inside their joint ranges."""

from __future__ import annotations

import numpy as np
import pytest

from controller.config import ArmSwingRatio, PdGains, WbcConfig
from controller.robot_model import RobotModel
from controller.tasks import ArmSwingJoint, ArmSwingTask, build_tasks
from scenarios.flywheel import FlywheelDerivation, upper_body_flywheel

GAINS = PdGains(kp=100.0, kd=20.0)


def _task(robot: RobotModel) -> ArmSwingTask:
    index = {name: 6 + k for k, name in enumerate(robot.actuated_joint_names)}
    joints = (ArmSwingJoint(index["LShSag"], 2.0), ArmSwingJoint(index["LShLat"], 0.0, roll_ratio_positive=1.5),
              ArmSwingJoint(index["RShLat"], 0.0, roll_ratio_negative=1.5))
    return ArmSwingTask(robot.nv, robot.q_reference, joints, 1.0, GAINS)


@pytest.mark.parametrize("roll", [0.2, -0.2])
def test_joint_targets_follow_the_body_angles(robot: RobotModel, roll: float) -> None:
    task = _task(robot)
    rest = np.array([robot.q_reference[j.velocity_index + 1] for j in task.joints])
    task.set_body_angles(np.array([roll, 0.3, 0.0]), np.array([1.0, -2.0, 0.0]), np.array([5.0, 4.0, 0.0]))
    left_roll, right_roll = (1.5, 0.0) if roll > 0.0 else (0.0, 1.5)
    np.testing.assert_allclose(task.position - rest, [0.6, left_roll * roll, right_roll * roll], rtol=0, atol=1e-15)
    np.testing.assert_allclose(task.velocity, [-4.0, left_roll, right_roll], rtol=0, atol=1e-15)
    np.testing.assert_allclose(task.acceleration, [8.0, 5.0 * left_roll, 5.0 * right_roll], rtol=0, atol=1e-15)


def test_the_rest_angles_are_the_reference_configurations_joints(robot: RobotModel) -> None:
    """Before any body angle the targets are the reference configuration's angles of the shoulder joints, found by
    name in the model (every joint of this reference has another angle, so a neighbour's would show)."""
    q_reference = robot.q_reference.copy()
    q_reference[7:] += 0.01 * np.arange(1, robot.nq - 6)
    index = {name: 6 + k for k, name in enumerate(robot.actuated_joint_names)}
    names = ("LShSag", "LShLat", "RShLat")
    task = ArmSwingTask(robot.nv, q_reference, tuple(ArmSwingJoint(index[n], 1.0) for n in names), 1.0, GAINS)
    model = robot.model
    np.testing.assert_array_equal(task.position, [q_reference[model.joints[model.getJointId(n)].idx_q] for n in names])


def test_objective_is_a_joint_space_pd(robot: RobotModel) -> None:
    task = _task(robot)
    q = robot.q_reference.copy()
    v = np.zeros(robot.nv)
    robot.update(q, v)
    task.set_body_angles(np.array([0.0, 0.1, 0.0]), np.zeros(3), np.zeros(3))
    h, g = task.compute_qp_objective(robot)
    rows = [j.velocity_index for j in task.joints]
    expected_h = np.zeros((robot.nv, robot.nv))
    expected_h[rows, rows] = 1.0
    np.testing.assert_array_equal(h, expected_h)
    # b = kp (q_ref - q) on the sagittal shoulder (0.2 rad), zero on the others (no roll)
    np.testing.assert_allclose(-g[rows], [GAINS.kp * 0.2, 0.0, 0.0], rtol=0, atol=1e-12)


def test_the_error_reads_each_arm_joints_own_position(robot: RobotModel) -> None:
    """With every joint off its reference by a different amount, each row's b is kp (target - q) of its own joint
    (q holds a joint at its velocity index + 1, past the base's quaternion)."""
    task = _task(robot)
    q = robot.q_reference.copy()
    q[7:] += np.linspace(0.01, 0.3, robot.nv - 6)
    robot.update(q, np.zeros(robot.nv))
    task.set_body_angles(np.array([0.05, 0.1, 0.0]), np.zeros(3), np.zeros(3))
    _, g = task.compute_qp_objective(robot)
    rows = [j.velocity_index for j in task.joints]
    expected = [GAINS.kp * (target - q[j.velocity_index + 1]) for target, j in zip(task.position, task.joints)]
    np.testing.assert_allclose(-g[rows], expected, rtol=0, atol=1e-12)


def test_factory_builds_it_from_the_configured_joints(robot: RobotModel) -> None:
    config = WbcConfig(arm_swing=(ArmSwingRatio("LShSag", pitch=1.0), ArmSwingRatio("RShSag", pitch=1.0)))
    task = build_tasks(config, robot)[-1]
    assert isinstance(task, ArmSwingTask)
    assert [j.velocity_index for j in task.joints] == [6 + robot.actuated_joint_names.index(n)
                                                       for n in ("LShSag", "RShSag")]
    assert not any(isinstance(t, ArmSwingTask) for t in build_tasks(WbcConfig(), robot))


def test_flywheel_with_arms_adds_their_inertia_within_their_ranges(robot: RobotModel) -> None:
    torso = upper_body_flywheel(FlywheelDerivation(max_arm_ratio=0.0))
    with_arms = upper_body_flywheel(FlywheelDerivation(max_arm_ratio=2.0))
    assert with_arms.inertia_y > torso.inertia_y and with_arms.inertia_x > torso.inertia_x
    assert torso.arm_swing == ()
    model = robot.model
    for ratio in with_arms.arm_swing:
        index = model.joints[model.getJointId(ratio.joint)].idx_q
        rest = robot.q_reference[index]
        for angle in (*with_arms.pitch_range,):
            assert model.lowerPositionLimit[index] < rest + ratio.pitch * angle < model.upperPositionLimit[index]
        for angle in with_arms.roll_range:
            turn = (ratio.roll_positive if angle >= 0.0 else ratio.roll_negative) * angle
            assert model.lowerPositionLimit[index] < rest + turn < model.upperPositionLimit[index]


def test_an_arm_swing_joint_the_robot_lacks_is_refused_naming_it(robot: RobotModel) -> None:
    config = WbcConfig(arm_swing=(ArmSwingRatio("LShSag", pitch=1.0), ArmSwingRatio("LElbowTwist", pitch=1.0)))
    with pytest.raises(ValueError, match="WbcConfig.arm_swing .*LElbowTwist"):
        build_tasks(config, robot)
