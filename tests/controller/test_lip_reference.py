"""Built-in DCM/LIP stepping reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.config import GaitConfig
from controller.lip_reference import LipSteppingReference, VrpPlan, dcm_from_vrp
from controller.reference import LEFT, RIGHT, MeasuredState

SOLES = np.array([[0.0, 0.0726, 0.0], [0.0, -0.0726, 0.0]])
COM = np.array([0.0, 0.0, 0.5])


def test_dcm_closed_form_matches_numerical_integral() -> None:
    omega = 4.0
    times = np.array([0.0, 0.5, 1.0, 1.3, 2.0])
    points = np.array([[0.0, 0.0], [0.0, 0.1], [0.05, 0.1], [0.05, -0.1], [0.1, 0.0]])
    for t in (0.0, 0.7, 1.2, 1.9, 2.5):
        s = np.linspace(t, t + 10.0, 200001)
        r = np.stack([np.interp(s, times, points[:, j]) for j in range(2)], axis=1)
        w = omega * np.exp(-omega * (s - t))
        numeric = np.trapezoid(w[:, None] * r, s, axis=0)
        np.testing.assert_allclose(dcm_from_vrp(t, times, points, omega), numeric, atol=1e-6)
    plan = VrpPlan(times, points, omega)
    for t in np.linspace(0.0, 3.0, 61):
        np.testing.assert_allclose(plan.dcm(t), dcm_from_vrp(t, times, points, omega), atol=1e-12)
        np.testing.assert_allclose(plan.vrp(t), [np.interp(t, times, points[:, j]) for j in range(2)], atol=1e-12)


def _measured(ref: LipSteppingReference, t: float) -> MeasuredState:
    return MeasuredState(t, ref.com.copy(), np.zeros(3), SOLES.copy(), np.array([150.0, 150.0]), np.zeros(3))


def test_reference_follows_lip_dynamics_and_schedule() -> None:
    gait = GaitConfig(n_steps=4, footstep_adjustment_gain=0.0)
    ref = LipSteppingReference(gait, COM, SOLES)
    dt = 1e-3
    refs = [ref.reference(k * dt, _measured(ref, k * dt)) for k in range(int(ref.end_time / dt))]
    com = np.array([r.com_position for r in refs])
    vel = np.array([r.com_velocity for r in refs])
    acc = np.array([r.com_acceleration for r in refs])
    np.testing.assert_allclose(np.diff(com[:, :2], axis=0) / dt, vel[1:, :2], atol=2e-3)
    np.testing.assert_allclose(np.diff(vel[:, :2], axis=0) / dt, acc[1:, :2], atol=0.05)
    # the CoM sways towards the stance foot: left during the first (right) swing
    first_swing = [r for r in refs if not r.feet[RIGHT].in_contact]
    assert first_swing and max(r.com_position[1] for r in first_swing) > 0.01
    assert refs[-1].feet[LEFT].in_contact and refs[-1].feet[RIGHT].in_contact
    assert ref.omega == pytest.approx(math.sqrt(9.81 / 0.5))


def test_footstep_adjustment_steps_towards_the_dcm_error() -> None:
    gait = GaitConfig(n_steps=2)
    ref = LipSteppingReference(gait, COM, SOLES)
    t0 = gait.initial_standing + 0.05
    out = None
    for k in range(150):  # a forward DCM error held for 0.15 s of the swing (the adjustment is filtered)
        t = t0 + k * 1e-3
        out = ref.reference(t, _pushed(t, (0.3, 0.0), (300.0, 0.0)))
    assert out is not None and not out.feet[RIGHT].in_contact
    assert out.feet[RIGHT].target_position[0] > 0.02
    assert out.feet[RIGHT].target_position[0] <= gait.max_footstep_adjustment + 1e-12


def test_the_plan_before_its_first_breakpoint_and_after_the_last_of_a_long_one() -> None:
    """Before the first breakpoint the VRP is held at its first point (the closed form of the integral); after the
    last, the DCM rests on the last point, also for a plan of more breakpoints than CPython caches small
    integers for (an identity test of the segment index would fail there)."""
    omega = 4.0
    times = np.array([0.5, 1.0, 1.3, 2.0])
    points = np.array([[0.0, 0.1], [0.05, 0.1], [0.05, -0.1], [0.1, 0.0]])
    plan = VrpPlan(times, points, omega)
    for t in (0.0, 0.3, 0.49):
        np.testing.assert_allclose(plan.dcm(t), dcm_from_vrp(t, times, points, omega), atol=1e-12)
        np.testing.assert_array_equal(plan.vrp(t), points[0])
    long_times = np.arange(300) * 0.1
    long_points = np.random.default_rng(2).normal(0.0, 0.1, (300, 2))
    long_plan = VrpPlan(long_times, long_points, omega)
    for t in (long_times[-1], long_times[-1] + 0.5):
        np.testing.assert_array_equal(long_plan.dcm(t), long_points[-1])
        np.testing.assert_array_equal(long_plan.vrp(t), long_points[-1])


def test_the_plan_is_affine_in_the_footstep_adjustments() -> None:
    """The plan rebuilt from the nominal one and its map (each tick an adjustment moves) equals the plan built
    from the adjusted footsteps."""
    ref = LipSteppingReference(GaitConfig(n_steps=4, step_length=0.1), COM, SOLES)
    adjustments = np.random.default_rng(1).normal(0.0, 0.03, (4, 2))
    np.testing.assert_allclose(ref._vrp_plan(adjustments).points, ref._vrp_plan_direct(adjustments).points,
                               atol=1e-15)


def _pushed(t: float, velocity: tuple[float, float], normal_forces: tuple[float, float]) -> MeasuredState:
    return MeasuredState(t, COM.copy(), np.array([*velocity, 0.0]), SOLES.copy(), np.array(normal_forces),
                         np.zeros(3))


def test_a_landed_steps_adjustment_enters_the_plan_after_its_touch_down() -> None:
    """Absolute mode: the right foot's landing point moves forward during its swing; after its touch-down
    (1.24 s) the plan's footstep follows it through the filter, so that the next step's VRP stands on the
    landed foot."""
    gait = GaitConfig(n_steps=2)
    ref = LipSteppingReference(gait, COM, SOLES)
    nominal = ref._vrp_plan_direct(np.zeros((2, 2)))
    for k in range(650, 1700):
        t = k * 1e-3
        if t < 1.14:  # a forward DCM error until the landing point is locked
            measured = _pushed(t, (0.3, 0.0), (300.0, 0.0))
        elif t < 1.24:
            measured = _pushed(t, (0.0, 0.0), (300.0, 0.0))
        else:
            measured = _pushed(t, (0.0, 0.0), (150.0, 150.0) if t < 1.4 else (0.0, 300.0))
        ref.reference(t, measured)
    landed = ref.landing_adjustments[0]
    assert landed[0] > 0.02
    np.testing.assert_allclose(ref.adjustments[0], landed, atol=1e-4)
    np.testing.assert_allclose(ref.vrp(1.7), nominal.vrp(1.7) + ref.adjustments[0], atol=1e-12)


def test_the_landing_point_keeps_the_minimum_step_width_to_the_stance_sole() -> None:
    """A DCM error towards the stance side would cross the legs: the right foot lands at the minimum width."""
    gait = GaitConfig(n_steps=2, min_step_width=0.13)
    ref = LipSteppingReference(gait, COM, SOLES)
    out = None
    for k in range(650, 1130):
        t = k * 1e-3
        out = ref.reference(t, _pushed(t, (0.0, 0.3), (300.0, 0.0)))
    assert out is not None and not out.feet[RIGHT].in_contact
    assert out.feet[RIGHT].target_position[1] == pytest.approx(SOLES[LEFT, 1] - 0.13, abs=1e-5)  # -0.0226 unbounded


def test_relative_adjustments_enter_the_plan_at_once_and_rebuild_it_only_beyond_their_tolerance() -> None:
    """Relative mode: the plan's footstep follows the filtered landing point within the tolerance at every tick,
    and the plan is rebuilt only for a move beyond it (the landing point settles at its bound on both axes, in
    ever smaller moves)."""
    gait = GaitConfig(n_steps=2, relative_footstep_adjustment=True)
    ref = LipSteppingReference(gait, COM, SOLES)
    plan, planned, rebuilds = ref._plan, ref.adjustments[0].copy(), 0
    for k in range(650, 1130):
        t = k * 1e-3
        ref.reference(t, _pushed(t, (0.5, -0.5), (300.0, 0.0)))
        assert np.abs(ref.adjustments[0] - ref.landing_adjustments[0]).max() <= 1e-6
        if ref._plan is not plan:
            assert np.abs(ref.adjustments[0] - planned).max() > 1e-6
            rebuilds += 1
        plan, planned = ref._plan, ref.adjustments[0].copy()
    np.testing.assert_allclose(ref.adjustments[0], [gait.max_footstep_adjustment, -gait.max_footstep_adjustment],
                               atol=1e-5)
    assert 0 < rebuilds < 480


def test_point_feet_in_double_support_put_the_vrp_on_the_segment_between_the_feet() -> None:
    """DCM tracking on point feet: r = r_ref + k (xi_meas - xi_ref), projected on the segment between the two
    contact points, and the CoM acceleration is the LIP's about it; beyond a foot the VRP stays at that foot."""
    gait = GaitConfig(n_steps=2, footstep_adjustment_gain=0.0)
    t = 0.1  # double support before the first step
    for velocity_y in (0.02, -0.5):
        ref = LipSteppingReference(gait, COM, SOLES, point_feet=True)
        assert ref.track_measured_com
        xi_ref, r_ref = ref.dcm(t), ref.vrp(t)
        out = ref.reference(t, _pushed(t, (0.1, velocity_y), (150.0, 150.0)))
        xi_measured = COM[:2] + np.array([0.1, velocity_y]) / ref.omega
        r_y = np.clip(r_ref[1] + gait.dcm_feedback_gain * (xi_measured[1] - xi_ref[1]), SOLES[RIGHT, 1],
                      SOLES[LEFT, 1])
        assert (r_y == SOLES[RIGHT, 1]) == (velocity_y < 0.0)
        np.testing.assert_allclose(out.com_acceleration[:2], ref.omega**2 * (COM[:2] - np.array([0.0, r_y])),
                                   atol=1e-12)


