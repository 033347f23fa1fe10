"""Stacked assembly of the least-squares tasks: H_vv = J^T J and g_v = -J^T (sqrt(W) b).

The weighted rows of all tasks are stacked in one matrix J (rows sqrt(W_k) A_k) and the terms of their
targets b_k = ff + Kp e + Kd (v_ref - A_k v) - J_dot v in one vector each, so the targets of all rows are
evaluated at once,

    sqrt(W) b = sqrt(W) (ff - drift + Kp e + Kd v_ref) - Kd (J v),

and H_vv, g_v are one product each. The tasks' Jacobians A_k are copied into one matrix and weighted by one
product, sqrt(W) A (a task without :meth:`Task.jacobian` writes its weighted rows after it). The per-row gains are
read once (they are fixed after construction); the row scales, and the rows of a task with a constant Jacobian,
are rewritten only when its weights change. This is the controller's per-tick path and also what
:meth:`Task.compute_qp_objective` runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from controller.robot_model import RobotModel

if TYPE_CHECKING:
    from controller.tasks.base import Task


class TaskStack:
    """Preallocated stacked rows of a fixed list of tasks.

    Args:
        tasks: the tasks, in row order.
        nv: generalized velocity dimension.
    """

    def __init__(self, tasks: Sequence[Task], nv: int) -> None:
        from controller.tasks.base import Task  # at run time: base imports this module

        self.tasks = list(tasks)
        rows = sum(t.dim for t in self.tasks)
        self.n_rows = rows
        self._jacobians = np.zeros((rows, nv))  # A (zero rows for the inactive tasks and those without jacobian())
        self._a = np.zeros((rows, nv))  # sqrt(W) A
        self._negative_b = np.zeros(rows)  # -sqrt(W) b
        self._feedforward, self._error, self._velocity_reference, self._drift = (np.zeros(rows) for _ in range(4))
        self._scales = np.zeros(rows)
        self._scale_column = self._scales[:, None]
        self._kp = np.zeros(rows)
        self._kd = np.zeros(rows)
        self._work = (np.zeros(rows), np.zeros(rows))
        self._blocks: list[tuple[Task, slice, np.ndarray, np.ndarray, tuple[np.ndarray, ...]]] = []
        self._has_jacobian: list[bool] = []
        row = 0
        for task in self.tasks:
            block = slice(row, row + task.dim)
            self._kp[block], self._kd[block] = task.row_gains()
            terms = (self._feedforward[block], self._error[block], self._velocity_reference[block], self._drift[block])
            self._blocks.append((task, block, self._jacobians[block], self._a[block], terms))
            self._has_jacobian.append(type(task).jacobian is not Task.jacobian)
            row += task.dim
        self._written_scales: list[np.ndarray | None] = [None] * len(self.tasks)
        self._zeroed = [False] * len(self.tasks)

    def write_objective(self, robot: RobotModel, h_vv: np.ndarray, g_v: np.ndarray) -> None:
        """Write H_vv = J^T J (nv, nv) and g_v = -J^T (sqrt(W) b) (nv,) into ``h_vv``, ``g_v``."""
        self._write_rows(robot)
        # sqrt(W) b = sqrt(W) (ff - drift + kp e + kd v_ref) - kd (sqrt(W) A) v, for all rows at once
        b, work = self._work
        np.subtract(self._feedforward, self._drift, out=b)
        np.multiply(self._kp, self._error, out=work)
        b += work
        np.multiply(self._kd, self._velocity_reference, out=work)
        b += work
        b *= self._scales
        np.matmul(self._a, robot.v, out=work)
        work *= self._kd
        # -sqrt(W) b = kd (sqrt(W) A) v - sqrt(W) (...): negating the difference and the product is exact
        np.subtract(work, b, out=self._negative_b)
        np.matmul(self._a.T, self._a, out=h_vv)
        np.matmul(self._negative_b, self._a, out=g_v)

    def _write_rows(self, robot: RobotModel) -> None:
        """The weighted Jacobian rows sqrt(W) A, the row scales and the PD terms of every task (an inactive task
        has zero rows)."""
        zeroed, written, row_scales, has_jacobian = self._zeroed, self._written_scales, self._scales, self._has_jacobian
        self_weighted: list[tuple[Task, np.ndarray]] = []
        for i, (task, block, jacobian_out, a_out, terms) in enumerate(self._blocks):
            if not task.is_active():
                if not zeroed[i]:
                    jacobian_out[:] = 0.0  # 0 * 0 in the weighting product: zero rows
                    row_scales[block] = 0.0
                    zeroed[i] = True
                    written[i] = None
                continue
            zeroed[i] = False
            scales = task.row_scales()  # the same array while the weights do not change
            constant = task.constant_jacobian
            if not has_jacobian[i]:
                self_weighted.append((task, a_out))
            elif not constant:
                np.copyto(jacobian_out, task.jacobian(robot))
            if scales is not written[i]:
                row_scales[block] = scales
                written[i] = scales
                if constant and has_jacobian[i]:
                    np.copyto(jacobian_out, task.jacobian(robot))
            task.write_pd_terms(robot, *terms)
        # sqrt(W) A: the products of Task.write_weighted_jacobian, for all rows at once
        np.multiply(self._jacobians, self._scale_column, out=self._a)
        for task, a_out in self_weighted:
            task.write_weighted_jacobian(robot, a_out)
