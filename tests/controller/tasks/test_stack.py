"""TaskStack, the controller's per-tick assembly: the stacked objective is the sum of the tasks' objectives,
tick after tick, through activation changes and weight changes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controller.config import WbcConfig
from controller.robot_model import RobotModel
from controller.tasks import Task, TaskStack, build_tasks


def _sum_of_objectives(tasks, robot) -> tuple[np.ndarray, np.ndarray]:
    h, g = np.zeros((robot.nv, robot.nv)), np.zeros(robot.nv)
    for task in tasks:
        task_h, task_g = task.compute_qp_objective(robot)
        h += task_h
        g += task_g
    return h, g


def test_stacked_objective_is_the_sum_of_the_task_objectives_over_ticks(robot, random_state, stand_command) -> None:
    """A swing tick (a sole task active, lift-off weight scale), a tick with another scale and a changed posture
    weight, then a double-support tick (the sole task inactive again): the stack matches every tick, so no
    stale rows or scales survive a change."""
    tasks = build_tasks(WbcConfig(), robot)
    stack = TaskStack(tasks, robot.nv)
    h, g = np.zeros((robot.nv, robot.nv)), np.zeros(robot.nv)
    posture = tasks[-2]
    q, v = random_state(8)
    robot.update(q, v, tuple(fid for task in tasks for fid in task.frames))
    swing = replace(stand_command(in_contact=(True, False), loads=(1.0, 0.0)), swing_weight_scale=(1.0, 50.0),
                    com_acceleration=np.array([0.1, 0.2, 0.3]), body_rpy=np.array([0.05, 0.1, 0.0]))
    ticks = [swing, replace(swing, swing_weight_scale=(1.0, 2.0)), stand_command()]
    for tick, cmd in enumerate(ticks):
        if tick == 1:
            posture.weight = 0.2  # a weight change: the stack's row scales follow
        for task in tasks:
            task.apply_command(cmd)
        stack.write_objective(robot, h, g)
        expected_h, expected_g = _sum_of_objectives(tasks, robot)
        for actual, expected in ((h, expected_h), (g, expected_g)):
            scale = np.abs(expected).max()
            np.testing.assert_allclose(actual, expected, atol=1e-15 * scale)  # measured 2e-16 of the largest entry
    assert not tasks[3].is_active() and not tasks[4].is_active()


class _SelfWeighted(Task):
    """A task of the stack seen without :meth:`Task.jacobian`: it writes its weighted rows itself."""

    def __init__(self, task: Task) -> None:
        super().__init__(task.weight)
        self.task = task

    @property
    def dim(self) -> int:
        return self.task.dim

    def is_active(self) -> bool:
        return self.task.is_active()

    def row_scales(self) -> np.ndarray:
        return self.task.row_scales()

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return self.task.row_gains()

    def write_weighted_jacobian(self, robot: RobotModel, out: np.ndarray) -> None:
        np.multiply(self.task.jacobian(robot), self.task.row_scales()[:, None], out=out)

    def write_pd_terms(self, robot: RobotModel, *terms: np.ndarray) -> None:
        self.task.write_pd_terms(robot, *terms)


class _NoJacobian(_SelfWeighted):
    write_weighted_jacobian = Task.write_weighted_jacobian


def test_jacobians_weighted_in_one_product_equal_the_tasks_own_weighting(robot, random_state, stand_command) -> None:
    """The stack's one weighting product of the tasks' Jacobians gives bit for bit the objective of tasks that
    weight their rows themselves (every other task so, both paths in one stack), over a swing tick, a weight
    change of the posture task and a double-support tick."""
    tasks = build_tasks(WbcConfig(), robot)
    mixed = [_SelfWeighted(task) if i % 2 else task for i, task in enumerate(tasks)]
    stacks = (TaskStack(tasks, robot.nv), TaskStack(mixed, robot.nv))
    q, v = random_state(5)
    robot.update(q, v, tuple(fid for task in tasks for fid in task.frames))
    assert all(task.jacobian(robot) is not None for task in tasks)  # after the update that caches the tasks' frames
    swing = replace(stand_command(in_contact=(False, True), loads=(0.0, 1.0)), swing_weight_scale=(3.0, 1.0))
    for tick, cmd in enumerate((swing, swing, stand_command())):
        if tick == 1:
            tasks[-2].weight = 0.3  # the posture task, in the self-weighted half
        for task in tasks:
            task.apply_command(cmd)
        (h, g), (h_mixed, g_mixed) = ((np.zeros((robot.nv, robot.nv)), np.zeros(robot.nv)) for _ in stacks)
        stacks[0].write_objective(robot, h, g)
        stacks[1].write_objective(robot, h_mixed, g_mixed)
        np.testing.assert_array_equal(h, h_mixed)
        np.testing.assert_array_equal(g, g_mixed)


def test_a_task_without_a_jacobian_or_weighted_rows_is_refused(robot) -> None:
    task = _NoJacobian(build_tasks(WbcConfig(), robot)[0])
    with pytest.raises(NotImplementedError, match="neither jacobian nor write_weighted_jacobian"):
        task.write_weighted_jacobian(robot, np.zeros((task.dim, robot.nv)))