def test_the_vrp_starts_under_the_com_with_the_soles_anywhere() -> None:
    """Finite feet: the plan's VRP is offset from the soles by the CoM's initial offset from their midpoint, so it
    starts under the CoM wherever the robot stands."""
    soles = SOLES + np.array([0.3, 0.1, 0.0])
    com = np.array([0.32, 0.09, 0.5])
    ref = LipSteppingReference(GaitConfig(n_steps=2), com, soles)
    np.testing.assert_allclose(ref.vrp(0.0), com[:2], atol=1e-15)


def test_relative_adjustments_leave_a_robot_on_its_plan_where_the_plan_puts_it() -> None:
    """Relative mode with a lateral VRP offset: a robot that follows the reference's own CoM exactly gets no
    correction (the nominal touch-down DCM offset is taken from the stance foot's own VRP point)."""
    gait = GaitConfig(n_steps=2, relative_footstep_adjustment=True, lateral_vrp_offset=0.02,
                      footstep_adjustment_deadband=0.005)
    ref = LipSteppingReference(gait, COM, SOLES)
    com, velocity = COM.copy(), np.zeros(3)
    for k in range(1130):
        t = k * 1e-3
        forces = (300.0, 0.0) if 0.6 <= t else (150.0, 150.0)
        out = ref.reference(t, MeasuredState(t, com, velocity, SOLES.copy(), np.array(forces), np.zeros(3)))
        com, velocity = out.com_position.copy(), out.com_velocity.copy()
    np.testing.assert_array_equal(ref.landing_adjustments[0], 0.0)


