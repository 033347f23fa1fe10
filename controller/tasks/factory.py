"""The whole-body controller's task list, built from the configuration."""

from __future__ import annotations

import numpy as np

from controller.config import WbcConfig
from controller.robot_model import RobotModel
from controller.tasks.angular_momentum import CentroidalAngularMomentumTask
from controller.tasks.arm_swing import ArmSwingJoint, ArmSwingTask
from controller.tasks.base import Task
from controller.tasks.body_orientation import BodyOrientationTask
from controller.tasks.com import CoMTask
from controller.tasks.posture import PostureTask
from controller.tasks.regularisation import AngularMomentumDamping
from controller.tasks.swing_foot import SolePoseTask


def posture_joint_weights(config: WbcConfig, robot: RobotModel) -> np.ndarray | None:
    """Per-joint posture weights: ``weights.leg_posture`` on the leg joints (``leg_joint_keywords``),
    ``weights.posture`` on the others; None when there is no separate leg weight."""
    w = config.weights
    if w.leg_posture is None:
        return None
    is_leg = [any(key in name for key in config.leg_joint_keywords) for name in robot.actuated_joint_names]
    return np.where(is_leg, w.leg_posture, w.posture)


def build_tasks(config: WbcConfig, robot: RobotModel, point_feet: bool = False) -> list[Task]:
    """The least-squares tasks of the QP, in row order: CoM, pelvis and torso orientation, both soles,
    posture, angular momentum damping, then the angular momentum task and the arm swing when they are configured.

    With ``body_rotation == "torso"`` (and a torso frame) the torso tracks the body angles and the pelvis only
    their yaw; otherwise both track them. Point feet keep the stance sole's orientation task.
    """
    w, gains = config.weights, config.gains
    torso_rotates = config.body_rotation == "torso" and bool(config.torso_frame)
    tasks: list[Task] = [
        CoMTask(w.com, gains.com),
        BodyOrientationTask(robot.frame_id(config.pelvis_frame), w.pelvis_orientation, gains.pelvis_orientation,
                            level=torso_rotates),
    ]
    if config.torso_frame:
        tasks.append(BodyOrientationTask(robot.frame_id(config.torso_frame), w.torso_orientation,
                                         gains.torso_orientation))
    tasks += [
        SolePoseTask(k, w.swing_foot_position, w.swing_foot_orientation, gains.swing_foot_position,
                     gains.swing_foot_orientation, stance_orientation=point_feet)
        for k in range(2)
    ]
    tasks.append(PostureTask(robot.nv, robot.q_reference, w.posture, gains.posture,
                             posture_joint_weights(config, robot)))
    tasks.append(AngularMomentumDamping(w.angular_momentum, gains.angular_momentum_damping))
    if w.angular_momentum_tracking > 0.0:
        tasks.append(CentroidalAngularMomentumTask(w.angular_momentum_tracking, gains.angular_momentum_tracking,
                                                   w.angular_momentum_axes))
    if config.arm_swing and w.arm_swing > 0.0:
        unknown = [ratio.joint for ratio in config.arm_swing if ratio.joint not in robot.actuated_joint_names]
        if unknown:
            raise ValueError(f"WbcConfig.arm_swing names joints the robot does not have: {', '.join(unknown)}")
        joints = tuple(ArmSwingJoint(6 + robot.actuated_joint_names.index(ratio.joint), ratio.pitch,
                                     ratio.roll_positive, ratio.roll_negative) for ratio in config.arm_swing)
        tasks.append(ArmSwingTask(robot.nv, robot.q_reference, joints, w.arm_swing, gains.arm_swing))
    return tasks
