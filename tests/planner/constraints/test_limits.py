"""Physical limits (planner/constraints/limits.py): footstep rate between updates, flywheel torques and body roll
(both given for the left foot and mirrored on the right foot), the body pitch rate."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from planner import DYNAMIC_FINITE_FEET, GaitSchedule, Nmpc, NmpcConfig, NmpcLimits, NmpcStatus, Plan, Strategies
from planner.constraints import (BodyAngleConstraint, ForwardPitchRateConstraint, FlywheelTorqueConstraint,
                                 FootstepRangeConstraint)

from planner_testing import limit_violations, walking_state

CONVERGED = dict(sqp_max_iterations=20, sqp_epsilon=1e-9, sqp_termination="max_block")
PUSH = (0.6, -0.4)
"""Extra CoM velocity [m/s] of the footstep-rate tests: without the rate limit the next footstep moves 15 cm forward
and 20 cm right within one update (measured)."""
TIGHT_RATE = NmpcLimits(step_rate_x=(-0.1, 0.1), step_rate_y=(-0.05, 0.1))
"""The next footstep may move 1 cm forward or back and 0.5 cm right / 1 cm left per 0.1 s update."""


def _rate_nmpc(limits: NmpcLimits) -> Nmpc:
    # the dynamic preset: footsteps cheap enough to move under the push
    return Nmpc(NmpcConfig(limits=limits, weights=DYNAMIC_FINITE_FEET), GaitSchedule(), solver="quadprog")


def _pushed_update(nmpc: Nmpc, previous: Plan, time: float) -> Plan:
    """Update at ``time`` in the step of ``previous``, from its first sample with the push added."""
    state = walking_state(nmpc.config, nmpc.gait, time=time)
    state.com_pos = previous.com_pos[0]
    state.com_vel = previous.com_vel[0] + np.array([PUSH[0], PUSH[1], 0.0])
    return nmpc.update(state)


def test_next_footstep_moves_at_most_rate_times_dt_within_a_step() -> None:
    tight, loose = _rate_nmpc(TIGHT_RATE), _rate_nmpc(NmpcLimits())
    moves = {}
    for name, nmpc in (("tight", tight), ("loose", loose)):
        first = nmpc.update(walking_state(nmpc.config, nmpc.gait, time=0.2))
        second = _pushed_update(nmpc, first, 0.3)
        assert not second.stats.status.qp_failed
        moves[name] = second.step_locations[0, :2] - first.step_locations[0, :2]
    dt = tight.config.dt
    # without the limit the footstep moves (0.150, -0.200) m (measured)
    assert moves["loose"][0] > 0.1 and moves["loose"][1] < -0.1
    # with it, it stops at the bounds rate x dt, here both active: (+0.01, -0.005) m (measured error 9.2e-17 m)
    np.testing.assert_allclose(moves["tight"], [0.1 * dt, -0.05 * dt], rtol=0, atol=3e-16)


def test_next_footstep_is_free_at_a_support_switch() -> None:
    """At the switch the rate rows are inactive: the plan equals the one without the limit, although the new next
    footstep lands far from where the previous plan put it (its second footstep)."""
    plans = {}
    for name, limits in (("tight", TIGHT_RATE), ("loose", NmpcLimits())):
        nmpc = _rate_nmpc(limits)
        before = nmpc.update(walking_state(nmpc.config, nmpc.gait, time=0.7))
        state = walking_state(nmpc.config, nmpc.gait, time=0.8, side="right", step_index=1)
        state.support_foot_pos = before.step_locations[0] + np.array([0.01, -0.005, 0.0])  # lands 1 cm off
        state.com_pos = before.com_pos[0]
        state.com_vel = before.com_vel[0] + np.array([PUSH[0], PUSH[1], 0.0])
        plans[name] = (before, nmpc.update(state))
        assert nmpc.last_data.prev_next_step is None
    before, after = plans["tight"]
    assert after.stats.status in (NmpcStatus.SOLVED, NmpcStatus.MAX_ITERATIONS)
    # measured move 0.133 m forward from the previous plan's second footstep: 13x the tight rate x dt
    assert after.step_locations[0, 0] - before.step_locations[1, 0] > 0.1
    np.testing.assert_array_equal(after.step_locations, plans["loose"][1].step_locations)
    np.testing.assert_array_equal(after.com_acc, plans["loose"][1].com_acc)


def _hip_plan(limits: NmpcLimits, side: str, push_y: float) -> tuple[Nmpc, Plan]:
    # quadprog: its active-set solutions reproduce to round-off (ProxQP's vary with the memory layout)
    cfg = NmpcConfig.finite_feet(limits=limits, **CONVERGED)
    gait = GaitSchedule(first_support_foot=side)
    nmpc = Nmpc(cfg, gait, solver="quadprog")
    plan = nmpc.update(walking_state(cfg, gait, time=0.2, extra_velocity=(0.0, push_y), side=side))
    assert not plan.stats.status.qp_failed and not plan.stats.relaxed
    return nmpc, plan


def test_roll_torque_is_clipped_at_the_side_bound_and_mirrored_on_the_right_foot() -> None:
    """Roll torque (-2, 4) N m on the left foot, (-4, 2) N m on the right; a lateral push wants up to 5.5 N m."""
    limits = NmpcLimits(roll_torque_range=(-2.0, 4.0))
    _, free = _hip_plan(NmpcLimits(), "left", -0.4)
    inertia = NmpcConfig().inertia_x
    assert np.min(free.theta_acc[:, 0]) * inertia < -5.0  # measured -5.5 N m with the default (-60, 80) N m
    left_nmpc, left = _hip_plan(limits, "left", -0.4)
    right_nmpc, right = _hip_plan(limits, "right", 0.4)  # the mirrored problem
    for nmpc, plan in ((left_nmpc, left), (right_nmpc, right)):
        assert limit_violations(nmpc, plan)["roll_acc"] <= 1e-14  # measured 0 (ProxQP: 6.7e-13 rad/s^2)
    on_left = left_nmpc.last_data.schedule.sample_left
    assert on_left[:6].all() and not on_left[6:].any()  # the step ends at 0.8 s, after sample 6
    torque_left = left.theta_acc[:, 0] * inertia
    # clipped at the left foot's -2 N m (samples 2, 3 and 5; measured error 0)
    assert np.min(torque_left[on_left]) == pytest.approx(-2.0, abs=1e-14)
    torque_right = right.theta_acc[:, 0] * inertia
    # on the right foot the bound is mirrored to +2 N m and the plan is the mirror image (measured 6.3e-14 N m)
    assert np.max(torque_right[~right_nmpc.last_data.schedule.sample_left]) == pytest.approx(2.0, abs=1e-14)
    np.testing.assert_allclose(torque_right, -torque_left, rtol=0, atol=2e-13)


def test_pitch_torque_stays_within_its_bounds() -> None:
    limits = NmpcLimits(pitch_torque_range=(-3.0, 3.0))
    cfg = NmpcConfig.finite_feet(limits=limits, **CONVERGED)
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait, solver="quadprog")
    plan = nmpc.update(walking_state(cfg, gait, time=0.2, extra_velocity=(0.4, 0.0)))
    torque = plan.theta_acc[:, 1] * cfg.inertia_y
    # a forward push wants 3.3 N m with the default +-80 N m (measured); here it stops at 3 N m (error 0)
    assert np.max(torque) == pytest.approx(3.0, abs=1e-14)
    assert np.min(torque) >= -3.0  # measured -1.54 N m


def test_roll_angle_bound_depends_on_the_support_side() -> None:
    """Roll (-0.02, 0.05) rad on the left foot, (-0.05, 0.02) rad on the right: a rightward push on the left foot
    reaches +0.05 rad while on the left foot and +0.02 rad after the switch to the right foot."""
    _, free = _hip_plan(NmpcLimits(), "left", -0.4)
    # the default bounds (-5, 10) deg let the roll reach 0.175 rad on the left foot, 0.075 rad on the right (measured)
    assert np.max(free.theta[:6, 0]) > 0.1 and np.max(free.theta[6:, 0]) > 0.05
    limits = NmpcLimits(roll_range=(-0.02, 0.05))
    nmpc, plan = _hip_plan(limits, "left", -0.4)
    on_left = nmpc.last_data.schedule.sample_left
    roll = plan.theta[:, 0]
    mid = plan.state_at(plan.times - 0.5 * plan.dt).theta[:, 0]
    # samples and interval midpoints within the side's bounds: measured excess 1.1e-16 rad
    assert limit_violations(nmpc, plan)["roll"] <= 5e-16
    assert np.max(roll[on_left]) == pytest.approx(0.05, abs=5e-16)  # samples 2 and 4
    assert np.max(roll[~on_left]) == pytest.approx(0.02, abs=5e-16)  # sample 7, the first on the right foot
    assert np.max(mid) <= 0.05 + 5e-16  # measured excess 0 to 1e-17 rad (one ulp, by machine)
    _, mirror = _hip_plan(limits, "right", 0.4)
    np.testing.assert_allclose(mirror.theta[:, 0], -roll, rtol=0, atol=1e-14)  # measured 2.5e-15 rad


def test_side_dependent_bounds_are_those_of_each_samples_foot_whatever_came_before() -> None:
    """The footstep-range, flywheel-torque and body-angle bounds (kept per pattern of support sides) against the
    side bounds written out sample by sample, over updates whose patterns alternate and repeat."""
    limits = NmpcLimits(roll_torque_range=(-2.0, 4.0), roll_range=(-0.1, 0.3), step_width_range=(0.1, 0.3))
    cfg = NmpcConfig(limits=limits)
    nmpc = Nmpc(cfg, GaitSchedule(), solver="quadprog")
    families = {type(f): f for f in nmpc.inequalities}
    data = nmpc.build_data(walking_state(cfg, nmpc.gait, time=0.2))
    n, nf = cfg.horizon_steps, cfg.num_future_steps
    rng = np.random.default_rng(8)
    patterns = [np.arange(n) < 6, np.arange(n) >= 6, np.arange(n) < 6, np.ones(n, bool), np.arange(n) >= 6]
    for left in patterns:
        sides = np.array([left[0], not left[0], left[0]])
        x_hat = rng.normal(size=(5, 2))
        d = replace(data, x_hat=x_hat, schedule=replace(data.schedule, sample_left=left, step_sides_left=sides))
        _, lo, hi = families[FlywheelTorqueConstraint].rows(d, np.zeros(nmpc.layout.size))
        tau_lo, tau_hi = np.where(left, -2.0, -4.0), np.where(left, 4.0, 2.0)
        np.testing.assert_allclose(lo[:n] * cfg.inertia_x, tau_lo, rtol=0, atol=1e-14)
        np.testing.assert_allclose(hi[:n] * cfg.inertia_x, tau_hi, rtol=0, atol=1e-14)
        _, lo, hi = families[BodyAngleConstraint].rows(d, np.zeros(nmpc.layout.size))
        free = families[BodyAngleConstraint]._pps_all @ x_hat[3]
        np.testing.assert_allclose(lo[: 2 * n] + free, np.tile(np.where(left, -0.1, -0.3), 2), rtol=0, atol=1e-15)
        np.testing.assert_allclose(hi[: 2 * n] + free, np.tile(np.where(left, 0.3, 0.1), 2), rtol=0, atol=1e-15)
        _, lo, hi = families[FootstepRangeConstraint].rows(d, np.zeros(nmpc.layout.size))
        np.testing.assert_array_equal(lo[nf:], np.where(sides[:nf], -0.3, 0.1))  # the foot before each step
        np.testing.assert_array_equal(hi[nf:], np.where(sides[:nf], -0.1, 0.3))


def test_forward_pitch_rate_stays_within_its_bound_at_every_sample_and_between() -> None:
    """A forward push makes the plan lean the upper body forward at up to 1.08 rad/s (measured, unbounded); bounded
    at 0.2 rad/s the forward rate stops there, at the samples and (the rate is piecewise linear) everywhere between,
    while the way back stays free (-0.33 rad/s, below -0.2)."""
    gait = GaitSchedule()
    rates = {}
    for bound in (math.inf, 0.2):
        cfg = NmpcConfig.finite_feet(limits=NmpcLimits(forward_pitch_rate_max=bound), **CONVERGED)
        nmpc = Nmpc(cfg, gait, solver="quadprog")
        plan = nmpc.update(walking_state(cfg, gait, time=0.2, extra_velocity=(0.4, 0.0)))
        assert not plan.stats.status.qp_failed
        between = plan.state_at(plan.times - 0.25 * plan.dt).theta_rate[:, 1]
        rates[bound] = np.concatenate([plan.theta_rate[:, 1], between])
        has_rows = any(isinstance(f, ForwardPitchRateConstraint) for f in nmpc.inequalities)
        assert has_rows == math.isfinite(bound)  # an infinite bound builds no rows
    assert np.max(rates[math.inf]) > 1.0
    assert np.max(rates[0.2]) == pytest.approx(0.2, abs=1e-12)  # active, measured error 0
    assert np.min(rates[0.2]) < -0.3  # backward: not bounded


def test_forward_pitch_rate_max_builds_no_rows_with_the_hip_strategy_off() -> None:
    """With the hip off the held body angles' equalities govern them; a rate bound adds nothing."""
    limits = NmpcLimits(forward_pitch_rate_max=0.2)
    for hip in (True, False):
        nmpc = Nmpc(NmpcConfig(limits=limits, strategies=Strategies(hip=hip)), GaitSchedule(), solver="quadprog")
        assert any(isinstance(f, ForwardPitchRateConstraint) for f in nmpc.inequalities) == hip


@pytest.mark.parametrize("bound", [0.0, -1.0, math.nan])
def test_a_forward_pitch_rate_max_that_is_not_positive_is_refused_by_name(bound: float) -> None:
    with pytest.raises(ValueError, match="NmpcLimits.forward_pitch_rate_max"):
        NmpcLimits(forward_pitch_rate_max=bound)
