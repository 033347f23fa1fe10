"""Body orientation task (pelvis or torso): roll/pitch references with feed-forward, yaw held.

    J_w v_dot + J_w_dot v = w_dot_ref + Kp log3(R_ref R^T) + Kd (w_ref - w)

all in world axes. The planner's hip strategy (upper-body rotation theta_r, theta_p and their
rates/accelerations) enters through (R_ref, w_ref, w_dot_ref), see :func:`rpy_reference`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from controller.config import PdGains
from controller.jit import kernel
from controller.robot_model import RobotModel
from controller.tasks.base import NO_POSITION, Task, write_tracking_terms

if TYPE_CHECKING:
    from controller.wbc import WbcCommand

_ROTATION_ENTRIES = 9
"""Entries of the rotation in a reference array of :func:`rpy_reference_into` (then omega, then omega_dot)."""
_OMEGA_END = _ROTATION_ENTRIES + 3
_REFERENCE_ENTRIES = _OMEGA_END + 3


def rpy_reference(
    rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation, world angular velocity and acceleration of R = Rz(yaw) Ry(pitch) Rx(roll).

    Args:
        rpy: (roll, pitch, yaw) [rad]; rpy_rate [rad/s]; rpy_acc [rad/s^2].

    Returns:
        (R, omega, omega_dot) with omega = yaw_dot e_z + pitch_dot a_p + roll_dot a_r, the pitch axis
        a_p = Rz e_y and the roll axis a_r = Rz Ry e_x, and omega_dot its time derivative (da_p/dt = w_yaw x a_p,
        da_r/dt = (w_yaw + w_pitch) x a_r), see :func:`rpy_reference_into`. Allocates: not for the tick.
    """
    values = np.empty(_REFERENCE_ENTRIES)
    rpy_reference_into(np.asarray(rpy, float), np.asarray(rpy_rate, float), np.asarray(rpy_acc, float), False,
                       values)
    return values[:_ROTATION_ENTRIES].reshape(3, 3), values[_ROTATION_ENTRIES:_OMEGA_END], values[_OMEGA_END:]


@kernel
def rpy_reference_into(rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray, level: bool,
                       out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Write :func:`rpy_reference` of the body angles, rates and accelerations into ``out`` (15,): the rotation
    row by row, then omega, then omega_dot. ``level``: of the angles only the yaw, its rate and acceleration (roll
    and pitch 0)."""
    yaw, yaw_d, yaw_dd = rpy[2], rpy_rate[2], rpy_acc[2]
    roll = pitch = roll_d = pitch_d = roll_dd = pitch_dd = 0.0
    if not level:
        roll, pitch, roll_d, pitch_d, roll_dd, pitch_dd = rpy[0], rpy[1], rpy_rate[0], rpy_rate[1], rpy_acc[0], rpy_acc[1]
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw),
                              math.sin(yaw))
    pitch_axis_x, pitch_axis_y = -sy, cy  # a_p = (-sy, cy, 0)
    roll_axis_x, roll_axis_y, roll_axis_z = cy * cp, sy * cp, -sp
    # w_yaw + w_pitch, and its cross product with the roll axis
    ux, uy, uz = pitch_d * pitch_axis_x, pitch_d * pitch_axis_y, yaw_d
    u_cross_roll_x = uy * roll_axis_z - uz * roll_axis_y
    u_cross_roll_y = uz * roll_axis_x - ux * roll_axis_z
    u_cross_roll_z = ux * roll_axis_y - uy * roll_axis_x
    yaw_cross_pitch_x, yaw_cross_pitch_y = -yaw_d * cy, -yaw_d * sy  # (yaw_d e_z) x a_p, z = 0
    out[0], out[1], out[2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    out[3], out[4], out[5] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    out[6], out[7], out[8] = -sp, cp * sr, cp * cr
    out[9], out[10], out[11] = ux + roll_d * roll_axis_x, uy + roll_d * roll_axis_y, uz + roll_d * roll_axis_z
    out[12] = pitch_dd * pitch_axis_x + pitch_d * yaw_cross_pitch_x + roll_dd * roll_axis_x + roll_d * u_cross_roll_x
    out[13] = pitch_dd * pitch_axis_y + pitch_d * yaw_cross_pitch_y + roll_dd * roll_axis_y + roll_d * u_cross_roll_y
    out[14] = roll_dd * roll_axis_z + roll_d * u_cross_roll_z + yaw_dd  # a_p and (yaw_d e_z) x a_p have no z


class BodyOrientationTask(Task):
    """Orientation of a body frame (3 rows, world axes).

    Args:
        frame_id: Pinocchio frame index (pass it to ``RobotModel.update(extra_frames=...)``).
        weight: [1/(rad/s^2)^2].
        gains: kp [1/s^2], kd [1/s].
        level: track only the yaw of the commanded body angles (roll and pitch 0), e.g. the pelvis while
            the torso realises the body angles through the waist.
    """

    def __init__(self, frame_id: int, weight: float, gains: PdGains, level: bool = False) -> None:
        super().__init__(weight)
        self.frame_id = frame_id
        self.frames = (frame_id,)
        self.gains = gains
        self.level = level
        # the target, written in place: the rotation (row by row), omega, omega_dot (rpy_reference_into)
        self._reference = np.zeros(_REFERENCE_ENTRIES)
        self.rotation = self._reference[:_ROTATION_ENTRIES].reshape(3, 3)
        self.rotation[:] = np.eye(3)
        self.angular_velocity = self._reference[_ROTATION_ENTRIES:_OMEGA_END]
        self.angular_acceleration = self._reference[_OMEGA_END:]

    @property
    def dim(self) -> int:
        return 3

    def set_target(self, rotation: np.ndarray, angular_velocity: np.ndarray, angular_acceleration: np.ndarray) -> None:
        """Desired world rotation, angular velocity [rad/s] and acceleration [rad/s^2] (copied)."""
        np.copyto(self.rotation, rotation)
        np.copyto(self.angular_velocity, angular_velocity)
        np.copyto(self.angular_acceleration, angular_acceleration)

    def set_rpy_target(self, rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray) -> None:
        """Desired (roll, pitch, yaw) [rad] with rates [rad/s] and accelerations [rad/s^2] (:func:`rpy_reference`;
        all three angles, level or not)."""
        rpy_reference_into(np.asarray(rpy, float), np.asarray(rpy_rate, float), np.asarray(rpy_acc, float), False,
                           self._reference)

    def apply_command(self, cmd: WbcCommand) -> None:
        """The command's body angles (a level task: only their yaw), one kernel call."""
        rpy_reference_into(cmd.body_rpy, cmd.body_rpy_rate, cmd.body_rpy_acceleration, self.level, self._reference)

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        return robot.frame_angular_jacobian(self.frame_id)

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(3, self.gains.kp), np.full(3, self.gains.kd)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        write_tracking_terms(self.angular_acceleration, NO_POSITION, NO_POSITION, self.rotation,
                             robot.frame_rotation(self.frame_id), self.angular_velocity,
                             robot.frame_angular_drift(self.frame_id), feedforward, error, velocity_reference, drift)
