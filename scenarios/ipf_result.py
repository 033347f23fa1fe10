"""The typed result of an IPF simulation (:mod:`scenarios.ipf`) and its JSON.

:meth:`IpfResult.to_json` gives the dict ``run_ipf_scenario`` returned before the results were typed (same keys,
same values, so saved results keep working), plus ``verdict`` and ``verdict_reason``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from scenarios.result import Verdict

if TYPE_CHECKING:
    from scenarios.ipf import IpfScenario
    from sim.push import Push

DCM_TOLERANCE_M = 1e-4
"""A step's final DCM offset counts as satisfying (10) within this tolerance [m]."""
PUSH_SETTLE_S = 1.0
"""Slacks count as "no push" once this long after the end of the last push [s]."""
DIVERGENCE_DISTANCE_M = 0.5
"""Divergence: horizontal CoM distance from the support foot [m] ..."""
DIVERGENCE_HEIGHT_M = 0.3
"""... or CoM height error about terrain + h_c [m]."""
TIME_TOLERANCE_S = 1e-9
"""Round-off tolerance on times that are sums of time steps [s]."""


@dataclass(frozen=True)
class PlantSeries:
    """The IPF plant sampled at 100 Hz (world frame, SI units; one row per sample, at the start of a 1 kHz substep).

    Attributes:
        t: (n,) sample times [s].
        com_pos, com_vel: (n, 3) CoM position [m] and velocity [m/s].
        cop: (n, 2) CoP of eq. (1) with the plant state and the applied plan accelerations [m].
        dcm: (n, 2) DCM with the scheduled CoM height [m].
        theta: (n, 2) body (flywheel) roll and pitch [rad].
        support_location: (n, 3) the support foot [m].
        com_height_ref: (n,) scheduled CoM height h_c above the support [m].
    """

    t: np.ndarray
    com_pos: np.ndarray
    com_vel: np.ndarray
    cop: np.ndarray
    dcm: np.ndarray
    theta: np.ndarray
    support_location: np.ndarray
    com_height_ref: np.ndarray

    def to_json(self) -> dict[str, list]:
        return {name: getattr(self, name).tolist() for name in self.__dataclass_fields__}


def _finite_or_none(values: np.ndarray) -> list[float | None]:
    """JSON has no inf: a non-finite value (an update without a successful QP) is None."""
    return [float(v) if math.isfinite(v) else None for v in values.tolist()]


@dataclass(frozen=True)
class UpdateSeries:
    """The NMPC updates (10 Hz), one row per update.

    Attributes:
        t: (m,) update times [s].
        slacks: (m, 4) CoP slacks (xi_xl, xi_xu, xi_yl, xi_yu) [m].
        step_locations, step_locations_ref: (m, num_future_steps, 3) planned footsteps and their references [m].
        final_dcm_offset: (m, 2) planned final DCM of the current step minus the next footstep (10) [m].
        dcm_bounds: (m, 4) bounds (x_min, x_max, y_min, y_max) of (11) [m].
        status: how each update's SQP loop ended (``solved``, ``max_iterations``, ``qp_failed_...``).
        solve_ms: (m,) wall time of each update [ms].
        iterations: (m,) SQP iterations.
        epsilon: (m,) termination value of (12), inf without a successful QP.
        delta_max: (m,) max |Delta X| of the last SQP iteration, inf without a successful QP.
    """

    t: np.ndarray
    slacks: np.ndarray
    step_locations: np.ndarray
    step_locations_ref: np.ndarray
    final_dcm_offset: np.ndarray
    dcm_bounds: np.ndarray
    status: tuple[str, ...]
    solve_ms: np.ndarray
    iterations: np.ndarray
    epsilon: np.ndarray
    delta_max: np.ndarray

    @property
    def qp_failures(self) -> int:
        """Updates whose QP failed for good."""
        return sum(1 for status in self.status if status.startswith("qp_failed"))

    @property
    def statuses(self) -> dict[str, int]:
        """Count of each status, sorted by name."""
        return {status: self.status.count(status) for status in sorted(set(self.status))}

    def to_json(self) -> dict[str, list]:
        return {
            "update_t": self.t.tolist(),
            "slacks": self.slacks.tolist(),
            "step_locations": self.step_locations.tolist(),
            "step_locations_ref": self.step_locations_ref.tolist(),
            "status": list(self.status),
            "solve_ms": self.solve_ms.tolist(),
            "epsilon": _finite_or_none(self.epsilon),
            "delta_max": _finite_or_none(self.delta_max),
            "planned_final_dcm_offset": self.final_dcm_offset.tolist(),
            "planned_dcm_bounds": self.dcm_bounds.tolist(),
            "sqp_iterations": self.iterations.tolist(),
        }


