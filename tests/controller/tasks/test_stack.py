"""TaskStack, the controller's per-tick assembly: the stacked objective is the sum of the tasks' objectives,
tick after tick, through activation changes and weight changes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from controller.config import WbcConfig
from controller.tasks import TaskStack, build_tasks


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
            posture.weight = 0.2  # a constant-Jacobian task: its rows are rewritten only on a weight change
        for task in tasks:
            task.apply_command(cmd)
        stack.write_objective(robot, h, g)
        expected_h, expected_g = _sum_of_objectives(tasks, robot)
        for actual, expected in ((h, expected_h), (g, expected_g)):
            scale = np.abs(expected).max()
            np.testing.assert_allclose(actual, expected, atol=1e-15 * scale)  # measured 2e-16 of the largest entry
    assert not tasks[3].is_active() and not tasks[4].is_active()
