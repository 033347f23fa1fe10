"""QP back-ends (planner/qp_solvers.py): ProxQP, quadprog and DAQP agree, report infeasibility without NaN, and
ProxQP and DAQP re-use their solver objects."""

from __future__ import annotations

import numpy as np

import pytest

from planner import ProxQpSolver, QpProblem, QuadprogSolver
from planner.config import QP_SOLVER_NAMES, QpSettings
from planner.qp_solvers import QP_SOLVERS, DaqpSolver, make_qp_solver


def test_solvers_agree_and_report_infeasibility() -> None:
    rng = np.random.default_rng(2)
    n = 6
    m = rng.normal(size=(n, n))
    h = m @ m.T + n * np.eye(n)
    g = rng.normal(size=n)
    c = rng.normal(size=(4, n))
    prob = QpProblem(h, g, np.zeros((1, n)) + np.eye(n)[:1], np.array([0.3]), c, -0.1 * np.ones(4), 0.1 * np.ones(4))
    rp = ProxQpSolver(QpSettings()).solve(prob)
    rq = QuadprogSolver(QpSettings()).solve(prob)
    rd = DaqpSolver(QpSettings()).solve(prob)
    assert rp.success and rq.success and rd.success
    np.testing.assert_allclose(rp.x, rq.x, rtol=0, atol=2e-11)  # measured 4.4e-12 (ProxQP eps_abs 1e-9)
    np.testing.assert_allclose(rd.x, rq.x, rtol=0, atol=1e-12)  # measured 2e-16 (both active-set methods)
    bad = QpProblem(h, g, np.zeros((0, n)), np.zeros(0), np.vstack([np.eye(n)[:1], np.eye(n)[:1]]),
                    np.array([1.0, -np.inf]), np.array([np.inf, 0.0]))
    for solver in (ProxQpSolver(QpSettings()), QuadprogSolver(QpSettings()), DaqpSolver(QpSettings())):
        r = solver.solve(bad)
        assert not r.success
        assert np.all(np.isfinite(r.x))


def test_proxqp_object_is_reused_and_reinitialised_only_on_new_dimensions() -> None:
    rng = np.random.default_rng(4)

    def problem(n: int, m: int) -> QpProblem:
        h = np.eye(n) * 2.0
        return QpProblem(h, rng.normal(size=n), np.zeros((0, n)), np.zeros(0), rng.normal(size=(m, n)),
                         -np.ones(m), np.ones(m), hessian_id=n)

    solver = ProxQpSolver(QpSettings())
    for _ in range(3):
        assert solver.solve(problem(5, 3)).success
    assert solver.num_inits == 1
    assert solver.solve(problem(5, 4)).success
    assert solver.num_inits == 2
    # a reused (dual warm-started) object gives the same answer as a fresh one: measured 0, ProxQP eps_abs 1e-9
    p = problem(5, 4)
    np.testing.assert_allclose(solver.solve(p).x, ProxQpSolver(QpSettings()).solve(p).x, rtol=0, atol=1e-9)


def _quadprog_reference(problem: QpProblem) -> np.ndarray:
    """quadprog called directly on the stacked rows [A; C[l finite]; -C[u finite]] (C^T x >= b form)."""
    import quadprog

    lo, hi = np.isfinite(problem.l), np.isfinite(problem.u)
    cmat = np.vstack([problem.A, problem.C[lo], -problem.C[hi]])
    bvec = np.concatenate([problem.b, problem.l[lo], -problem.u[hi]])
    return quadprog.solve_qp(problem.H, -problem.g, np.ascontiguousarray(cmat.T), bvec, problem.A.shape[0])[0]


