"""Plan construction (planner/plan_builder.py): the plan's CoP is eq. (1) of its own trajectory, evaluated here
independently; support locations (15)-(16) and the CoM height reference (6)."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, Plan

from planner_testing import walking_state


@pytest.fixture(scope="module")
def plan_and_config() -> tuple[Plan, NmpcConfig]:
    # different flywheel inertias about x and y, so that swapping them in (1) shows
    cfg = NmpcConfig.finite_feet(inertia_x=0.25, inertia_y=0.40)
    gait = GaitSchedule(terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait)
    return nmpc.update(walking_state(cfg, gait, time=0.3, extra_velocity=(0.5, 0.4))), cfg


def test_plan_cop_is_eq1_of_the_plan_trajectory(plan_and_config) -> None:
    plan, cfg = plan_and_config
    dt = plan.dt
    # accelerations of each interval from finite differences of the planned velocities (exact for the
    # piecewise-constant accelerations of the model, up to round-off)
    com_acc = np.diff(np.vstack([plan.com_vel0, plan.com_vel]), axis=0) / dt
    theta_acc = np.diff(np.vstack([plan.theta_rate0, plan.theta_rate]), axis=0) / dt
    # the positions are the exact integration of those accelerations (measured 3.3e-16 m)
    pos, vel = plan.com_pos0.copy(), plan.com_vel0.copy()
    for i in range(plan.times.size):
        pos = pos + vel * dt + 0.5 * com_acc[i] * dt * dt
        vel = vel + com_acc[i] * dt
        np.testing.assert_allclose(pos, plan.com_pos[i], rtol=0, atol=1e-15)
    # eq. (1) at sample i: CoM of sample i, accelerations of interval i, the sample's support height
    c, d_z = plan.com_pos, plan.support_location[:, 2]
    normal = cfg.gravity + com_acc[:, 2]
    p_x = c[:, 0] - (c[:, 2] - d_z) * com_acc[:, 0] / normal - cfg.inertia_y * theta_acc[:, 1] / (cfg.mass * normal)
    p_y = c[:, 1] - (c[:, 2] - d_z) * com_acc[:, 1] / normal + cfg.inertia_x * theta_acc[:, 0] / (cfg.mass * normal)
    # the flywheel terms matter here: measured 35 rad/s^2 (swapping I_x and I_y moves the CoP by 0.14 m)
    assert np.max(np.abs(theta_acc)) > 10.0
    np.testing.assert_allclose(plan.cop, np.column_stack([p_x, p_y]), rtol=0, atol=5e-15)  # measured 1.8e-15 m


def test_support_locations_and_height_reference(plan_and_config) -> None:
    plan, cfg = plan_and_config
    for name in ("com_pos", "com_vel", "com_acc", "theta", "cop", "support_location", "step_locations", "slacks"):
        assert np.all(np.isfinite(getattr(plan, name))), name
    assert plan.step_locations.shape == (cfg.num_future_steps, 3)
    assert plan.times.shape == (cfg.horizon_steps,)
    # the current step ends 0.5 s after t = 0.3: samples 1..5 on the current foot, then the next step
    np.testing.assert_array_equal(plan.support_location[:5], np.repeat([[0.0, 0.0725, 0.0]], 5, axis=0))
    np.testing.assert_array_equal(plan.support_location[5:], np.repeat(plan.step_locations[:1], 5, axis=0))
    assert plan.step_locations[0, 2] == pytest.approx(0.05, abs=1e-15)  # d_z = terrain of step 1
    # CoM height reference (6) = h_c + terrain of each sample's support
    np.testing.assert_allclose(plan.com_ref[:, 2], cfg.com_height + plan.support_location[:, 2], rtol=0, atol=1e-15)
