"""The printed summaries say what ran: the max-push line names the push's start, phase and scenario, and the QP solvers
when they were asked for."""

from __future__ import annotations

from cli.summary import max_push_summary
from scenarios.max_push import MaxPushQuery, Trial, find_max_push
from scenarios.result import Verdict


def _below(limit_N: float):
    return lambda query, force: Trial(force, Verdict.RECOVERED if force < limit_N else Verdict.FELL)


def test_the_max_push_line_names_the_push_start_its_phase_and_the_scenario():
    at_phase = find_max_push(MaxPushQuery(direction_deg=90.0, push_phase=0.5, scenario="walk"), _below(60.0))
    at_time = find_max_push(MaxPushQuery(direction_deg=0.0, push_time_s=1.5), _below(100.0))
    text = max_push_summary([at_phase, at_time], wall_time_s=3.0)
    phase_line, time_line = text.splitlines()[1:3]
    assert "direction 90 deg" in phase_line and "0.1 s from 2.6 s (phase 0.5), walk" in phase_line
    assert "ankle,hip,step,height,timing (nmpc" in phase_line  # the walk's own strategies
    assert "0.1 s from 1.5 s, push" in time_line and "(phase" not in time_line
    assert "max push 59.4 N" in phase_line and text.endswith("wall time 3.0 s")


def test_the_max_push_line_names_the_solvers_asked_for():
    asked = find_max_push(MaxPushQuery(nmpc_solver="proxqp"), _below(60.0))
    lip = find_max_push(MaxPushQuery(planner="lip", wbc_solver="proxqp"), _below(60.0))
    default = find_max_push(MaxPushQuery(), _below(60.0))
    asked_line, lip_line, default_line = max_push_summary([asked, lip, default]).splitlines()[1:4]
    assert asked_line.split(": max push")[0].endswith(", push, QP proxqp (NMPC) / daqp (whole body)")
    assert lip_line.split(": max push")[0].endswith(", push, QP proxqp (whole body)")
    assert ", QP " not in default_line


def test_the_run_summary_names_the_qp_solvers_and_the_backups_work():
    from types import SimpleNamespace

    from cli.summary import _solver_rows
    from scenarios.nmpc_report import NmpcReport

    timing = SimpleNamespace(wbc_step_ms=SimpleNamespace(median=0.4, p99=0.9))
    loop = SimpleNamespace(timing=timing, wbc_qp_backend="proxqp", solver=SimpleNamespace(qp_failures=0))
    nmpc = NmpcReport.of([], "proxqp", "quadprog", 3)
    nmpc = NmpcReport(**{**nmpc.__dict__, "updates": 12, "solve_ms_median": 1.5, "solve_ms_p99": 2.5})
    rows = dict(_solver_rows(SimpleNamespace(loop=loop, nmpc=nmpc)))
    assert rows["whole-body QP"].startswith("proxqp, 0.400 ms median per tick")
    assert rows["NMPC"].startswith("proxqp, 12 updates") and rows["NMPC"].endswith(", 3 QPs solved by the backup quadprog")
    quiet = NmpcReport(**{**nmpc.__dict__, "backup_qp_solves": 0})
    assert "backup" not in dict(_solver_rows(SimpleNamespace(loop=loop, nmpc=quiet)))["NMPC"]
    assert "off the plan" not in rows["NMPC"]  # no update compared with a plan


def test_the_run_summary_gives_how_far_the_dcm_ran_from_the_plan():
    from types import SimpleNamespace

    from cli.summary import _solver_rows
    from scenarios.nmpc_report import NmpcReport

    timing = SimpleNamespace(wbc_step_ms=SimpleNamespace(median=0.4, p99=0.9))
    loop = SimpleNamespace(timing=timing, wbc_qp_backend="daqp", solver=SimpleNamespace(qp_failures=0))
    nmpc = NmpcReport.of([], "quadprog", "quadprog", 0)
    nmpc = NmpcReport(**{**nmpc.__dict__, "updates": 12, "solve_ms_median": 1.5, "solve_ms_p99": 2.5,
                         "max_dcm_error_m": 0.0437})
    row = dict(_solver_rows(SimpleNamespace(loop=loop, nmpc=nmpc)))["NMPC"]
    assert row.endswith("max CoP slack 0 mm, DCM off the plan at most 4.37 cm")
