"""The IPF flywheel of the closed loop, derived from the robot model: the upper body turned through the waist
joints (its composite inertia, the joints' ranges and torque limits), optionally with the arms swinging with it
(docs/tuning.md, "How the hip strategy is realised")."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import pinocchio as pin

from controller.config import ArmSwingRatio
from controller.robot_model import RobotModel
from planner import NmpcConfig
from sim.scene import ROBOT_XML

__all__ = ["Flywheel", "FlywheelDerivation", "upper_body_flywheel"]


@dataclass(frozen=True)
class FlywheelDerivation:
    """How the IPF flywheel of the closed loop follows from the robot: the upper body turned through the waist,
    the arms swinging with it.

    Attributes:
        roll_joint, pitch_joint: the waist joints that roll and pitch the upper body (the first one is the root of
            the upper body's subtree).
        arm_pitch_joints: the sagittal shoulder joints (both swing with the pitch).
        arm_roll_joints: the lateral shoulder joints, (left, right): a positive roll lifts the left arm, a
            negative one the right arm.
        angle_margin_rad: the body-angle bounds and the arms' swing stay this far inside the joints' ranges [rad].
        torque_margin: share of the actuators' torque limits the flywheel may use (the whole-body QP's
            ``torque_limit_margin``) [-].
        max_arm_ratio: largest shoulder angle per body angle [rad/rad]; 0: the arms hold their posture.
    """

    roll_joint: str = "WaistLat"
    pitch_joint: str = "WaistSag"
    arm_pitch_joints: tuple[str, ...] = ("LShSag", "RShSag")
    arm_roll_joints: tuple[str, str] = ("LShLat", "RShLat")
    angle_margin_rad: float = 0.1
    torque_margin: float = 0.95
    max_arm_ratio: float = 0.0


@dataclass(frozen=True)
class Flywheel:
    """The IPF flywheel of the robot (see :func:`upper_body_flywheel`).

    Attributes:
        inertia_x, inertia_y: roll and pitch inertia, the upper body's and the swinging arms' [kg m^2].
        roll_range, pitch_range: body-angle bounds [rad].
        roll_torque, pitch_torque: largest flywheel torque, either sign [N m].
        arm_swing: how the shoulder joints follow the body angles (the whole-body QP's ``WbcConfig.arm_swing``).
    """

    inertia_x: float
    inertia_y: float
    roll_range: tuple[float, float]
    pitch_range: tuple[float, float]
    roll_torque: float
    pitch_torque: float
    arm_swing: tuple[ArmSwingRatio, ...] = ()

    def applied_to(self, nmpc: NmpcConfig, roll: bool = False) -> NmpcConfig:
        """``nmpc`` with this flywheel's pitch inertia, angle and torque bounds, and its roll ones with ``roll``."""
        limits = replace(nmpc.limits, pitch_range=self.pitch_range,
                         pitch_torque_range=(-self.pitch_torque, self.pitch_torque))
        nmpc = nmpc.with_(inertia_y=self.inertia_y, limits=limits)
        if not roll:
            return nmpc
        limits = replace(nmpc.limits, roll_range=self.roll_range, roll_torque_range=(-self.roll_torque, self.roll_torque))
        return nmpc.with_(inertia_x=self.inertia_x, limits=limits)


@dataclass(frozen=True)
class _Turning:
    """A subtree turned about one of its joint's axes: inertia [kg m^2], joint range and torque limit, gravity
    moment per sine of the lean [N m], rest angle [rad]."""

    inertia: float
    low: float
    high: float
    torque: float
    weight_lever: float
    rest: float


_ALIGNED_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}


def _joint_axis(joint: pin.JointModel) -> np.ndarray:
    """Unit axis of a revolute joint, in its parent's frame (aligned or not)."""
    name = joint.shortname()
    if name in _ALIGNED_AXES:
        return np.eye(3)[_ALIGNED_AXES[name]]
    return np.asarray(joint.extract().axis, dtype=float)


