"""DCM offset (planner/constraints/dcm.py): the bounds (11) and their lateral counterpart, the rows of (10)."""

from __future__ import annotations

import math

import numpy as np

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcLimits, dcm, dcm_offset_bounds, natural_frequency
from planner.constraints import DcmOffsetConstraint

from planner_testing import walking_state


def test_dcm_offset_bounds_hand_computed() -> None:
    limits = NmpcLimits(step_x_range=(-0.2, 0.3), step_width_range=(0.1, 0.3))
    omega, period = 2.0, math.log(3.0) / 2.0  # e^{wT} = 3
    b_left = dcm_offset_bounds(limits, period, omega, support_left=True)
    # (11): s / (e^{wT} - 1) = s / 2; lateral w / (1 + e^{wT}) = w / 4
    np.testing.assert_allclose(b_left, [-0.1, 0.15, 0.025, 0.075])
    b_right = dcm_offset_bounds(limits, period, omega, support_left=False)
    np.testing.assert_allclose(b_right, [-0.1, 0.15, -0.075, -0.025])


def test_dcm_bounds_contain_the_periodic_gait_offset() -> None:
    # the nominal LIP gait (0.15 m steps, 0.145 m width) must be inside the bounds, else walking is infeasible
    omega = natural_frequency(9.81, 0.47)
    t = 0.8
    e = math.exp(omega * t)
    b = dcm_offset_bounds(NmpcLimits(), t, omega, support_left=True)
    assert b[0] < 0.15 / (e - 1.0) < b[1]
    assert b[2] < 0.145 / (1.0 + e) < b[3]


def test_dcm_rows_give_the_final_dcm_offset_between_samples() -> None:
    """The rows of (10) and the plan's final DCM offset equal c + c_dot / w0 - d_1 of the plan's own trajectory at
    the step end, here between two samples (T = 0.75 s, dt = 0.1 s: the step ends 0.55 s after the update)."""
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(step_period=0.75)
    nmpc = Nmpc(cfg, gait)
    plan = nmpc.update(walking_state(cfg, gait, time=0.2, extra_velocity=(0.2, 0.1)))
    data, x = nmpc.last_data, nmpc.last_solution
    assert plan.final_dcm_in_horizon
    end = plan.state_at(gait.step_end_time(0))
    expected = dcm(end.com_pos, end.com_vel, data.omega0) - plan.step_locations[0, :2]
    np.testing.assert_allclose(plan.final_dcm_offset, expected, rtol=0, atol=2e-16)  # measured 5.6e-17 m
    fam = next(f for f in nmpc.inequalities if isinstance(f, DcmOffsetConstraint))
    c, lower, upper = fam.rows(data, x)
    # lower = b^min - (state part of the offset): C X + b^min - lower is the offset itself
    np.testing.assert_allclose(c @ x + data.dcm_bounds[[0, 2]] - lower, expected, rtol=0, atol=1e-16)  # 2.8e-17
    np.testing.assert_allclose(upper - lower, data.dcm_bounds[[1, 3]] - data.dcm_bounds[[0, 2]], rtol=0, atol=1e-16)