def test_quadprog_reused_row_selection_follows_the_pattern_of_finite_bounds() -> None:
    """One solver object over problems whose finite bounds, equality count and size change gives what quadprog
    gives on the rows stacked afresh (the row selection and buffers are rebuilt when the pattern changes)."""
    rng = np.random.default_rng(5)
    solver = QuadprogSolver(QpSettings())
    for index, (n, n_eq, lower, upper) in enumerate([(5, 1, [-1.0, -np.inf, -1.0], [1.0, 1.0, np.inf]),
                                  (5, 1, [-1.0, -np.inf, -1.0], [1.0, 1.0, np.inf]),
                                  (5, 0, [-np.inf, -1.0, -1.0], [1.0, np.inf, 1.0]),
                                  (5, 0, [-np.inf, -1.0, -np.inf], [1.0, np.inf, 1.0]),  # the pattern alone
                                  (6, 2, [-1.0, -1.0, -1.0, -np.inf], [1.0, 1.0, 1.0, 0.5])]):
        m = rng.normal(size=(n, n))
        problem = QpProblem(m @ m.T + n * np.eye(n), rng.normal(size=n), rng.normal(size=(n_eq, n)),
                            0.1 * rng.normal(size=n_eq), rng.normal(size=(len(lower), n)), np.array(lower),
                            np.array(upper), hessian_id=index)
        result = solver.solve(problem)
        assert result.success
        np.testing.assert_allclose(result.x, _quadprog_reference(problem), rtol=0, atol=1e-12)  # measured 6e-17


def _numpy_violation(problem: QpProblem, x: np.ndarray) -> float:
    """The largest row violation written with numpy's reductions and Python's max."""
    viol = float(np.max(np.abs(problem.A @ x - problem.b))) if problem.A.shape[0] else 0.0
    if problem.C.shape[0]:
        cx = problem.C @ x
        viol = max(viol, float(np.max(problem.l - cx)), float(np.max(cx - problem.u)))
    return viol


@pytest.mark.parametrize("n_eq, n_in", [(2, 5), (0, 5), (2, 0), (0, 0), (1, 1)])
def test_the_largest_violation_is_numpys_and_pythons_maximum_nan_included(n_eq: int, n_in: int) -> None:
    rng = np.random.default_rng(n_eq + 7 * n_in)
    n = 4
    for trial in range(30):
        problem = QpProblem(np.eye(n), np.zeros(n), rng.normal(size=(n_eq, n)), rng.normal(size=n_eq),
                            rng.normal(size=(n_in, n)), rng.normal(size=n_in) - 1.0, rng.normal(size=n_in) + 1.0)
        if n_in:
            problem.l[rng.random(n_in) < 0.3] = -np.inf
            problem.u[rng.random(n_in) < 0.3] = np.inf
        x = rng.normal(size=n)
        if trial % 3 == 1 and n_eq:
            problem.b[rng.integers(n_eq)] = np.nan  # a NaN among the equalities comes first: it is the answer
        if trial % 3 == 2 and n_in:
            problem.u[rng.integers(n_in)] = np.nan  # among the upper rows: Python's max keeps what came before
        expected = _numpy_violation(problem, x)
        got = problem.max_violation(x)
        assert (np.isnan(got) and np.isnan(expected)) or got == expected


def test_daqp_workspace_is_updated_warm_and_starts_cold_after_a_failure() -> None:
    """One DAQP solver object over a sequence of problems (the Hessian, the rows, their bounds and the
    dimensions change; one is infeasible) gives what quadprog gives on each alone, and the warm start from the
    previous active set takes fewer iterations than a cold start on problems that differ little."""
    rng = np.random.default_rng(6)
    n, m = 8, 12
    base = rng.normal(size=(m, n))
    gradient = 5.0 * rng.normal(size=n)

    def problem(index: int, n_in: int = m, infeasible: bool = False) -> QpProblem:
        h = np.diag(1.0 + np.arange(n)) if index < 3 else np.eye(n) * 3.0
        rows = base[:n_in] + 1e-3 * rng.normal(size=(n_in, n))
        lower, upper = -0.2 * np.ones(n_in), 0.2 * np.ones(n_in)
        if infeasible:
            rows[1], lower[1], upper[0], rows[0] = rows[0], 1.0, -1.0, rows[0]  # row 0 <= -1 and row 0 >= 1
        return QpProblem(h, gradient + 0.01 * rng.normal(size=n), np.eye(n)[:1], np.array([0.05]), rows, lower,
                         upper, hessian_id=0 if index < 3 else 1)

    solver = DaqpSolver(QpSettings())
    sequence = [problem(0), problem(1), problem(2), problem(3), problem(4, infeasible=True), problem(5),
                problem(6, n_in=m - 2), problem(7, n_in=m - 2)]
    warm_iterations, cold_iterations = [], []
    for index, p in enumerate(sequence):
        result = solver.solve(p)
        reference = QuadprogSolver(QpSettings()).solve(p)
        assert result.success == reference.success, index
        if not result.success:
            assert np.all(np.isfinite(result.x))
            continue
        np.testing.assert_allclose(result.x, reference.x, rtol=0, atol=1e-10)  # measured 4e-16
        if index in (1, 2, 3, 7):  # warm: the previous problem was solved with the same dimensions
            warm_iterations.append(result.iterations)
            cold_iterations.append(DaqpSolver(QpSettings()).solve(p).iterations)
    assert sum(warm_iterations) < sum(cold_iterations), (warm_iterations, cold_iterations)


