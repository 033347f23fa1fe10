"""The QP workspaces, DAQP and ProxQP (first solve creates, later solves update, cold re-solves), on small QPs with
hand-derived solutions, against each other on recorded whole-body QPs, and the FaultInjectingQp decorator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import quadprog

from controller.config import SolverConfig, WbcConfig
from controller.qp_workspace import DaqpWorkspace, FaultInjectingQp, ProxQpWorkspace, QpStatus, make_workspace
from controller.wbc import WholeBodyController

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
    stance = np.abs(a).max(axis=1) > 0.0  # a swing foot's contact rows are 0 = 0, which quadprog refuses
    a, b = a[stance], b[stance]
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


def test_daqp_reports_an_unbounded_qp_as_dual_infeasible() -> None:
    """x_3 has no curvature and no bound, and the cost falls along it: DAQP's exit flag -3."""
    result = DaqpWorkspace(SolverConfig()).solve(np.diag([1.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0]),
                                                 np.zeros((0, 3)), np.zeros(0), np.array([[1.0, 0.0, 0.0]]),
                                                 np.array([-1.0]), np.array([1.0]))
    assert result.status is QpStatus.DUAL_INFEASIBLE and not result.solved and result.detail == "daqp exit flag -3"


def test_daqp_reports_its_iteration_limit() -> None:
    qp = _recorded_ticks()[1]
    result = DaqpWorkspace(SolverConfig(max_iter=1)).solve(*qp)
    assert result.status is QpStatus.MAX_ITER_REACHED and not result.solved and result.detail == "daqp exit flag -4"


@pytest.mark.parametrize("field, value", [("backend", "osqp"), ("eps_abs", 0.0), ("eps_infeasibility", float("nan")),
                                          ("max_iter", 0), ("max_iter", 2.5), ("warm_start", 1)])
def test_bad_solver_settings_are_refused_by_name(field, value) -> None:
    with pytest.raises(ValueError, match=f"SolverConfig.{field}"):
        SolverConfig(**{field: value})


# ------------------------------------------------------------------ variables held at zero (DAQP leaves them out)
HELD_ROW = np.array([[0.0, 0.0, 1.0]])  # with bounds [0, 0]: x_3 = 0 at every feasible point


def test_daqp_leaves_out_a_variable_held_at_zero_and_returns_the_whole_solution() -> None:
    """x_3 held at zero by its own row: marked or not, the solution is the whole QP's, (0, 1, 0); marked, DAQP
    gets 2 variables and the equality only, and the cold re-solve solves that reduced QP again."""
    g, zero = -np.array([1.0, 2.0, 3.0]), np.array([False, False, True])
    for marked, size in ((None, (3, 2)), (zero, (2, 1))):
        workspace = DaqpWorkspace(SolverConfig())
        result = workspace.solve(H, g, A, B, HELD_ROW, np.zeros(1), np.zeros(1), marked)
        assert result.solved and workspace.solved_size == size
        np.testing.assert_allclose(result.x, [0.0, 1.0, 0.0], atol=TOL)
    assert result.x[2] == 0.0
    cold = workspace.solve_cold()
    assert cold.solved and workspace.solved_size == (2, 1)
    np.testing.assert_allclose(cold.x, [0.0, 1.0, 0.0], atol=TOL)


@pytest.mark.parametrize("bounds, solution", [((0.5, 1.0), (-0.5, 0.5, 1.0)), ((-1.0, -0.5), (0.25, 1.25, -0.5)),
                                              ((np.nan, 0.0), None)])
def test_daqp_solves_the_whole_qp_when_a_row_left_out_would_not_hold_at_zero(bounds, solution) -> None:
    """A marked x_3 whose row excludes 0 from above (0.5 <= x_3 <= 1) or from below (-1 <= x_3 <= -0.5), or has a
    NaN bound: the whole QP goes to DAQP, and for the first two the row's bound nearest the unconstrained
    x_3 = 4/3 is active."""
    lower, upper = np.array([bounds[0]]), np.array([bounds[1]])
    workspace = DaqpWorkspace(SolverConfig())
    result = workspace.solve(H, -np.array([1.0, 2.0, 3.0]), A, B, HELD_ROW, lower, upper,
                             np.array([False, False, True]))
    assert workspace.solved_size == (3, 2)
    if solution is not None:
        assert result.solved
        np.testing.assert_allclose(result.x, solution, atol=TOL)


