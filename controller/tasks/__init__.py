"""Whole-body QP tasks (one class per term)."""

from controller.tasks.base import InvalidTaskParameter, Task
from controller.tasks.body_orientation import BodyOrientationTask, rpy_reference
from controller.tasks.com import CoMTask
from controller.tasks.posture import PostureTask
from controller.tasks.regularisation import AccelerationRegularisation, AngularMomentumDamping, ForceRegularisation
from controller.tasks.swing_foot import SolePoseTask

__all__ = [
    "AccelerationRegularisation",
    "AngularMomentumDamping",
    "BodyOrientationTask",
    "CoMTask",
    "ForceRegularisation",
    "InvalidTaskParameter",
    "PostureTask",
    "SolePoseTask",
    "Task",
    "rpy_reference",
]
