"""Whole-body QP constraints (one class per block of rows, on a common base)."""

from controller.constraints.base import (
    INF,
    Constraint,
    ConstraintState,
    EqualityConstraint,
    InequalityConstraint,
)
from controller.constraints.contact import ContactAcceleration
from controller.constraints.cop import CopSupportConstraint
from controller.constraints.dynamics import FloatingBaseDynamics
from controller.constraints.friction import FrictionPyramid
from controller.constraints.layout import ContactLayout, ContactWrenchMap, contact_wrench_jacobian_transpose
from controller.constraints.torque_limits import TorqueLimits

__all__ = [
    "INF",
    "Constraint",
    "ConstraintState",
    "ContactAcceleration",
    "ContactLayout",
    "ContactWrenchMap",
    "CopSupportConstraint",
    "EqualityConstraint",
    "FloatingBaseDynamics",
    "FrictionPyramid",
    "InequalityConstraint",
    "TorqueLimits",
    "contact_wrench_jacobian_transpose",
]
