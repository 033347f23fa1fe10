"""Sole pose task (swing foot position + orientation; for point feet also the stance sole orientation).

    J_sole v_dot + J_sole_dot v = [a_ref + Kp_p (p_ref - p) + Kd_p (v_ref - v);
                                   Kp_R log3(R_ref R^T) - Kd_R w]
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks.base import Task


_ZERO6 = np.zeros(6)


class SolePoseTask(Task):
    """6-D sole task in LOCAL_WORLD_ALIGNED.

    Args:
        sole_index: 0 left, 1 right.
        position_weight: [1/(m/s^2)^2]; orientation_weight: [1/(rad/s^2)^2].
        position_gains, orientation_gains: PD gains.
    """

    def __init__(
        self,
        sole_index: int,
        position_weight: float,
        orientation_weight: float,
        position_gains: PdGains,
        orientation_gains: PdGains,
    ) -> None:
        super().__init__(max(position_weight, orientation_weight))
        if orientation_weight < 0.0:
            raise ValueError("orientation_weight must be >= 0")
        self.sole_index = sole_index
        self.position_weight = float(position_weight)
        self.orientation_weight = float(orientation_weight)
        self.position_gains = position_gains
        self.orientation_gains = orientation_gains
        self.position = np.zeros(3)
        self.velocity = np.zeros(3)
        self.acceleration = np.zeros(3)
        self.rotation = np.eye(3)
        self.active = False
        self._scale_key: tuple[float, float] | None = None
        self._scales = _ZERO6

    @property
    def dim(self) -> int:
        return 6

    def set_target(
        self, position: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray, rotation: np.ndarray
    ) -> None:
        """Desired sole position [m], velocity [m/s], acceleration [m/s^2] and rotation (world)."""
        self.position, self.velocity, self.acceleration, self.rotation = position, velocity, acceleration, rotation

    def set_weights(self, position_weight: float, orientation_weight: float) -> None:
        """Change the row weights (e.g. swing vs point-foot stance use)."""
        self.position_weight, self.orientation_weight = position_weight, orientation_weight

    def is_active(self) -> bool:
        return self.active and (self.position_weight > 0.0 or self.orientation_weight > 0.0)

    def row_scales(self) -> np.ndarray:
        if not self.active:
            return _ZERO6
        key = (self.position_weight, self.orientation_weight)
        if key != self._scale_key:
            self._scale_key = key
            self._scales = np.repeat(np.sqrt([self.position_weight, self.orientation_weight]), 3)
        return self._scales

    def compute_error(self, robot: RobotModel) -> np.ndarray:
        placement = robot.sole_placement(self.sole_index)
        return np.concatenate(
            (self.position - placement.translation, pin.log3(self.rotation @ placement.rotation.T))
        )

    def compute_jacobian(self, robot: RobotModel) -> np.ndarray:
        return robot.sole_jacobian(self.sole_index)

    def write_weighted_jacobian(self, robot: RobotModel, out: np.ndarray) -> None:
        jac = robot.sole_jacobian(self.sole_index)
        np.multiply(jac, self.row_scales()[:, None], out=out)

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        gp, gr = self.position_gains, self.orientation_gains
        return np.repeat([gp.kp, gr.kp], 3), np.repeat([gp.kd, gr.kd], 3)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        # angular feed-forward and velocity reference are zero
        k = self.sole_index
        feedforward[:3] = self.acceleration
        np.subtract(self.position, robot.sole_translation(k), out=error[:3])
        error[3:] = pin.log3(self.rotation @ robot.sole_rotation(k).T)
        velocity_reference[:3] = self.velocity
        drift[:] = robot.sole_drift(k)

    def compute_target_acceleration(self, robot: RobotModel) -> np.ndarray:
        error = self.compute_error(robot)
        vel = robot.sole_velocity(self.sole_index)
        gp, gr = self.position_gains, self.orientation_gains
        lin = self.acceleration + gp.kp * error[:3] + gp.kd * (self.velocity - vel[:3])
        ang = gr.kp * error[3:] - gr.kd * vel[3:]
        return np.concatenate((lin, ang)) - robot.sole_drift(self.sole_index)
