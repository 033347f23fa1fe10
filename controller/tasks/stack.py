"""Stacked assembly of the least-squares tasks: H_vv = J^T J and g_v = -J^T (sqrt(W) b).

The weighted rows of all tasks are stacked in one matrix J (rows sqrt(W_k) A_k) and the terms of their
targets b_k = ff + Kp e + Kd (v_ref - A_k v) - J_dot v in one vector each, so the targets of all rows are
evaluated at once,

    sqrt(W) b = sqrt(W) (ff - drift + Kp e + Kd v_ref) - Kd (J v),

and H_vv, g_v are one product each. The tasks' Jacobians A_k are copied into one matrix by one call and weighted,
with the targets, by one compiled kernel, sqrt(W) A (a task without :meth:`Task.jacobian` writes its weighted rows
after it). The per-row gains are read once (they are fixed after construction); the row scales are rewritten only
when a task's weights change. This is the controller's per-tick path and also what
:meth:`Task.compute_qp_objective` runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from controller.jit import kernel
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
            self._blocks.append((task, block, np.zeros((task.dim, nv)), self._a[block], terms))
            self._has_jacobian.append(type(task).jacobian is not Task.jacobian)
            row += task.dim
        self._pieces: list[np.ndarray] = [zero_rows for _, _, zero_rows, _, _ in self._blocks]
        self._self_weighted: list[tuple[Task, np.ndarray]] = []
        self._written_scales: list[np.ndarray | None] = [None] * len(self.tasks)
        self._zeroed = [False] * len(self.tasks)

    def write_objective(self, robot: RobotModel, h_vv: np.ndarray, g_v: np.ndarray) -> None:
        """Write H_vv = J^T J (nv, nv) and g_v = -J^T (sqrt(W) b) (nv,) into ``h_vv``, ``g_v``."""
        self._write_rows(robot)
        a, b, jv = self._a, self._work[0], self._work[1]
        # sqrt(W) A, and sqrt(W) b = sqrt(W) (ff - drift + kp e + kd v_ref) - kd (sqrt(W) A) v, for all rows at once
        _weigh_rows(self._jacobians, self._scales, self._feedforward, self._drift, self._kp, self._error, self._kd,
                    self._velocity_reference, a, b)
        for task, a_out in self._self_weighted:
            task.write_weighted_jacobian(robot, a_out)
        a.dot(robot.v, out=jv)  # ndarray.dot: np.matmul's bits, in less than half its time at this size
        _negative_target(jv, self._kd, b, self._negative_b)
        np.matmul(a.T, a, out=h_vv)
        self._negative_b.dot(a, out=g_v)

    def _write_rows(self, robot: RobotModel) -> None:
        """The Jacobian rows A (one copy of all tasks' Jacobians; an inactive task and one that weights its own
        rows have zero rows), the row scales and the PD terms of every task; notes the active tasks that weight
        their own rows (:attr:`_self_weighted`)."""
        zeroed, written, row_scales, pieces = self._zeroed, self._written_scales, self._scales, self._pieces
        self._self_weighted.clear()
        for i, (task, block, zero_rows, a_out, terms) in enumerate(self._blocks):
            if not task.is_active():
                pieces[i] = zero_rows  # 0 * 0 in the weighting: zero rows
                if not zeroed[i]:
                    row_scales[block] = 0.0
                    zeroed[i] = True
                    written[i] = None
                continue
            zeroed[i] = False
            scales = task.row_scales()  # the same array while the weights do not change
            if scales is not written[i]:
                row_scales[block] = scales
                written[i] = scales
            if self._has_jacobian[i]:
                pieces[i] = task.jacobian(robot)
            else:
                pieces[i] = zero_rows
                self._self_weighted.append((task, a_out))
            task.write_pd_terms(robot, *terms)
        np.concatenate(pieces, axis=0, out=self._jacobians)


@kernel
def _weigh_rows(jacobians: np.ndarray, scales: np.ndarray, feedforward: np.ndarray, drift: np.ndarray,
                kp: np.ndarray, error: np.ndarray, kd: np.ndarray, velocity_reference: np.ndarray, a: np.ndarray,
                b: np.ndarray) -> None:  # pragma: no cover - compiled
    """a = sqrt(W) A and b = sqrt(W) (ff - drift + kp e + kd v_ref), row by row (numpy's order of operations)."""
    rows, nv = jacobians.shape
    for r in range(rows):
        scale = scales[r]
        for j in range(nv):
            a[r, j] = jacobians[r, j] * scale
        b[r] = (feedforward[r] - drift[r] + kp[r] * error[r] + kd[r] * velocity_reference[r]) * scale


@kernel
def _negative_target(jv: np.ndarray, kd: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """-sqrt(W) b of the rows: kd (sqrt(W) A) v - sqrt(W) (...) (negating the difference is exact)."""
    for r in range(jv.shape[0]):
        out[r] = jv[r] * kd[r] - b[r]
