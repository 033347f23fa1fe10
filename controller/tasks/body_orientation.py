"""Body orientation task (pelvis or torso): roll/pitch references with feed-forward, yaw held.

    J_w v_dot + J_w_dot v = w_dot_ref + Kp log3(R_ref R^T) + Kd (w_ref - w)

all in world axes. The planner's hip strategy (upper-body rotation theta_r, theta_p and their
rates/accelerations) enters through (R_ref, w_ref, w_dot_ref), see :func:`rpy_reference`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks.base import Task

if TYPE_CHECKING:
    from controller.wbc import WbcCommand

def rpy_reference(
    rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation, world angular velocity and acceleration of R = Rz(yaw) Ry(pitch) Rx(roll).

    Args:
        rpy: (roll, pitch, yaw) [rad]; rpy_rate [rad/s]; rpy_acc [rad/s^2].

    Returns:
        (R, omega, omega_dot) with omega = yaw_dot e_z + pitch_dot a_p + roll_dot a_r, the pitch axis
        a_p = Rz e_y and the roll axis a_r = Rz Ry e_x, and omega_dot its time derivative (da_p/dt = w_yaw x a_p,
        da_r/dt = (w_yaw + w_pitch) x a_r). In Python floats: this runs twice per tick on three-vectors.
    """
    roll, pitch, yaw = (float(angle) for angle in rpy)
    roll_d, pitch_d, yaw_d = (float(rate) for rate in rpy_rate)
    roll_dd, pitch_dd, yaw_dd = (float(acc) for acc in rpy_acc)
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw),
                              math.sin(yaw))
    rotation = np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])
    pitch_axis = (-sy, cy, 0.0)
    roll_axis = (cy * cp, sy * cp, -sp)
    # w_yaw + w_pitch, and its cross product with the roll axis
    ux, uy, uz = pitch_d * pitch_axis[0], pitch_d * pitch_axis[1], yaw_d
    u_cross_roll = (uy * roll_axis[2] - uz * roll_axis[1], uz * roll_axis[0] - ux * roll_axis[2],
                    ux * roll_axis[1] - uy * roll_axis[0])
    yaw_cross_pitch = (-yaw_d * cy, -yaw_d * sy, 0.0)  # (yaw_d e_z) x a_p
    omega = np.array([ux + roll_d * roll_axis[0], uy + roll_d * roll_axis[1], uz + roll_d * roll_axis[2]])
    omega_dot = np.array([
        pitch_dd * pitch_axis[i] + pitch_d * yaw_cross_pitch[i] + roll_dd * roll_axis[i] + roll_d * u_cross_roll[i]
        for i in range(3)
    ])
    omega_dot[2] += yaw_dd
    return rotation, omega, omega_dot


_RPY_MEMO: dict[tuple[float, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
"""Last results of :func:`rpy_reference` by their inputs: the pelvis and torso tasks that track the same
body angles compute them once per tick (~20 us each)."""
_RPY_MEMO_SIZE = 4


def _memoised_rpy_reference(
    key: tuple[float, ...], rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`rpy_reference` of (rpy, rpy_rate, rpy_acc), whose floats are ``key`` (read-only arrays: shared)."""
    result = _RPY_MEMO.get(key)
    if result is None:
        if len(_RPY_MEMO) >= _RPY_MEMO_SIZE:
            _RPY_MEMO.clear()
        result = rpy_reference(rpy, rpy_rate, rpy_acc)
        for array in result:
            array.flags.writeable = False
        _RPY_MEMO[key] = result
    return result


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
        self.rotation = np.eye(3)
        self.angular_velocity = np.zeros(3)
        self.angular_acceleration = np.zeros(3)
        self._rpy_key: tuple[float, ...] | None = None

    @property
    def dim(self) -> int:
        return 3

    def set_target(self, rotation: np.ndarray, angular_velocity: np.ndarray, angular_acceleration: np.ndarray) -> None:
        """Desired world rotation, angular velocity [rad/s] and acceleration [rad/s^2]."""
        self.rotation = rotation
        self.angular_velocity = angular_velocity
        self.angular_acceleration = angular_acceleration

    def set_rpy_target(self, rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray) -> None:
        """Desired (roll, pitch, yaw) [rad] with rates [rad/s] and accelerations [rad/s^2]."""
        key = (*np.asarray(rpy, float).tolist(), *np.asarray(rpy_rate, float).tolist(),
               *np.asarray(rpy_acc, float).tolist())  # Python floats: a cheap comparison
        if key != self._rpy_key:
            self._rpy_key = key
            self.set_target(*_memoised_rpy_reference(key, rpy, rpy_rate, rpy_acc))

    def apply_command(self, cmd: WbcCommand) -> None:
        if self.level:
            self.set_rpy_target(np.array([0.0, 0.0, cmd.body_rpy[2]]), np.array([0.0, 0.0, cmd.body_rpy_rate[2]]),
                                np.array([0.0, 0.0, cmd.body_rpy_acceleration[2]]))
        else:
            self.set_rpy_target(cmd.body_rpy, cmd.body_rpy_rate, cmd.body_rpy_acceleration)

    def write_weighted_jacobian(self, robot: RobotModel, out: np.ndarray) -> None:
        np.multiply(robot.frame_angular_jacobian(self.frame_id), self.uniform_scale(), out=out)

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(3, self.gains.kp), np.full(3, self.gains.kd)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        feedforward[:] = self.angular_acceleration
        error[:] = pin.log3(self.rotation @ robot.frame_rotation(self.frame_id).T)
        velocity_reference[:] = self.angular_velocity
        drift[:] = robot.frame_angular_drift(self.frame_id)
