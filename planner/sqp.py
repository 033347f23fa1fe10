"""SQP loop of the NMPC: QP steps with their failure handling, and the termination rule (12).

One step: the primary QP solver; if it fails, the backup solver once; if that fails too (and the QP has
state-bound rows), the primary solver once more on the QP without them: after a large push the state bounds
can be unreachable, the DCM offset (10) with the footsteps fixed (stepping off) or at their limits, the body
angles when the measured rates are large, while the inputs, CoP and footstep limits still have a solution.
A failed step is a status, never an exception: no good iterate yet gives ``QP_FAILED_FALLBACK`` (the caller
returns the warm start, the shifted previous plan), a later failure ``QP_FAILED_PARTIAL`` (the last good
iterate is kept).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import NmpcConfig
from .constraints import ConstraintFamily
from .jit import kernel
from .plan import PlanStats
from .problem import BLOCK_NAMES, DecisionLayout, UpdateData
from .qp_assembly import QpAssembler
from .qp_solvers import QpProblem, QpResult, QpSolver
from .status import NmpcStatus

__all__ = ["Termination", "StepOutcome", "StepSolver", "SqpLoop"]


@kernel
def _block_maxima(dx, starts, end):  # pragma: no cover - compiled
    """max |dx| over each block [starts[k], starts[k + 1]) (the last one to ``end``); a NaN in a block is its
    maximum, as numpy's maximum gives."""
    maxima = np.empty(starts.size)
    for k in range(starts.size):
        stop = starts[k + 1] if k + 1 < starts.size else end
        largest = abs(dx[starts[k]])
        for i in range(starts[k] + 1, stop):
            v = abs(dx[i])
            if v > largest or np.isnan(v):
                largest = v
            if np.isnan(largest):
                break
        maxima[k] = largest
    return maxima


@kernel
def _termination_values(dx, starts, end, free_blocks, max_rule):  # pragma: no cover - compiled
    """(epsilon of (12), max over the free blocks) of dx: max |dx| of each block, then the min (or the max) over the
    free ones; (NaN, NaN) when a free block holds a NaN."""
    maxima = _block_maxima(dx, starts, end)
    largest = maxima[free_blocks[0]]
    smallest = largest
    for k in free_blocks:
        if np.isnan(maxima[k]):
            return maxima[k], maxima[k]
        largest = max(largest, maxima[k])
        smallest = min(smallest, maxima[k])
    return (largest if max_rule else smallest), largest


class Termination:
    """Termination value (12): min over the free channel blocks of max |Delta X_block| ('max_block': the max).

    A block is fixed when the equality rows restricted to it have full column rank (its Delta is then 0 by
    construction after the first iteration). d_z is always fixed to the terrain; strategy switches fix more
    blocks. Taking the minimum of (12) over a fixed block would end every SQP after its first iteration, so
    those blocks are left out.
    """

    def __init__(self, layout: DecisionLayout, equalities: list[ConstraintFamily], rule: str) -> None:
        blocks = layout.blocks()
        self._block_starts = np.array([b.start for b in blocks])
        self._block_end = blocks[-1].stop
        self._max_rule = rule == "max_block"
        eq = np.vstack([fam.rows_matrix() for fam in equalities]) if equalities else None
        free = np.array([not (eq is not None and np.linalg.matrix_rank(eq[:, b]) == b.stop - b.start) for b in blocks])
        #: (8,) True for the blocks of (12) not fully fixed by the equality rows
        self.free_mask = free if free.any() else np.ones_like(free)
        self._free_blocks = np.flatnonzero(self.free_mask)

    @property
    def free_block_names(self) -> tuple[str, ...]:
        """Names of the channel blocks that enter the termination value (12)."""
        return tuple(n for n, free in zip(BLOCK_NAMES, self.free_mask) if free)

    def block_maxima(self, dx: np.ndarray) -> np.ndarray:
        """max |Delta X| of each of the 8 channel blocks of (12)."""
        return _block_maxima(dx, self._block_starts, self._block_end)

    def values(self, dx: np.ndarray) -> tuple[float, float]:
        """(epsilon of (12) under the configured rule, max over the free blocks) of the step dx."""
        epsilon, delta_max = _termination_values(dx, self._block_starts, self._block_end, self._free_blocks,
                                                 self._max_rule)
        return float(epsilon), float(delta_max)