@dataclass(frozen=True)
class StepRecord:
    """A finished step: where the next one landed and its final DCM offset against (11).

    Attributes:
        step_index: index of the finished step.
        t_end: when it ended [s].
        support_side: its stance side.
        final_dcm_offset: (2,) DCM at the step's end minus the new support location [m].
        bounds: (4,) the bounds of (11) of the latest plan [m].
        within_bounds: whether the offset is within the bounds up to :data:`DCM_TOLERANCE_M`.
        landing: (3,) the new support location [m].
    """

    step_index: int
    t_end: float
    support_side: str
    final_dcm_offset: np.ndarray
    bounds: np.ndarray
    within_bounds: bool
    landing: np.ndarray

    def to_json(self) -> dict[str, Any]:
        return {"step_index": self.step_index, "t_end": self.t_end, "support_side": self.support_side,
                "final_dcm_offset": self.final_dcm_offset.tolist(), "bounds": self.bounds.tolist(),
                "within_bounds": self.within_bounds, "landing": self.landing.tolist()}


def _window_max(values: np.ndarray, mask: np.ndarray) -> float:
    return float(values[mask].max()) if np.any(mask) else 0.0


def _push_windows(t: np.ndarray, push: "Push | None") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Masks (no push, before the push, push window = from its start to PUSH_SETTLE_S after its end) of ``t``."""
    if push is None:
        everywhere = np.ones(t.size, dtype=bool)
        return everywhere, everywhere, np.zeros(t.size, dtype=bool)
    settled = push.end_s + PUSH_SETTLE_S
    before = t < push.time_s
    return before | (t >= settled), before, (t >= push.time_s) & (t < settled)


@dataclass(frozen=True)
class IpfFigures:
    """Figures of an IPF run, read off its series (the push window runs from the push start to
    :data:`PUSH_SETTLE_S` after its end; "last 1 s" is the last :data:`PUSH_SETTLE_S` of the run).

    Attributes:
        max_cop_slack_*_m: largest CoP slack of an update, over the run and over each window [m].
        max_cop_offset_*_m: (x, y) largest |CoP - support location| of the plant samples [m].
        max_abs_theta_*_rad: (roll, pitch) largest |body angle| [rad].
        max_com_height_error_last_1s_m: largest |CoM height - support height - h_c| over the last second [m].
        max_com_distance_from_support_m: largest horizontal CoM distance from the support foot [m].
    """

    max_cop_slack_m: float
    max_cop_slack_no_push_m: float
    max_cop_slack_before_push_m: float
    max_cop_slack_push_window_m: float
    max_cop_slack_last_1s_m: float
    max_cop_offset_before_push_m: tuple[float, float]
    max_cop_offset_push_window_m: tuple[float, float]
    max_abs_theta_before_push_rad: tuple[float, float]
    max_abs_theta_push_window_rad: tuple[float, float]
    max_com_height_error_last_1s_m: float
    max_com_distance_from_support_m: float

    @classmethod
    def of(cls, plant: PlantSeries, updates: UpdateSeries, push: "Push | None") -> "IpfFigures":
        slacks = np.abs(updates.slacks).max(axis=1)
        t_upd, t_rec = updates.t, plant.t
        no_push, before, window = _push_windows(t_upd, push)
        _, rec_before, rec_window = _push_windows(t_rec, push)
        last = t_upd >= t_upd[-1] - PUSH_SETTLE_S + TIME_TOLERANCE_S
        rec_last = t_rec >= t_rec[-1] - PUSH_SETTLE_S
        cop_dev = np.abs(plant.cop - plant.support_location[:, :2])
        theta_abs = np.abs(plant.theta)
        height_err = plant.com_pos[:, 2] - plant.support_location[:, 2] - plant.com_height_ref

        def per_axis(values: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
            return _window_max(values[:, 0], mask), _window_max(values[:, 1], mask)

        distance = np.linalg.norm(plant.com_pos[:, :2] - plant.support_location[:, :2], axis=1)
        return cls(
            max_cop_slack_m=float(slacks.max()),
            max_cop_slack_no_push_m=_window_max(slacks, no_push),
            max_cop_slack_before_push_m=_window_max(slacks, before),
            max_cop_slack_push_window_m=_window_max(slacks, window),
            max_cop_slack_last_1s_m=_window_max(slacks, last),
            max_cop_offset_before_push_m=per_axis(cop_dev, rec_before),
            max_cop_offset_push_window_m=per_axis(cop_dev, rec_window),
            max_abs_theta_before_push_rad=per_axis(theta_abs, rec_before),
            max_abs_theta_push_window_rad=per_axis(theta_abs, rec_window),
            max_com_height_error_last_1s_m=_window_max(np.abs(height_err), rec_last),
            max_com_distance_from_support_m=float(distance.max()),
        )

    def to_json(self) -> dict[str, Any]:
        return {name: list(value) if isinstance(value, tuple) else value
                for name, value in ((n, getattr(self, n)) for n in self.__dataclass_fields__)}


@dataclass(frozen=True)
class IpfResult:
    """One IPF simulation.

    Attributes:
        scenario: the scenario as run (its ``config`` carries the run's overrides: hard CoP, N_s, epsilon).
        solver: the QP back-end (``proxqp`` or ``quadprog``).
        duration_s: simulated time asked for [s].
        seed: seed of the initial velocity perturbation.
        plant: the 100 Hz plant series.
        updates: the 10 Hz NMPC update series.
        steps: the finished steps, in order.
        divergence_reason: why the run stopped early, None when it did not diverge.
        final_com_pos, final_support_location: plant CoM and support foot at the end [m].
        qp_solver_inits: times the ProxQP solver object was created, None for other back-ends.
        figures: the figures of the series.
        comparison: the hard-CoP runs of ``ipf-point-feet``, None otherwise.
    """

    scenario: "IpfScenario"
    solver: str
    duration_s: float
    seed: int
    plant: PlantSeries
    updates: UpdateSeries
    steps: tuple[StepRecord, ...]
    divergence_reason: str | None
    final_com_pos: np.ndarray
    final_support_location: np.ndarray
    qp_solver_inits: int | None
    figures: IpfFigures
    comparison: "HardCopComparison | None" = None

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def push(self) -> "Push | None":
        return self.scenario.push

    @property
    def diverged(self) -> bool:
        return self.divergence_reason is not None

    @property
    def simulated_s(self) -> float:
        """Simulated time: one NMPC period per update [s]."""
        return float(self.updates.t.size * self.scenario.config.dt)

    @property
    def dcm_offset_within_bounds(self) -> bool:
        """Every finished step's final DCM offset satisfied (11), and the run did not diverge."""
        return all(step.within_bounds for step in self.steps) and not self.diverged

    @property
    def cop_bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((x_min, x_max), (y_min, y_max)) of the CoP region about the support location [m]."""
        return self.scenario.config.effective_cop_bounds

    @property
    def point_feet(self) -> bool:
        """Whether the CoP region is a point (point feet, or the ankle strategy off)."""
        (x_lo, x_hi), (y_lo, y_hi) = self.cop_bounds
        return x_lo == x_hi and y_lo == y_hi

    @property
    def sole_half_size(self) -> tuple[float, float]:
        """Half length and half width of the IPF's foot: its CoP region before the margin (zero for point feet) [m]."""
        (x_lo, x_hi), (y_lo, y_hi) = self.scenario.config.cop_x_bounds, self.scenario.config.cop_y_bounds
        return 0.5 * (x_hi - x_lo), 0.5 * (y_hi - y_lo)

    @property
    def footholds(self) -> np.ndarray:
        """(k + 1, 3) the initial support location, then the landing of each of the k finished steps [m]."""
        return np.vstack([self.plant.support_location[:1], *(step.landing[None, :] for step in self.steps)])

    @property
    def push_force(self) -> np.ndarray:
        """(n, 3) push force acting at each plant sample [N] (the plant's 1 kHz rule at the sample times)."""
        force = np.zeros((self.plant.t.size, 3))
        if self.push is not None:
            force[push_active(self.push, self.plant.t)] = self.push.force
        return force

    @property
    def verdict(self) -> Verdict:
        return Verdict.DIVERGED if self.diverged else Verdict.RECOVERED

    @property
    def verdict_reason(self) -> str:
        if self.divergence_reason is not None:
            return self.divergence_reason
        reason = (f"the CoM stayed within {DIVERGENCE_DISTANCE_M} m of the support foot and {DIVERGENCE_HEIGHT_M} m "
                  f"of the height reference for {self.simulated_s:.1f} s ({len(self.steps)} steps)")
        outside = [step.step_index for step in self.steps if not step.within_bounds]
        if outside:
            reason += f"; the final DCM offset of step(s) {', '.join(map(str, outside))} left the bounds (11)"
        return reason

    def summary_json(self) -> dict[str, Any]:
        """Every key of :meth:`to_json` but the series, the steps and the comparison."""
        config, updates, push = self.scenario.config, self.updates, self.push
        solve = updates.solve_ms
        finite_eps = updates.epsilon[np.isfinite(updates.epsilon)]
        finite_delta = updates.delta_max[np.isfinite(updates.delta_max)]
        return {
            "scenario": self.name, "solver": self.solver, "hard_cop": config.hard_cop,
            "sqp_max_iterations": config.sqp_max_iterations, "duration_s": self.duration_s,
            "simulated_s": self.simulated_s, "seed": self.seed, "diverged": self.diverged,
            "divergence_reason": self.divergence_reason or "",
            "verdict": self.verdict.value, "verdict_reason": self.verdict_reason,
            "dcm_offset_within_bounds": self.dcm_offset_within_bounds, "dcm_tolerance_m": DCM_TOLERANCE_M,
            "completed_steps": len(self.steps),
            **self.figures.to_json(),
            "final_com_pos": self.final_com_pos.tolist(),
            "final_support_location": self.final_support_location.tolist(),
            "nmpc_solve_ms": {"median": float(np.median(solve)), "p99": float(np.percentile(solve, 99)),
                              "max": float(solve.max())},
            "sqp_iterations": {"median": float(np.median(updates.iterations)), "max": int(updates.iterations.max())},
            "termination_epsilon_median": float(np.median(finite_eps)) if finite_eps.size else None,
            "delta_max_median": float(np.median(finite_delta)) if finite_delta.size else None,
            "qp_failures": updates.qp_failures,
            "statuses": updates.statuses,
            "qp_solver_inits": self.qp_solver_inits,
            "push": None if push is None else {"start_s": push.time_s, "duration_s": push.duration_s,
                                               "force_N": push.force.tolist()},
            "cop_bounds": [list(bounds) for bounds in self.cop_bounds],
        }

    def to_json(self) -> dict[str, Any]:
        """The JSON of the run (strict JSON: no NaN or inf)."""
        out = self.summary_json()
        out["series"] = {**self.plant.to_json(), **self.updates.to_json()}
        out["steps"] = [step.to_json() for step in self.steps]
        if self.comparison is not None:
            out.update(self.comparison.to_json(self))
        return out


def push_active(push: "Push", t: np.ndarray, timestep: float = 1e-3) -> np.ndarray:
    """Mask of the times ``t`` (starts of steps of ``timestep``) at which ``push`` acts: :meth:`Push.is_active`,
    vectorised."""
    tolerance = 0.5 * timestep
    return (t >= push.time_s - tolerance) & (t < push.end_s - tolerance)


HARD_COP_SERIES = ("t", "com_pos", "cop", "update_t", "status")
"""Series kept in the JSON of a hard-CoP comparison run."""


@dataclass(frozen=True)
class HardCopRun:
    """A run of ``ipf-point-feet`` with hard CoP constraints (no backup solver).

    Attributes:
        result: the run.
    """

    result: IpfResult

    @property
    def failure_mode(self) -> str:
        """``none``, ``infeasible_qp``, ``diverged`` or ``infeasible_qp_and_diverged``."""
        infeasible, diverged = self.result.updates.qp_failures > 0, self.result.diverged
        if infeasible and diverged:
            return "infeasible_qp_and_diverged"
        return "infeasible_qp" if infeasible else "diverged" if diverged else "none"

    @property
    def max_cop_offset_between_samples_m(self) -> list[float]:
        """(x, y) largest |CoP - support| over the run: with hard constraints the CoP must stay on the point foot
        at the samples, between them it need not [m]."""
        figures = self.result.figures
        return [max(a, b) for a, b in zip(figures.max_cop_offset_before_push_m, figures.max_cop_offset_push_window_m)]

    def to_json(self) -> dict[str, Any]:
        out = self.result.summary_json()
        series = {**self.result.plant.to_json(), **self.result.updates.to_json()}
        out["series"] = {name: series[name] for name in HARD_COP_SERIES}
        out["max_cop_offset_m"] = self.max_cop_offset_between_samples_m
        return out

    def mode_json(self) -> dict[str, Any]:
        return {"failure_mode": self.failure_mode, "qp_failures": self.result.updates.qp_failures,
                "diverged": self.result.diverged, "dcm_offset_within_bounds": self.result.dcm_offset_within_bounds,
                "max_cop_offset_between_samples_m": self.max_cop_offset_between_samples_m}


@dataclass(frozen=True)
class HardCopComparison:
    """Soft against hard CoP constraints on point feet (the paper's Section IV-A2).

    Attributes:
        runs: the hard runs; the first uses the soft run's solver, the others quadprog (the paper's solver family).
    """

    runs: tuple[HardCopRun, ...]

    @property
    def hard_fails(self) -> bool:
        """Whether a hard run had an infeasible QP or diverged."""
        return any(run.failure_mode != "none" for run in self.runs)

    @staticmethod
    def soft_bounded(soft: IpfResult) -> bool:
        """The soft run did not diverge and its CoM stayed closer than the divergence distance to the support."""
        return not soft.diverged and soft.figures.max_com_distance_from_support_m < DIVERGENCE_DISTANCE_M

    def to_json(self, soft: IpfResult) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for run in self.runs:
            key = "hard_cop_run" if run.result.solver == soft.solver else f"hard_cop_run_{run.result.solver}"
            out[key] = run.to_json()
        out["comparison"] = {
            "hard_fails": self.hard_fails,
            "hard_by_solver": {run.result.solver: run.mode_json() for run in self.runs},
            "soft_bounded": self.soft_bounded(soft),
            "soft_qp_failures": soft.updates.qp_failures,
        }
        return out
