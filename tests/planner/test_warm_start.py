"""Warm start (planner/warm_start.py): accelerations shifted by the elapsed samples, footsteps kept in world
coordinates across a support switch."""

from __future__ import annotations

import numpy as np

from planner import GaitSchedule, Nmpc, NmpcConfig
from planner.problem import DecisionLayout
from planner.warm_start import WarmStart

from planner_testing import walking_state


def test_footsteps_shift_by_the_steps_taken() -> None:
    layout = DecisionLayout(horizon_steps=4, num_future_steps=3)
    warm = WarmStart(layout, dt=0.1)
    steps_world = np.array([[0.15, -0.07, 0.0], [0.30, 0.07, 0.05], [0.45, -0.07, 0.10]])
    warm.remember(0.7, 4, np.zeros(layout.size), steps_world)
    origin = np.array([0.16, -0.08, 0.0])  # the foot landed 1 cm off the planned first footstep
    step_ref = np.arange(9.0).reshape(3, 3)
    same_step = warm.shifted_steps(4, origin, step_ref)
    np.testing.assert_array_equal(same_step, steps_world - origin)
    one_later = warm.shifted_steps(5, origin, step_ref)
    np.testing.assert_array_equal(one_later[:2], steps_world[1:] - origin)  # the 2nd becomes the 1st
    np.testing.assert_array_equal(one_later[2], step_ref[2])  # beyond the previous plan: the reference
    np.testing.assert_array_equal(warm.shifted_steps(7, origin, step_ref), step_ref)  # nothing left to keep
    np.testing.assert_array_equal(warm.shifted_steps(3, origin, step_ref), step_ref)  # going back: no warm start
    # the footstep-rate rows only see the previous next step within the same step
    np.testing.assert_array_equal(warm.previous_next_step(4, origin), steps_world[0, :2] - origin[:2])
    assert warm.previous_next_step(5, origin) is None
    warm.reset()
    np.testing.assert_array_equal(warm.shifted_steps(4, origin, step_ref), step_ref)


def test_with_two_future_steps_a_support_switch_keeps_the_reference_beyond_the_previous_plan() -> None:
    """The closed loop's N_f = 2: after one step the previous second footstep becomes the first, and the second is
    the reference's (a slice to nf ^ m would overwrite it)."""
    layout = DecisionLayout(horizon_steps=4, num_future_steps=2)
    warm = WarmStart(layout, dt=0.1)
    steps_world = np.array([[0.15, -0.07, 0.0], [0.30, 0.07, 0.05]])
    warm.remember(0.7, 4, np.zeros(layout.size), steps_world)
    origin = np.array([0.16, -0.08, 0.0])
    step_ref = np.arange(6.0).reshape(2, 3)
    one_later = warm.shifted_steps(5, origin, step_ref)
    np.testing.assert_array_equal(one_later[0], steps_world[1] - origin)
    np.testing.assert_array_equal(one_later[1], step_ref[1])


def test_accelerations_shift_by_the_elapsed_samples() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)
    layout = nmpc.layout
    x = np.arange(layout.size, dtype=float)
    warm = WarmStart(layout, cfg.dt)
    warm.remember(0.0, 0, x, np.zeros((cfg.num_future_steps, 3)))
    data = nmpc.build_data(walking_state(cfg, gait, time=0.2))
    x0 = warm.initial_iterate(0.2, data)
    acc = x[layout.all_acc].reshape(5, -1)
    expected = np.concatenate([acc[:, 2:], acc[:, -1:], acc[:, -1:]], axis=1)  # 2 samples on, last repeated
    np.testing.assert_array_equal(x0[layout.all_acc].reshape(5, -1), expected)
    np.testing.assert_array_equal(x0[layout.slacks], x[layout.slacks])
    np.testing.assert_array_equal(x0[layout.step(2)], data.schedule.future_terrain)  # d_z on the terrain


def test_after_a_support_switch_the_first_footstep_is_the_previous_second_one() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait)
    before = nmpc.update(walking_state(cfg, gait, time=0.7, extra_velocity=(0.2, 0.1)))
    state = walking_state(cfg, gait, time=0.8, side="right", step_index=1)
    state.support_foot_pos = before.step_locations[0] + np.array([0.01, -0.005, 0.0])  # lands 1 cm off the plan
    state.com_pos = before.com_pos[0]
    state.com_vel = before.com_vel[0]
    data = nmpc.build_data(state)
    # in world coordinates (re-based on the actual landing point): measured error 0
    first_world = data.warm_steps[0, :2] + data.origin[:2]
    np.testing.assert_allclose(first_world, before.step_locations[1, :2], rtol=0, atol=1e-16)
    assert data.prev_next_step is None


def test_the_first_iterate_has_zero_accelerations_and_a_late_one_the_last_acceleration_throughout() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)
    layout = nmpc.layout
    warm = WarmStart(layout, cfg.dt)
    data = nmpc.build_data(walking_state(cfg, gait, time=0.2))
    first = warm.initial_iterate(0.2, data)
    assert not first[layout.all_acc].any() and not first[layout.slacks].any()
    np.testing.assert_array_equal(first[layout.step(0)], data.warm_steps[:, 0])
    np.testing.assert_array_equal(first[layout.step(1)], data.warm_steps[:, 1])
    x = np.arange(layout.size, dtype=float)
    warm.remember(0.0, 0, x, np.zeros((cfg.num_future_steps, 3)))
    late = warm.initial_iterate(0.2 + 5.0, data)  # more samples than the horizon: the last one everywhere
    acc = x[layout.all_acc].reshape(5, -1)
    np.testing.assert_array_equal(late[layout.all_acc].reshape(5, -1), np.repeat(acc[:, -1:], layout.horizon_steps, 1))
