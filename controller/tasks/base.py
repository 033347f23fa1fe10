"""Base class of the whole-body QP tasks.

A task is a weighted least-squares term on the generalized acceleration ``v_dot``:

    cost = || sqrt(W) (A v_dot - b) ||^2,    b = ff + Kp e + Kd (v_ref - A v) - J_dot v,

with ``A`` the task Jacobian, ``W`` its per-row weights and ``b`` the desired task acceleration (feed-forward
``ff``, PD feedback on the error ``e`` and on the velocity error, minus the drift ``J_dot v``). A task gives
its Jacobian ``A`` (or writes its weighted rows itself) and writes the terms of ``b`` into preallocated blocks;
the stacked assembly
(:class:`~controller.tasks.stack.TaskStack`) evaluates ``b`` for all rows at once and forms the objective
``H = A^T W A``, ``g = -A^T W b`` (the factor 2 of the gradient of the cost is dropped consistently).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np

from controller.jit import kernel
from controller.robot_model import RobotModel
from controller.tasks.stack import TaskStack

if TYPE_CHECKING:
    from controller.wbc import WbcCommand


class InvalidTaskParameter(ValueError):
    """Raised when a task is built with a negative weight or gain."""


class Task(ABC):
    """Acceleration-level least-squares task.

    Args:
        weight: cost weight [1/(task unit)^2]; must be >= 0.
    """

    frames: tuple[int, ...] = ()
    """Frame ids whose Jacobian and drift the task reads (``RobotModel.update(extra_frames=...)``)."""

    def __init__(self, weight: float) -> None:
        if not weight >= 0.0:  # refuses NaN too
            raise InvalidTaskParameter(f"weight must be >= 0, got {weight}")
        self.weight = float(weight)

    @property
    @abstractmethod
    def dim(self) -> int:
        """Number of task rows."""

    def jacobian(self, robot: RobotModel) -> np.ndarray | None:
        """The task Jacobian A (dim, nv) at the robot's state, unweighted; None (the default) when the task only
        implements :meth:`write_weighted_jacobian`.

        The assembly copies the Jacobians of all tasks into one matrix and applies all row scales with one
        product (the products of :meth:`write_weighted_jacobian`, at once)."""
        return None

    def write_weighted_jacobian(self, robot: RobotModel, out: np.ndarray) -> None:
        """Write the weighted Jacobian sqrt(W) A into the preallocated block ``out`` (dim, nv) (default:
        :meth:`jacobian` times :meth:`row_scales`; a task without :meth:`jacobian` overrides this)."""
        jacobian = self.jacobian(robot)
        if jacobian is None:
            raise NotImplementedError(f"{type(self).__name__} defines neither jacobian nor write_weighted_jacobian")
        np.multiply(jacobian, self.row_scales()[:, None], out=out)

    @abstractmethod
    def write_pd_terms(
        self,
        robot: RobotModel,
        feedforward: np.ndarray,
        error: np.ndarray,
        velocity_reference: np.ndarray,
        drift: np.ndarray,
    ) -> None:
        """Write the terms of b = ff + kp e + kd (v_ref - A v) - J_dot v into preallocated (dim,) blocks.

        The gains are those of :meth:`row_gains`; A v comes from one product of the stacked Jacobian.
        Blocks a task does not write keep their values (zero)."""

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-row (kp, kd) of the PD form of the target (read once, at assembly allocation)."""
        return np.zeros(self.dim), np.zeros(self.dim)

    def apply_command(self, cmd: WbcCommand) -> None:
        """Set the task's targets from this tick's command (default: the task has no per-tick target)."""

    def is_active(self) -> bool:
        """Whether the task contributes this tick (cheap check used by the assembly)."""
        return self.weight > 0.0

    def row_scales(self) -> np.ndarray:
        """Per-row sqrt of the weight; the same array while the weights do not change (tasks with
        per-row weights override this)."""
        cached = self.__dict__.get("_row_scales")
        if cached is None or cached[0] != self.weight:
            cached = (self.weight, np.full(self.dim, np.sqrt(self.weight)))
            self.__dict__["_row_scales"] = cached
        return cached[1]

    def compute_qp_objective(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """(H, g) of the task on v_dot, H = A^T W A and g = -A^T W b, built by the controller's assembly
        (:class:`~controller.tasks.stack.TaskStack`) for this task alone. Allocates: not for the tick."""
        h, g = np.zeros((robot.nv, robot.nv)), np.zeros(robot.nv)
        TaskStack([self], robot.nv).write_objective(robot, h, g)
        return h, g


@kernel
def write_tracking_terms(feedforward_source: np.ndarray, target: np.ndarray, measured: np.ndarray,
                         velocity_source: np.ndarray, drift_source: np.ndarray, feedforward: np.ndarray,
                         error: np.ndarray, velocity_reference: np.ndarray,
                         drift: np.ndarray) -> None:  # pragma: no cover - compiled
    """The PD terms of a tracking task in one call: the leading entries of ``feedforward``, ``error``,
    ``velocity_reference`` and ``drift`` become ``feedforward_source``, ``target - measured``, ``velocity_source``
    and ``drift_source`` (each as long as its source; the other entries are left as they are). An error already
    computed is passed as ``target`` with a zero ``measured`` (x - 0 is x, bit for bit)."""
    for i in range(feedforward_source.shape[0]):
        feedforward[i] = feedforward_source[i]
    for i in range(target.shape[0]):
        error[i] = target[i] - measured[i]
    for i in range(velocity_source.shape[0]):
        velocity_reference[i] = velocity_source[i]
    for i in range(drift_source.shape[0]):
        drift[i] = drift_source[i]