def test_every_solver_is_made_by_name_and_an_unknown_one_is_refused() -> None:
    assert tuple(QP_SOLVERS) == QP_SOLVER_NAMES  # the names QpSettings.backup_solver accepts
    with pytest.raises(ValueError, match="QpSettings.backup_solver"):
        QpSettings(backup_solver="osqp")
    for name, cls in QP_SOLVERS.items():
        assert isinstance(make_qp_solver(name, QpSettings()), cls)
    with pytest.raises(ValueError, match="unknown QP solver 'osqp'"):
        make_qp_solver("osqp", QpSettings())


@pytest.mark.parametrize("field, value", [("daqp_primal_tol", 0.0), ("daqp_primal_tol", float("nan")),
                                          ("daqp_iter_limit", 0), ("daqp_iter_limit", 2.5),
                                          ("daqp_iter_limit", True)])
def test_bad_daqp_settings_are_refused_by_name(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=f"QpSettings.{field}"):
        QpSettings(**{field: value})


def test_daqp_settings_reach_the_solver() -> None:
    """The iteration cap is DAQP's: a cap of 1 fails a problem that needs several active-set changes."""
    rng = np.random.default_rng(7)
    n = 6
    p = QpProblem(np.eye(n), 10.0 * rng.normal(size=n), np.zeros((0, n)), np.zeros(0), np.eye(n),
                  -0.1 * np.ones(n), 0.1 * np.ones(n))
    assert DaqpSolver(QpSettings()).solve(p).iterations > 1
    capped = DaqpSolver(QpSettings(daqp_iter_limit=1)).solve(p)
    assert not capped.success and "exit flag -4" in capped.status


def test_daqp_follows_a_change_of_the_equality_count_at_the_same_number_of_rows() -> None:
    """Problems of 3 equalities + 3 inequalities, then 2 + 4, then 3 + 3 (the same 6 stacked rows): each is
    solved as itself (before the fix the 2 + 4 problem kept row 2 as an equality: 0.41 off quadprog's)."""
    rng = np.random.default_rng(8)
    n = 6
    solver = DaqpSolver(QpSettings())
    for n_eq in (3, 2, 3):
        n_in = 6 - n_eq
        p = QpProblem(np.eye(n) * 2.0, rng.normal(size=n), rng.normal(size=(n_eq, n)), 0.1 * rng.normal(size=n_eq),
                      rng.normal(size=(n_in, n)), -np.ones(n_in), np.ones(n_in), hessian_id=0)
        result = solver.solve(p)
        assert result.success
        np.testing.assert_allclose(p.A @ result.x, p.b, rtol=0, atol=1e-12)
        np.testing.assert_allclose(result.x, QuadprogSolver(QpSettings()).solve(p).x, rtol=0, atol=1e-10)


def test_quadprogs_routine_called_directly_gives_the_bits_and_statuses_of_its_wrapper() -> None:
    """The solver calls quadprog's qpgen2_ on its own buffers: the same solution bits, iteration counts and failure
    statuses as through ``quadprog.solve_qp``, over feasible, infeasible and not positive definite problems, one
    solver object each (its buffers kept across solves, rebuilt when the pattern of finite bounds changes)."""
    from planner.quadprog_call import load_qpgen2

    assert load_qpgen2() is not None, "the installed quadprog exports no qpgen2_: every solve pays its wrapper"
    rng = np.random.default_rng(11)
    direct, wrapped = QuadprogSolver(QpSettings()), QuadprogSolver(QpSettings(), direct=False)
    assert direct.calls_the_routine and not wrapped.calls_the_routine
    statuses = set()
    for trial in range(60):
        n, n_eq, n_in = 8, int(rng.integers(0, 3)), 12
        m = rng.normal(size=(n, n))
        h = m @ m.T + (0.1 if trial % 7 else -50.0) * np.eye(n)  # every 7th indefinite
        lower, upper = rng.normal(size=n_in) - 1.0, rng.normal(size=n_in) + 1.0
        lower[rng.random(n_in) < 0.3] = -np.inf
        upper[rng.random(n_in) < 0.3] = np.inf
        if trial % 5 == 4:
            lower[0], upper[0] = 1.0, -1.0  # inconsistent
        problem = QpProblem(h, rng.normal(size=n), rng.normal(size=(n_eq, n)), rng.normal(size=n_eq),
                            rng.normal(size=(n_in, n)), lower, upper, hessian_id=trial)
        for _ in range(2):  # the second solve reuses the factor of the Hessian and the buffers
            a, b = direct.solve(problem), wrapped.solve(problem)
            assert (a.success, a.status, a.iterations) == (b.success, b.status, b.iterations)
            assert _bitwise(a.x, b.x)
            statuses.add(a.status)
    assert statuses == {"solved", "infeasible: constraints are inconsistent, no solution",
                        "hessian_not_positive_definite"}


