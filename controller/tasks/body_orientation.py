"""Body orientation task (pelvis or torso): roll/pitch references with feed-forward, yaw held.

    J_w v_dot + J_w_dot v = w_dot_ref + Kp log3(R_ref R^T) + Kd (w_ref - w)

all in world axes. The planner's hip strategy (upper-body rotation theta_r, theta_p and their
rates/accelerations) enters through (R_ref, w_ref, w_dot_ref), see :func:`rpy_reference`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from controller.config import PdGains
from controller.robot_model import RobotModel
from controller.tasks.base import Task

if TYPE_CHECKING:
    from controller.wbc import WbcCommand

_EX = np.array([1.0, 0.0, 0.0])
_EY = np.array([0.0, 1.0, 0.0])
_EZ = np.array([0.0, 0.0, 1.0])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-D cross product (np.cross has a large per-call overhead for single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def rpy_reference(
    rpy: np.ndarray, rpy_rate: np.ndarray, rpy_acc: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation, world angular velocity and acceleration of R = Rz(yaw) Ry(pitch) Rx(roll).

    Args:
        rpy: (roll, pitch, yaw) [rad]; rpy_rate [rad/s]; rpy_acc [rad/s^2].

    Returns:
        (R, omega, omega_dot) with omega = yaw_dot e_z + pitch_dot Rz e_y + roll_dot Rz Ry e_x.
    """
    roll, pitch, yaw = rpy
    rz = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)
    ry = pin.rpy.rpyToMatrix(0.0, pitch, 0.0)
    rotation = pin.rpy.rpyToMatrix(roll, pitch, yaw)
    axis_pitch = rz @ _EY
    axis_roll = rz @ ry @ _EX
    w_yaw = rpy_rate[2] * _EZ
    w_pitch = rpy_rate[1] * axis_pitch
    omega = w_yaw + w_pitch + rpy_rate[0] * axis_roll
    omega_dot = (
        rpy_acc[2] * _EZ
        + rpy_acc[1] * axis_pitch
        + rpy_rate[1] * _cross(w_yaw, axis_pitch)
        + rpy_acc[0] * axis_roll
        + rpy_rate[0] * _cross(w_yaw + w_pitch, axis_roll)
    )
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