def test_the_landing_point_is_frozen_from_its_lock_time_on() -> None:
    """At the lock time itself (``footstep_lock_time`` before the touch-down) the landing point no longer moves."""
    gait = GaitConfig(n_steps=2)
    ref = LipSteppingReference(gait, COM, SOLES)
    lock = ref.schedule.steps[0].touchdown_time - gait.footstep_lock_time
    for k in range(650, 1100):
        ref.reference(k * 1e-3, _pushed(k * 1e-3, (0.3, 0.0), (300.0, 0.0)))
    before = ref.landing_adjustments[0].copy()
    assert before[0] > 0.02
    ref.reference(lock, _pushed(lock, (0.6, 0.0), (300.0, 0.0)))
    np.testing.assert_array_equal(ref.landing_adjustments[0], before)


def test_walking_lands_step_k_at_k_plus_one_step_lengths() -> None:
    gait = GaitConfig(n_steps=3, step_length=0.1, footstep_adjustment_gain=0.0)
    ref = LipSteppingReference(gait, COM, SOLES)
    for k, step in enumerate(ref.schedule.steps):
        t = 0.5 * (step.liftoff_time + step.touchdown_time)
        foot = ref.reference(t, _pushed(t, (0.0, 0.0), (300.0, 300.0))).feet[step.foot]
        assert not foot.in_contact
        np.testing.assert_allclose(foot.target_position[:2], [SOLES[step.foot, 0] + (k + 1) * 0.1,
                                                              SOLES[step.foot, 1]], atol=1e-15)
