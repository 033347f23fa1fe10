"""The planner's fast paths give the same bits as the plain formulas: the CoP rows written through strided views and
cached per-update parts, the cached gait quantities, the Python-float termination value and the CoP of eq. (1)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from planner_testing import walking_state

from planner import GaitSchedule, Nmpc, NmpcConfig, cop
from planner.constraints import CopConstraint
from planner.problem import UpdateData


def _bitwise_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """Same shape and the same bits (signed zeros included)."""
    return a.shape == b.shape and bool(np.all(a.view(np.uint64) == b.view(np.uint64)))


def _reference_cop(fam: CopConstraint, data: UpdateData, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(g(X), dg/dX) of (17) entry by entry, with the operations of the formulas in their written order."""
    lay, p, cfg = fam.layout, fam.prediction, fam.config
    n, nf = lay.horizon_steps, lay.num_future_steps
    ec = data.schedule.E_c
    acc = x[: 5 * n].reshape(5, n)
    steps = x[lay.all_steps].reshape(3, nf)
    rel = (p.pps @ data.x_hat[:3].T + p.ppu @ acc[:3].T - ec @ steps.T).T
    w = cfg.gravity + acc[2]
    e = rel[2]
    (pxmin, pxmax), (pymin, pymax) = cfg.effective_cop_bounds
    bounds = np.array([[pxmax], [pxmin], [pymax], [pymin]]) if data.cop_bounds is None else data.cop_bounds
    slacks = x[lay.slacks]  # xl, xu, yl, yu
    kx, ky = cfg.inertia_x / cfg.mass, cfg.inertia_y / cfg.mass
    value = np.zeros((4, n))
    jac = np.zeros((4 * n, lay.size))
    for block in range(4):
        axis, side = divmod(block, 2)
        s = 1.0 if side == 0 else -1.0
        xi = slacks[2 * axis + (1 - side)]
        u = rel[axis] - xi - bounds[block]
        moment = e * acc[axis] + (ky * acc[4] if axis == 0 else -kx * acc[3])
        value[block] = s * (u * w - moment)
        rows = slice(block * n, (block + 1) * n)
        own = w[:, None] * p.ppu
        own[np.arange(n), np.arange(n)] -= e
        jac[rows, lay.acc(axis)] = s * own
        vert = -s * (acc[axis][:, None] * p.ppu)
        vert[np.arange(n), np.arange(n)] += s * u
        jac[rows, lay.acc(2)] = vert
        jac[rows, lay.step(axis)] = -s * (w[:, None] * ec)
        jac[rows, lay.step(2)] = s * (acc[axis][:, None] * ec)
        jac[rows, lay.slacks.start + 2 * axis + (1 - side)] = -s * w
        angle = lay.acc(4) if axis == 0 else lay.acc(3)
        gain = -ky if axis == 0 else kx
        jac[rows, angle] = s * gain * np.eye(n)
    return value.ravel(), jac


def _nmpc_data(horizon_steps: int, num_future_steps: int) -> tuple[Nmpc, UpdateData, CopConstraint]:
    cfg = NmpcConfig.finite_feet(horizon_steps=horizon_steps, num_future_steps=num_future_steps)
    gait = GaitSchedule(step_period=0.4, terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait)
    data = nmpc.build_data(walking_state(cfg, gait, time=0.1, extra_velocity=(0.2, -0.1)))
    fam = next(f for f in nmpc.inequalities if isinstance(f, CopConstraint))
    return nmpc, data, fam


@pytest.mark.parametrize("layout", [(10, 2), (9, 3)])
def test_cop_rows_have_the_bits_of_the_plain_formulas(layout: tuple[int, int]) -> None:
    nmpc, data, fam = _nmpc_data(*layout)
    lay = nmpc.layout
    rng = np.random.default_rng(21)
    n = lay.horizon_steps
    region = np.vstack([0.1 + 0.05 * rng.random(n), -0.1 - 0.05 * rng.random(n),
                        0.05 + 0.05 * rng.random(n), -0.05 - 0.05 * rng.random(n)])
    for update in (data, replace(data, cop_bounds=region), data):  # a new update data refreshes the cached parts
        for _ in range(2):  # the same update data twice: the cached parts are reused
            x = np.zeros(lay.size)
            x[lay.all_acc] = rng.normal(0.0, 2.0, 5 * n)
            x[lay.acc(0)][:2] = 0.0  # zero accelerations: the signs of the zero products must match too
            x[lay.all_steps] = rng.normal(0.0, 0.2, 3 * lay.num_future_steps)
            x[lay.slacks] = rng.normal(0.0, 0.01, 4)
            value, jac = _reference_cop(fam, update, x)
            assert _bitwise_equal(fam.value(update, x), value)
            assert _bitwise_equal(fam.jacobian(update, x), jac)
            _, _, upper = fam.rows(update, x)
            assert _bitwise_equal(upper, jac @ x - value)


def test_reference_steps_and_terrain_come_fresh_from_the_caches() -> None:
    heights = (0.0, 0.05, 0.10)
    tabulated = GaitSchedule(step_length_pattern=(0.3, 0.0), terrain_heights=heights)
    by_function = replace(tabulated, terrain_heights=lambda j: heights[min(j, 2)])
    for gait in (tabulated, by_function):
        for _ in range(2):  # the second call reads the caches
            steps = gait.reference_step_locations(1, "right", np.array([1.0, -0.1, 0.02]), 3)
            m = np.arange(1, 4)
            np.testing.assert_array_equal(steps[:, 0], 1.0 + np.cumsum(gait.step_advance(1 + m)))
            np.testing.assert_array_equal(steps[:, 1], -0.1 + np.where(m % 2 == 1, gait.step_width, 0.0))
            np.testing.assert_array_equal(steps[:, 2], gait.terrain_height(1 + m))
            np.testing.assert_array_equal(gait.next_terrain_heights(1, 3), gait.terrain_height(1 + m))
            steps[:] = np.nan  # the caller owns the array: the caches stay intact


def test_termination_value_propagates_a_nan() -> None:
    nmpc, _, _ = _nmpc_data(10, 2)
    dx = np.zeros(nmpc.layout.size)
    dx[0] = np.nan
    eps, delta_max = nmpc._termination.values(dx)
    assert np.isnan(eps) and np.isnan(delta_max)


def test_cop_of_eq1_keeps_the_stacked_shape() -> None:
    args = {"mass": 30.0, "inertia_x": 1.0, "inertia_y": 2.0, "gravity": 9.81}
    point = cop(np.array([0.1, 0.2, 0.8]), np.array([0.5, -0.3, 0.2]), np.array([0.4, -0.6]), 0.05, **args)
    rows = cop(np.tile([0.1, 0.2, 0.8], (4, 1)), np.tile([0.5, -0.3, 0.2], (4, 1)), np.tile([0.4, -0.6], (4, 1)),
               np.full(4, 0.05), **args)
    assert point.shape == (2,) and rows.shape == (4, 2)
    denom = 9.81 + 0.2
    expected_x = 0.1 - (0.8 - 0.05) * 0.5 / denom - 2.0 * -0.6 / (30.0 * denom)
    assert point[0] == expected_x and np.all(rows == point)
