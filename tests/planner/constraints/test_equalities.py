"""Equalities (planner/constraints/equalities.py): each strategy switch really removes its strategy, hard-CoP mode
removes the slacks."""

from __future__ import annotations

import numpy as np
import pytest

from planner import Plan, Strategies

from planner_testing import strategy_plan


@pytest.fixture(scope="module")
def all_on() -> Plan:
    return strategy_plan(Strategies())


def test_step_off_keeps_reference_footsteps(all_on: Plan) -> None:
    assert np.max(np.abs(all_on.step_locations[:, :2] - all_on.step_locations_ref[:, :2])) > 0.01  # measured 0.035 m
    off = strategy_plan(Strategies(step=False))
    np.testing.assert_allclose(off.step_locations, off.step_locations_ref, rtol=0, atol=2e-13)  # measured 5.6e-14 m


def test_hip_off_keeps_body_upright(all_on: Plan) -> None:
    assert np.max(np.abs(all_on.theta)) > 0.05  # measured 0.175 rad (the roll bound)
    off = strategy_plan(Strategies(hip=False))
    assert np.max(np.abs(off.theta)) < 1e-11  # measured 2.0e-12 rad
    assert np.max(np.abs(off.theta_acc)) < 2e-10  # measured 6.7e-11 rad/s^2


def test_height_off_follows_height_reference(all_on: Plan) -> None:
    assert np.max(np.abs(all_on.com_pos[:, 2] - all_on.com_ref[:, 2])) > 0.02  # measured 0.071 m
    off = strategy_plan(Strategies(height=False))
    np.testing.assert_allclose(off.com_pos[:, 2], off.com_ref[:, 2], rtol=0, atol=1e-15)  # measured 1.7e-16 m


def test_hard_cop_has_zero_slacks() -> None:
    soft = strategy_plan(Strategies(), push=(0.9, 0.4))
    assert np.max(np.abs(soft.slacks)) > 0.03  # measured 0.107 m
    hard = strategy_plan(Strategies(), hard_cop=True, push=(0.2, 0.1))
    np.testing.assert_allclose(hard.slacks, 0.0, rtol=0, atol=5e-17)  # measured 9.6e-18 m
    rel = hard.cop - hard.support_location[:, :2]
    # inside the sole (0.2 x 0.1 m): measured excess -2.8e-15 m (on the lateral edge)
    assert np.max(np.abs(rel[:, 0]) - 0.1) <= 1e-14 and np.max(np.abs(rel[:, 1]) - 0.05) <= 1e-14


def test_step_off_holds_every_footstep_of_a_three_step_layout() -> None:
    """N_f = 3: the fixed-footstep rows select the x and y of each of the three future steps (2 N_f rows)."""
    from planner import GaitSchedule, Nmpc, NmpcConfig
    from planner.constraints import FixedFootstepEquality

    from planner_testing import walking_state

    cfg = NmpcConfig.finite_feet(strategies=Strategies(step=False), horizon_steps=9, num_future_steps=3)
    gait = GaitSchedule(step_period=0.4)
    nmpc = Nmpc(cfg, gait)
    (family,) = [f for f in nmpc.equalities if isinstance(f, FixedFootstepEquality)]
    assert family.num_rows == 6
    data = nmpc.build_data(walking_state(cfg, gait, time=0.1, extra_velocity=(0.3, -0.2)))
    c, lower, upper = family.rows(data, np.zeros(nmpc.layout.size))
    x = np.random.default_rng(4).normal(0.0, 0.1, nmpc.layout.size)
    np.testing.assert_array_equal(c @ x, np.concatenate([x[nmpc.layout.step(0)], x[nmpc.layout.step(1)]]))
    np.testing.assert_array_equal(lower, upper)
    plan = nmpc.update(walking_state(cfg, gait, time=0.1, extra_velocity=(0.3, -0.2)))
    np.testing.assert_allclose(plan.step_locations[:, :2], plan.step_locations_ref[:, :2], rtol=0, atol=1e-12)
