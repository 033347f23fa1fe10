"""Where a step can land sideways, read off the model: the lateral step-width limits of the NMPC.

- The narrowest step keeps the soles' inner edges ``clearance_m`` apart: the sole width (from the MJCF's sole box)
  plus the clearance, so the legs never cross and the swing foot never brushes the stance foot.
- The widest step puts the stance foot under its hip and the swing foot as far out as its leg reaches: the
  distance between the hip roll joints plus the reach, the horizontal distance a leg of its straight length (less
  ``knee_margin_m``, a knee never straightened) spans from a hip at its standing height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.robot_description import COMAN, RobotDescription

HIP_ROLL_JOINTS = ("LHipLat", "RHipLat")
"""The hip roll joints of the COMAN-like MJCF (left, right): where each leg's lateral swing turns."""


@dataclass(frozen=True)
class StepGeometryConfig:
    """How the step-width limits are derived.

    Attributes:
        clearance_m: gap between the soles' inner edges at the narrowest step [m].
        knee_margin_m: a leg never reaches its straight length by this much [m].
    """

    clearance_m: float = 0.01
    knee_margin_m: float = 0.01


@dataclass(frozen=True)
class LateralStepLimits:
    """Lateral distance between consecutive feet [m] and what it is made of.

    Attributes:
        min_width_m: the narrowest step.
        max_width_m: the widest step.
        hip_spacing_m: distance between the hip roll joints.
        reach_m: horizontal reach of a leg from its hip at the standing height.
    """

    min_width_m: float
    max_width_m: float
    hip_spacing_m: float
    reach_m: float


def lateral_step_limits(model: pin.Model, sole_half_width_m: float, config: StepGeometryConfig = StepGeometryConfig(),
                        description: RobotDescription = COMAN) -> LateralStepLimits:
    """The lateral step-width limits of ``model`` (Pinocchio, from the MJCF) with soles of ``sole_half_width_m``."""
    data = model.createData()
    sole = model.getFrameId(description.sole_sites[0])
    hip = model.getJointId(HIP_ROLL_JOINTS[0])
    pin.framesForwardKinematics(model, data, pin.neutral(model))  # straight legs
    straight = float(np.linalg.norm(data.oMf[sole].translation - data.oMi[hip].translation))
    pin.framesForwardKinematics(model, data, model.referenceConfigurations[description.keyframe])
    hip_height = float(data.oMi[hip].translation[2] - data.oMf[sole].translation[2])
    hips = [data.oMi[model.getJointId(name)].translation for name in HIP_ROLL_JOINTS]
    spacing = float(abs(hips[0][1] - hips[1][1]))
    usable = straight - config.knee_margin_m
    reach = math.sqrt(max(usable * usable - hip_height * hip_height, 0.0))
    return LateralStepLimits(2.0 * sole_half_width_m + config.clearance_m, spacing + reach, spacing, reach)
