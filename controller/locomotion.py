"""Reference -> QP command: contact transitions, swing trajectories, then the whole-body QP.

:class:`LocomotionController` turns each tick's :class:`ControllerReference` (CoM, body angles,
contact state, swing targets with touch-down times) into a :class:`WbcCommand`: a swing trajectory
starts at lift-off from the measured sole position and is re-targeted whenever the reference moves
the landing point or time.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.config import SwingConfig, WbcConfig
from controller.contact_schedule import smoothstep
from controller.qp_workspace import QpWorkspace
from controller.reference import ControllerReference
from controller.robot_model import RobotModel
from controller.swing_trajectory import SwingTrajectory
from controller.wbc import WbcCommand, WbcOutput, WholeBodyController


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
            np.dot(start, pin.exp3(smoothstep(progress) * self._swing_rotation_log[k]), out=rot[k])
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