def _turning(robot: RobotModel, data: pin.Data, name: str, axis: int, torque_margin: float) -> _Turning:
    """The subtree of joint ``name`` turned about world axis ``axis`` through the joint: its composite inertia about
    its CoM plus mu d^2 (d the lever perpendicular to the axis, mu the reduced mass of the subtree and the rest)."""
    model = robot.model
    joint = model.getJointId(name)
    body = data.oMi[joint].act(data.Ycrb[joint])
    lever = body.lever - data.oMi[joint].translation
    reduced_mass = body.mass * (robot.mass - body.mass) / robot.mass
    perpendicular = [k for k in range(3) if k != axis]
    inertia = float(body.inertia[axis, axis] + reduced_mass * sum(lever[k] ** 2 for k in perpendicular))
    index = model.joints[joint].idx_q
    scale = abs(float(_joint_axis(model.joints[joint])[axis]))  # a tilted joint axis turns less about ``axis``
    torque = torque_margin * float(robot.torque_limits[model.joints[joint].idx_v - 6])
    return _Turning(inertia, scale * float(model.lowerPositionLimit[index]),
                    scale * float(model.upperPositionLimit[index]), torque,
                    body.mass * robot.gravity * float(np.linalg.norm(lever)), float(robot.q_reference[index]))


def _axis_flywheel(torso: _Turning, arms: tuple[_Turning, ...], arm_sides: tuple[int, ...], margin: float,
                   max_ratio: float) -> tuple[float, tuple[float, float], float, float]:
    """(inertia, angle range, torque, arm ratio) of one axis: the torso within its joint range and torque, each arm
    turning ``ratio`` times the torso angle on its side (+1: positive angles, -1: negative, 0: both)."""
    low, high = torso.low + margin, torso.high - margin
    ratio = max_ratio
    for arm, side in zip(arms, arm_sides):
        if side >= 0:
            ratio = min(ratio, (arm.high - margin - arm.rest) / high)
        if side <= 0:
            ratio = min(ratio, (arm.rest - arm.low - margin) / -low)
    ratio = max(ratio, 0.0)
    lean = max(abs(low), abs(high))
    torso_torque = torso.torque - torso.weight_lever * math.sin(lean)
    acceleration = torso_torque / torso.inertia
    if ratio > 0.0:
        for arm in arms:
            arm_torque = arm.torque - arm.weight_lever * math.sin(ratio * lean)
            acceleration = min(acceleration, arm_torque / (ratio * arm.inertia))
    # a roll turns one arm at a time (the one of its sign), a pitch both
    arm_inertia = ratio * (max(arm.inertia for arm in arms) if 0 not in arm_sides else sum(a.inertia for a in arms))
    inertia = torso.inertia + arm_inertia
    return inertia, (low, high), inertia * acceleration, ratio


@lru_cache(maxsize=4)
def upper_body_flywheel(derivation: FlywheelDerivation = FlywheelDerivation()) -> Flywheel:
    """The flywheel of the robot file at the stand keyframe: the upper body turned through the waist, with the arms
    swinging at a ratio of its angle.

    Inertia: the upper body's composite inertia about its CoM plus mu d^2 (d the waist-to-upper-body-CoM lever
    perpendicular to the axis, mu the reduced mass of the upper and lower bodies: the CoM is held), plus the ratio
    times the arms' inertia about their shoulders (the same way). Angles: the waist joints' ranges (roll scaled by
    the x share of the tilted roll axis) shrunk by the margin; the ratio keeps the arms inside their ranges, by
    the margin, up to ``max_arm_ratio``. Torque: the torso's and the arms' actuator limits times the margin, less
    their gravity moment leaning to the bound, over their inertias: the smallest angular acceleration times the
    flywheel's inertia.
    """
    robot = RobotModel.from_mjcf(ROBOT_XML)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.q_reference)
    pin.crba(robot.model, data, robot.q_reference)
    margin, torque_margin = derivation.angle_margin_rad, derivation.torque_margin
    axes = {}
    for axis, (waist, joints, sides) in {
        0: (derivation.roll_joint, derivation.arm_roll_joints, (1, -1)),
        1: (derivation.pitch_joint, derivation.arm_pitch_joints, (0,) * len(derivation.arm_pitch_joints)),
    }.items():
        torso = _turning(robot, data, waist, axis, torque_margin)
        arms = tuple(_turning(robot, data, name, axis, torque_margin) for name in joints)
        axes[axis] = _axis_flywheel(torso, arms, sides, margin, derivation.max_arm_ratio)
    (inertia_x, roll_range, roll_torque, roll_ratio), (inertia_y, pitch_range, pitch_torque, pitch_ratio) = \
        axes[0], axes[1]
    left, right = derivation.arm_roll_joints
    swing = tuple(ArmSwingRatio(name, pitch=pitch_ratio) for name in derivation.arm_pitch_joints)
    swing += (ArmSwingRatio(left, roll_positive=roll_ratio), ArmSwingRatio(right, roll_negative=roll_ratio))
    return Flywheel(inertia_x, inertia_y, roll_range, pitch_range, roll_torque, pitch_torque,
                    swing if derivation.max_arm_ratio > 0.0 else ())
