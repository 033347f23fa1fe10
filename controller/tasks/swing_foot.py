"""Sole pose task (swing foot position + orientation; for point feet also the stance sole orientation).

    J_sole v_dot + J_sole_dot v = [a_ref + Kp_p (p_ref - p) + Kd_p (v_ref - v);
                                   Kp_R log3(R_ref R^T) - Kd_R w]
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks.base import InvalidTaskParameter, Task, write_tracking_terms

if TYPE_CHECKING:
    from controller.wbc import WbcCommand

_ZERO6 = np.zeros(6)


class SolePoseTask(Task):
    """6-D sole task in LOCAL_WORLD_ALIGNED, active while the foot swings.

    Args:
        sole_index: 0 left, 1 right.
        position_weight: [1/(m/s^2)^2]; orientation_weight: [1/(rad/s^2)^2] (the swing weights).
        position_gains, orientation_gains: PD gains.
        stance_orientation: keep the sole's orientation task (position weight 0) while the foot is in
            contact: a point foot can rotate about its contact.
    """

    def __init__(
        self,
        sole_index: int,
        position_weight: float,
        orientation_weight: float,
        position_gains: PdGains,
        orientation_gains: PdGains,
        stance_orientation: bool = False,
    ) -> None:
        for name, value in (("position_weight", position_weight), ("orientation_weight", orientation_weight)):
            if not value >= 0.0:  # refuses NaN too
                raise InvalidTaskParameter(f"{name} must be >= 0, got {value}")
        super().__init__(max(position_weight, orientation_weight))
        self.sole_index = sole_index
        self.swing_weights = (float(position_weight), float(orientation_weight))
        self.position_weight, self.orientation_weight = self.swing_weights
        self.position_gains = position_gains
        self.orientation_gains = orientation_gains
        self.stance_orientation = stance_orientation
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

    def apply_command(self, cmd: WbcCommand) -> None:
        """Swing foot: active with the swing weights times the lift-off blend ``swing_weight_scale``; stance foot:
        inactive, or orientation only (``stance_orientation``)."""
        k = self.sole_index
        self.position, self.velocity = cmd.sole_positions[k], cmd.sole_velocities[k]
        self.acceleration, self.rotation = cmd.sole_accelerations[k], cmd.sole_rotations[k]
        position_weight, orientation_weight = self.swing_weights
        if not cmd.in_contact[k]:
            self.active = True
            scale = cmd.swing_weight_scale[k]
            self.position_weight, self.orientation_weight = position_weight * scale, orientation_weight * scale
        elif self.stance_orientation:
            self.active = True
            self.position_weight = 0.0
            self.orientation_weight = orientation_weight
        else:
            self.active = False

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

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        return robot.sole_jacobian(self.sole_index)

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        gp, gr = self.position_gains, self.orientation_gains
        return np.repeat([gp.kp, gr.kp], 3), np.repeat([gp.kd, gr.kd], 3)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        # angular feed-forward and velocity reference are zero
        k = self.sole_index
        write_tracking_terms(self.acceleration, self.position, robot.sole_translation(k), self.rotation,
                             robot.sole_rotation(k), self.velocity, robot.sole_drift(k), feedforward, error,
                             velocity_reference, drift)
