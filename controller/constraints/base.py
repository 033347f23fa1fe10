"""Base classes of the whole-body QP constraints and their per-tick inputs.

A constraint is a block of rows over the QP variables x = [v_dot; f_hat] (see
:mod:`controller.constraints.layout`): equalities A x = b or inequalities l <= C x <= u. The controller
preallocates the stacked rows of all constraints and, per constraint, writes the parts that never change
once (:meth:`write_constant`) and the others every tick (:meth:`write`) into the constraint's block.
:meth:`compute_qp_constraints` runs the same two writes into fresh arrays.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from controller.constraints.layout import ContactLayout, ContactWrenchMap
from controller.robot_model import RobotModel

INF = 1.0e20
"""An absent bound (ProxQP's convention; a bound no solution reaches for DAQP too)."""


@dataclass
class ConstraintState:
    """Per-tick inputs of the constraint rows (the controller keeps one and updates it in place).

    Attributes:
        robot: the model, updated at this tick's state.
        mass_matrix, bias_forces: the robot's M (nv, nv) and h (nv,) at this state (read once per tick).
        jc_t: J_c^T (nv, n_f) of the normalised force variables at this state (:class:`ContactWrenchMap`).
        in_contact: per foot, stance constraint active.
        loads: (2,) per-foot normal-force share in [0, 1] of the stance feet (0 for a swing foot).
    """

    robot: RobotModel
    mass_matrix: np.ndarray
    bias_forces: np.ndarray
    jc_t: np.ndarray
    in_contact: tuple[bool, bool] = (True, True)
    loads: np.ndarray = field(default_factory=lambda: np.ones(2))

    @classmethod
    def at(
        cls,
        robot: RobotModel,
        wrench_map: ContactWrenchMap,
        in_contact: tuple[bool, bool] = (True, True),
        loads: np.ndarray | tuple[float, float] = (1.0, 1.0),
    ) -> ConstraintState:
        """The state of an updated ``robot`` with J_c^T from ``wrench_map`` (allocates: not for the tick)."""
        return cls(robot, robot.mass_matrix, robot.bias_forces, wrench_map.compute(robot), in_contact,
                   np.asarray(loads, dtype=float))


class Constraint(ABC):
    """A block of ``n_rows`` QP rows over x (``layout.n`` columns).

    Args:
        layout: QP variable layout.
    """

    n_rows: int

    def __init__(self, layout: ContactLayout) -> None:
        self.layout = layout

    @abstractmethod
    def compute_qp_constraints(self, state: ConstraintState) -> tuple[np.ndarray, ...]:
        """The rows at ``state`` through the controller's write path: (A, b) or (C, l, u)."""


class EqualityConstraint(Constraint):
    """Rows A x = b."""

    def write_constant(self, a_out: np.ndarray, b_out: np.ndarray) -> None:
        """Write the entries that never change into the block (n_rows, n), (n_rows,), once (default: none)."""

    @abstractmethod
    def write(self, state: ConstraintState, a_out: np.ndarray, b_out: np.ndarray) -> None:
        """Write this tick's entries into the block (after :meth:`write_constant`)."""

    def compute_qp_constraints(self, state: ConstraintState) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) at ``state`` (allocates: not for the tick)."""
        a, b = np.zeros((self.n_rows, self.layout.n)), np.zeros(self.n_rows)
        self.write_constant(a, b)
        self.write(state, a, b)
        return a, b


class InequalityConstraint(Constraint):
    """Rows l <= C x <= u (an absent bound is +-:data:`INF`)."""

    def write_constant(self, c_out: np.ndarray, l_out: np.ndarray, u_out: np.ndarray) -> None:
        """Write the entries that never change into the block, once (default: none)."""

    @abstractmethod
    def write(self, state: ConstraintState, c_out: np.ndarray, l_out: np.ndarray, u_out: np.ndarray) -> None:
        """Write this tick's entries into the block (after :meth:`write_constant`)."""

    def compute_qp_constraints(self, state: ConstraintState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(C, l, u) at ``state`` (allocates: not for the tick)."""
        c, lower, upper = np.zeros((self.n_rows, self.layout.n)), np.zeros(self.n_rows), np.zeros(self.n_rows)
        self.write_constant(c, lower, upper)
        self.write(state, c, lower, upper)
        return c, lower, upper
