"""Reference -> QP command: contact transitions, swing trajectories, then the whole-body QP.

:class:`LocomotionController` turns each tick's :class:`ControllerReference` (CoM, body angles,
contact state, swing targets with touch-down times) into a :class:`WbcCommand`: a swing trajectory
starts at lift-off from the measured sole position and is re-targeted whenever the reference moves
the landing point or time.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from controller.config import SwingConfig, WbcConfig
from controller.contact_schedule import smoothstep
from controller.jit import kernel
from controller.qp_workspace import QpWorkspace
from controller.reference import ControllerReference
from controller.robot_model import RobotModel
from controller.swing_trajectory import SwingTrajectory
from controller.wbc import WbcCommand, WbcOutput, WholeBodyController

SMALL_ANGLE_SQUARED = 1.0e-10
"""Squared rotation angle [rad^2] below which :func:`rotate_by_exp` takes the second-order series of sin and cos
(their truncation error, about angle^4 / 24, is then below 1e-21)."""


class LocomotionController:
    """Whole-body controller driven by a :class:`ControllerReference` per tick.

    Args:
        robot: robot model.
        config: QP configuration; swing: swing-foot parameters; point_feet: point-foot contact model.
        qp: the whole-body QP's workspace (None: the one of ``config.solver.backend``), see
            :class:`WholeBodyController`.
    """

    def __init__(
        self,
        robot: RobotModel,
        config: WbcConfig = WbcConfig(),
        swing: SwingConfig = SwingConfig(),
        point_feet: bool = False,
        qp: QpWorkspace | None = None,
    ) -> None:
        self.robot = robot
        self.wbc = WholeBodyController(robot, config, point_feet, qp=qp)
        self.swing_config = swing
        self.swing: list[SwingTrajectory | None] = [None, None]
        self._liftoff_rotation = [np.eye(3), np.eye(3)]
        self._yaw = [0.0, 0.0]
        self._yaw_rotation = [np.eye(3), np.eye(3)]
        # log3(R_liftoff^T R_landing) per foot, with the (trajectory, yaw) it was computed for
        self._swing_rotation_log = [np.zeros(3), np.zeros(3)]
        self._swing_rotation_key: list[tuple[SwingTrajectory, float] | None] = [None, None]

    def update_model(self, q: np.ndarray, v: np.ndarray) -> None:
        """Kinematics + dynamics of this tick (call before reading measured quantities and :meth:`step`)."""
        self.robot.update(q, v, self.wbc.extra_frames)

    def command(self, ref: ControllerReference) -> WbcCommand:
        """QP targets of this tick (after :meth:`update_model`)."""
        robot = self.robot
        pva = np.zeros((3, 2, 3))  # sole positions, velocities, accelerations
        rot = np.empty((2, 3, 3))
        for k, foot in enumerate(ref.feet):
            if foot.target_yaw != self._yaw[k]:
                self._yaw[k] = foot.target_yaw
                self._yaw_rotation[k] = pin.rpy.rpyToMatrix(0.0, 0.0, foot.target_yaw)
            rot[k] = self._yaw_rotation[k]
            if foot.in_contact:
                self.swing[k] = None
                pva[0, k] = robot.sole_translation(k)
                continue
            traj = self.swing[k]
            if traj is None:
                traj = SwingTrajectory(robot.sole_placement(k).translation, ref.time, foot.target_position,
                                       foot.touchdown_time, self.swing_config)
                self.swing[k] = traj
                self._liftoff_rotation[k] = robot.sole_placement(k).rotation.copy()
            else:
                traj.retarget(ref.time, foot.target_position, foot.touchdown_time)
            traj.evaluate_into(ref.time, pva[:, k])
            # orientation: from the lift-off rotation to the landing rotation (no jump at lift-off)
            progress = (ref.time - traj.liftoff_time) / max(traj.touchdown_time - traj.liftoff_time, self.wbc.config.dt)
            start = self._liftoff_rotation[k]
            key = (traj, self._yaw[k])
            if self._swing_rotation_key[k] != key:
                self._swing_rotation_key[k] = key
                self._swing_rotation_log[k] = pin.log3(start.T @ rot[k])
            rotate_by_exp(start, self._swing_rotation_log[k], smoothstep(progress), rot[k])
        loads = np.array([f.load for f in ref.feet])
        scales = [1.0, 1.0]
        cfg = self.swing_config
        for k, traj in enumerate(self.swing):
            if traj is not None:
                blend = smoothstep((ref.time - traj.liftoff_time) / cfg.liftoff_blend_duration)
                scales[k] = cfg.liftoff_weight_factor ** (1.0 - blend)  # geometric blend to 1
        return WbcCommand(
            ref.com_position, ref.com_velocity, ref.com_acceleration,
            ref.body_rpy, ref.body_rpy_rate, ref.body_rpy_acceleration,
            (ref.feet[0].in_contact, ref.feet[1].in_contact), loads, pva[0], pva[1], pva[2], rot,
            ref.angular_momentum_rate, (scales[0], scales[1]), ref.angular_momentum, ref.angular_momentum_axes,
        )

    def step(self, q: np.ndarray, v: np.ndarray, ref: ControllerReference) -> WbcOutput:
        """Build the command and solve the QP (the model must be updated with (q, v) already)."""
        return self.wbc.step(q, v, self.command(ref), update_model=False)


@kernel
def rotate_by_exp(start: np.ndarray, log: np.ndarray, scale: float,
                  out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``out`` = ``start`` exp([scale log]_x) (3, 3): Rodrigues' formula exp([w]_x) = cos|w| I + sin|w| / |w| [w]_x
    + (1 - cos|w|) / |w|^2 w w^T, with the series below :data:`SMALL_ANGLE_SQUARED` (what ``pin.exp3`` computes)."""
    wx, wy, wz = scale * log[0], scale * log[1], scale * log[2]
    angle2 = wx * wx + wy * wy + wz * wz
    if angle2 < SMALL_ANGLE_SQUARED:
        cos_angle = 1.0 - 0.5 * angle2
        sin_by_angle = 1.0 - angle2 / 6.0
        one_minus_cos_by_angle2 = 0.5 - angle2 / 24.0
    else:
        angle = math.sqrt(angle2)
        cos_angle = math.cos(angle)
        sin_by_angle = math.sin(angle) / angle
        one_minus_cos_by_angle2 = (1.0 - cos_angle) / angle2
    e00 = cos_angle + one_minus_cos_by_angle2 * wx * wx
    e11 = cos_angle + one_minus_cos_by_angle2 * wy * wy
    e22 = cos_angle + one_minus_cos_by_angle2 * wz * wz
    xy, xz, yz = one_minus_cos_by_angle2 * wx * wy, one_minus_cos_by_angle2 * wx * wz, one_minus_cos_by_angle2 * wy * wz
    sx, sy, sz = sin_by_angle * wx, sin_by_angle * wy, sin_by_angle * wz
    e01, e02, e10 = xy - sz, xz + sy, xy + sz
    e12, e20, e21 = yz - sx, xz - sy, yz + sx
    for i in range(3):
        a, b, c = start[i, 0], start[i, 1], start[i, 2]
        out[i, 0] = a * e00 + b * e10 + c * e20
        out[i, 1] = a * e01 + b * e11 + c * e21
        out[i, 2] = a * e02 + b * e12 + c * e22
