"""What the NMPC of a closed-loop run produced: one record per update, the 10 Hz series and the run's figures."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class NmpcUpdateRecord:
    """What one NMPC update produced (kept for the run's figures and recordings)."""

    time: float
    solve_time_s: float
    iterations: int
    status: str
    epsilon: float
    slacks: np.ndarray
    step_location: np.ndarray
    step_location_ref: np.ndarray
    final_dcm_offset: np.ndarray
    dcm_bounds: np.ndarray
    final_dcm_in_horizon: bool
    planned_cop: np.ndarray
    support_location: np.ndarray
    support_side: str
    step_index: int
    touchdown_time: float = math.nan
    next_step_duration: float = math.nan
    timing_searched: bool = False
    dcm_error: np.ndarray = field(default_factory=lambda: np.full(2, math.nan))



@dataclass(frozen=True)
class NmpcSeries:
    """The NMPC updates of a run (10 Hz), one row per update (world frame, SI units).

    Attributes:
        t: (n,) update times [s].
        slacks: (n, 4) CoP slacks (xi_xl, xi_xu, xi_yl, xi_yu) [m].
        step_location, step_location_ref: (n, 3) the adjusted next footstep and its reference [m].
        final_dcm_offset: (n, 2) planned final DCM of the step minus the next footstep (10) [m].
        final_dcm_in_horizon: (n,) whether the current step ends inside the horizon.
        dcm_bounds: (n, 4) bounds of (11) [m].
        planned_cop: (n, 2) the plan's CoP at its first sample [m].
        support_location: (n, 3) the plan's support foot at its first sample [m].
        support_side: the stance side of each update.
        touchdown_time: (n,) end of the current step in the plan taken (its touch-down) [s].
        next_step_duration: (n,) duration of the next step in the plan taken [s].
        timing_searched: (n,) the step-timing candidates were solved at this update.
        dcm_error: (n, 2) the measured DCM minus the reference's (the plan being tracked) at the update, before it
            [m]: how far the robot ran from the previous plan; NaN at the first update.
        solve_ms: (n,) wall time of each update (every timing candidate included) [ms].
        iterations: (n,) SQP iterations.
        status: the status label of each update (``solved``, ``max_iterations``, ..., ``_relaxed`` suffix).
    """

    t: np.ndarray
    slacks: np.ndarray
    step_location: np.ndarray
    step_location_ref: np.ndarray
    final_dcm_offset: np.ndarray
    final_dcm_in_horizon: np.ndarray
    dcm_bounds: np.ndarray
    planned_cop: np.ndarray
    support_location: np.ndarray
    support_side: tuple[str, ...]
    touchdown_time: np.ndarray
    next_step_duration: np.ndarray
    timing_searched: np.ndarray
    dcm_error: np.ndarray
    solve_ms: np.ndarray
    iterations: np.ndarray
    status: tuple[str, ...]

    def to_json(self) -> dict[str, list]:
        """JSON-ready lists."""
        return {name: (list(value) if isinstance(value, tuple) else value.tolist())
                for name, value in ((n, getattr(self, n)) for n in self.__dataclass_fields__)}


@dataclass(frozen=True)
class NmpcReport:
    """What the NMPC did over a run.

    Attributes:
        updates: number of updates.
        solve_ms_median, solve_ms_p99: update wall time [ms] (NaN without updates).
        iterations_median, iterations_max: SQP iterations per update.
        statuses: count of each status label.
        not_converged: updates that stopped at the iteration cap or on a failed QP (their labels' counts).
        max_cop_slack_m: largest CoP slack over the updates [m].
        series: the updates, row by row.
        max_dcm_error_m: largest horizontal distance of the measured DCM from the plan's at an update (the norm of
            ``series.dcm_error``; NaN without two updates) [m].
        qp_solver: the QP back-end of the SQP (``NmpcLoopConfig.solver``).
        backup_qp_solver: the back-end tried once when ``qp_solver`` fails (``QpSettings.backup_solver``; None:
            none).
        backup_qp_solves: QPs the backup solved over the run (the step-timing search's candidates included).
    """

    updates: int
    solve_ms_median: float
    solve_ms_p99: float
    iterations_median: float
    iterations_max: int
    statuses: dict[str, int]
    max_cop_slack_m: float
    series: NmpcSeries
    max_dcm_error_m: float = math.nan
    qp_solver: str = ""
    backup_qp_solver: str | None = None
    backup_qp_solves: int = 0

    @classmethod
    def of(cls, records: list[NmpcUpdateRecord], qp_solver: str = "", backup_qp_solver: str | None = None,
           backup_qp_solves: int = 0) -> "NmpcReport":
        """Figures and series of the update records, and what the solvers named did."""
        series = NmpcSeries(
            t=np.array([r.time for r in records]),
            slacks=np.array([r.slacks for r in records]).reshape(-1, 4),
            step_location=np.array([r.step_location for r in records]).reshape(-1, 3),
            step_location_ref=np.array([r.step_location_ref for r in records]).reshape(-1, 3),
            final_dcm_offset=np.array([r.final_dcm_offset for r in records]).reshape(-1, 2),
            final_dcm_in_horizon=np.array([r.final_dcm_in_horizon for r in records], dtype=bool),
            dcm_bounds=np.array([r.dcm_bounds for r in records]).reshape(-1, 4),
            planned_cop=np.array([r.planned_cop for r in records]).reshape(-1, 2),
            support_location=np.array([r.support_location for r in records]).reshape(-1, 3),
            support_side=tuple(r.support_side for r in records),
            touchdown_time=np.array([r.touchdown_time for r in records]),
            next_step_duration=np.array([r.next_step_duration for r in records]),
            timing_searched=np.array([r.timing_searched for r in records], dtype=bool),
            dcm_error=np.array([r.dcm_error for r in records]).reshape(-1, 2),
            solve_ms=np.array([r.solve_time_s * 1e3 for r in records]),
            iterations=np.array([r.iterations for r in records], dtype=int),
            status=tuple(r.status for r in records),
        )
        statuses: dict[str, int] = {}
        for label in series.status:
            statuses[label] = statuses.get(label, 0) + 1
        solve = series.solve_ms
        return cls(
            updates=len(records),
            solve_ms_median=float(np.median(solve)) if solve.size else math.nan,
            solve_ms_p99=float(np.percentile(solve, 99)) if solve.size else math.nan,
            iterations_median=float(np.median(series.iterations)) if records else math.nan,
            iterations_max=int(series.iterations.max()) if records else 0,
            statuses=statuses,
            max_cop_slack_m=float(np.abs(series.slacks).max()) if records else 0.0,
            series=series,
            max_dcm_error_m=_max_norm(series.dcm_error),
            qp_solver=qp_solver,
            backup_qp_solver=backup_qp_solver,
            backup_qp_solves=backup_qp_solves,
        )

    @property
    def not_converged(self) -> int:
        """Updates that did not reach the termination rule (12): iteration cap or a failed QP."""
        return sum(count for label, count in self.statuses.items() if not label.startswith("solved"))

    def figures_json(self) -> dict:
        """The figures under the JSON names of the run result."""
        solvers = {"nmpc_qp_solver": self.qp_solver, "nmpc_backup_qp_solver": self.backup_qp_solver,
                   "nmpc_backup_qp_solves": self.backup_qp_solves}
        if not self.updates:
            return {"nmpc_updates": 0, **solvers}
        return {
            "nmpc_updates": self.updates,
            **solvers,
            "nmpc_solve_ms": {"median": self.solve_ms_median, "p99": self.solve_ms_p99},
            "nmpc_iterations": {"median": self.iterations_median, "max": self.iterations_max},
            "nmpc_statuses": dict(self.statuses),
            "max_cop_slack_m": self.max_cop_slack_m,
            "max_dcm_error_m": None if math.isnan(self.max_dcm_error_m) else self.max_dcm_error_m,
        }


def _max_norm(vectors: np.ndarray) -> float:
    """Largest Euclidean norm of the rows, the NaN rows left out (NaN when every row is NaN)."""
    norms = np.linalg.norm(vectors, axis=1)
    finite = norms[np.isfinite(norms)]
    return float(finite.max()) if finite.size else math.nan
