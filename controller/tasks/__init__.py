"""Whole-body QP tasks (one class per term) and their stacked assembly."""

from controller.tasks.angular_momentum import CentroidalAngularMomentumTask
from controller.tasks.arm_swing import ArmSwingJoint, ArmSwingTask
from controller.tasks.base import InvalidTaskParameter, Task
from controller.tasks.body_orientation import BodyOrientationTask, rpy_reference
from controller.tasks.com import CoMTask
from controller.tasks.factory import build_tasks, posture_joint_weights
from controller.tasks.posture import PostureTask
from controller.tasks.regularisation import AccelerationRegularisation, AngularMomentumDamping, ForceRegularisation
from controller.tasks.stack import TaskStack
from controller.tasks.swing_foot import SolePoseTask

__all__ = [
    "AccelerationRegularisation",
    "AngularMomentumDamping",
    "ArmSwingJoint",
    "ArmSwingTask",
    "BodyOrientationTask",
    "CentroidalAngularMomentumTask",
    "CoMTask",
    "ForceRegularisation",
    "InvalidTaskParameter",
    "PostureTask",
    "SolePoseTask",
    "Task",
    "TaskStack",
    "build_tasks",
    "posture_joint_weights",
    "rpy_reference",
]
