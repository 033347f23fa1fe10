"""Time series of the NMPC updates (10 Hz), shared by the IPF and the closed-loop recordings."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from viz.entities import BOUND_KEYS, E_STATUS_LOG, SCALAR_ENTITIES, SLACK_NAMES
from viz.recorder import Recorder

SOLVED_STATUS = "solved"
"""NMPC status of an update that reached the termination rule (12)."""


def status_changes(times: np.ndarray, statuses: Sequence[str]) -> tuple[list[float], list[str], list[str]]:
    """Text log entries (times, texts, levels) at the first update and at every status change."""
    out_t, out_text, out_level = [], [], []
    previous = None
    for t, status in zip(times, statuses):
        if status != previous:
            out_t.append(float(t))
            out_text.append(f"status: {status}")
            out_level.append("INFO" if status == SOLVED_STATUS else "WARN")
            previous = status
    return out_t, out_text, out_level


def log_solver(rec: Recorder, t: np.ndarray, slacks: np.ndarray, solve_ms: np.ndarray, iterations: np.ndarray,
               statuses: Sequence[str]) -> None:
    """CoP slacks [m], solve time [ms], SQP iterations, solved flag and the status log of every update."""
    for i, name in enumerate(SLACK_NAMES):
        rec.series(SCALAR_ENTITIES[f"slack_{name}"], t, slacks[:, i], name=name)
    rec.series(SCALAR_ENTITIES["solve_ms"], t, solve_ms, name="NMPC solve [ms]")
    rec.series(SCALAR_ENTITIES["iterations"], t, iterations, name="SQP iterations")
    ok = np.array([1.0 if status == SOLVED_STATUS else 0.0 for status in statuses])
    rec.series(SCALAR_ENTITIES["status_ok"], t, ok, name="solved (1) / not (0)")
    rec.text_series(E_STATUS_LOG, *status_changes(t, statuses))


def log_step_plan(rec: Recorder, t: np.ndarray, step: np.ndarray, step_ref: np.ndarray, final_offset: np.ndarray,
                  dcm_bounds: np.ndarray) -> None:
    """The next footstep's adjustment from its reference [m], and the planned final DCM offset (10) against its
    bounds (11) [m]."""
    adjust = step[:, :2] - step_ref[:, :2]
    for k, axis in enumerate("xy"):
        rec.series(SCALAR_ENTITIES[f"footstep_adjustment_{axis}"], t, adjust[:, k],
                   name=f"next footstep - reference {axis} [m]")
        rec.series(SCALAR_ENTITIES[f"final_dcm_offset_{axis}"], t, final_offset[:, k],
                   name=f"planned final DCM offset {axis}", rgba=rec.style.final_dcm)
    for i, key in enumerate(BOUND_KEYS):
        rec.series(SCALAR_ENTITIES[f"final_dcm_offset_{key}"], t, dcm_bounds[:, i], name=f"bound {key} (10)",
                   rgba=rec.style.bound)
