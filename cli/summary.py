"""The summary a run prints: what ran, the push as applied, the verdict and why, what the solvers did, and every
file written."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from scenarios.max_push import MaxPushResult, SearchRange, solvers_text
from scenarios.result import RunResult

if TYPE_CHECKING:
    from scenarios.ipf_result import IpfResult

WBC_FALLBACK_MEANING = "ticks whose whole-body QP failed; the previous torques, decayed and damped, were applied"
NMPC_CAP_MEANING = "stopped at the SQP iteration cap N_s before (12) held; the last iterate was used"
NMPC_FAILED_MEANING = "a QP failed; the last good iterate or the shifted previous plan was used"


def _rows_text(rows: Sequence[tuple[str, str]]) -> str:
    width = max(len(label) for label, _ in rows)
    return "\n".join(f"  {label:<{width}}  {value}" for label, value in rows)


def _files_rows(files: Sequence[tuple[str, Path]]) -> list[tuple[str, str]]:
    rows = [(label, str(path)) for label, path in files]
    recordings = [path for label, path in files if label == "recording"]
    if recordings:
        rows.append(("open it with", f"rerun {recordings[0]}"))
    return rows


def _push_row(result: RunResult) -> str:
    if result.push is None:
        return "none"
    applied, push = result.push, result.push.push
    return (f"{push.force_N:g} N toward {push.direction_deg:g} deg at {push.time_s:g} s for {push.duration_s:g} s: "
            f"delta-v {applied.delta_v_mps:.3f} m/s, {applied.side.value} (stance foot {applied.stance_side})")


def _solver_rows(result: RunResult) -> list[tuple[str, str]]:
    loop = result.loop
    rows = [("whole-body QP", f"{loop.wbc_qp_backend}, {loop.timing.wbc_step_ms.median:.3f} ms median per tick, "
                              f"{loop.timing.wbc_step_ms.p99:.3f} ms p99")]
    failures = loop.solver.qp_failures
    if failures:
        times = ", ".join(f"{t:.2f}" for t in loop.solver.qp_failure_times_s[:5])
        more = ", ..." if failures > 5 else ""
        rows.append(("QP fallbacks", f"{failures} ({WBC_FALLBACK_MEANING}; first: {loop.solver.first_failure_status}"
                                     f"; at {times}{more} s)"))
    else:
        rows.append(("QP fallbacks", "0"))
    nmpc = result.nmpc
    if nmpc is not None and nmpc.updates:
        backup = f", {nmpc.backup_qp_solves} QPs solved by the backup {nmpc.backup_qp_solver}" \
            if nmpc.backup_qp_solves else ""
        off_plan = f", DCM off the plan at most {nmpc.max_dcm_error_m * 1e2:.3g} cm" \
            if math.isfinite(nmpc.max_dcm_error_m) else ""
        rows.append(("NMPC", f"{nmpc.qp_solver}, {nmpc.updates} updates, {nmpc.solve_ms_median:.2f} ms median, "
                             f"{nmpc.solve_ms_p99:.2f} ms p99, max CoP slack {nmpc.max_cop_slack_m * 1e3:.3g} mm"
                             f"{off_plan}{backup}"))
        capped = sum(n for label, n in nmpc.statuses.items() if label.startswith("max_iterations"))
        failed = sum(n for label, n in nmpc.statuses.items() if label.startswith("qp_failed"))
        rows.append(("NMPC not converged", f"{capped} ({NMPC_CAP_MEANING})"))
        if failed:
            rows.append(("NMPC QP failures", f"{failed} ({NMPC_FAILED_MEANING})"))
    return rows


def run_summary(result: RunResult, files: Sequence[tuple[str, Path]] = ()) -> str:
    """The summary of a closed-loop run."""
    outcome = result.loop.outcome
    what = f"{result.planner}" + (f", strategies {result.strategies}" if result.strategies else "")
    rows = [
        ("scenario", result.scenario),
        ("reference", f"{what}, {result.feet} feet"),
        ("push", _push_row(result)),
        ("verdict", f"{result.verdict.value}: {result.verdict_reason}"),
        ("simulated", f"{outcome.sim_time_s:.2f} s of {result.duration_requested_s:g} s, wall {outcome.wall_time_s:.1f} s, "
                      f"real-time factor {outcome.real_time_factor:.2f}"),
        *_solver_rows(result),
        ("max foot slip", f"{result.loop.slip.max_foot_slip_m * 1e3:.2f} mm"),
        *_files_rows(files),
    ]
    return _rows_text(rows)


def _max_push_line(result: MaxPushResult) -> str:
    q = result.query
    tried = ", ".join(f"{t.force_N:g} {'ok' if t.recovered else t.verdict.value}" for t in result.trials)
    dv = result.max_delta_v_mps
    dv_text = "" if dv is None or not math.isfinite(dv) else f" (delta-v {dv:.3f} m/s)"
    who = f"{q.strategies_label} ({q.planner}" if q.strategies_label else f"({q.planner}"
    phase = f" (phase {q.push_phase:g})" if q.push_phase is not None else ""
    when = f"{q.push_duration_s:g} s from {q.push_start_s():g} s{phase}, {q.scenario}"
    if q.nmpc_solver is not None or q.wbc_solver is not None:  # both back-ends named, as they run
        names = q.solver_names()
        when += solvers_text(names["nmpc"], names["whole_body"])
    return (f"  direction {q.direction_deg:g} deg, {who}, {q.feet} feet), {when}: max push {result.max_push_N:g} N"
            f"{dv_text}   [{tried}]")


def max_push_summary(results: Sequence[MaxPushResult], files: Sequence[tuple[str, Path]] = (),
                     wall_time_s: float | None = None, search: SearchRange | None = None) -> str:
    """The summary of a max-push search (``search``: its range, named in the header when given)."""
    header = "max-push:" if search is None else \
        f"max-push (to {search.resolution_N:g} N in [0, {search.max_force_N:g}] N):"
    lines = [header, *(_max_push_line(result) for result in results)]
    if wall_time_s is not None:
        lines.append(f"  wall time {wall_time_s:.1f} s")
    lines += [f"  {label}: {path}" for label, path in files]
    return "\n".join(lines)


def ipf_summary(result: "IpfResult", files: Sequence[tuple[str, Path]] = ()) -> str:
    """The summary of an IPF simulation (the paper's Section IV-A)."""
    updates, figures = result.updates, result.figures
    push = result.push
    rows = [
        ("scenario", result.name),
        ("push", "none" if push is None else f"{push.force_N:.1f} N toward {push.direction_deg:.1f} deg at "
                                             f"{push.time_s:g} s for {push.duration_s:g} s (on the CoM)"),
        ("verdict", f"{result.verdict.value}: {result.verdict_reason}"),
        ("final DCM offsets within (11)", "yes" if result.dcm_offset_within_bounds else "no"),
        ("max CoP slack", f"{figures.max_cop_slack_m * 1e3:.3g} mm"),
        ("simulated", f"{result.simulated_s:.1f} s, {len(result.steps)} steps"),
        ("NMPC", f"{updates.t.size} updates, {float(np.median(updates.solve_ms)):.2f} ms median; "
                 f"QP failures {updates.qp_failures}"),
        *_files_rows(files),
    ]
    if result.comparison is not None:
        rows.insert(4, ("hard CoP constraints", "fail" if result.comparison.hard_fails else "hold"))
    return _rows_text(rows)
