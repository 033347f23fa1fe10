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
