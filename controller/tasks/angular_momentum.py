"""Centroidal angular-momentum task: the whole body realises the planner's flywheel (the hip strategy).

    A_g,ang v_dot + A_g,ang_dot v = L_dot_ref + K (L_ref - L)        [N m]

with A_g,ang the angular rows of the centroidal momentum matrix (L = A_g,ang v about the CoM, world axes), the
drift A_g,ang_dot v from the robot model's zero-acceleration pass (``RobotModel.centroidal_angular_drift``), and
the planned momentum L_ref and its rate L_dot_ref of the command (the IPF flywheel's I theta_dot and I theta_ddot). The task
is active only while the command carries a planned momentum: with the hip strategy off (and with the LIP and
standing references) no angular-momentum task acts on the body. Of a planned momentum, only the rows of the
command's ``angular_momentum_axes`` are tracked (the others are weighted zero that tick).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from controller.reference import ALL_AXES
from controller.robot_model import RobotModel
from controller.tasks.base import InvalidTaskParameter, Task

if TYPE_CHECKING:
    from controller.wbc import WbcCommand


class CentroidalAngularMomentumTask(Task):
    """Tracks a planned centroidal angular momentum and its rate (3 rows, world axes).

    Args:
        weight: [1/(N m)^2].
        gain: K, the momentum feedback rate [1/s] (>= 0).
        axes: share of the weight on the x, y and z rows [-] (each >= 0).
    """

    def __init__(self, weight: float, gain: float, axes: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> None:
        super().__init__(weight)
        if not gain >= 0.0:
            raise InvalidTaskParameter(f"gain must be >= 0, got {gain}")
        if len(axes) != 3 or not all(share >= 0.0 for share in axes):
            raise InvalidTaskParameter(f"axes must be three shares >= 0, got {axes}")
        self.axes = tuple(float(share) for share in axes)
        self.gain = float(gain)
        self.momentum_reference = np.zeros(3)
        self.rate_reference = np.zeros(3)
        self.planned = False
        self.tracked_axes: tuple[bool, bool, bool] = ALL_AXES

    @property
    def dim(self) -> int:
        return 3

    def set_target(self, momentum: np.ndarray, rate: np.ndarray,
                   axes: tuple[bool, bool, bool] = ALL_AXES) -> None:
        """Planned angular momentum about the CoM [N m s] and its rate [N m] (world axes), tracked on ``axes``."""
        self.momentum_reference = np.asarray(momentum, dtype=float)
        self.rate_reference = np.asarray(rate, dtype=float)
        self.tracked_axes = axes
        self.planned = True

    def apply_command(self, cmd: WbcCommand) -> None:
        if cmd.angular_momentum is None:
            self.planned = False
        else:
            self.set_target(cmd.angular_momentum, cmd.angular_momentum_rate, cmd.angular_momentum_axes)

    def is_active(self) -> bool:
        """A weight and a planned momentum (the command's ``angular_momentum`` is not None)."""
        return self.planned and self.weight > 0.0

    def row_scales(self) -> np.ndarray:
        """sqrt(weight * share) per tracked row, 0 on the others; the same array while the weight and the tracked
        axes do not change."""
        key = (self.weight, self.tracked_axes)
        cached = self.__dict__.get("_axis_scales")
        if cached is None or cached[0] != key:
            shares = np.asarray(self.axes) * np.asarray(self.tracked_axes, dtype=float)
            cached = (key, np.sqrt(self.weight * shares))
            self.__dict__["_axis_scales"] = cached
        return cached[1]

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        return robot.centroidal_map[3:]

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(3), np.full(3, self.gain)  # b = L_dot_ref + K (L_ref - A v) - drift

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        feedforward[:] = self.rate_reference
        velocity_reference[:] = self.momentum_reference
        drift[:] = robot.centroidal_angular_drift()
