"""NMPC planner of "Versatile Locomotion by Integrating Ankle, Hip, Stepping, and Height Variation Strategies".

Nonlinear IPF model (1), acceleration-input prediction (2)-(3), cost (4), soft CoP (9)/(17)-(18) and hard
DCM-offset (10)-(11) constraints, solved by SQP with ProxQP (or quadprog) and the termination rule (12).
"""

from .config import (
    CHANNELS,
    STRATEGY_NAMES,
    TABLE_II_FINITE_FEET,
    TABLE_II_POINT_FEET,
    DYNAMIC_FINITE_FEET,
    DYNAMIC_POINT_FEET,
    WEIGHT_PRESETS,
    NmpcConfig,
    NmpcLimits,
    NmpcWeights,
    QpSettings,
    StepTimingConfig,
    Strategies,
)
from .constraints import dcm_offset_bounds
from .gait import GaitSchedule, HorizonSchedule, horizon_schedule, periodic_lip_state
from .ipf_model import cop, dcm, natural_frequency
from .lip_reference import lip_reference
from .nmpc import Nmpc, NmpcState
from .plan import Plan, PlanSample, PlanStats
from .prediction import PredictionMatrices, prediction_matrices
from .qp_solvers import ProxQpSolver, QpProblem, QpResult, QpSolver, QuadprogSolver, make_qp_solver
from .status import NmpcStatus
from .step_timing import StepTimingSearch, TimingChoice, TimingDecision

__all__ = [
    "CHANNELS",
    "STRATEGY_NAMES",
    "TABLE_II_FINITE_FEET",
    "TABLE_II_POINT_FEET",
    "DYNAMIC_FINITE_FEET",
    "DYNAMIC_POINT_FEET",
    "WEIGHT_PRESETS",
    "NmpcConfig",
    "NmpcLimits",
    "NmpcWeights",
    "QpSettings",
    "Strategies",
    "StepTimingConfig",
    "StepTimingSearch",
    "TimingChoice",
    "TimingDecision",
    "dcm_offset_bounds",
    "GaitSchedule",
    "HorizonSchedule",
    "horizon_schedule",
    "lip_reference",
    "periodic_lip_state",
    "cop",
    "dcm",
    "natural_frequency",
    "Nmpc",
    "NmpcState",
    "Plan",
    "PlanSample",
    "PlanStats",
    "NmpcStatus",
    "PredictionMatrices",
    "prediction_matrices",
    "ProxQpSolver",
    "QuadprogSolver",
    "QpProblem",
    "QpResult",
    "QpSolver",
    "make_qp_solver",
]
