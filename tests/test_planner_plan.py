"""Plan output: state_at continuity, consistency with the prediction model and eq. (1); gait mapping."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, cop, horizon_schedule

from test_planner_common import walking_state


@pytest.fixture(scope="module")
def plan_and_config():
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait)
    return nmpc.update(walking_state(cfg, gait, time=0.3, extra_velocity=(0.1, 0.0))), cfg


def test_state_at_is_continuous_and_hits_the_samples(plan_and_config) -> None:
    plan, _ = plan_and_config
    s0 = plan.state_at(plan.time)
    np.testing.assert_allclose(s0.com_pos, plan.com_pos0)
    np.testing.assert_allclose(s0.com_acc, plan.com_acc[0])
    samples = plan.state_at(plan.times)
    np.testing.assert_allclose(samples.com_pos, plan.com_pos, atol=1e-12)
    np.testing.assert_allclose(samples.com_vel, plan.com_vel, atol=1e-12)
    np.testing.assert_allclose(samples.theta, plan.theta, atol=1e-12)
    eps = 1e-7
    before = plan.state_at(plan.times[:-1] - eps)
    after = plan.state_at(plan.times[:-1] + eps)
    assert np.max(np.abs(after.com_pos - before.com_pos)) < 1e-6
    assert np.max(np.abs(after.com_vel - before.com_vel)) < 1e-4
    # finite-difference velocity inside an interval matches the returned velocity
    t = plan.time + 0.25 * plan.dt
    fd = (plan.state_at(t + 1e-6).com_pos - plan.state_at(t - 1e-6).com_pos) / 2e-6
    np.testing.assert_allclose(fd, plan.state_at(t).com_vel, atol=1e-6)
    with pytest.raises(ValueError, match="outside the plan"):
        plan.state_at(plan.horizon_end + 0.05)
    with pytest.raises(ValueError, match="outside the plan"):
        plan.state_at(np.array([plan.time - 0.01]))
    # the scalar fast path and the vectorised path agree
    times = plan.time + np.array([0.0, 0.0371, 0.5, plan.horizon_end - plan.time])
    vec = plan.state_at(times)
    for i, t_i in enumerate(times):
        one = plan.state_at(float(t_i))
        for name in ("com_pos", "com_vel", "com_acc", "theta", "theta_rate", "theta_acc"):
            np.testing.assert_allclose(getattr(one, name), getattr(vec, name)[i], atol=1e-12)


def test_plan_cop_is_eq1_and_everything_finite(plan_and_config) -> None:
    plan, cfg = plan_and_config
    expected = cop(plan.com_pos, plan.com_acc, plan.theta_acc, plan.support_location[:, 2], mass=cfg.mass,
                   inertia_x=cfg.inertia_x, inertia_y=cfg.inertia_y, gravity=cfg.gravity)
    np.testing.assert_allclose(plan.cop, expected)
    for name in ("com_pos", "com_vel", "com_acc", "theta", "cop", "support_location", "step_locations", "slacks"):
        assert np.all(np.isfinite(getattr(plan, name))), name
    assert plan.step_locations.shape == (cfg.num_future_steps, 3)
    assert plan.times.shape == (cfg.horizon_steps,)
    # the current step ends 0.5 s after t = 0.3: samples 1..5 on the current foot, then the next step
    np.testing.assert_allclose(plan.support_location[:5], np.repeat([[0.0, 0.0725, 0.0]], 5, axis=0), atol=1e-12)
    np.testing.assert_allclose(plan.support_location[5:], np.repeat(plan.step_locations[:1], 5, axis=0))
    assert plan.step_locations[0, 2] == pytest.approx(0.05)  # d_z = terrain of step 1
    # CoM height reference (6) = h_c + terrain of each sample's support
    np.testing.assert_allclose(plan.com_ref[:, 2], cfg.com_height + plan.support_location[:, 2], atol=1e-12)


def test_footstep_mapping_and_reference_steps() -> None:
    gait = GaitSchedule(step_period=0.3, step_length=0.1, step_width=0.2, first_support_foot="right",
                        terrain_heights=lambda j: 0.01 * j, start_time=0.05)
    assert gait.step_index(0.0) == 0 and gait.step_index(0.35) == 1 and gait.step_index(0.349) == 0
    assert gait.support_side(0) == "right" and gait.support_side(1) == "left"
    sched = horizon_schedule(gait, 0.15, 0, "right", 0.0, 0.1, 6, 2, 0.47)
    # step 0 ends at 0.35: samples ending at 0.25, 0.35 are on foot 0; 0.45..0.65 on step 1; 0.75 on step 2
    np.testing.assert_array_equal(sched.step_offset, [0, 0, 1, 1, 1, 2])
    np.testing.assert_array_equal(sched.e_c, [1, 1, 0, 0, 0, 0])
    np.testing.assert_array_equal(sched.E_c[:, 0], [0, 0, 1, 1, 1, 0])
    np.testing.assert_array_equal(sched.E_c[:, 1], [0, 0, 0, 0, 0, 1])
    assert sched.samples_in_current_step == 2
    np.testing.assert_array_equal(sched.sample_left, [False, False, True, True, True, False])
    np.testing.assert_allclose(sched.future_terrain, [0.01, 0.02])
    ref = gait.reference_step_locations(0, "right", np.array([1.0, -0.1, 0.0]), 3)
    np.testing.assert_allclose(ref, [[1.1, 0.1, 0.01], [1.2, -0.1, 0.02], [1.3, 0.1, 0.03]])


def test_com_height_schedule_for_low_passages() -> None:
    gait = GaitSchedule(com_height_schedule=[(1.0, 0.47), (2.0, 0.43)])
    assert gait.com_height(0.5, 0.5) == pytest.approx(0.47)
    assert gait.com_height(1.5, 0.5) == pytest.approx(0.45)
    assert gait.com_height(3.0, 0.5) == pytest.approx(0.43)
    assert GaitSchedule().com_height(3.0, 0.5) == pytest.approx(0.5)
    cfg = NmpcConfig.finite_feet()
    nmpc = Nmpc(cfg, GaitSchedule(com_height_schedule=lambda t: 0.43))
    plan = nmpc.update(walking_state(cfg, GaitSchedule()))
    np.testing.assert_allclose(plan.com_ref[:, 2], 0.43)