# ------------------------------------------------------------------ deferred rows (DAQP checks them after)
def test_daqp_keeps_the_solution_without_deferred_rows_that_hold() -> None:
    """x_3 <= 1 deferred and inactive at (3, 2, 1) - 5/3: DAQP gets the equality only, and the solution is the
    whole QP's; the cold re-solve defers the row again."""
    workspace = DaqpWorkspace(SolverConfig())
    result = workspace.solve(H, -np.array([3.0, 2.0, 1.0]), A, B, C, LOWER, UPPER, None, 1)
    assert result.solved and workspace.solved_size == (3, 1)
    np.testing.assert_allclose(result.x, [4.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0], atol=TOL)
    cold = workspace.solve_cold()
    assert cold.solved and workspace.solved_size == (3, 1)
    np.testing.assert_allclose(cold.x, result.x, atol=TOL)


@pytest.mark.parametrize("zero", [None, np.array([False, False, False, True])])
def test_daqp_solves_with_a_deferred_row_the_first_solve_violates(zero) -> None:
    """x_3 <= 1 deferred, but the QP without it has x_3 = 4/3: the whole QP is solved, x = (-1/2, 1/2, 1), its
    iterations those of both solves. The row's dual is kept: the next solve, warm-started, takes fewer.
    With a fourth variable held at zero by its own row and marked, the same through the reduced QP."""
    h, a, c = np.eye(4), np.array([[1.0, 1.0, 1.0, 0.0]]), np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0]])
    lower, upper = np.array([0.0, -1.0e20]), np.array([0.0, 1.0])
    g = -np.array([1.0, 2.0, 3.0, 0.0])
    without = DaqpWorkspace(SolverConfig()).solve(h, g, a, B, c[:1], lower[:1], upper[:1], zero)
    assert without.solved and without.x[2] > 1.0 + 0.3  # the deferred row is violated by the first solve
    workspace = DaqpWorkspace(SolverConfig())
    result = workspace.solve(h, g, a, B, c, lower, upper, zero, 1)
    assert result.solved and workspace.solved_size == ((3, 2) if zero is not None else (4, 3))
    np.testing.assert_allclose(result.x, [-0.5, 0.5, 1.0, 0.0], atol=TOL)
    assert result.iterations == without.iterations + DaqpWorkspace(SolverConfig()).solve(
        h, g, a, B, c, lower, upper, zero).iterations
    warm = workspace.solve(h, g, a, B, c, lower, upper, zero, 1)
    np.testing.assert_allclose(warm.x, result.x, atol=TOL)
    # the first solve fails the check again; the whole QP, warm-started at its solution, takes DAQP's one
    # confirming iteration (measured 1 + 1 against 1 + 2 cold)
    assert warm.iterations < result.iterations


def test_daqp_solves_the_whole_qp_when_the_first_solve_fails() -> None:
    """Without its deferred row the QP is infeasible (x_1 + x_2 + x_3 = 1, each x_i <= -0.1): the whole QP is
    solved, and reported infeasible as well."""
    c = np.vstack([np.eye(3), C])
    lower, upper = np.full(4, -1.0e20), np.array([-0.1, -0.1, -0.1, 1.0])
    workspace = DaqpWorkspace(SolverConfig())
    result = workspace.solve(H, np.zeros(3), A, B, c, lower, upper, None, 1)
    assert result.primal_infeasible and workspace.solved_size == (3, 5)


@pytest.mark.parametrize("deferred", [-1, 2])
def test_daqp_refuses_more_deferred_rows_than_c_has(deferred) -> None:
    with pytest.raises(ValueError, match="deferred"):
        DaqpWorkspace(SolverConfig()).solve(H, np.zeros(3), A, B, C, LOWER, UPPER, None, deferred)


