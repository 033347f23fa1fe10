"""Task contracts the controller relies on: the force weights follow the loads also when written into the same
buffer tick after tick; an inactive sole task has one zero scale per row, and a sole task with only a position
weight is active; a posture weight vector of the wrong size is refused with the expected shape in the message; a
fresh momentum-damping task has no feed-forward; the body-orientation targets are each task's own, written in
place (a level task's are the full angles' with roll and pitch zero, bit for bit); zero per-joint posture weights are allowed; the body-rotation mode is compared by
value (a mode read from a file)."""

from __future__ import annotations

import re
import tomllib
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from controller.config import PdGains, WbcConfig
from controller.tasks import AngularMomentumDamping, BodyOrientationTask, CoMTask, ForceRegularisation
from controller.tasks import InvalidTaskParameter, PostureTask, SolePoseTask, build_tasks

GAINS = PdGains(kp=10.0, kd=2.0)


def test_force_weights_follow_the_loads_in_the_same_buffer() -> None:
    base, leaving = 1e-3, 1.0
    reg = ForceRegularisation(base, leaving, 3)
    diagonal = np.zeros(6)
    for loads in ([1.0, 0.5], [0.25, 1.0], [0.25, 1.0], [0.0, 1.0]):
        reg.set_loads(np.array(loads))
        reg.write_hessian_diagonal(diagonal)
        # base / load, capped at base + leaving (load 0): written out per foot
        expected = [min(base / load, base + leaving) if load > 0.0 else base + leaving for load in loads]
        np.testing.assert_allclose(diagonal, np.repeat(expected, 3), rtol=1e-15)


def test_inactive_sole_task_has_a_zero_scale_per_row() -> None:
    task = SolePoseTask(0, 1e3, 1e2, GAINS, GAINS)
    assert not task.is_active()
    np.testing.assert_array_equal(task.row_scales(), np.zeros(task.dim))


def test_posture_weights_of_the_wrong_size_name_the_expected_shape(robot) -> None:
    """Too few, too many or a column of the right length: each refused with the shape it needs."""
    na = robot.nv - 6
    for weights in (np.ones(3), np.ones(na + 1), np.ones((na, 1))):
        with pytest.raises(ValueError, match=re.escape(f"needs shape ({na},), got {weights.shape}")):
            PostureTask(robot.nv, robot.q_reference, 1.0, GAINS, joint_weights=weights)


def test_a_sole_task_with_only_a_position_weight_is_active(robot, stand_command) -> None:
    task = SolePoseTask(0, 1e3, 0.0, GAINS, GAINS)
    robot.update(robot.q_reference.copy(), np.zeros(robot.nv))
    task.apply_command(stand_command(in_contact=(False, True), loads=(0.0, 1.0)))
    assert task.is_active()
    np.testing.assert_array_equal(task.row_scales(), np.repeat([np.sqrt(1e3), 0.0], 3))
    h, _ = task.compute_qp_objective(robot)
    jacobian = robot.sole_jacobian(0)[:3]
    np.testing.assert_allclose(h, 1e3 * jacobian.T @ jacobian, rtol=1e-12, atol=1e-12 * np.abs(h).max())


def test_a_fresh_momentum_damping_task_has_no_feedforward(robot, random_state, target_of) -> None:
    q, v = random_state(8)
    robot.update(q, v)
    damping = 2.0
    task = AngularMomentumDamping(1.0, damping)
    _, g = task.compute_qp_objective(robot)
    momentum = robot.centroidal_momentum[3:]
    # b = L_dot_ref - K L with L_dot_ref = 0 before any command
    np.testing.assert_allclose(target_of(robot.centroidal_map[3:], 1.0, g), -damping * momentum, rtol=0,
                               atol=1e-14 * np.abs(momentum).max())  # measured 1.5e-15 of the largest momentum


def test_orientation_targets_are_each_tasks_own_and_written_in_place() -> None:
    pelvis, torso = BodyOrientationTask(1, 1.0, GAINS, level=True), BodyOrientationTask(2, 1.0, GAINS)
    targets = (torso.rotation, torso.angular_velocity, torso.angular_acceleration)
    angles, rates, accelerations = np.array([0.1, -0.05, 0.3]), np.array([0.2, 0.1, -0.4]), np.array([1.0, 2.0, 3.0])
    cmd = SimpleNamespace(body_rpy=angles, body_rpy_rate=rates, body_rpy_acceleration=accelerations)
    pelvis.apply_command(cmd)
    torso.apply_command(cmd)
    assert (torso.rotation, torso.angular_velocity, torso.angular_acceleration) == targets  # the same arrays
    assert not np.shares_memory(pelvis.rotation, torso.rotation)
    leveled = BodyOrientationTask(3, 1.0, GAINS)
    yaw_only = np.array([0.0, 0.0, 1.0])
    leveled.set_rpy_target(angles * yaw_only, rates * yaw_only, accelerations * yaw_only)
    for level, full in ((pelvis.rotation, leveled.rotation), (pelvis.angular_velocity, leveled.angular_velocity),
                        (pelvis.angular_acceleration, leveled.angular_acceleration)):
        np.testing.assert_array_equal(level, full)
    torso.rotation[0, 0] = 2.0  # a task's target is its own
    assert pelvis.rotation[0, 0] != 2.0 and leveled.rotation[0, 0] != 2.0


def test_zero_posture_weights_leave_those_joints_free(robot) -> None:
    weights = np.ones(robot.na)
    weights[:3] = 0.0
    task = PostureTask(robot.nv, robot.q_reference, 1.0, GAINS, joint_weights=weights)
    np.testing.assert_array_equal(task.row_scales(), np.sqrt(weights))


def test_body_rotation_mode_read_from_a_config_file(robot) -> None:
    mode = tomllib.loads('body_rotation = "torso"')["body_rotation"]
    tasks = build_tasks(replace(WbcConfig(), body_rotation=mode), robot)
    pelvis, torso = (task for task in tasks if isinstance(task, BodyOrientationTask))
    assert pelvis.level and not torso.level  # the torso realises the body angles, the pelvis only their yaw


@pytest.mark.parametrize("position_weight, orientation_weight", [(-1.0, 1e2), (1e3, -1.0), (np.nan, 1e2),
                                                                 (1e3, np.nan)])
def test_negative_or_nan_sole_weights_are_refused(position_weight: float, orientation_weight: float) -> None:
    """Each weight on its own: a negative position weight beside a positive orientation weight was accepted."""
    with pytest.raises(InvalidTaskParameter, match="weight must be >= 0"):
        SolePoseTask(0, position_weight, orientation_weight, GAINS, GAINS)


def test_nan_task_weight_is_refused() -> None:
    with pytest.raises(InvalidTaskParameter, match="weight must be >= 0, got nan"):
        CoMTask(np.nan, GAINS)


def test_row_scales_follow_a_changed_weight() -> None:
    """The cached per-row sqrt(weight) is made again when the public ``weight`` is changed after construction, and
    kept (the same array, which the stack then does not rewrite) while it is not."""
    task = CoMTask(0.3, GAINS)
    first = task.row_scales()
    assert task.row_scales() is first
    task.weight = 2.0
    np.testing.assert_array_equal(task.row_scales(), np.full(task.dim, np.sqrt(2.0)))
    task.weight = 0.3
    np.testing.assert_array_equal(task.row_scales(), np.full(task.dim, np.sqrt(0.3)))
