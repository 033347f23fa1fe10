"""Whole-body QP constraints (each returns its rows)."""

from controller.constraints.contact import ContactAcceleration
from controller.constraints.cop import CopSupportConstraint
from controller.constraints.dynamics import FloatingBaseDynamics, write_equations_of_motion
from controller.constraints.friction import FrictionPyramid
from controller.constraints.layout import ContactLayout, ContactWrenchMap, contact_wrench_jacobian_transpose
from controller.constraints.torque_limits import TorqueLimits

__all__ = [
    "ContactAcceleration",
    "ContactLayout",
    "ContactWrenchMap",
    "CopSupportConstraint",
    "FloatingBaseDynamics",
    "FrictionPyramid",
    "TorqueLimits",
    "contact_wrench_jacobian_transpose",
    "write_equations_of_motion",
]
