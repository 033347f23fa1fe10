"""The NMPC: SQP over the QCQP of the paper (Appendix, eq. 13), termination (12), warm start, fallback.

Each update (10 Hz):

1. re-base the state on the current support foot (as the authors' code does) and build the footstep
   mapping (15)-(16) and the references (6)-(8) (:mod:`planner.update_data`);
2. warm start X0 from the previous solution shifted by the elapsed samples (footsteps shifted at a
   support switch, :mod:`planner.warm_start`);
3. SQP (:mod:`planner.sqp`): linearise the quadratic CoP rows (17) at X0, solve the scaled QP
   (:mod:`planner.qp_assembly`) for the step Delta X (cost (4) with its constant Hessian, all other rows
   linear), X0 += Delta X, until (12) holds or N_s QPs are solved;
4. return a :class:`~planner.plan.Plan` in the world frame (:mod:`planner.plan_builder`).

A failed QP is a status, never an exception (:class:`~planner.status.NmpcStatus`): when the first QP fails the
shifted previous plan is returned (``QP_FAILED_FALLBACK``).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from enum import Enum

import numpy as np

from .config import NmpcConfig, QpSettings
from .constraints import ComHeightBandConstraint, ConstraintFamily, DcmOffsetConstraint, build_constraint_families
from .costs import CostTerm, default_cost_terms
from .gait import GaitSchedule
from .plan import Plan
from .plan_builder import make_plan
from .prediction import prediction_matrices
from .problem import DecisionLayout, UpdateData
from .qp_assembly import QpAssembler
from .qp_solvers import QpSolver, make_qp_solver
from .sqp import SqpLoop, StepSolver, Termination
from .state import NmpcState
from .update_data import UpdateDataBuilder
from .warm_start import WarmStart

__all__ = ["NmpcState", "Nmpc", "NmpcCandidate", "FROM_CONFIG"]

RELAXABLE_FAMILIES: tuple[type[ConstraintFamily], ...] = (DcmOffsetConstraint, ComHeightBandConstraint)
"""State-bound families dropped for one retry when a QP is infeasible (``PlanStats.relaxed``)."""


class _FromConfig(Enum):
    BACKUP_SOLVER = "config.qp.backup_solver"


FROM_CONFIG = _FromConfig.BACKUP_SOLVER
"""Default of ``Nmpc(backup_solver=...)``: the solver named by ``config.qp.backup_solver`` (none if it is the
primary solver's name)."""


def _make_solvers(
    solver: str | QpSolver, backup_solver: str | QpSolver | None | _FromConfig, settings: QpSettings
) -> tuple[QpSolver, QpSolver | None]:
    """(primary, backup) QP solvers from names or instances."""
    primary = make_qp_solver(solver, settings) if isinstance(solver, str) else solver
    if not isinstance(primary, QpSolver):
        raise ValueError(f"solver must be a QP solver name or a QpSolver, got {type(solver).__name__}")
    if backup_solver is FROM_CONFIG:
        name = settings.backup_solver
        backup_solver = name if name is not None and name != primary.name else None
    if isinstance(backup_solver, str):
        backup_solver = make_qp_solver(backup_solver, settings)
    if backup_solver is not None and not isinstance(backup_solver, QpSolver):
        raise ValueError(f"backup_solver must be a name, a QpSolver or None, got {type(backup_solver).__name__}")
    return primary, backup_solver


@dataclass
class NmpcCandidate:
    """An update solved for one gait, not yet taken (the warm start is unchanged until :meth:`Nmpc.accept`).

    Attributes:
        state: the measured state it was solved from.
        gait: the gait (step timing) it was solved for.
        data: its problem data.
        x: the final SQP iterate (re-based on the support foot).
        plan: the plan (world frame).
        cost: the cost (4) of ``x``, constants included, so that candidates with different references compare.
    """

    state: NmpcState
    gait: GaitSchedule
    data: UpdateData
    x: np.ndarray
    plan: Plan
    cost: float

    @property
    def feasible(self) -> bool:
        """Every constraint held: the QPs succeeded without dropping the state-bound rows."""
        stats = self.plan.stats
        return not stats.status.qp_failed and not stats.relaxed


class Nmpc:
    """Nonlinear MPC of the paper (IPF model, soft CoP and hard DCM constraints, SQP).

    Args:
        config: NMPC configuration.
        gait: gait schedule (step timing, footstep references, terrain, h_c schedule).
        solver: 'proxqp' (default), 'quadprog' or a :class:`~planner.qp_solvers.QpSolver` instance.
        backup_solver: the solver tried once when ``solver`` fails: a name, an instance or None (no backup);
            by default the one named by ``config.qp.backup_solver``, unless that is the primary solver.
    """

    def __init__(
        self,
        config: NmpcConfig,
        gait: GaitSchedule,
        solver: str | QpSolver = "proxqp",
        backup_solver: str | QpSolver | None | _FromConfig = FROM_CONFIG,
    ) -> None:
        if not isinstance(config, NmpcConfig):
            raise ValueError(f"config must be an NmpcConfig, got {type(config).__name__}")
        if not isinstance(gait, GaitSchedule):
            raise ValueError(f"gait must be a GaitSchedule, got {type(gait).__name__}")
        if gait.step_period < config.dt:
            raise ValueError(f"gait.step_period {gait.step_period!r} is shorter than dt {config.dt!r}")
        self.config = config
        self.layout = DecisionLayout(config.horizon_steps, config.num_future_steps)
        self.prediction = prediction_matrices(config.dt, config.horizon_steps)
        self.cost_terms: list[CostTerm] = default_cost_terms(self.layout, self.prediction, config.weights)
        hessian = np.asarray(sum(term.hessian for term in self.cost_terms))
        families = build_constraint_families(self.layout, self.prediction, config)
        self._assembler = QpAssembler(families, hessian, RELAXABLE_FAMILIES)
        self.equalities: list[ConstraintFamily] = self._assembler.equalities
        self.inequalities: list[ConstraintFamily] = self._assembler.inequalities
        self._termination = Termination(self.layout, self.equalities, config.sqp_termination)
        primary, backup = _make_solvers(solver, backup_solver, config.qp)
        self._step_solver = StepSolver(primary, backup, self._assembler, config.qp.feasibility_tolerance)
        self._sqp = SqpLoop(config, self._assembler, self._termination, self._step_solver)
        self._data_builder = UpdateDataBuilder(config, gait, self.layout, self.prediction)
        self._warm = WarmStart(self.layout, config.dt)
        #: problem data and decision vector X (re-based on the support foot) of the last update
        self.last_data: UpdateData | None = None
        self.last_solution: np.ndarray | None = None

    @property
    def solver(self) -> QpSolver:
        """The primary QP solver."""
        return self._step_solver.solver

    @property
    def backup_solver(self) -> QpSolver | None:
        """The QP solver tried once when the primary one fails (None: no backup)."""
        return self._step_solver.backup_solver

    @property
    def backup_solves(self) -> int:
        """Number of QPs the backup solver rescued since construction."""
        return self._step_solver.backup_solves

    @property
    def free_block_names(self) -> tuple[str, ...]:
        """Names of the channel blocks that enter the termination value (12)."""
        return self._termination.free_block_names

    def termination_value(self, dx: np.ndarray) -> float:
        """(12) of the step dx: min over the free channel blocks of max |Delta X_block| ('max_block': max)."""
        return self._termination.values(dx)[0]

    def reset(self) -> None:
        """Forget the warm start."""
        self._warm.reset()

    @property
    def gait(self) -> GaitSchedule:
        """The gait the updates plan with."""
        return self._data_builder.gait

    @gait.setter
    def gait(self, gait: GaitSchedule) -> None:
        if not isinstance(gait, GaitSchedule):
            raise ValueError(f"gait must be a GaitSchedule, got {type(gait).__name__}")
        self._data_builder.gait = gait

    def build_data(self, state: NmpcState, gait: GaitSchedule | None = None) -> UpdateData:
        """Re-based problem data (references, mapping, bounds) for ``state`` (with ``gait``, default the NMPC's)."""
        return self._data_builder.build(state, self._warm, gait)

    def solve(self, state: NmpcState, gait: GaitSchedule | None = None) -> NmpcCandidate:
        """Solve the update of ``state`` for ``gait`` (default the NMPC's) from the current warm start, without
        changing it. ``stats.solve_time_s`` is this solve's wall time."""
        if not isinstance(state, NmpcState):
            raise ValueError(f"state must be an NmpcState, got {type(state).__name__}")
        t_start = _time.perf_counter()
        gait = self.gait if gait is None else gait
        data = self.build_data(state, gait)
        x0 = self._warm.initial_iterate(state.time, data)
        data.warm_iterate = x0
        self._assembler.assemble_constant_rows(data, x0)
        linear = [term.gradient_and_constant(data) for term in self.cost_terms]
        h_lin = sum(gradient for gradient, _ in linear)
        x, stats = self._sqp.run(data, x0, h_lin)
        plan = make_plan(self.config, self.layout, state, data, x, stats)
        cost = float(0.5 * x @ self._assembler.hessian @ x + h_lin @ x + sum(constant for _, constant in linear))
        stats.solve_time_s = _time.perf_counter() - t_start
        return NmpcCandidate(state, gait, data, x, plan, cost)

    def accept(self, candidate: NmpcCandidate) -> Plan:
        """Take ``candidate``: its gait becomes the NMPC's and its solution the next warm start."""
        self.gait = candidate.gait
        self.last_data = candidate.data
        self.last_solution = candidate.x.copy()
        self._warm.remember(candidate.state.time, candidate.state.step_index, candidate.x,
                            candidate.plan.step_locations)
        return candidate.plan

    def update(self, state: NmpcState) -> Plan:
        """Plan from the measured ``state`` (solve and accept)."""
        return self.accept(self.solve(state))
