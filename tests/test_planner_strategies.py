"""Each strategy switch really removes its strategy; hard-CoP mode removes the slacks."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, Plan, Strategies

from test_planner_common import walking_state

PUSH = (0.5, 0.3)  # extra CoM velocity [m/s]: every strategy is needed


def _plan(strategies: Strategies, *, hard_cop: bool = False, push: tuple[float, float] = PUSH) -> Plan:
    # converged SQP (every block settled), flat ground (a 5 cm step with the height held at the
    # discontinuous reference (6) is infeasible under the z-acceleration bound)
    cfg = NmpcConfig.finite_feet(
        strategies=strategies, hard_cop=hard_cop, sqp_max_iterations=15, sqp_epsilon=1e-9, sqp_termination="max_block"
    )
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)
    plan = nmpc.update(walking_state(cfg, gait, time=0.2, extra_velocity=push))
    assert plan.stats.status in ("solved", "max_iterations"), plan.stats
    return plan


@pytest.fixture(scope="module")
def all_on() -> Plan:
    return _plan(Strategies())


def test_stepping_off_keeps_reference_footsteps(all_on: Plan) -> None:
    assert np.max(np.abs(all_on.step_locations[:, :2] - all_on.step_locations_ref[:, :2])) > 1e-3
    off = _plan(Strategies(stepping=False))
    np.testing.assert_allclose(off.step_locations, off.step_locations_ref, atol=1e-7)


def test_hip_off_keeps_body_upright(all_on: Plan) -> None:
    assert np.max(np.abs(all_on.theta)) > 1e-3
    off = _plan(Strategies(hip=False))
    assert np.max(np.abs(off.theta)) < 1e-7
    assert np.max(np.abs(off.theta_acc)) < 1e-5


def test_height_off_follows_height_reference(all_on: Plan) -> None:
    assert np.max(np.abs(all_on.com_pos[:, 2] - all_on.com_ref[:, 2])) > 1e-3
    off = _plan(Strategies(height=False))
    np.testing.assert_allclose(off.com_pos[:, 2], off.com_ref[:, 2], atol=1e-7)


def test_ankle_off_is_a_point_foot(all_on: Plan) -> None:
    rel_on = all_on.cop - all_on.support_location[:, :2]
    assert np.max(np.abs(rel_on)) > 0.02  # the ankle strategy moves the CoP inside the foot
    nominal_on = _plan(Strategies(), push=(0.0, 0.0))
    assert np.max(np.abs(nominal_on.slacks)) < 1e-6  # walking fits in the foot: no slack needed
    # unpushed walking (the full-step SQP converges slowly on pushed point-foot problems)
    off = _plan(Strategies(ankle=False), push=(0.0, 0.0))
    assert off.stats.status == "solved"
    xl, xu, yl, yu = off.slacks
    assert max(xu, yu) > 1e-3  # zero CoP region: the same walking needs the slacks now
    rel = off.cop - off.support_location[:, :2]
    tol = 1e-6
    # any CoP offset comes only from the (penalised) slacks
    assert np.all(rel[:, 0] <= xu + tol) and np.all(rel[:, 0] >= xl - tol)
    assert np.all(rel[:, 1] <= yu + tol) and np.all(rel[:, 1] >= yl - tol)


def test_hard_cop_has_zero_slacks() -> None:
    soft = _plan(Strategies(), push=(0.9, 0.4))
    assert np.max(np.abs(soft.slacks)) > 1e-4
    hard = _plan(Strategies(), hard_cop=True, push=(0.2, 0.1))
    np.testing.assert_allclose(hard.slacks, 0.0, atol=1e-9)
    rel = hard.cop - hard.support_location[:, :2]
    assert np.all(np.abs(rel[:, 0]) <= 0.1 + 1e-5) and np.all(np.abs(rel[:, 1]) <= 0.05 + 1e-5)


def test_strategies_from_names() -> None:
    s = Strategies.from_names("ankle, hip")
    assert s == Strategies(ankle=True, hip=True, stepping=False, height=False)
    assert Strategies.from_names("") == Strategies(False, False, False, False)
    assert Strategies.from_names(["stepping"]).names() == ("stepping",)
    with pytest.raises(ValueError, match="knee"):
        Strategies.from_names("ankle,knee")
