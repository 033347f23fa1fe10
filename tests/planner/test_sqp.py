"""SQP loop (planner/sqp.py): termination value (12), and the status of every failure path (backup solver,
relaxed retry, fallback to the shifted previous plan, partial result)."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcStatus, Plan
from planner.nmpc import RELAXABLE_FAMILIES

from planner_testing import (
    FORCED_FAILURE,
    ScriptedSolver,
    always_fails,
    fails_from_call,
    fails_unless_relaxed,
    is_relaxed,
    limit_violations,
    never_fails,
    walking_state,
)

FIXED_ITERATIONS = dict(sqp_epsilon=0.0, sqp_termination="max_block")
"""Every update runs N_s SQP iterations (no block settles to exactly 0 under the max rule)."""
CONVERGED = dict(sqp_max_iterations=30, sqp_epsilon=1e-9, sqp_termination="max_block")
"""SQP settings under which the final iterate satisfies the nonlinear CoP rows (17)."""
ROW_TOLERANCE = 5e-14
"""Violation allowed of a kept row at a converged final iterate [m, rad, N]; measured at most 9.1e-15 (CoP rows
of the hard-CoP push below, 19 ProxQP iterations)."""


def _row_violations(nmpc: Nmpc) -> dict[str, float]:
    """Largest violation of each constraint family's rows at the last solution (CoP rows: their exact value)."""
    x, data = nmpc.last_solution, nmpc.last_data
    out = {}
    for fam in nmpc.inequalities + nmpc.equalities:
        c, lower, upper = fam.rows(data, x)
        value = c @ x
        out[type(fam).__name__] = float(np.max(np.maximum(np.maximum(lower - value, value - upper), 0.0), initial=0.0))
    return out


def _kept_rows_hold_and_dropped_rows_do_not(nmpc: Nmpc, plan: Plan) -> None:
    relaxed_names = {cls.__name__ for cls in RELAXABLE_FAMILIES}
    violations = _row_violations(nmpc)
    kept = {name: v for name, v in violations.items() if name not in relaxed_names}
    assert max(kept.values()) <= ROW_TOLERANCE, kept
    # the retry was needed: the dropped DCM-offset rows (10) are violated by far
    # (measured 0.74 m for the hard-CoP push, 0.59 m for the injected failure)
    assert violations["DcmOffsetConstraint"] > 0.1
    assert limit_violations(nmpc, plan)["dcm_offset"] > 0.1


@pytest.mark.parametrize("solver,noise_floor", [("quadprog", 1e-12), ("proxqp", 1e-8), ("daqp", 1e-12)])
def test_sqp_reduces_termination_value_monotonically(solver: str, noise_floor: float) -> None:
    # fixed problem: first update of a gait pushed by (0.2, 0.1) m/s, cold start
    cfg = NmpcConfig.finite_feet(sqp_max_iterations=5, sqp_epsilon=0.0)
    gait = GaitSchedule(terrain_heights=(0.0, 0.05))
    nmpc = Nmpc(cfg, gait, solver=solver)
    plan = nmpc.update(walking_state(cfg, gait, extra_velocity=(0.2, 0.1)))
    eps = np.asarray(plan.stats.epsilon_history)
    assert plan.stats.iterations == 5
    above = eps[eps > noise_floor]
    assert above.size >= 2
    assert np.all(np.diff(above) < 0.0), eps
    assert eps[-1] < 1e-2 * eps[0]


def test_termination_stops_at_epsilon_and_reports_solved() -> None:
    cfg = NmpcConfig.finite_feet(sqp_max_iterations=10, sqp_epsilon=1e-6)
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait, solver="quadprog")
    plan = nmpc.update(walking_state(cfg, gait))
    assert plan.stats.status is NmpcStatus.SOLVED and plan.stats.converged
    assert plan.stats.label == "solved"
    assert plan.stats.epsilon <= 1e-6
    assert plan.stats.iterations < 10
    assert all(e > 1e-6 for e in plan.stats.epsilon_history[:-1])


