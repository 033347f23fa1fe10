"""Centre-of-mass task: feed-forward acceleration plus PD feedback.

    J_com v_dot + J_com_dot v = c_ddot_ref + Kp (c_ref - c) + Kd (c_dot_ref - c_dot)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks.base import NO_ROTATION, Task, write_tracking_terms

if TYPE_CHECKING:
    from controller.wbc import WbcCommand


class CoMTask(Task):
    """CoM position task (3 rows, world axes).

    Args:
        weight: [1/(m/s^2)^2].
        gains: kp [1/s^2], kd [1/s].
    """

    def __init__(self, weight: float, gains: PdGains) -> None:
        super().__init__(weight)
        self.gains = gains
        self.position = np.zeros(3)
        self.velocity = np.zeros(3)
        self.acceleration = np.zeros(3)

    @property
    def dim(self) -> int:
        return 3

    def set_target(self, position: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> None:
        """Desired CoM position [m], velocity [m/s] and acceleration [m/s^2] (world)."""
        self.position = np.asarray(position, float)
        self.velocity = np.asarray(velocity, float)
        self.acceleration = np.asarray(acceleration, float)

    def apply_command(self, cmd: WbcCommand) -> None:
        self.set_target(cmd.com_position, cmd.com_velocity, cmd.com_acceleration)

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        return robot.com_jacobian

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(3, self.gains.kp), np.full(3, self.gains.kd)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        write_tracking_terms(self.acceleration, self.position, robot.com_pos, NO_ROTATION, NO_ROTATION, self.velocity,
                             robot.com_drift, feedforward, error, velocity_reference, drift)
