"""ProxQpWorkspace (init once, update after, cold re-solves) on small QPs with hand-derived solutions, and the
FaultInjectingQp decorator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from controller.config import SolverConfig
from controller.qp_workspace import FaultInjectingQp, ProxQpWorkspace, QpStatus

# min 1/2 |x|^2 + g^T x  s.t.  x_1 + x_2 + x_3 = 1,  x_3 <= u
H, A, B, C = np.eye(3), np.ones((1, 3)), np.ones(1), np.array([[0.0, 0.0, 1.0]])
LOWER, UPPER = np.array([-1.0e20]), np.array([1.0])
TOL = 1e-5  # the solver's eps_abs; measured errors 2e-6


def _solve(workspace, g: np.ndarray, upper: np.ndarray = UPPER):
    return workspace.solve(H, g, A, B, C, LOWER, upper)


def test_first_solve_initialises_and_later_solves_update_the_data() -> None:
    workspace = ProxQpWorkspace(SolverConfig())
    first = _solve(workspace, -np.array([1.0, 2.0, 3.0]))  # x_3 <= 1 active: x = (-1/2, 1/2, 1)
    assert first.solved and first.iterations > 0 and first.solve_time_s > 0.0
    np.testing.assert_allclose(first.x, [-0.5, 0.5, 1.0], atol=TOL)
    second = _solve(workspace, -np.array([3.0, 2.0, 1.0]))  # bound inactive: x = (3, 2, 1) - 5/3
    assert second.solved
    np.testing.assert_allclose(second.x, [4.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0], atol=TOL)


def test_cold_solves_reuse_the_last_data() -> None:
    workspace = ProxQpWorkspace(SolverConfig())
    with pytest.raises(RuntimeError):
        workspace.solve_cold()
    _solve(workspace, -np.array([3.0, 2.0, 1.0]))
    cold = workspace.solve_cold()
    assert cold.solved
    np.testing.assert_allclose(cold.x, [4.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0], atol=TOL)


def test_infeasible_qp_reports_primal_infeasible() -> None:
    result = ProxQpWorkspace(SolverConfig()).solve(H, np.zeros(3), A, B, np.eye(3), np.zeros(3), np.zeros(3))
    assert result.primal_infeasible and not result.solved


def test_fault_injection_fails_every_solve_while_failing() -> None:
    workspace = FaultInjectingQp(ProxQpWorkspace(SolverConfig()), failing=True)
    results = (_solve(workspace, -np.ones(3)), workspace.solve_cold())
    for result in results:
        assert result.status == QpStatus.PROXQP_NOT_RUN and not result.solved
        assert result.x.shape == (3,) and np.isnan(result.x).all()
    workspace.failing = False
    result = _solve(workspace, -np.array([1.0, 2.0, 3.0]))
    assert result.solved
    np.testing.assert_allclose(result.x, [-0.5, 0.5, 1.0], atol=TOL)


def test_a_tight_touch_down_qp_is_solved_not_declared_infeasible() -> None:
    """Whole-body QPs recorded in the push scenario: the first tick's (which sets ProxQP's preconditioner), the
    tick before a touch-down and the tick 1 ms after it, when the landing foot's normal forces are bounded by
    2e-4 m g. The last is feasible (quadprog solves it), but with ProxQP's default infeasibility tolerance 1e-4
    its cold re-solve reported PROXQP_PRIMAL_INFEASIBLE and the tick fell back to damped torques (docs/tuning.md)."""
    data = np.load(Path(__file__).with_name("data") / "touchdown_qp.npz")
    ticks = [[data[f"{name}_{key}"] for key in ("h", "g", "a", "b", "c", "l", "u")]
             for name in ("first", "previous", "touchdown")]

    def cold_touchdown(eps: float):
        workspace = ProxQpWorkspace(SolverConfig(eps_infeasibility=eps))
        for qp in ticks:
            workspace.solve(*qp)
        return workspace.solve_cold()

    solved = cold_touchdown(SolverConfig().eps_infeasibility)
    assert solved.solved
    _, _, a, b, c, l, u = ticks[-1]
    x = solved.x
    assert np.abs(a @ x - b).max() < 1e-4 and (l - c @ x).max() < 1e-4 and (c @ x - u).max() < 1e-4
    assert cold_touchdown(1e-4).primal_infeasible