def test_max_iterations_when_epsilon_is_not_reached() -> None:
    cfg = NmpcConfig.finite_feet(sqp_max_iterations=2, **FIXED_ITERATIONS)
    gait = GaitSchedule()
    plan = Nmpc(cfg, gait, solver="quadprog").update(walking_state(cfg, gait, extra_velocity=(0.2, 0.1)))
    assert plan.stats.status is NmpcStatus.MAX_ITERATIONS and not plan.stats.converged
    assert plan.stats.label == "max_iterations" and plan.stats.iterations == 2


def test_termination_value_is_min_over_free_blocks_of_max_abs() -> None:
    cfg = NmpcConfig.finite_feet()
    nmpc = Nmpc(cfg, GaitSchedule())
    lay = nmpc.layout
    assert "dz" not in nmpc.free_block_names  # d_z is fixed to the terrain by an equality
    dx = np.zeros(lay.size)
    for i, blk in enumerate(lay.blocks()):
        dx[blk] = 0.1 * (i + 1)
    dx[lay.acc(0).start] = -5.0  # the max of block cx is 5, its min magnitude 0.1
    dx[lay.step(2)] = 0.0  # a fixed block never counts
    assert nmpc.termination_value(dx) == pytest.approx(0.2)  # block cy
    strict = Nmpc(cfg.with_(sqp_termination="max_block"), GaitSchedule())
    assert strict.termination_value(dx) == pytest.approx(5.0)


def test_first_qp_failing_falls_back_to_the_shifted_previous_plan() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    solver = never_fails()
    nmpc = Nmpc(cfg, gait, solver=solver, backup_solver=always_fails())
    first = nmpc.update(walking_state(cfg, gait))
    assert first.stats.iterations >= 1 and not first.stats.status.qp_failed
    solver.fails = lambda call, problem: True  # from now on every QP fails
    n = cfg.horizon_steps
    later = walking_state(cfg, gait)
    later.time = cfg.dt
    later.com_pos = first.com_pos[0]
    later.com_vel = first.com_vel[0]
    plan = nmpc.update(later)
    assert plan.stats.status is NmpcStatus.QP_FAILED_FALLBACK and plan.stats.status.qp_failed
    assert plan.stats.label == "qp_failed_fallback" and not plan.stats.relaxed
    assert plan.stats.iterations == 0
    # primary, backup and the relaxed retry were all tried
    assert plan.stats.qp_statuses == [f"{FORCED_FAILURE}>scripted:{FORCED_FAILURE}>relaxed:{FORCED_FAILURE}"]
    assert is_relaxed(solver.last_problem)
    # the accelerations are the previous ones shifted by one sample (last one repeated)
    np.testing.assert_array_equal(plan.com_acc[: n - 1], first.com_acc[1:])
    np.testing.assert_array_equal(plan.com_acc[-1], first.com_acc[-1])
    # and the trajectory from the same initial state is the previous plan shifted (measured 8.3e-17 m)
    np.testing.assert_allclose(plan.com_pos[: n - 1], first.com_pos[1:], rtol=0, atol=3e-16)
    np.testing.assert_array_equal(plan.step_locations, first.step_locations)


def test_relaxed_retry_rescues_an_infeasible_qp() -> None:
    """Hard CoP and a lateral push: the DCM offset (10) is out of reach; without the state rows it is solvable."""
    cfg = NmpcConfig.finite_feet(hard_cop=True, **CONVERGED)
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)  # ProxQP, quadprog backup: both report the full QP infeasible
    plan = nmpc.update(walking_state(cfg, gait, time=0.2, extra_velocity=(0.3, 0.3)))
    assert plan.stats.status is NmpcStatus.SOLVED and plan.stats.relaxed
    assert plan.stats.label == "solved_relaxed"
    assert any(">relaxed:PROXQP_SOLVED" in s for s in plan.stats.qp_statuses)
    np.testing.assert_allclose(plan.slacks, 0.0, rtol=0, atol=2e-18)  # hard CoP; measured 4.7e-19 m
    _kept_rows_hold_and_dropped_rows_do_not(nmpc, plan)


