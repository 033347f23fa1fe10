"""Arm swing task: the arms turn with the planner's flywheel, adding their inertia to the upper body's.

Each listed shoulder joint follows the body angles (theta_r, theta_p) of the command,

    q_j,ref = q_j,0 + k_j,p theta_p + k_j,r+ max(theta_r, 0) + k_j,r- min(theta_r, 0),

with its rate and acceleration, as a joint-space PD task (constant Jacobian: the joint's row of the identity).
With the sagittal shoulder joints on the pitch and the lateral ones on the roll, the arms swing the way the
torso turns: the angular momentum of the flywheel is the torso's and the arms' (humans windmill their arms).
A roll turns one arm only, the one that lifts away from the body (the other one would hit the torso): the
ratios of each sign are separate. With the hip strategy off the body angles stay zero and the arms at q_0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks.base import Task

if TYPE_CHECKING:
    from controller.wbc import WbcCommand


@dataclass(frozen=True)
class ArmSwingJoint:
    """How one shoulder joint follows the body angles.

    Attributes:
        velocity_index: the joint's index in v (6 + actuated index).
        pitch_ratio: joint angle per body pitch [rad/rad].
        roll_ratio_positive, roll_ratio_negative: joint angle per positive / negative body roll [rad/rad].
    """

    velocity_index: int
    pitch_ratio: float
    roll_ratio_positive: float = 0.0
    roll_ratio_negative: float = 0.0

    def ratios(self, roll: float) -> tuple[float, float]:
        """(roll ratio for this sign of the roll, pitch ratio)."""
        return (self.roll_ratio_positive if roll >= 0.0 else self.roll_ratio_negative), self.pitch_ratio


class ArmSwingTask(Task):
    """Shoulder joints following the body angles (one row per joint).

    Args:
        nv: velocity dimension; q_reference: the configuration whose joint angles are q_0 (nq,).
        joints: the shoulder joints and their ratios.
        weight: [1/(rad/s^2)^2]; gains: kp [1/s^2], kd [1/s].
    """

    def __init__(self, nv: int, q_reference: np.ndarray, joints: tuple[ArmSwingJoint, ...], weight: float,
                 gains: PdGains) -> None:
        super().__init__(weight)
        self.joints = tuple(joints)
        self.gains = gains
        self._rest = np.array([float(q_reference[joint.velocity_index + 1]) for joint in self.joints])
        self._jacobian = np.zeros((len(self.joints), nv))
        for row, joint in enumerate(self.joints):
            self._jacobian[row, joint.velocity_index] = 1.0
        self.position = self._rest.copy()
        self.velocity = np.zeros(len(self.joints))
        self.acceleration = np.zeros(len(self.joints))

    @property
    def dim(self) -> int:
        return len(self.joints)

    def set_body_angles(self, rpy: np.ndarray, rate: np.ndarray, acceleration: np.ndarray) -> None:
        """Joint targets of the body roll and pitch [rad], their rates [rad/s] and accelerations [rad/s^2]."""
        for row, joint in enumerate(self.joints):
            roll_ratio, pitch_ratio = joint.ratios(float(rpy[0]))
            self.position[row] = self._rest[row] + roll_ratio * rpy[0] + pitch_ratio * rpy[1]
            self.velocity[row] = roll_ratio * rate[0] + pitch_ratio * rate[1]
            self.acceleration[row] = roll_ratio * acceleration[0] + pitch_ratio * acceleration[1]

    def apply_command(self, cmd: WbcCommand) -> None:
        self.set_body_angles(cmd.body_rpy, cmd.body_rpy_rate, cmd.body_rpy_acceleration)

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        return self._jacobian

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(self.dim, self.gains.kp), np.full(self.dim, self.gains.kd)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        feedforward[:] = self.acceleration
        for row, joint in enumerate(self.joints):
            error[row] = self.position[row] - robot.q[joint.velocity_index + 1]
        velocity_reference[:] = self.velocity
