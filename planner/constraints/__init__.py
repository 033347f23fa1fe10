"""Constraint families of the NMPC (Section III-D and the Appendix), one small object per family.

Where each equation lives:

* :mod:`.cop`: soft CoP constraints (9) in the quadratic form (17)-(18), linearised at the SQP iterate;
* :mod:`.dcm`: hard DCM-offset constraints (10) and their bounds (11);
* :mod:`.limits`: the physical limits of Section III-D-3 (footstep range and rate, CoM height band, vertical
  acceleration, body angles, flywheel torques) and the slack signs of (9);
* :mod:`.equalities`: footstep heights on the terrain, the strategy switches and the hard-CoP mode;
* :mod:`.base`: the family interface, rows ``(C, lower, upper)`` over the whole decision vector X (5).
"""

from __future__ import annotations

import math

from ..config import NmpcConfig
from ..prediction import PredictionMatrices
from ..problem import DecisionLayout
from .base import ConstraintFamily, Rows
from .cop import CopConstraint
from .dcm import DcmOffsetConstraint, dcm_offset_bounds
from .equalities import (
    FixedBodyAngleEquality,
    FixedBodyRollEquality,
    FixedFootstepEquality,
    FixedHeightEquality,
    HardCopEquality,
    TerrainHeightEquality,
)
from .limits import (
    BodyAngleConstraint,
    ForwardPitchRateConstraint,
    ComHeightBandConstraint,
    FlywheelTorqueConstraint,
    FootstepRangeConstraint,
    FootstepRateConstraint,
    SlackSignConstraint,
    VerticalAccelerationConstraint,
)

__all__ = [
    "ConstraintFamily",
    "CopConstraint",
    "DcmOffsetConstraint",
    "FootstepRangeConstraint",
    "FootstepRateConstraint",
    "ComHeightBandConstraint",
    "VerticalAccelerationConstraint",
    "BodyAngleConstraint",
    "ForwardPitchRateConstraint",
    "FlywheelTorqueConstraint",
    "SlackSignConstraint",
    "TerrainHeightEquality",
    "FixedFootstepEquality",
    "FixedHeightEquality",
    "FixedBodyAngleEquality",
    "FixedBodyRollEquality",
    "HardCopEquality",
    "dcm_offset_bounds",
    "build_constraint_families",
    "Rows",
]


def build_constraint_families(
    layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig
) -> list[ConstraintFamily]:
    """All families active for ``config`` (strategy switches and hard-CoP mode add equalities; a finite forward
    pitch rate adds its rows while the hip strategy is on)."""
    args = (layout, prediction, config)
    s = config.strategies
    bounded_lean = s.hip and math.isfinite(config.limits.forward_pitch_rate_max)
    pitch_rate = (ForwardPitchRateConstraint(*args),) if bounded_lean else ()
    families: list[ConstraintFamily] = [
        CopConstraint(*args),
        DcmOffsetConstraint(*args),
        FootstepRangeConstraint(*args),
        FootstepRateConstraint(*args),
        ComHeightBandConstraint(*args),
        VerticalAccelerationConstraint(*args),
        BodyAngleConstraint(*args),
        *pitch_rate,
        FlywheelTorqueConstraint(*args),
        SlackSignConstraint(*args),
        TerrainHeightEquality(*args),
    ]
    if not s.step:
        families.append(FixedFootstepEquality(*args))
    if not s.height:
        families.append(FixedHeightEquality(*args))
    if not s.hip:
        families.append(FixedBodyAngleEquality(*args))
    elif not config.roll_flywheel:
        families.append(FixedBodyRollEquality(*args))
    if config.hard_cop:
        families.append(HardCopEquality(*args))
    return families
