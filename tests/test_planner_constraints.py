"""CoP constraints (17): exact value against eq. (1) and their SQP linearisation against finite differences;
every QP solution satisfies its constraints."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, cop
from planner.constraints import CopConstraint
from planner.qp_solvers import ProxQpSolver, QuadprogSolver

from test_planner_common import walking_state


def _random_iterate(nmpc: Nmpc, rng: np.random.Generator) -> np.ndarray:
    lay = nmpc.layout
    x = np.zeros(lay.size)
    x[lay.all_acc] = rng.normal(0.0, 2.0, 5 * lay.horizon_steps)
    x[lay.all_steps] = rng.normal(0.0, 0.2, 3 * lay.num_future_steps)
    x[lay.slacks] = rng.normal(0.0, 0.01, 4)
    return x


@pytest.fixture(scope="module")
def setup() -> tuple[Nmpc, object, CopConstraint]:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait)
    state = walking_state(cfg, gait, time=0.3, extra_velocity=(0.2, -0.1))
    data = nmpc.build_data(state)
    fam = next(f for f in nmpc.inequalities if isinstance(f, CopConstraint))
    return nmpc, data, fam


def test_cop_constraint_value_equals_eq1_times_normal_force(setup) -> None:
    nmpc, data, fam = setup
    cfg = nmpc.config
    lay = nmpc.layout
    p = nmpc.prediction
    rng = np.random.default_rng(11)
    x = _random_iterate(nmpc, rng)
    acc = x[lay.all_acc].reshape(5, -1)
    pos = p.pps @ data.x_hat.T + p.ppu @ acc.T
    steps = x[lay.all_steps].reshape(3, -1).T
    support = data.schedule.E_c @ steps
    pc = cop(pos[:, :3], acc[:3].T, acc[3:].T, support[:, 2], mass=cfg.mass, inertia_x=cfg.inertia_x,
             inertia_y=cfg.inertia_y, gravity=cfg.gravity)
    rel = pc - support[:, :2]
    (pxmin, pxmax), (pymin, pymax) = cfg.effective_cop_bounds
    xl, xu, yl, yu = x[lay.slacks]
    normal = cfg.gravity + acc[2]
    expected = np.concatenate([
        (rel[:, 0] - pxmax - xu) * normal,
        (pxmin + xl - rel[:, 0]) * normal,
        (rel[:, 1] - pymax - yu) * normal,
        (pymin + yl - rel[:, 1]) * normal,
    ])
    np.testing.assert_allclose(fam.value(data, x), expected, rtol=0, atol=1e-10)


def test_cop_linearisation_matches_finite_differences(setup) -> None:
    nmpc, data, fam = setup
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(5):
        x = _random_iterate(nmpc, rng)
        jac = fam.jacobian(data, x)
        fd = np.empty_like(jac)
        for j in range(x.size):
            e = np.zeros(x.size)
            e[j] = h
            fd[:, j] = (fam.value(data, x + e) - fam.value(data, x - e)) / (2.0 * h)
        np.testing.assert_allclose(jac, fd, rtol=0, atol=1e-6)
        # the linear model of rows() is exact up to second order (the constraint is bilinear)
        c, lo, up = fam.rows(data, x)
        dx = 1e-4 * rng.normal(size=x.size)
        lin = fam.value(data, x) + jac @ dx
        assert np.max(np.abs(fam.value(data, x + dx) - lin)) < 1e-6
        np.testing.assert_allclose(c @ x - up, fam.value(data, x), atol=1e-9)


def test_bilinear_terms_are_kept(setup) -> None:
    # d g / d c_z_dd must contain the CoM-position term (c_x - d_x - p - xi), not only the constant g part
    nmpc, data, fam = setup
    lay = nmpc.layout
    x0 = _random_iterate(nmpc, np.random.default_rng(5))
    x1 = x0.copy()
    x1[lay.acc(0)] += 1.0  # changes c_x, hence the c_x x c_z_dd product
    j0 = fam.jacobian(data, x0)[: lay.horizon_steps, lay.acc(2)]
    j1 = fam.jacobian(data, x1)[: lay.horizon_steps, lay.acc(2)]
    assert np.max(np.abs(j1 - j0)) > 1e-3


@pytest.mark.parametrize("solver", ["proxqp", "quadprog"])
@pytest.mark.parametrize("push", [(0.0, 0.0), (0.6, 0.3), (-0.4, -0.3)])
def test_every_qp_solution_satisfies_its_constraints(solver: str, push: tuple[float, float]) -> None:
    # enough SQP iterations to converge, so the nonlinear constraints can be checked on the result
    cfg = NmpcConfig.finite_feet(sqp_max_iterations=20, sqp_epsilon=1e-10)
    gait = GaitSchedule(terrain_heights=(0.0, 0.05))
    nmpc = Nmpc(cfg, gait, solver=solver)
    seen: list[float] = []
    inner = nmpc.solver.solve

    def checked(problem):
        result = inner(problem)
        assert result.success, result.status
        seen.append(problem.max_violation(result.x))
        # equalities, inequalities, and the slack signs of (9)
        assert problem.max_violation(result.x) < 1e-6
        return result

    nmpc.solver.solve = checked  # type: ignore[method-assign]
    state = walking_state(cfg, gait, extra_velocity=push)
    plan = nmpc.update(state)
    assert plan.stats.status in ("solved", "max_iterations")
    assert len(seen) == plan.stats.iterations >= 1
    assert plan.slacks[0] <= 1e-9 and plan.slacks[2] <= 1e-9
    assert plan.slacks[1] >= -1e-9 and plan.slacks[3] >= -1e-9
    # the converged SQP iterate satisfies the nonlinear CoP constraints (17)
    data = nmpc.last_data
    fam = next(f for f in nmpc.inequalities if isinstance(f, CopConstraint))
    x = nmpc.last_solution
    assert np.max(fam.value(data, x)) < 1e-6
    # physical limits hold on the plan itself
    lim = cfg.limits
    assert np.all(plan.com_acc[:, 2] >= -cfg.gravity + lim.min_vertical_acc_margin - 1e-6)
    assert np.all(np.abs(plan.theta[:, 1]) <= lim.pitch_range[1] + 1e-6)
    band = plan.com_pos[:, 2] - plan.support_location[:, 2] - cfg.com_height
    assert np.all(np.abs(band) <= lim.com_height_band + 1e-6)
    steps = plan.step_locations
    dxs = np.diff(np.vstack([state.support_foot_pos, steps])[:, 0])
    assert np.all(dxs >= lim.step_x_range[0] - 1e-6) and np.all(dxs <= lim.step_x_range[1] + 1e-6)
    if plan.final_dcm_in_horizon:
        b = plan.dcm_bounds
        off = plan.final_dcm_offset
        assert b[0] - 1e-6 <= off[0] <= b[1] + 1e-6 and b[2] - 1e-6 <= off[1] <= b[3] + 1e-6
    # CoP of the plan (eq. 1) is inside the region enlarged by the slacks
    rel = plan.cop - plan.support_location[:, :2]
    (pxmin, pxmax), (pymin, pymax) = cfg.effective_cop_bounds
    tol = 1e-5
    assert np.all(rel[:, 0] <= pxmax + plan.slacks[1] + tol) and np.all(rel[:, 0] >= pxmin + plan.slacks[0] - tol)
    assert np.all(rel[:, 1] <= pymax + plan.slacks[3] + tol) and np.all(rel[:, 1] >= pymin + plan.slacks[2] - tol)


def test_solvers_agree_and_report_infeasibility() -> None:
    from planner.config import QpSettings
    from planner.qp_solvers import QpProblem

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
    np.testing.assert_allclose(rp.x, rq.x, atol=1e-6)
    bad = QpProblem(h, g, np.zeros((0, n)), np.zeros(0), np.vstack([np.eye(n)[:1], np.eye(n)[:1]]),
                    np.array([1.0, -np.inf]), np.array([np.inf, 0.0]))
    for solver in (ProxQpSolver(QpSettings()), QuadprogSolver(QpSettings())):
        r = solver.solve(bad)
        assert not r.success
        assert np.all(np.isfinite(r.x))


def test_proxqp_object_is_reused_and_reinitialised_only_on_new_dimensions() -> None:
    from planner.config import QpSettings
    from planner.qp_solvers import QpProblem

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
    # a reused object gives the same answer as a fresh one
    p = problem(5, 4)
    np.testing.assert_allclose(solver.solve(p).x, ProxQpSolver(QpSettings()).solve(p).x, atol=1e-6)
