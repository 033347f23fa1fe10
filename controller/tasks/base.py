"""Base class of the whole-body QP tasks.

A task is a weighted least-squares term on the generalized acceleration ``v_dot``:

    cost = weight * || A v_dot - b ||^2,

where ``A`` is the task Jacobian and ``b`` the desired task acceleration minus the drift
``J_dot v``. Its QP objective contribution is ``H = 2 w A^T A`` and ``g = -2 w A^T b``
(the factor 2 is dropped consistently: ``H = w A^T A``, ``g = -w A^T b``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from controller.robot_model import RobotModel


class InvalidTaskParameter(ValueError):
    """Raised when a task is built with a negative weight or gain."""


class Task(ABC):
    """Acceleration-level task.

    Args:
        weight: cost weight [1/(task unit)^2]; must be >= 0.
    """

    def __init__(self, weight: float) -> None:
        if weight < 0.0:
            raise InvalidTaskParameter(f"weight must be >= 0, got {weight}")
        self.weight = float(weight)

    @property
    @abstractmethod
    def dim(self) -> int:
        """Number of task rows."""

    @abstractmethod
    def compute_error(self, robot: RobotModel) -> np.ndarray:
        """Task-space error (target minus current), in the task's position unit."""

    @abstractmethod
    def compute_jacobian(self, robot: RobotModel) -> np.ndarray:
        """Task Jacobian (dim, nv)."""

    @abstractmethod
    def compute_target_acceleration(self, robot: RobotModel) -> np.ndarray:
        """Right-hand side b: desired task acceleration (feed-forward + PD) minus drift J_dot v."""

    constant_jacobian: bool = False
    """True when the Jacobian never changes: the assembly writes its weighted rows only when the
    row weights change (per tick only the target is written)."""

    def write_weighted_jacobian(self, robot: RobotModel, out: np.ndarray) -> None:
        """Write the weighted Jacobian sqrt(W) A into the preallocated block ``out`` (dim, nv)."""
        np.multiply(self.compute_jacobian(robot), self.row_scales()[:, None], out=out)

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-row (kp, kd) of the PD form of the target (see :meth:`write_pd_terms`); zeros for a task
        that writes its whole target as feed-forward (the default)."""
        return np.zeros(self.dim), np.zeros(self.dim)

    def write_pd_terms(
        self,
        robot: RobotModel,
        feedforward: np.ndarray,
        error: np.ndarray,
        velocity_reference: np.ndarray,
        drift: np.ndarray,
    ) -> None:
        """Write the terms of b = ff + kp e + kd (v_ref - A v) - J_dot v into preallocated (dim,) blocks.

        The assembly stacks these terms of all tasks and evaluates b for every row at once (with A v
        from one product of the stacked Jacobian). Blocks a task does not write stay zero. The
        default writes the whole target as feed-forward (:meth:`row_gains` zero)."""
        feedforward[:] = self.compute_target_acceleration(robot)

    def uniform_scale(self) -> float:
        """sqrt(weight), the row scale of a task whose rows share one weight."""
        return math.sqrt(self.weight)

    def residual(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) of the residual A v_dot - b (unweighted)."""
        return self.compute_jacobian(robot), self.compute_target_acceleration(robot)

    def is_active(self) -> bool:
        """Whether the task contributes this tick (cheap check used by the assembly)."""
        return self.weight > 0.0

    def row_scales(self) -> np.ndarray:
        """Per-row sqrt of the weight (tasks with per-row weights override this)."""
        cached = self.__dict__.get("_row_scales")
        if cached is None or cached[0] != self.weight:
            cached = (self.weight, np.full(self.dim, np.sqrt(self.weight)))
            self.__dict__["_row_scales"] = cached
        return cached[1]

    def compute_qp_objective(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """(H, g) contribution of the task on v_dot: H = A^T W A, g = -A^T W b."""
        a, b = self.residual(robot)
        w = self.row_scales() ** 2
        wa = a * w[:, None]
        return a.T @ wa, -(wa.T @ b)
