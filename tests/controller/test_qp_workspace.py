"""The QP workspaces, DAQP and ProxQP (first solve creates, later solves update, cold re-solves), on small QPs with
hand-derived solutions, against each other on recorded whole-body QPs, and the FaultInjectingQp decorator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import quadprog

from controller.config import SolverConfig
from controller.qp_workspace import DaqpWorkspace, FaultInjectingQp, ProxQpWorkspace, QpStatus, make_workspace

# min 1/2 |x|^2 + g^T x  s.t.  x_1 + x_2 + x_3 = 1,  x_3 <= u
H, A, B, C = np.eye(3), np.ones((1, 3)), np.ones(1), np.array([[0.0, 0.0, 1.0]])
LOWER, UPPER = np.array([-1.0e20]), np.array([1.0])
TOL = 1e-5  # the solver's eps_abs; measured errors 2e-6


def _solve(workspace, g: np.ndarray, upper: np.ndarray = UPPER):
    return workspace.solve(H, g, A, B, C, LOWER, upper)


BACKENDS = ("daqp", "proxqp")


@pytest.mark.parametrize("backend", BACKENDS)
def test_first_solve_initialises_and_later_solves_update_the_data(backend) -> None:
    workspace = make_workspace(SolverConfig(backend=backend))
    first = _solve(workspace, -np.array([1.0, 2.0, 3.0]))  # x_3 <= 1 active: x = (-1/2, 1/2, 1)
    assert first.solved and first.iterations > 0 and first.solve_time_s > 0.0
    np.testing.assert_allclose(first.x, [-0.5, 0.5, 1.0], atol=TOL)
    second = _solve(workspace, -np.array([3.0, 2.0, 1.0]))  # bound inactive: x = (3, 2, 1) - 5/3
    assert second.solved
    np.testing.assert_allclose(second.x, [4.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0], atol=TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_cold_solves_reuse_the_last_data(backend) -> None:
    workspace = make_workspace(SolverConfig(backend=backend))
    with pytest.raises(RuntimeError):
        workspace.solve_cold()
    _solve(workspace, -np.array([3.0, 2.0, 1.0]))
    cold = workspace.solve_cold()
    assert cold.solved
    np.testing.assert_allclose(cold.x, [4.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0], atol=TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_infeasible_qp_reports_primal_infeasible(backend) -> None:
    workspace = make_workspace(SolverConfig(backend=backend))
    # x_1 + x_2 + x_3 = 1 with every x_i <= -0.1
    result = workspace.solve(H, np.zeros(3), A, B, np.eye(3), np.full(3, -1.0e20), np.full(3, -0.1))
    assert result.primal_infeasible and not result.solved and result.detail


def test_fault_injection_fails_every_solve_while_failing() -> None:
    workspace = FaultInjectingQp(ProxQpWorkspace(SolverConfig()), failing=True)
    results = (_solve(workspace, -np.ones(3)), workspace.solve_cold())
    for result in results:
        assert result.status is QpStatus.NOT_RUN and not result.solved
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


def _recorded_ticks() -> list[list[np.ndarray]]:
    data = np.load(Path(__file__).with_name("data") / "touchdown_qp.npz")
    return [[data[f"{name}_{key}"] for key in ("h", "g", "a", "b", "c", "l", "u")]
            for name in ("first", "previous", "touchdown")]


def _feasible_cost(x: np.ndarray, qp: list[np.ndarray], tol: float) -> float:
    """The objective at x, after checking x is feasible within ``tol``."""
    h, g, a, b, c, l, u = qp
    assert np.abs(a @ x - b).max() < tol and (l - c @ x).max() < tol and (c @ x - u).max() < tol
    return float(0.5 * x @ h @ x + g @ x)


def _quadprog_solution(qp: list[np.ndarray]) -> np.ndarray:
    """The minimiser by quadprog (Goldfarb-Idnani, exact active set), an independent reference."""
    h, g, a, b, c, l, u = qp
    rows = np.vstack([a, c, -c])
    bounds = np.concatenate([b, l, -u])
    return quadprog.solve_qp(h, -g, rows.T, bounds, a.shape[0])[0]


def test_daqp_matches_quadprog_on_recorded_whole_body_qps() -> None:
    """DAQP, warm and cold, on the recorded push-run ticks (a touch-down among them) against quadprog: the same
    minimiser (the QPs are strictly convex, H's eigenvalues at least 1e-3), to 1e-6 (measured 6e-12)."""
    workspace = DaqpWorkspace(SolverConfig())
    for qp in _recorded_ticks():
        assert np.linalg.eigvalsh(qp[0]).min() > 0.99e-3
        expected = _quadprog_solution(qp)
        for result in (workspace.solve(*qp), workspace.solve_cold()):
            assert result.solved
            _feasible_cost(result.x, qp, 1e-8)
            np.testing.assert_allclose(result.x, expected, atol=1e-6)


def test_daqp_warm_start_starts_from_the_previous_active_set() -> None:
    """The same QP twice: warm, the second solve starts on the first's active set (no iteration to add a
    constraint); without warm start, and cold, it adds them again."""
    qp = _recorded_ticks()[1]
    warm = DaqpWorkspace(SolverConfig())
    first, second = warm.solve(*qp), warm.solve(*qp)
    assert first.solved and second.solved and first.iterations > 1
    assert second.iterations < first.iterations
    np.testing.assert_allclose(second.x, first.x, atol=1e-9)
    assert warm.solve_cold().iterations == first.iterations
    cold = DaqpWorkspace(SolverConfig(warm_start=False))
    assert cold.solve(*qp).iterations == cold.solve(*qp).iterations == first.iterations


def test_daqp_reports_its_iteration_limit() -> None:
    qp = _recorded_ticks()[1]
    result = DaqpWorkspace(SolverConfig(max_iter=1)).solve(*qp)
    assert result.status is QpStatus.MAX_ITER_REACHED and not result.solved and result.detail == "daqp exit flag -4"


@pytest.mark.parametrize("field, value", [("backend", "osqp"), ("eps_abs", 0.0), ("eps_infeasibility", float("nan")),
                                          ("max_iter", 0), ("max_iter", 2.5), ("warm_start", 1)])
def test_bad_solver_settings_are_refused_by_name(field, value) -> None:
    with pytest.raises(ValueError, match=f"SolverConfig.{field}"):
        SolverConfig(**{field: value})