def test_relaxed_label_when_only_the_relaxed_qps_are_solved() -> None:
    cfg = NmpcConfig.finite_feet(**CONVERGED)
    gait = GaitSchedule()
    solver = fails_unless_relaxed()
    nmpc = Nmpc(cfg, gait, solver=solver, backup_solver=None)
    plan = nmpc.update(walking_state(cfg, gait, time=0.2, extra_velocity=(0.5, 0.3)))
    assert plan.stats.status in (NmpcStatus.SOLVED, NmpcStatus.MAX_ITERATIONS) and plan.stats.relaxed
    assert plan.stats.label == f"{plan.stats.status.value}_relaxed"
    assert plan.stats.qp_statuses[0] == f"{FORCED_FAILURE}>relaxed:solved"
    assert plan.stats.iterations == len(plan.stats.qp_statuses) >= 2
    _kept_rows_hold_and_dropped_rows_do_not(nmpc, plan)


def test_a_later_qp_failing_keeps_the_last_good_iterate() -> None:
    cfg = NmpcConfig.finite_feet(sqp_max_iterations=5, **FIXED_ITERATIONS)
    gait = GaitSchedule()
    state = walking_state(cfg, gait, extra_velocity=(0.2, 0.1))
    nmpc = Nmpc(cfg, gait, solver=fails_from_call(2), backup_solver=None)  # fails on the 2nd SQP iteration
    plan = nmpc.update(state)
    assert plan.stats.status is NmpcStatus.QP_FAILED_PARTIAL and plan.stats.status.qp_failed
    # the relaxed retry failed as well: no relaxed label
    assert plan.stats.label == "qp_failed_partial" and not plan.stats.relaxed
    assert plan.stats.iterations == 1
    assert plan.stats.qp_statuses[1] == f"{FORCED_FAILURE}>relaxed:{FORCED_FAILURE}"
    one = Nmpc(cfg.with_(sqp_max_iterations=1), gait, solver=never_fails(), backup_solver=None).update(state)
    np.testing.assert_array_equal(plan.com_acc, one.com_acc)
    np.testing.assert_array_equal(plan.step_locations, one.step_locations)


def test_partial_after_a_relaxed_step_keeps_the_relaxed_label() -> None:
    cfg = NmpcConfig.finite_feet(sqp_max_iterations=5, **FIXED_ITERATIONS)
    gait = GaitSchedule()
    # full QPs always fail; the first relaxed retry (call 2) is solved, every later call fails
    solver = ScriptedSolver(lambda call, problem: not (is_relaxed(problem) and call == 2))
    plan = Nmpc(cfg, gait, solver=solver, backup_solver=None).update(walking_state(cfg, gait))
    assert plan.stats.status is NmpcStatus.QP_FAILED_PARTIAL and plan.stats.relaxed
    assert plan.stats.label == "qp_failed_partial_relaxed"
    assert plan.stats.iterations == 1


def test_backup_solver_rescues_a_failed_primary_qp() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait, solver=always_fails())  # quadprog, the configuration's backup, rescues every QP
    assert nmpc.backup_solver is not None and nmpc.backup_solver.name == "quadprog"
    plan = nmpc.update(walking_state(cfg, gait))
    assert plan.stats.status in (NmpcStatus.SOLVED, NmpcStatus.MAX_ITERATIONS) and not plan.stats.relaxed
    assert plan.stats.qp_statuses[0] == f"{FORCED_FAILURE}>quadprog:solved"
    assert nmpc.backup_solves == plan.stats.iterations >= 1
