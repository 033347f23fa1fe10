"""SQP loop: termination value (12), monotone decrease on a fixed problem, fallback on a failed QP."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig
from planner.qp_solvers import QpResult

from test_planner_common import walking_state


@pytest.mark.parametrize("solver,noise_floor", [("quadprog", 1e-12), ("proxqp", 1e-8)])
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
    assert plan.stats.status == "solved"
    assert plan.stats.epsilon <= 1e-6
    assert plan.stats.iterations < 10
    assert all(e > 1e-6 for e in plan.stats.epsilon_history[:-1])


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


def test_failed_qp_falls_back_to_shifted_previous_plan() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)
    state = walking_state(cfg, gait)
    first = nmpc.update(state)
    n = cfg.horizon_steps

    def failing(problem):
        return QpResult(np.zeros(problem.H.shape[0]), False, "forced_failure", 0, 0.0)

    nmpc.solver.solve = failing  # type: ignore[method-assign]
    assert nmpc.backup_solver is not None
    nmpc.backup_solver.solve = failing  # type: ignore[method-assign]
    later = walking_state(cfg, gait)
    later.time = cfg.dt
    later.com_pos = first.com_pos[0]
    later.com_vel = first.com_vel[0]
    plan = nmpc.update(later)
    assert plan.stats.status == "qp_failed_fallback"
    assert plan.stats.iterations == 0
    # the accelerations are the previous ones shifted by one sample (last one repeated)
    np.testing.assert_allclose(plan.com_acc[: n - 1], first.com_acc[1:], atol=1e-12)
    np.testing.assert_allclose(plan.com_acc[-1], first.com_acc[-1], atol=1e-12)
    # and the trajectory from the same initial state is the previous plan shifted
    np.testing.assert_allclose(plan.com_pos[: n - 1], first.com_pos[1:], atol=1e-9)
    np.testing.assert_allclose(plan.step_locations, first.step_locations, atol=1e-12)
    for value in (plan.com_pos, plan.cop, plan.slacks, plan.final_dcm_offset):
        assert np.all(np.isfinite(value))


def test_backup_solver_rescues_a_failed_primary_qp() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)  # ProxQP, quadprog as backup
    nmpc.solver.solve = lambda p: QpResult(np.zeros(p.H.shape[0]), False, "forced_failure", 0, 0.0)  # type: ignore
    plan = nmpc.update(walking_state(cfg, gait))
    assert plan.stats.status in ("solved", "max_iterations")
    assert plan.stats.qp_statuses[0] == "forced_failure>quadprog:solved"
    assert nmpc.backup_solves == plan.stats.iterations >= 1


@pytest.mark.parametrize("solver", ["proxqp", "quadprog"])
def test_random_states_never_crash_or_return_nan(solver: str) -> None:
    rng = np.random.default_rng(0)
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait, solver=solver)
    statuses = set()
    for k in range(30):
        state = walking_state(cfg, gait, time=0.1 * k, extra_velocity=tuple(rng.normal(0.0, 0.6, 2)))
        state.step_index = gait.step_index(state.time)
        state.support_side = gait.support_side(state.step_index)
        state.com_pos = state.com_pos + rng.normal(0.0, 0.03, 3)
        state.theta = rng.normal(0.0, 0.05, 2)
        state.theta_rate = rng.normal(0.0, 0.5, 2)
        plan = nmpc.update(state)
        statuses.add(plan.stats.status)
        for name in ("com_pos", "com_vel", "com_acc", "theta", "theta_acc", "cop", "step_locations", "slacks",
                     "final_dcm_offset"):
            assert np.all(np.isfinite(getattr(plan, name))), (k, name, plan.stats)
    assert statuses <= {"solved", "max_iterations", "qp_failed_fallback", "qp_failed_partial"}
