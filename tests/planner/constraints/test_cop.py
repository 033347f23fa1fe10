"""CoP constraints (planner/constraints/cop.py): the exact value of (17) against eq. (1), its SQP linearisation
against finite differences (on the default layout and on one whose slack block is not 4-aligned), and the ankle
strategy switch (zero CoP region)."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcStatus, Strategies, cop
from planner.constraints import CopConstraint

from planner_testing import strategy_plan, walking_state


def _random_iterate(nmpc: Nmpc, rng: np.random.Generator) -> np.ndarray:
    lay = nmpc.layout
    x = np.zeros(lay.size)
    x[lay.all_acc] = rng.normal(0.0, 2.0, 5 * lay.horizon_steps)
    x[lay.all_steps] = rng.normal(0.0, 0.2, 3 * lay.num_future_steps)
    x[lay.slacks] = rng.normal(0.0, 0.01, 4)
    return x


def _central_difference_jacobian(fam: CopConstraint, data, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    fd = np.empty((fam.value(data, x).size, x.size))
    for j in range(x.size):
        e = np.zeros(x.size)
        e[j] = h
        fd[:, j] = (fam.value(data, x + e) - fam.value(data, x - e)) / (2.0 * h)
    return fd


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
    np.testing.assert_allclose(fam.value(data, x), expected, rtol=0, atol=1e-14)  # measured 2.0e-15 (values ~6)


def test_cop_linearisation_matches_finite_differences(setup) -> None:
    nmpc, data, fam = setup
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = _random_iterate(nmpc, rng)
        jac = fam.jacobian(data, x)
        fd = _central_difference_jacobian(fam, data, x)
        np.testing.assert_allclose(jac, fd, rtol=0, atol=5e-9)  # measured 1.2e-9 (central differences, h = 1e-6)
        # the linear model of rows() is exact up to second order (the constraint is bilinear): the error is the
        # quadratic term, measured 3.6e-8 for |dx| ~ 1e-4
        c, lo, up = fam.rows(data, x)
        dx = 1e-4 * rng.normal(size=x.size)
        lin = fam.value(data, x) + jac @ dx
        assert np.max(np.abs(fam.value(data, x + dx) - lin)) < 1e-7
        np.testing.assert_allclose(c @ x - up, fam.value(data, x), rtol=0, atol=5e-15)  # measured 8.9e-16


def test_bilinear_terms_are_kept(setup) -> None:
    # d g / d c_z_dd must contain the CoM-position term (c_x - d_x - p - xi), not only the constant g part
    nmpc, data, fam = setup
    lay = nmpc.layout
    x0 = _random_iterate(nmpc, np.random.default_rng(5))
    x1 = x0.copy()
    x1[lay.acc(0)] += 1.0  # changes c_x, hence the c_x x c_z_dd product
    j0 = fam.jacobian(data, x0)[: lay.horizon_steps, lay.acc(2)]
    j1 = fam.jacobian(data, x1)[: lay.horizon_steps, lay.acc(2)]
    assert np.max(np.abs(j1 - j0)) > 0.1  # measured 0.495


def test_ankle_off_is_a_point_foot() -> None:
    on = strategy_plan(Strategies())
    assert np.max(np.abs(on.cop - on.support_location[:, :2])) > 0.05  # the ankle strategy: measured 0.12 m
    nominal_on = strategy_plan(Strategies(), push=(0.0, 0.0))
    assert np.max(np.abs(nominal_on.slacks)) < 4e-7  # walking fits in the foot: measured 1.2e-7 m
    # unpushed walking (the full-step SQP converges slowly on pushed point-foot problems)
    off = strategy_plan(Strategies(ankle=False), push=(0.0, 0.0))
    assert off.stats.status is NmpcStatus.SOLVED
    xl, xu, yl, yu = off.slacks
    assert max(xu, yu) > 3e-3  # zero CoP region: the same walking needs the slacks now (measured 8.0e-3 m)
    rel = off.cop - off.support_location[:, :2]
    # any CoP offset comes only from the (penalised) slacks: measured excess 1.1e-13 m
    excess = np.concatenate([rel[:, 0] - xu, xl - rel[:, 0], rel[:, 1] - yu, yl - rel[:, 1]])
    assert np.max(excess) <= 5e-13


def test_cop_jacobian_matches_finite_differences_on_another_layout() -> None:
    """N_h = 9, N_f = 3: the flat indices of the iterate-dependent entries and the slack columns move."""
    cfg = NmpcConfig.finite_feet(horizon_steps=9, num_future_steps=3)
    gait = GaitSchedule(step_period=0.4, terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait)
    assert nmpc.layout.slacks.start == 54  # not a multiple of 4, unlike the default layout's 56
    data = nmpc.build_data(walking_state(cfg, gait, time=0.1, extra_velocity=(0.2, -0.1)))
    fam = next(f for f in nmpc.inequalities if isinstance(f, CopConstraint))
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = _random_iterate(nmpc, rng)
        jac = fam.jacobian(data, x)
        np.testing.assert_allclose(jac, _central_difference_jacobian(fam, data, x), rtol=0, atol=5e-9)  # 1.2e-9
        c, _, upper = fam.rows(data, x)
        np.testing.assert_allclose(c @ x - upper, fam.value(data, x), rtol=0, atol=5e-15)  # measured 8.9e-16


def test_cop_rows_with_a_per_sample_region_match_eq1_and_finite_differences(setup) -> None:
    """A per-sample CoP region (double support, ``UpdateData.cop_bounds``): the value against eq. (1) with each
    sample's bounds, the Jacobian (whose c_z_dd diagonal carries the bounds) against central differences."""
    from dataclasses import replace

    nmpc, data, fam = setup
    cfg, lay, p = nmpc.config, nmpc.layout, nmpc.prediction
    rng = np.random.default_rng(13)
    n = lay.horizon_steps
    bounds = np.vstack([0.1 + 0.05 * rng.random(n), -0.1 - 0.05 * rng.random(n),
                        0.05 + 0.05 * rng.random(n), -0.05 - 0.05 * rng.random(n)])
    data = replace(data, cop_bounds=bounds)
    x = _random_iterate(nmpc, rng)
    acc = x[lay.all_acc].reshape(5, -1)
    pos = p.pps @ data.x_hat.T + p.ppu @ acc.T
    support = data.schedule.E_c @ x[lay.all_steps].reshape(3, -1).T
    pc = cop(pos[:, :3], acc[:3].T, acc[3:].T, support[:, 2], mass=cfg.mass, inertia_x=cfg.inertia_x,
             inertia_y=cfg.inertia_y, gravity=cfg.gravity)
    rel = pc - support[:, :2]
    xl, xu, yl, yu = x[lay.slacks]
    normal = cfg.gravity + acc[2]
    expected = np.concatenate([(rel[:, 0] - bounds[0] - xu) * normal, (bounds[1] + xl - rel[:, 0]) * normal,
                               (rel[:, 1] - bounds[2] - yu) * normal, (bounds[3] + yl - rel[:, 1]) * normal])
    np.testing.assert_allclose(fam.value(data, x), expected, rtol=0, atol=1e-14)  # measured 8.9e-16
    np.testing.assert_allclose(fam.jacobian(data, x), _central_difference_jacobian(fam, data, x), rtol=0,
                               atol=5e-9)  # measured 7.6e-10 (central differences, h = 1e-6)
