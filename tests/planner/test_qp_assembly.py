"""QP assembly (planner/qp_assembly.py): the scaled QP has the solution of the unscaled step problem, and the
relaxed copy drops exactly the state-bound rows."""

from __future__ import annotations

import numpy as np

from planner import GaitSchedule, Nmpc, NmpcConfig, QpProblem, QuadprogSolver
from planner.config import QpSettings
from planner.nmpc import RELAXABLE_FAMILIES
from planner.qp_assembly import RELAXED_BOUND, QpAssembler

from planner_testing import walking_state


def _assembler_and_data(cfg: NmpcConfig):
    gait = GaitSchedule(terrain_heights=(0.0, 0.05))
    nmpc = Nmpc(cfg, gait)
    data = nmpc.build_data(walking_state(cfg, gait, time=0.3, extra_velocity=(0.3, -0.2)))
    hessian = sum(term.hessian for term in nmpc.cost_terms)
    gradient = sum(term.gradient(data) for term in nmpc.cost_terms)
    families = nmpc.equalities + nmpc.inequalities
    return nmpc, QpAssembler(families, hessian, RELAXABLE_FAMILIES), data, hessian, gradient


def test_scaled_qp_gives_the_step_of_the_unscaled_qp() -> None:
    cfg = NmpcConfig.finite_feet()
    nmpc, assembler, data, hessian, gradient = _assembler_and_data(cfg)
    x0 = np.zeros(nmpc.layout.size)
    assembler.assemble_constant_rows(data, x0)
    assembler.assemble_iterate_rows(data, x0)
    scaled = assembler.step_problem(x0, hessian @ x0 + gradient)
    step = assembler.unscale(QuadprogSolver(QpSettings()).solve(scaled).x)
    # the same step problem written directly from the families' rows, unscaled
    eq = [fam.rows(data, x0) for fam in assembler.equalities]
    ineq = [fam.rows(data, x0) for fam in assembler.inequalities]
    a, b = np.vstack([r[0] for r in eq]), np.concatenate([r[1] for r in eq])
    c = np.vstack([r[0] for r in ineq])
    lower, upper = np.concatenate([r[1] for r in ineq]), np.concatenate([r[2] for r in ineq])
    direct = QpProblem(hessian, hessian @ x0 + gradient, a, b - a @ x0, c, lower - c @ x0, upper - c @ x0)
    assert direct.max_violation(step) <= 1e-14  # measured 0 (unscaled rows: m, rad, N)
    reference = QuadprogSolver(QpSettings()).solve(direct)
    assert reference.success
    np.testing.assert_allclose(step, reference.x, rtol=0, atol=5e-12)  # measured 1.5e-12 m/s^2 (steps up to 4.2)


def test_relaxed_copy_drops_only_the_state_bound_rows() -> None:
    cfg = NmpcConfig.finite_feet()
    nmpc, assembler, data, hessian, gradient = _assembler_and_data(cfg)
    x0 = np.zeros(nmpc.layout.size)
    assembler.assemble_constant_rows(data, x0)
    assembler.assemble_iterate_rows(data, x0)
    problem = assembler.step_problem(x0, hessian @ x0 + gradient)
    lower, upper = problem.l.copy(), problem.u.copy()
    relaxed = assembler.relaxed(problem)
    dropped = np.zeros(lower.size, dtype=bool)
    start = 0
    for fam in assembler.inequalities:
        dropped[start : start + fam.num_rows] = isinstance(fam, RELAXABLE_FAMILIES)
        start += fam.num_rows
    assert dropped.sum() == 2 + cfg.horizon_steps  # the DCM-offset rows (10) and the CoM height band
    np.testing.assert_array_equal(relaxed.l[dropped], -RELAXED_BOUND)
    np.testing.assert_array_equal(relaxed.u[dropped], RELAXED_BOUND)
    np.testing.assert_array_equal(relaxed.l[~dropped], lower[~dropped])
    np.testing.assert_array_equal(relaxed.u[~dropped], upper[~dropped])
    np.testing.assert_array_equal(problem.l, lower)  # the original problem is left as it was
    np.testing.assert_array_equal(problem.u, upper)


def test_every_scaled_row_has_a_unit_infinity_norm() -> None:
    """After Jacobi scaling each equality and inequality row is divided by its infinity norm (a zero row by 1), with
    the strategies off too (their held-channel equalities), so that no row's scale depends on the weights."""
    from planner import Strategies

    for strategies in (Strategies(), Strategies(ankle=True, hip=False, step=False, height=False)):
        cfg = NmpcConfig.finite_feet(strategies=strategies)
        nmpc, assembler, data, hessian, gradient = _assembler_and_data(cfg)
        x0 = np.zeros(nmpc.layout.size)
        assembler.assemble_constant_rows(data, x0)
        assembler.assemble_iterate_rows(data, x0)
        problem = assembler.step_problem(x0, hessian @ x0 + gradient)
        for rows in (problem.A, problem.C):
            norms = np.max(np.abs(rows), axis=1)
            assert rows.shape[0] and np.all((np.abs(norms - 1.0) <= 1e-15) | (norms == 0.0)), norms
