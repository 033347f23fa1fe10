"""The NMPC (planner/nmpc.py): solver injection, constraint satisfaction of its plans, warm-start reset, and which
candidates count as feasible."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcStatus, ProxQpSolver, QuadprogSolver
from planner.qp_solvers import make_qp_solver
from planner.constraints import CopConstraint

from planner_testing import ScriptedSolver, always_fails, fails_unless_relaxed, limit_violations, never_fails
from planner_testing import walking_state

LIMIT_TOLERANCE = 5e-12
"""Allowed excess over a physical limit or the DCM bounds [m, rad, rad/s^2]; measured at most 1.3e-12 (the DCM
offset with ProxQP over the random states below)."""
QP_ROW_TOLERANCE = 3e-9
"""Allowed (scaled) row violation of an accepted QP solution; measured 9.2e-10 (ProxQP, eps_abs = 1e-9)."""


def test_solvers_are_injected_by_name_or_instance() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    default = Nmpc(cfg, gait)
    assert isinstance(default.solver, ProxQpSolver) and isinstance(default.backup_solver, QuadprogSolver)
    assert Nmpc(cfg, gait, solver="quadprog").backup_solver is None  # the configured backup is the primary
    primary, backup = QuadprogSolver(cfg.qp), ProxQpSolver(cfg.qp)
    injected = Nmpc(cfg, gait, solver=primary, backup_solver=backup)
    assert injected.solver is primary and injected.backup_solver is backup
    assert Nmpc(cfg, gait, backup_solver=None).backup_solver is None
    assert isinstance(Nmpc(cfg, gait, solver="quadprog", backup_solver="proxqp").backup_solver, ProxQpSolver)
    with pytest.raises(ValueError, match="unknown QP solver 'osqp'"):
        Nmpc(cfg, gait, solver="osqp")
    with pytest.raises(ValueError, match="backup_solver"):
        Nmpc(cfg, gait, backup_solver=42)  # type: ignore[arg-type]


@pytest.mark.parametrize("solver", ["proxqp", "quadprog", "daqp"])
@pytest.mark.parametrize("push", [(0.0, 0.0), (0.6, 0.3), (-0.4, -0.3)])
def test_converged_plan_satisfies_every_constraint(solver: str, push: tuple[float, float]) -> None:
    # enough SQP iterations to converge, so the nonlinear CoP constraints (17) can be checked on the result
    cfg = NmpcConfig.finite_feet(sqp_max_iterations=20, sqp_epsilon=1e-10)
    gait = GaitSchedule(terrain_heights=(0.0, 0.05))
    recorder = ScriptedSolver(lambda call, problem: False, make_qp_solver(solver, cfg.qp))
    nmpc = Nmpc(cfg, gait, solver=recorder, backup_solver=None)
    plan = nmpc.update(walking_state(cfg, gait, extra_velocity=push))
    assert plan.stats.status in (NmpcStatus.SOLVED, NmpcStatus.MAX_ITERATIONS) and not plan.stats.relaxed
    assert len(recorder.violations) == plan.stats.iterations >= 1
    assert max(recorder.violations) <= QP_ROW_TOLERANCE
    violations = limit_violations(nmpc, plan)
    assert max(violations.values()) <= LIMIT_TOLERANCE, violations
    # the converged iterate satisfies the nonlinear CoP constraints (17): measured max 1.9e-9 (m (m/s^2))
    fam = next(f for f in nmpc.inequalities if isinstance(f, CopConstraint))
    assert np.max(fam.value(nmpc.last_data, nmpc.last_solution)) <= 5e-9
    # so the plan's CoP (1) is inside the region enlarged by the slacks: measured excess 1.7e-10 m
    rel = plan.cop - plan.support_location[:, :2]
    (pxmin, pxmax), (pymin, pymax) = cfg.effective_cop_bounds
    xl, xu, yl, yu = plan.slacks
    excess = np.concatenate(
        [rel[:, 0] - pxmax - xu, pxmin + xl - rel[:, 0], rel[:, 1] - pymax - yu, pymin + yl - rel[:, 1]]
    )
    assert np.max(excess) <= 5e-10


@pytest.mark.parametrize("solver", ["proxqp", "quadprog", "daqp"])
def test_random_states_are_solved_within_the_limits(solver: str) -> None:
    """Pushed, off-gait states (3 SQP iterations as in real time): every update solves, no limit is broken.
    Each back-end on its own (no backup solver), so a failing solver fails the test."""
    rng = np.random.default_rng(0)
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait, solver=solver, backup_solver=None)
    for k in range(30):
        state = walking_state(cfg, gait, time=0.1 * k, extra_velocity=tuple(rng.normal(0.0, 0.6, 2)))
        state.step_index = gait.step_index(state.time)
        state.support_side = gait.support_side(state.step_index)
        state.com_pos = state.com_pos + rng.normal(0.0, 0.03, 3)
        state.theta = rng.normal(0.0, 0.05, 2)
        state.theta_rate = rng.normal(0.0, 0.5, 2)
        plan = nmpc.update(state)
        assert plan.stats.status in (NmpcStatus.SOLVED, NmpcStatus.MAX_ITERATIONS), (k, plan.stats)
        assert not plan.stats.relaxed, (k, plan.stats)
        violations = limit_violations(nmpc, plan)
        assert max(violations.values()) <= LIMIT_TOLERANCE, (k, violations)
        for name in ("com_pos", "com_vel", "com_acc", "theta", "theta_acc", "cop", "step_locations", "slacks"):
            assert np.all(np.isfinite(getattr(plan, name))), (k, name)


def test_reset_forgets_the_warm_start() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    state = walking_state(cfg, gait, time=0.2, extra_velocity=(0.3, 0.1))
    nmpc = Nmpc(cfg, gait, solver="quadprog")
    nmpc.update(walking_state(cfg, gait, time=0.1))
    warm = nmpc.update(state)
    nmpc.reset()
    cold = nmpc.update(state)
    fresh = Nmpc(cfg, gait, solver="quadprog").update(state)
    np.testing.assert_allclose(cold.com_acc, fresh.com_acc, rtol=0, atol=1e-12)  # measured 0 (same QPs)
    # the warm start does change the plan: measured 6.5e-4 m/s^2 (3 SQP iterations from another iterate)
    assert np.max(np.abs(warm.com_acc - cold.com_acc)) > 1e-4


@pytest.mark.parametrize("solver, qp_failed, relaxed", [(never_fails, False, False),
                                                       (fails_unless_relaxed, False, True),
                                                       (always_fails, True, False)])
def test_a_candidate_is_feasible_only_when_its_qps_held_every_row(solver, qp_failed: bool, relaxed: bool) -> None:
    """The step-timing search ranks candidates by this: a relaxed retry (state-bound rows dropped) or a failed QP
    is not feasible, even when the other condition holds."""
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait, solver=solver(), backup_solver=None)
    candidate = nmpc.solve(walking_state(cfg, gait, time=0.2, extra_velocity=(0.3, 0.1)))
    assert (candidate.plan.stats.status.qp_failed, candidate.plan.stats.relaxed) == (qp_failed, relaxed)
    assert candidate.feasible is (not qp_failed and not relaxed)
