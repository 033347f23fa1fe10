"""ProxQpWorkspace (init once, update after, cold re-solves) on small QPs with hand-derived solutions, and the
FaultInjectingQp decorator."""

from __future__ import annotations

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


def test_cold_solves_reuse_the_last_data_and_can_replace_the_bounds() -> None:
    workspace = ProxQpWorkspace(SolverConfig())
    with pytest.raises(RuntimeError):
        workspace.solve_cold()
    _solve(workspace, -np.array([3.0, 2.0, 1.0]))
    cold = workspace.solve_cold()
    assert cold.solved
    np.testing.assert_allclose(cold.x, [4.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0], atol=TOL)
    bounded = workspace.solve_cold_with_bounds(LOWER, np.array([-1.0]))  # x_3 = -1 active: x = (3/2, 1/2, -1)
    assert bounded.solved
    np.testing.assert_allclose(bounded.x, [1.5, 0.5, -1.0], atol=TOL)


def test_infeasible_qp_reports_primal_infeasible() -> None:
    result = ProxQpWorkspace(SolverConfig()).solve(H, np.zeros(3), A, B, np.eye(3), np.zeros(3), np.zeros(3))
    assert result.primal_infeasible and not result.solved


def test_fault_injection_fails_every_solve_while_failing() -> None:
    workspace = FaultInjectingQp(ProxQpWorkspace(SolverConfig()), failing=True)
    results = (_solve(workspace, -np.ones(3)), workspace.solve_cold(), workspace.solve_cold_with_bounds(LOWER, UPPER))
    for result in results:
        assert result.status == QpStatus.PROXQP_NOT_RUN and not result.solved
        assert result.x.shape == (3,) and np.isnan(result.x).all()
    workspace.failing = False
    result = _solve(workspace, -np.array([1.0, 2.0, 3.0]))
    assert result.solved
    np.testing.assert_allclose(result.x, [-0.5, 0.5, 1.0], atol=TOL)
