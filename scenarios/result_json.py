"""The JSON form of :class:`scenarios.result.RunResult` (the ``--json`` file of a closed-loop run)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from sim.observers import Percentiles

if TYPE_CHECKING:
    from scenarios.result import RunResult


def _finite_or_none(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _percentiles(value: Percentiles) -> dict[str, float | None]:
    return {"median": _finite_or_none(value.median), "p99": _finite_or_none(value.p99)}


def _loop_json(result: "RunResult") -> dict[str, Any]:
    loop = result.loop
    outcome, termination = loop.outcome, loop.outcome.termination
    fell = loop.fell
    timing = loop.timing
    return {
        "controller_rate_hz": loop.controller_rate_hz,
        "fell": fell,
        "fall_time_s": termination.time_s if fell and termination else None,
        "fall_reason": termination.reason if fell and termination else None,
        "diverged": loop.diverged,
        "divergence_reason": termination.reason if loop.diverged and termination else None,
        "interrupted": loop.interrupted,
        "sim_time_s": outcome.sim_time_s,
        "wall_time_s": outcome.wall_time_s,
        "real_time_factor": _finite_or_none(outcome.real_time_factor),
        "wbc_step_ms": _percentiles(timing.wbc_step_ms),
        "wbc_step_parts_us": {"kinematics_dynamics": _percentiles(timing.kinematics_dynamics_us),
                              "qp_build": _percentiles(timing.qp_build_us),
                              "qp_solve": _percentiles(timing.qp_solve_us)},
        "tick_us": _percentiles(timing.tick_us),
        "tick_parts_us": {"reference": _percentiles(timing.reference_us),
                          "outside_controller": _percentiles(timing.outside_controller_us)},
        "max_foot_slip_m": loop.slip.max_foot_slip_m,
        "max_foot_slip_per_step_m": list(loop.slip.max_foot_slip_per_step_m),
        "wbc_qp_backend": loop.wbc_qp_backend,
        "qp_failures": loop.solver.qp_failures,
        "first_failure_status": loop.solver.first_failure_status,
        "qp_failure_times_s": list(loop.solver.qp_failure_times_s),
        "torques_finite": not (loop.diverged and termination is not None and "torque" in termination.reason),
        "max_abs_torque_ratio": loop.torque.max_abs_torque_ratio,
        "max_torque_step_Nm": loop.torque.max_torque_step_Nm,
        "max_torque_step_time_s": loop.torque.max_torque_step_time_s,
        "com_initial": loop.com_initial.tolist(),
        "com_final": loop.com_final.tolist(),
        "com_drift_m": float(((loop.com_final - loop.com_initial) ** 2).sum() ** 0.5),
        "single_support_ticks": loop.support_cop.single_support_ticks,
        "single_support_cop_outside_ticks": loop.support_cop.single_support_cop_outside_ticks,
        "single_support_cop_missing_ticks": loop.support_cop.single_support_cop_missing_ticks,
        "single_support_min_cop_margin_m": loop.support_cop.single_support_min_cop_margin_m,
        "non_foot_contact_checks": int(bool(termination and termination.non_foot_geoms)),
        "non_foot_contact_geoms": sorted(termination.non_foot_geoms) if termination else [],
        "n_steps_completed": loop.steps_completed,
        "mass_kg": loop.mass_kg,
    }


def run_result_json(result: "RunResult", include_series: bool = True) -> dict[str, Any]:
    """Every field of ``result`` under its JSON name; the series only with ``include_series``."""
    from scenarios.result import SCHEMA_VERSION

    out: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "version": result.provenance.version,
        "git_commit": result.provenance.git_commit,
        "command_line": result.provenance.command_line,
        "scenario": result.scenario,
        "planner": result.planner,
        "feet": result.feet,
        "seed": result.seed,
        "strategies": result.strategies,
        "duration_requested_s": result.duration_requested_s,
        "step_period_s": result.step_period_s,
        "push": None if result.push is None else result.push.to_json(),
        "verdict": result.verdict.value,
        "verdict_reason": result.verdict_reason,
        "recovered": result.recovered,
        "final_com_speed_mps": result.final_com_speed_mps,
        **_loop_json(result),
    }
    if result.nmpc is not None:
        out.update(result.nmpc.figures_json())
    series = result.loop.series
    out["series"] = series.to_json() if include_series and series is not None else None
    if result.nmpc is not None and include_series:
        out["nmpc"] = result.nmpc.series.to_json()
    return out
