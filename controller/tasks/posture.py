"""Joint posture regularisation towards the stand keyframe (low weight).

    v_dot_joints = Kp (q_ref - q)_joints - Kd v_joints
"""

from __future__ import annotations

import numpy as np

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks.base import Task


class PostureTask(Task):
    """Posture task on the actuated joints.

    Args:
        nv: velocity dimension; q_reference: reference configuration (nq,) [rad for joints].
        weight: [1/(rad/s^2)^2]; gains: kp [1/s^2], kd [1/s].
    """

    def __init__(self, nv: int, q_reference: np.ndarray, weight: float, gains: PdGains) -> None:
        super().__init__(weight)
        self.gains = gains
        self.q_reference = np.asarray(q_reference, float).copy()
        self._jacobian = np.zeros((nv - 6, nv))
        self._jacobian[:, 6:] = np.eye(nv - 6)

    constant_jacobian = True

    @property
    def dim(self) -> int:
        return self._jacobian.shape[0]

    def set_target(self, q_reference: np.ndarray) -> None:
        """Reference configuration (only its joint part q[7:] is used)."""
        self.q_reference = np.asarray(q_reference, float).copy()

    def compute_error(self, robot: RobotModel) -> np.ndarray:
        return self.q_reference[7:] - robot.q[7:]

    def compute_jacobian(self, robot: RobotModel) -> np.ndarray:
        return self._jacobian

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(self.dim, self.gains.kp), np.full(self.dim, self.gains.kd)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        np.subtract(self.q_reference[7:], robot.q[7:], out=error)

    def compute_target_acceleration(self, robot: RobotModel) -> np.ndarray:
        return self.gains.kp * self.compute_error(robot) - self.gains.kd * robot.v[6:]
