"""Whole-body controller: Pinocchio inverse-dynamics QP (DAQP or ProxQP) for the COMAN-like humanoid.

Layers (each in its own module):

* :mod:`controller.robot_model` - :class:`RobotModel`, Pinocchio wrapper (MJCF or URDF), one update per tick.
* :mod:`controller.tasks` / :mod:`controller.constraints` - one class per QP term.
* :mod:`controller.wbc` - :class:`WholeBodyController`, assembles the terms, one reused QP workspace
  (:mod:`controller.qp_workspace`).
* :mod:`controller.contact_schedule`, :mod:`controller.swing_trajectory` - contact phases with smooth force
  hand-over; C2 swing trajectories with mid-swing re-targeting.
* :mod:`controller.reference` - the per-tick :class:`ControllerReference` and the :class:`ReferenceSource`
  protocol a planner implements (built in: :class:`LipSteppingReference`, :class:`StandingReference`).
* :mod:`controller.locomotion` - :class:`LocomotionController`, reference -> swing trajectories -> QP.

Controller rate: 1 kHz (one tick per 0.001 s MuJoCo step, see :mod:`sim.closed_loop`).
"""

from controller.config import (
    ContactConfig,
    GaitConfig,
    PdGains,
    SolverConfig,
    SwingConfig,
    TaskGains,
    TaskWeights,
    WbcConfig,
)
from controller.contact_schedule import ContactSchedule, FootContactState, StepTiming
from controller.initial_posture import com_over_soles_configuration
from controller.lip_reference import LipSteppingReference, VrpPlan, dcm_from_vrp
from controller.locomotion import LocomotionController
from controller.reference import (
    LEFT,
    RIGHT,
    ControllerReference,
    FootReference,
    MeasuredState,
    ReferenceSource,
)
from controller.robot_description import COMAN, RobotDescription
from controller.robot_model import RobotModel, SoleSpec, soles_from_mjcf
from controller.standing_reference import BodyPitchConfig, StandingReference, SwayConfig
from controller.swing_trajectory import QuinticSegment, SwingTrajectory
from controller.wbc import STATUS_SOLVED, WbcCommand, WbcOutput, WbcStatus, WholeBodyController

__all__ = [
    "LEFT",
    "RIGHT",
    "STATUS_SOLVED",
    "COMAN",
    "BodyPitchConfig",
    "ContactConfig",
    "ContactSchedule",
    "ControllerReference",
    "FootContactState",
    "FootReference",
    "GaitConfig",
    "LipSteppingReference",
    "LocomotionController",
    "MeasuredState",
    "PdGains",
    "QuinticSegment",
    "ReferenceSource",
    "RobotDescription",
    "RobotModel",
    "SoleSpec",
    "SolverConfig",
    "StandingReference",
    "StepTiming",
    "SwayConfig",
    "SwingConfig",
    "SwingTrajectory",
    "TaskGains",
    "TaskWeights",
    "VrpPlan",
    "WbcCommand",
    "WbcConfig",
    "WbcOutput",
    "WbcStatus",
    "WholeBodyController",
    "soles_from_mjcf",
    "com_over_soles_configuration",
    "dcm_from_vrp",
]