class _Recorder:
    """A DAQP workspace that keeps copies of the data of its last solve."""

    def __init__(self) -> None:
        self.inner = DaqpWorkspace(SolverConfig())
        self.data: tuple[np.ndarray, ...] = ()

    def solve(self, *data: np.ndarray):
        self.data = tuple(array.copy() if isinstance(array, np.ndarray) else array for array in data)
        return self.inner.solve(*data)

    def solve_cold(self):
        return self.inner.solve_cold()


def test_daqp_without_an_unloaded_foot_solves_the_whole_body_qp(robot, random_state, stand_command) -> None:
    """Whole-body QPs of double support, single support with the right foot unloaded (its 7 force variables and its
    17 rows left out), double, and single with the left foot unloaded (the variables kept are not contiguous),
    warm-started in turn: each solution is quadprog's of the whole QP, to 1e-6, the unloaded foot's forces exactly
    zero, and the warm start across the contact changes gives the cold solution. The torque limits, inactive here,
    are deferred: the QP handed to DAQP has none of their rows, and the solution is that of the QP with them."""
    recorder = _Recorder()
    wbc = WholeBodyController(robot, WbcConfig(), qp=recorder)
    q, v = random_state(3, velocity_std=0.2)
    robot.update(q, v, wbc.extra_frames)
    n, m = wbc.layout.n, wbc.dynamics.n_rows + wbc.contacts.n_rows + wbc.torque_limits.n_rows + wbc.cop.n_rows \
        + wbc.friction.n_rows
    right = wbc.layout.force_slice(1)
    dropped_rows = wbc.contacts.n_rows // 2 + wbc.layout.points_per_foot + 1 + wbc.friction.rows_per_foot
    m -= wbc.torque_limits.n_rows  # deferred, and inactive
    cases = [((True, True), (1.0, 1.0), (n, m)), ((True, False), (1.0, 0.0), (n - 7, m - dropped_rows)),
             ((True, True), (0.5, 0.5), (n, m)), ((False, True), (0.0, 1.0), (n - 7, m - dropped_rows))]
    for in_contact, loads, size in cases:
        output = wbc.step(q, v, stand_command(in_contact=in_contact, loads=loads), update_model=False)
        assert output.ok and recorder.inner.solved_size == size
        *qp, zero, deferred = recorder.data
        assert deferred == wbc.torque_limits.n_rows
        x = np.concatenate([output.v_dot, output.force_variables])
        cost = _feasible_cost(x, qp, 1e-8)
        np.testing.assert_allclose(x, _quadprog_without(qp, zero), atol=1e-6)
        cold = DaqpWorkspace(SolverConfig(warm_start=False)).solve(*qp, zero)
        np.testing.assert_allclose(cold.x, x, atol=1e-9)
        whole = DaqpWorkspace(SolverConfig()).solve(*qp)  # no variable left out
        assert whole.solved and cost <= _feasible_cost(whole.x, qp, 1e-5) + 1e-9 * abs(cost)
        if all(in_contact):
            assert zero is None  # nothing to leave out: no mask
        else:
            unloaded = right if not in_contact[1] else wbc.layout.force_slice(0)
            assert zero[unloaded].all() and zero.sum() == unloaded.stop - unloaded.start
            assert not x[unloaded].any()


def _quadprog_without(qp: list[np.ndarray], zero: np.ndarray | None) -> np.ndarray:
    """quadprog's minimiser of ``qp`` with the variables ``zero`` set to zero and the rows left with no
    coefficient dropped (the whole single-support QP is degenerate for quadprog: its unloaded foot's corner rows
    and their sum are all active), in numpy, independently of the workspace's kernel."""
    if zero is None:
        return _quadprog_solution(qp)
    h, g, a, b, c, l, u = qp
    free = ~zero
    a, c = a[:, free], c[:, free]
    stance, involved = np.abs(a).max(axis=1) > 0.0, np.abs(c).max(axis=1) > 0.0
    y = _quadprog_solution([h[np.ix_(free, free)], g[free], a[stance], b[stance], c[involved], l[involved],
                            u[involved]])
    x = np.zeros(zero.shape)
    x[free] = y
    return x
