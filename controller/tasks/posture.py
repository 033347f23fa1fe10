"""Joint posture regularisation towards the stand keyframe (low weight).

    v_dot_joints = Kp (q_ref - q)_joints - Kd v_joints
"""

from __future__ import annotations

import numpy as np

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks.base import Task


class PostureTask(Task):
    """Posture task on the actuated joints (constant Jacobian [0, I]).

    Args:
        nv: velocity dimension; q_reference: reference configuration (nq,) [rad for joints].
        weight: [1/(rad/s^2)^2]; gains: kp [1/s^2], kd [1/s].
        joint_weights: (nv - 6,) per-joint weights [1/(rad/s^2)^2] replacing ``weight`` row by row (None: all
            rows ``weight``).
    """

    def __init__(self, nv: int, q_reference: np.ndarray, weight: float, gains: PdGains,
                 joint_weights: np.ndarray | None = None) -> None:
        super().__init__(weight)
        self.gains = gains
        self.q_reference = np.asarray(q_reference, float).copy()
        self._jacobian = np.zeros((nv - 6, nv))
        self._jacobian[:, 6:] = np.eye(nv - 6)
        self._joint_scales: np.ndarray | None = None
        if joint_weights is not None:
            joint_weights = np.asarray(joint_weights, dtype=float)
            if joint_weights.shape != (nv - 6,):
                raise ValueError(f"joint_weights needs shape ({nv - 6},), got {joint_weights.shape}")
            if not np.all(np.isfinite(joint_weights)) or np.any(joint_weights < 0.0):
                raise ValueError(f"joint_weights must be finite and >= 0, got {joint_weights.tolist()}")
            self._joint_scales = np.sqrt(joint_weights)

    def row_scales(self) -> np.ndarray:
        if self._joint_scales is None:
            return super().row_scales()
        return self._joint_scales

    @property
    def dim(self) -> int:
        return self._jacobian.shape[0]

    def set_target(self, q_reference: np.ndarray) -> None:
        """Reference configuration (only its joint part q[7:] is used)."""
        self.q_reference = np.asarray(q_reference, float).copy()

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        return self._jacobian

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(self.dim, self.gains.kp), np.full(self.dim, self.gains.kd)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        np.subtract(self.q_reference[7:], robot.q[7:], out=error)
