"""Problem data (planner/update_data.py) where the horizon spans more steps than the decision vector has
footsteps (short steps), and where the double support ends between two samples."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcState

COM_HEIGHT = 0.508
HALF_WIDTH = 0.0726


@pytest.mark.parametrize("side", ["left", "right"])
def test_references_beyond_the_planned_footsteps_follow_the_nominal_gait(side: str) -> None:
    """Beyond its N_f footsteps the LIP references (7)-(8) continue with the gait's nominal steps: on a first
    update (the footsteps are their references) they equal those of an NMPC with enough footsteps."""
    gait = GaitSchedule(step_period=0.2, step_length_pattern=(0.1, 0.2, 0.05), step_width=2 * HALF_WIDTH)
    foot = np.array([0.0, HALF_WIDTH if side == "left" else -HALF_WIDTH, 0.0])
    state = NmpcState(0.25, foot + [0.02, -0.5 * foot[1], COM_HEIGHT], [0.3, 0.1, 0.0], support_foot_pos=foot,
                      support_side=side, step_index=1)
    short = Nmpc(NmpcConfig.finite_feet(com_height=COM_HEIGHT), gait).build_data(state)
    assert short.schedule.step_offset.max() == 5  # the horizon reaches 5 steps ahead, N_f = 2
    full = Nmpc(NmpcConfig.finite_feet(com_height=COM_HEIGHT, num_future_steps=6), gait).build_data(state)
    assert np.ptp(short.refs[1]) > 0.01  # the references do sway: measured 0.020 m
    np.testing.assert_allclose(short.refs[:2], full.refs[:2], rtol=0, atol=1e-15)  # measured 0 (same arithmetic)


@pytest.mark.parametrize("time", [0.0, 0.06, 0.08])
def test_double_support_region_ends_at_liftoff_between_samples(time: float) -> None:
    """The CoP region spans both feet for the samples before lift-off (0.6 s + 0.2 x 0.8 s), also when lift-off
    falls between two samples (t = 0.08 s: samples at 0.68 s and 0.78 s); a sample at lift-off itself (t = 0.06 s)
    is single support."""
    gait = GaitSchedule(step_period=0.8, double_support_fraction=0.2, step_length=0.0, step_width=2 * HALF_WIDTH,
                        first_support_foot="left", start_time=0.6)
    cfg = NmpcConfig.finite_feet(com_height=COM_HEIGHT)
    state = NmpcState(time=time, com_pos=[0.0, 0.0, COM_HEIGHT], com_vel=[0.0, 0.0, 0.0],
                      support_foot_pos=[0.0, HALF_WIDTH, 0.0], support_side="left", step_index=0,
                      trailing_foot_pos=[0.0, -HALF_WIDTH, 0.0])
    data = Nmpc(cfg, gait).build_data(state)
    py_min = cfg.effective_cop_bounds[1][0]
    before = data.schedule.sample_times < 0.76 - 1e-6
    assert before.any() and not before.all()
    reaches_trailing_foot = data.cop_bounds[3] < py_min
    np.testing.assert_array_equal(reaches_trailing_foot, before)
    single = replace(state, trailing_foot_pos=None)
    assert Nmpc(cfg, gait).build_data(single).cop_bounds is None


@pytest.mark.parametrize("dx", [-0.15, 0.12], ids=["behind", "ahead"])
@pytest.mark.parametrize("side", ["left", "right"])
def test_double_support_region_is_the_bounding_box_of_both_feet(side: str, dx: float) -> None:
    """Before lift-off the CoP region is the bounding box of the support foot's and the trailing foot's regions."""
    gait = GaitSchedule(step_period=0.8, double_support_fraction=0.2, step_length=0.0, step_width=2 * HALF_WIDTH,
                        first_support_foot=side, start_time=0.6)
    cfg = NmpcConfig.finite_feet(com_height=COM_HEIGHT)
    support_y = HALF_WIDTH if side == "left" else -HALF_WIDTH
    state = NmpcState(time=0.0, com_pos=[0.0, 0.0, COM_HEIGHT], com_vel=[0.0, 0.0, 0.0],
                      support_foot_pos=[0.0, support_y, 0.0], support_side=side, step_index=0,
                      trailing_foot_pos=[dx, -support_y, 0.0])
    data = Nmpc(cfg, gait).build_data(state)
    (px_min, px_max), (py_min, py_max) = cfg.effective_cop_bounds
    dy = -2.0 * support_y  # the trailing foot relative to the support foot
    box = [max(px_max, dx + px_max), min(px_min, dx + px_min), max(py_max, dy + py_max), min(py_min, dy + py_min)]
    before = data.schedule.sample_times < 0.6 + 0.2 * 0.8
    np.testing.assert_allclose(data.cop_bounds[:, before], np.tile(np.array(box)[:, None], (1, before.sum())),
                               rtol=0, atol=1e-16)  # sums of the configured bounds: measured error 0
    single = np.array([px_max, px_min, py_max, py_min])[:, None]
    np.testing.assert_array_equal(data.cop_bounds[:, ~before], np.tile(single, (1, (~before).sum())))


def test_a_step_ending_beyond_the_horizon_is_planned() -> None:
    """With the step end beyond the horizon the DCM-offset rows (10) are all zero (no bound): the QP scaling must
    leave them finite, and the update solves."""
    cfg = NmpcConfig.finite_feet(com_height=COM_HEIGHT)
    gait = GaitSchedule(step_period=1.5, step_length=0.1, step_width=2 * HALF_WIDTH)
    state = NmpcState(0.0, [0.0, 0.02, COM_HEIGHT], [0.1, -0.05, 0.0], support_foot_pos=[0.0, HALF_WIDTH, 0.0])
    nmpc = Nmpc(cfg, gait)
    plan = nmpc.update(state)
    assert not nmpc.last_data.schedule.step_end_in_horizon
    assert plan.stats.status.value == "solved" and not plan.stats.relaxed, plan.stats
    assert np.all(np.isfinite(plan.com_pos)) and np.all(np.isfinite(plan.cop))