def _bitwise(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.all(a.view(np.uint64) == b.view(np.uint64)))


def test_the_routines_buffers_take_only_the_rows_they_were_made_for() -> None:
    from planner.quadprog_call import Qpgen2Call, load_qpgen2

    call = Qpgen2Call(load_qpgen2(), 4, 6)
    r_inv = np.asfortranarray(np.eye(4))
    for rows in (0, 7):
        with pytest.raises(ValueError, match=f"1 to 6 rows here, got {rows}"):
            call.solve(r_inv, rows, 0)
    call.constraints[:1] = np.eye(4)[:1]
    call.bounds[:1] = 2.0  # x_0 >= 2
    call.linear[:] = 0.0
    code, x, iterations = call.solve(r_inv, 1, 0)
    assert code == 0 and iterations == 2
    np.testing.assert_allclose(x, [2.0, 0.0, 0.0, 0.0], atol=1e-15)


def test_daqp_reports_a_hessian_that_is_not_positive_definite_and_recovers_at_the_next_problem() -> None:
    """The least-distance form needs the Hessian's Cholesky factor: an indefinite Hessian is a reported failure
    (finite x), and the next, positive definite, problem of the same solver is solved as a fresh solver solves it."""
    rng = np.random.default_rng(9)
    n = 5
    rows = rng.normal(size=(3, n))
    bad = QpProblem(np.diag([1.0, 1.0, -1.0, 1.0, 1.0]), rng.normal(size=n), np.zeros((0, n)), np.zeros(0), rows,
                    -np.ones(3), np.ones(3), hessian_id=1)
    good = QpProblem(np.eye(n) * 3.0, rng.normal(size=n), np.zeros((0, n)), np.zeros(0), rows, -np.ones(3),
                     np.ones(3), hessian_id=1)  # the same identity as the failed one's: it must be factored anyway
    solver = DaqpSolver(QpSettings())
    failed = solver.solve(bad)
    assert not failed.success and failed.status == "hessian_not_positive_definite"
    assert np.all(np.isfinite(failed.x))
    result = solver.solve(good)
    assert result.success
    np.testing.assert_allclose(result.x, QuadprogSolver(QpSettings()).solve(good).x, rtol=0, atol=1e-12)


def test_daqp_hands_over_only_the_bounds_when_no_row_changed() -> None:
    """A problem with the previous one's rows and other bounds (as the SQP's relaxed retry): no row is transformed
    or handed to DAQP again, and the solution is a fresh solver's; then new rows are taken up again."""
    rng = np.random.default_rng(10)
    n, m = 6, 8
    h = np.eye(n) * 2.0 + 0.1
    rows = rng.normal(size=(m, n))

    def problem(bound: float, c: np.ndarray) -> QpProblem:
        return QpProblem(h, rng.normal(size=n), np.eye(n)[:1], np.array([0.1]), c, -bound * np.ones(m),
                         bound * np.ones(m), hessian_id=0)

    solver = DaqpSolver(QpSettings())
    for p, transformed in ((problem(0.3, rows), m + 1), (problem(0.05, rows), 0), (problem(0.2, rows + 0.1), m)):
        result = solver.solve(p)
        assert result.success and solver._form.rows_transformed == transformed
        np.testing.assert_allclose(result.x, QuadprogSolver(QpSettings()).solve(p).x, rtol=0, atol=1e-12)
