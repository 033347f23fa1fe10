"""QP back-ends (planner/qp_solvers.py): ProxQP and quadprog agree, report infeasibility without NaN, and ProxQP
re-uses its solver object."""

from __future__ import annotations

import numpy as np

from planner import ProxQpSolver, QpProblem, QuadprogSolver
from planner.config import QpSettings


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
    assert rp.success and rq.success
    np.testing.assert_allclose(rp.x, rq.x, rtol=0, atol=2e-11)  # measured 4.4e-12 (ProxQP eps_abs 1e-9)
    bad = QpProblem(h, g, np.zeros((0, n)), np.zeros(0), np.vstack([np.eye(n)[:1], np.eye(n)[:1]]),
                    np.array([1.0, -np.inf]), np.array([np.inf, 0.0]))
    for solver in (ProxQpSolver(QpSettings()), QuadprogSolver(QpSettings())):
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
                                  (6, 2, [-1.0, -1.0, -1.0, -np.inf], [1.0, 1.0, 1.0, 0.5])]):
        m = rng.normal(size=(n, n))
        problem = QpProblem(m @ m.T + n * np.eye(n), rng.normal(size=n), rng.normal(size=(n_eq, n)),
                            0.1 * rng.normal(size=n_eq), rng.normal(size=(len(lower), n)), np.array(lower),
                            np.array(upper), hessian_id=index)
        result = solver.solve(problem)
        assert result.success
        np.testing.assert_allclose(result.x, _quadprog_reference(problem), rtol=0, atol=1e-12)  # measured 6e-17
