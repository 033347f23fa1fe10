"""Problem data of an update (planner/update_data.py): the double-support CoP region (with the trailing foot still
down, the current step's double-support samples may put the CoP anywhere between both feet, which lets the NMPC
start stepping from standing without slack) and the references (6)."""

from __future__ import annotations

import numpy as np

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcState, NmpcStatus

COM_HEIGHT = 0.508
HALF_WIDTH = 0.0726


def standing_start(trailing: bool) -> tuple[Nmpc, NmpcState]:
    gait = GaitSchedule(step_period=0.8, double_support_fraction=0.2, step_length=0.0,
                        step_width=2 * HALF_WIDTH, first_support_foot="left", start_time=0.6)
    nmpc = Nmpc(NmpcConfig.finite_feet(com_height=COM_HEIGHT), gait)
    state = NmpcState(
        time=0.0, com_pos=[0.0, 0.0, COM_HEIGHT], com_vel=[0.0, 0.0, 0.0],
        support_foot_pos=[0.0, HALF_WIDTH, 0.0], support_side="left", step_index=0,
        trailing_foot_pos=[0.0, -HALF_WIDTH, 0.0] if trailing else None,
    )
    return nmpc, state


def test_bounds_span_both_feet_only_before_liftoff():
    nmpc, state = standing_start(trailing=True)
    data = nmpc.build_data(state)
    (px_min, px_max), (py_min, py_max) = nmpc.config.effective_cop_bounds
    liftoff = 0.6 + 0.2 * 0.8
    before = data.schedule.sample_times < liftoff
    assert before.any() and (~before).any()
    # reaches the right foot (sums of the configured bounds: measured error 0)
    np.testing.assert_allclose(data.cop_bounds[3, before], -2 * HALF_WIDTH + py_min, rtol=0, atol=1e-16)
    np.testing.assert_allclose(data.cop_bounds[2, before], py_max, rtol=0, atol=1e-16)
    single_support = np.tile([[px_max], [px_min], [py_max], [py_min]], (1, int((~before).sum())))
    np.testing.assert_array_equal(data.cop_bounds[:, ~before], single_support)
    _, single = standing_start(trailing=False)
    assert nmpc.build_data(single).cop_bounds is None


def test_standing_start_needs_no_slack_with_the_double_support_region():
    nmpc, state = standing_start(trailing=True)
    plan = nmpc.update(state)
    assert plan.stats.status in (NmpcStatus.SOLVED, NmpcStatus.MAX_ITERATIONS)
    # no slack: measured 1.6e-28 m (the bound is ProxQP's accuracy); without the region 2.8e-3 m
    assert np.max(np.abs(plan.slacks)) < 1e-9
    # The CoP goes towards the trailing (right) foot to push the CoM over the new support (left) foot:
    # measured CoP -0.039 m, CoM 0.066 m at the horizon end
    assert plan.cop[0, 1] < -0.02
    assert plan.com_pos[-1, 1] > 0.04
    single_nmpc, single_state = standing_start(trailing=False)
    single_plan = single_nmpc.update(single_state)
    assert single_plan.com_pos[-1, 1] < 0.0, "without the region the CoM cannot reach the support foot"
