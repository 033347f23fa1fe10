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

import math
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


NO_ROTATION = np.zeros((0, 0))
"""The rotations of :func:`write_tracking_terms` for a task without an orientation error."""
NO_POSITION = np.zeros(0)
"""The positions of :func:`write_tracking_terms` for a task without a position error."""
SMALL_ROTATION_ANGLE = 1.0e-5
"""Below this angle [rad] the rotation error uses theta / (2 sin theta) ~ (1 + theta^2 / 6) / 2 (its next term is
theta^4 7 / 720, under 1e-22)."""
NEAR_PI_ANGLE = 1.0e-2
"""Within this of pi [rad] the rotation error's axis comes from the symmetric part of the rotation, where the
antisymmetric part (2 sin theta axis) is too small to give it."""


@kernel
def write_tracking_terms(feedforward_source: np.ndarray, position_target: np.ndarray, position: np.ndarray,
                         rotation_target: np.ndarray, rotation: np.ndarray, velocity_source: np.ndarray,
                         drift_source: np.ndarray, feedforward: np.ndarray, error: np.ndarray,
                         velocity_reference: np.ndarray, drift: np.ndarray) -> None:  # pragma: no cover - compiled
    """The PD terms of a tracking task in one call. The error is [position_target - position; log3(R_target
    R^T)] (either part absent: :data:`NO_POSITION`, :data:`NO_ROTATION`); the leading entries of
    ``feedforward``, ``velocity_reference`` and ``drift`` become ``feedforward_source``, ``velocity_source`` and
    ``drift_source`` (each as long as its source; the other entries are left as they are)."""
    for i in range(feedforward_source.shape[0]):
        feedforward[i] = feedforward_source[i]
    n_position = position_target.shape[0]
    for i in range(n_position):
        error[i] = position_target[i] - position[i]
    if rotation_target.shape[0] == 3:
        _rotation_error(rotation_target, rotation, error, n_position)
    for i in range(velocity_source.shape[0]):
        velocity_reference[i] = velocity_source[i]
    for i in range(drift_source.shape[0]):
        drift[i] = drift_source[i]


@kernel
def _rotation_error(target: np.ndarray, rotation: np.ndarray, error: np.ndarray,
                    start: int) -> None:  # pragma: no cover - compiled
    """error[start:start + 3] = log3(target rotation^T), the rotation vector theta * axis in [0, pi] (world
    axes); theta = atan2(sin, cos) is accurate at every angle."""
    # m = target rotation^T, a tuple of its rows (no array allocated on the tick's path)
    m = ((_row_dot(target, 0, rotation, 0), _row_dot(target, 0, rotation, 1), _row_dot(target, 0, rotation, 2)),
         (_row_dot(target, 1, rotation, 0), _row_dot(target, 1, rotation, 1), _row_dot(target, 1, rotation, 2)),
         (_row_dot(target, 2, rotation, 0), _row_dot(target, 2, rotation, 1), _row_dot(target, 2, rotation, 2)))
    vee_x, vee_y, vee_z = m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]  # 2 sin(theta) axis
    cos_theta = 0.5 * (m[0][0] + m[1][1] + m[2][2] - 1.0)
    sin_theta = 0.5 * math.sqrt(vee_x * vee_x + vee_y * vee_y + vee_z * vee_z)
    theta = math.atan2(sin_theta, cos_theta)
    if theta < SMALL_ROTATION_ANGLE:
        half = 0.5 * (1.0 + theta * theta / 6.0)
        error[start], error[start + 1], error[start + 2] = half * vee_x, half * vee_y, half * vee_z
    elif theta < math.pi - NEAR_PI_ANGLE:
        half = 0.5 * theta / sin_theta
        error[start], error[start + 1], error[start + 2] = half * vee_x, half * vee_y, half * vee_z
    else:
        # (m + m^T) / 2 = cos(theta) I + (1 - cos(theta)) a a^T: the axis from its largest diagonal entry
        k = 0
        for i in range(1, 3):
            if m[i][i] > m[k][k]:
                k = i
        one_minus_cos = 1.0 - cos_theta
        axis = np.empty(3)
        axis[k] = math.sqrt(max((m[k][k] - cos_theta) / one_minus_cos, 0.0))
        for i in range(3):
            if i != k:
                axis[i] = (m[i][k] + m[k][i]) / (2.0 * one_minus_cos * axis[k])
        if axis[0] * vee_x + axis[1] * vee_y + axis[2] * vee_z < 0.0:  # the sign of sin(theta) axis
            theta = -theta
        for i in range(3):
            error[start + i] = theta * axis[i]


@kernel
def _row_dot(a: np.ndarray, i: int, b: np.ndarray, j: int) -> float:  # pragma: no cover - compiled
    """Row ``i`` of ``a`` times row ``j`` of ``b`` (3 entries, summed left to right): entry (i, j) of a b^T."""
    return a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]
