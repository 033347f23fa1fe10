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

RpyKey = tuple[float, float, float, float, float, float, float, float, float]
"""(roll, pitch, yaw, their rates, their accelerations) as Python floats."""


def rpy_reference(
    rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation, world angular velocity and acceleration of R = Rz(yaw) Ry(pitch) Rx(roll).

    Args:
        rpy: (roll, pitch, yaw) [rad]; rpy_rate [rad/s]; rpy_acc [rad/s^2].

    Returns:
        (R, omega, omega_dot) with omega = yaw_dot e_z + pitch_dot a_p + roll_dot a_r, the pitch axis
        a_p = Rz e_y and the roll axis a_r = Rz Ry e_x, and omega_dot its time derivative (da_p/dt = w_yaw x a_p,
        da_r/dt = (w_yaw + w_pitch) x a_r), see :func:`rpy_reference_of`.
    """
    return rpy_reference_of(rpy_key(rpy, rpy_rate, rpy_acc))


def rpy_key(rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray) -> RpyKey:
    """(roll, pitch, yaw, their rates, their accelerations) as Python floats: the input of
    :func:`rpy_reference_of` and the key of its memo."""
    return (*np.asarray(rpy, float).tolist(), *np.asarray(rpy_rate, float).tolist(),
            *np.asarray(rpy_acc, float).tolist())


def rpy_reference_of(key: RpyKey) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`rpy_reference` of the body angles, rates and accelerations ``key``. In Python floats, written into
    one new array (15 entries) whose views are returned: this runs every tick on three-vectors."""
    roll, pitch, yaw, roll_d, pitch_d, yaw_d, roll_dd, pitch_dd, yaw_dd = key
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
    values = np.array([
        cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
        sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
        -sp, cp * sr, cp * cr,
        ux + roll_d * roll_axis_x, uy + roll_d * roll_axis_y, uz + roll_d * roll_axis_z,
        pitch_dd * pitch_axis_x + pitch_d * yaw_cross_pitch_x + roll_dd * roll_axis_x + roll_d * u_cross_roll_x,
        pitch_dd * pitch_axis_y + pitch_d * yaw_cross_pitch_y + roll_dd * roll_axis_y + roll_d * u_cross_roll_y,
        roll_dd * roll_axis_z + roll_d * u_cross_roll_z + yaw_dd,  # a_p and (yaw_d e_z) x a_p have no z
    ])
    return values[:_ROTATION_ENTRIES].reshape(3, 3), values[_ROTATION_ENTRIES:_OMEGA_END], values[_OMEGA_END:]


_ROTATION_ENTRIES = 9
"""Entries of the rotation in the array of :func:`rpy_reference_of` (then omega, then omega_dot)."""
_OMEGA_END = _ROTATION_ENTRIES + 3


_RPY_MEMO: dict[RpyKey, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
"""Last results of :func:`rpy_reference_of` by their inputs: the pelvis and torso tasks that track the same
body angles compute them once per tick."""
_RPY_MEMO_SIZE = 4


def _memoised_rpy_reference(key: RpyKey) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`rpy_reference_of` ``key`` (read-only arrays: shared)."""
    result = _RPY_MEMO.get(key)
    if result is None:
        if len(_RPY_MEMO) >= _RPY_MEMO_SIZE:
            _RPY_MEMO.clear()
        result = rpy_reference_of(key)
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
        self._rpy_key: RpyKey | None = None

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
        self._set_rpy_key(rpy_key(rpy, rpy_rate, rpy_acc))

    def _set_rpy_key(self, key: RpyKey) -> None:
        """Target of the body angles, rates and accelerations ``key`` (Python floats: a cheap comparison)."""
        if key != self._rpy_key:
            self._rpy_key = key
            self.set_target(*_memoised_rpy_reference(key))

    def apply_command(self, cmd: WbcCommand) -> None:
        key = cmd.body_rpy_floats
        if self.level:
            self._set_rpy_key((0.0, 0.0, key[2], 0.0, 0.0, key[5], 0.0, 0.0, key[8]))
        else:
            self._set_rpy_key(key)

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        return robot.frame_angular_jacobian(self.frame_id)

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(3, self.gains.kp), np.full(3, self.gains.kd)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        feedforward[:] = self.angular_acceleration
        error[:] = pin.log3(np.dot(self.rotation, robot.frame_rotation(self.frame_id).T))
        velocity_reference[:] = self.angular_velocity
        drift[:] = robot.frame_angular_drift(self.frame_id)