@dataclass
class StepOutcome:
    """One QP step: the accepted result (None: every attempt failed) and how it was obtained.

    Attributes:
        result: the accepted QP solution, or None.
        violation: largest scaled row violation of the accepted solution (inf when none).
        qp_status: the attempts, e.g. ``"PROXQP_MAX_ITER_REACHED>quadprog:infeasible...>relaxed:PROXQP_SOLVED"``.
        relaxed: True when the accepted solution is the one without the state-bound rows.
    """

    result: QpResult | None
    violation: float
    qp_status: str
    relaxed: bool = False


class StepSolver:
    """Solves the QP of one SQP step: primary solver, backup solver, then the primary on the relaxed QP."""

    def __init__(
        self, solver: QpSolver, backup_solver: QpSolver | None, assembler: QpAssembler, feasibility_tolerance: float
    ) -> None:
        self.solver = solver
        self.backup_solver = backup_solver
        self.assembler = assembler
        self.feasibility_tolerance = feasibility_tolerance
        #: number of QPs the backup solver rescued since construction
        self.backup_solves = 0

    def _solve_checked(self, solver: QpSolver, problem: QpProblem) -> tuple[QpResult | None, float, str]:
        """Solve and verify the solution against every row: (result or None on failure, violation, status)."""
        result = solver.solve(problem)
        if not result.success:
            return None, math.inf, result.status
        viol = problem.max_violation(result.x)
        if viol > self.feasibility_tolerance:
            return None, viol, f"{result.status}_violation_{viol:.1e}"
        return result, viol, result.status

    def solve(self, problem: QpProblem) -> StepOutcome:
        """The step of ``problem``; failures are reported in the outcome."""
        result, viol, qp_status = self._solve_checked(self.solver, problem)
        if result is None and self.backup_solver is not None:
            result, viol, second = self._solve_checked(self.backup_solver, problem)
            qp_status = f"{qp_status}>{self.backup_solver.name}:{second}"
            self.backup_solves += int(result is not None)
        if result is None and self.assembler.can_relax:
            result, viol, third = self._solve_checked(self.solver, self.assembler.relaxed(problem))
            return StepOutcome(result, viol, f"{qp_status}>relaxed:{third}", relaxed=result is not None)
        return StepOutcome(result, viol, qp_status)


class SqpLoop:
    """The SQP iterations of one update: X0 += Delta X until (12) holds or N_s QPs are solved."""

    def __init__(
        self, config: NmpcConfig, assembler: QpAssembler, termination: Termination, step_solver: StepSolver
    ) -> None:
        self.config = config
        self.assembler = assembler
        self.termination = termination
        self.step_solver = step_solver
        self._fixed_count = config.sqp_termination == "fixed_count"

    def run(self, data: UpdateData, x0: np.ndarray, h_lin: np.ndarray) -> tuple[np.ndarray, PlanStats]:
        """(final iterate, statistics) from the warm start x0; ``h_lin`` is the linear term of the cost (4).

        The constant rows must be assembled for ``data``. On ``QP_FAILED_FALLBACK`` the iterate is x0.
        """
        cfg = self.config
        assembler = self.assembler
        hessian = assembler.hessian
        stats = PlanStats(iterations=0, solve_time_s=0.0, epsilon=math.inf, status=NmpcStatus.MAX_ITERATIONS)
        x = x0
        for _ in range(cfg.sqp_max_iterations):
            assembler.assemble_iterate_rows(data, x)
            step = self.step_solver.solve(assembler.step_problem(x, hessian.dot(x) + h_lin))
            stats.qp_statuses.append(step.qp_status)
            if step.result is None:
                failed_first = stats.iterations == 0
                stats.status = NmpcStatus.QP_FAILED_FALLBACK if failed_first else NmpcStatus.QP_FAILED_PARTIAL
                break
            stats.relaxed = stats.relaxed or step.relaxed
            stats.qp_iterations.append(step.result.iterations)
            stats.max_violation = max(stats.max_violation, step.violation)
            dx = assembler.unscale(step.result.x)
            x = x + dx
            stats.iterations += 1
            stats.epsilon, stats.delta_max = self.termination.values(dx)
            stats.epsilon_history.append(stats.epsilon)
            if stats.epsilon <= cfg.sqp_epsilon and not self._fixed_count:
                stats.status = NmpcStatus.SOLVED
                break
        return x, stats
