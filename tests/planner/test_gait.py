"""Gait schedule (planner/gait.py): step timing, footstep mapping (15)-(16), reference steps, h_c schedule."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, horizon_schedule, lip_reference

from planner_testing import walking_state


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


def test_step_length_pattern_gives_a_step_to_gait():
    gait = GaitSchedule(step_length=0.15, step_length_pattern=(0.30, 0.0), step_width=0.145)
    steps = gait.reference_step_locations(0, "left", np.array([0.0, 0.0725, 0.0]), 4)
    np.testing.assert_allclose(steps[:, 0], [0.30, 0.30, 0.60, 0.60])
    np.testing.assert_allclose(gait.reference_step_locations(1, "right", np.zeros(3), 2)[:, 0], [0.0, 0.30])
    with pytest.raises(ValueError, match="step_length_pattern"):
        GaitSchedule(step_length_pattern=())


def test_lip_reference_solves_the_two_point_boundary_problems() -> None:
    """(7)-(8): each step's segment is a LIP about its foothold, c(t + dt) + c(t - dt) - 2 F = 2 cosh(w dt) (c(t) - F),
    starting at the actual CoM and passing through the footholds' midpoint at the step end."""
    gait = GaitSchedule(step_period=0.8)
    dt, omega = 0.1, 4.5
    sched = horizon_schedule(gait, 0.3, 0, "left", 0.0, dt, 10, 2, 0.47)
    footholds = np.array([[0.0, 0.0], [0.15, -0.145], [0.30, 0.0]])
    com = np.array([-0.02, -0.06])
    ref = lip_reference(sched, dt, omega, com, footholds)
    samples = np.vstack([com, ref])  # sample 0 is the current CoM; the step ends at sample 5 (t = 0.8 s)
    np.testing.assert_allclose(samples[5], 0.5 * (footholds[0] + footholds[1]), rtol=0, atol=1e-16)  # 1.4e-17 m
    ch = np.cosh(omega * dt)
    for j, foot in ((1, 0), (2, 0), (3, 0), (4, 0), (6, 1), (7, 1), (8, 1), (9, 1)):
        lhs = samples[j + 1] + samples[j - 1] - 2.0 * footholds[foot]
        np.testing.assert_allclose(lhs, 2.0 * ch * (samples[j] - footholds[foot]), rtol=0, atol=3e-16)  # 8.3e-17 m


def test_adapted_step_timing_moves_the_later_steps():
    """Step 2 of a 0.8 s gait ends at 2.7 s instead of 3.0 s and step 3 lasts 0.6 s; step 4 and later keep 0.8 s."""
    gait = GaitSchedule(step_period=0.8, start_time=0.6)
    timed = gait.with_step_timing(2, 2.7, 0.6)
    assert timed.step_ends == pytest.approx((1.4, 2.2, 2.7, 3.3))
    assert [timed.step_end_time(j) for j in range(6)] == pytest.approx([1.4, 2.2, 2.7, 3.3, 4.1, 4.9])
    assert [timed.step_start_time(j) for j in range(1, 5)] == pytest.approx([1.4, 2.2, 2.7, 3.3])
    assert [timed.step_duration(j) for j in (2, 3, 4)] == pytest.approx([0.5, 0.6, 0.8])
    times = np.array([0.0, 1.39, 2.2, 2.69, 2.7, 3.29, 3.3, 4.2, 4.9])
    expected = [0, 0, 2, 2, 3, 3, 4, 5, 6]  # a time on a boundary belongs to the later step
    assert [timed.step_index(t) for t in times] == expected
    np.testing.assert_array_equal(timed.step_index(times), expected)  # vectorised, same answer
    assert timed.liftoff_time(3) == pytest.approx(2.7 + 0.16)
    assert timed.time_remaining(2.5) == pytest.approx(0.2)
    # unchanged: the periodic timing before the adapted step, and the nominal gait is untouched
    assert gait.step_ends == () and gait.step_end_time(2) == pytest.approx(3.0)
    again = timed.with_step_timing(4, 4.0)  # a later adaptation keeps the earlier one
    assert again.step_end_time(3) == pytest.approx(3.3) and again.step_end_time(5) == pytest.approx(4.8)
    with pytest.raises(ValueError, match="before its start"):
        gait.with_step_timing(2, 2.1)


def test_the_horizon_follows_the_adapted_timing():
    gait = GaitSchedule(step_period=0.8, start_time=0.6).with_step_timing(2, 2.7, 0.6)
    sched = horizon_schedule(gait, 2.4, 2, "left", 0.0, 0.1, 10, 2, 0.47)
    assert sched.time_remaining == pytest.approx(0.3)
    # samples end at 2.5 .. 3.4: step 2 until 2.7, step 3 (0.6 s) until 3.3, then step 4
    np.testing.assert_array_equal(sched.step_offset, [0, 0, 0, 1, 1, 1, 1, 1, 1, 2])
    np.testing.assert_allclose(sched.step_durations, [0.3, 0.6, 0.8])


def test_the_double_support_hand_over_blends_the_support():
    """With the hand-over model the first 0.16 s of a future step share the support by the controller's load
    ramp (smoothstep): the rows of E_c over the current foot (implicit) and the new one sum to one."""
    gait = GaitSchedule(step_period=0.8, start_time=0.6)
    sched = horizon_schedule(gait, 2.72, 2, "left", 0.0, 0.1, 10, 2, 0.47, handover_s=0.16)
    instant = horizon_schedule(gait, 2.72, 2, "left", 0.0, 0.1, 10, 2, 0.47)
    # samples at 2.82, 2.92, 3.02, 3.12, 3.22, ...: step 3 starts at 3.0; the sample at 3.02 belongs to the
    # interval (2.92, 3.02] of the current step, the one at 3.12 is 0.12 s into step 3's double support
    x = 0.12 / 0.16
    assert sched.E_c[3, 0] == pytest.approx(x * x * (3 - 2 * x))
    np.testing.assert_allclose(sched.E_c[4:, 0], 1.0)
    np.testing.assert_array_equal(instant.E_c[3:, 0], 1.0)
    np.testing.assert_array_equal(sched.E_c[:3], instant.E_c[:3])  # the current step is untouched


def test_the_hand_over_of_every_future_step_matches_a_per_sample_computation():
    """Short steps, so the horizon holds the double support of two future steps: each sample's row of E_c against
    the share written out sample by sample (new foot smoothstep, previous future foot the rest)."""
    gait = GaitSchedule(step_period=0.4, start_time=0.0).with_step_timing(4, 1.95, 0.45)
    handover, dt, n, nf = 0.16, 0.05, 20, 2
    sched = horizon_schedule(gait, 1.72, 4, "left", 0.0, dt, n, nf, 0.47, handover_s=handover)
    blended = 0
    for i in range(n):
        t = 1.72 + (i + 1) * dt
        offset = int(gait.step_index(t - 0.5 * dt)) - 4
        expected = np.zeros(nf)
        if offset >= 1:
            foot = min(offset, nf)
            expected[foot - 1] = 1.0
            x = min(max((t - gait.step_start_time(4 + foot)) / handover, 0.0), 1.0)
            share = x * x * (3.0 - 2.0 * x)
            if offset == foot and share < 1.0:
                blended += 1
                expected[foot - 1] = share
                if foot >= 2:
                    expected[foot - 2] = 1.0 - share
        np.testing.assert_array_equal(sched.E_c[i], expected)
    assert blended == 4  # two samples in the double support of step 5, two in that of step 6


def test_lip_reference_refuses_one_foothold_too_few() -> None:
    """A horizon spanning n steps needs n + 1 footholds (the current support and one per step); n are refused."""
    gait = GaitSchedule(step_period=0.8)
    sched = horizon_schedule(gait, 0.3, 0, "left", 0.0, 0.1, 10, 2, 0.47)
    n_steps = sched.step_durations.size
    footholds = np.zeros((n_steps + 1, 2))
    lip_reference(sched, 0.1, 4.5, np.zeros(2), footholds)
    with pytest.raises(ValueError, match=f"needs {n_steps + 1} footholds, got {n_steps}"):
        lip_reference(sched, 0.1, 4.5, np.zeros(2), footholds[:n_steps])


def test_a_com_height_schedule_must_be_pairs() -> None:
    with pytest.raises(ValueError, match=r"\(t, h_c\) pairs"):
        GaitSchedule(step_period=0.8, com_height_schedule=[(0.0, 0.47, 1.0), (1.0, 0.40, 1.0)])
    with pytest.raises(ValueError, match=r"\(t, h_c\) pairs"):
        GaitSchedule(step_period=0.8, com_height_schedule=[(0.0,), (1.0,)])


@pytest.mark.parametrize("t", [1, np.float64(1.0), np.array(1.0)], ids=["int", "numpy-float", "0-d-array"])
def test_a_scalar_time_of_any_type_gives_a_python_int_step_index(t) -> None:
    """The step index of a scalar time is a Python int whatever the scalar's type, the same as its float's."""
    gait = GaitSchedule(step_period=0.8, step_ends=(0.8, 1.6, 2.4))
    index = gait.step_index(t)
    assert type(index) is int and index == gait.step_index(1.0) == 1


def test_a_tabulated_terrains_heights_are_kept_read_only_and_a_callable_terrain_is_asked_each_time() -> None:
    """The next steps' heights of a tabulated terrain are built once per step and shared, so read-only; a terrain
    given as a function is evaluated at every call."""
    tabulated = GaitSchedule(step_period=0.8, terrain_heights=(0.0, 0.05, 0.10, 0.15, 0.20))
    heights = tabulated.next_terrain_heights(0, 3)
    np.testing.assert_array_equal(heights, [0.05, 0.10, 0.15])
    assert not heights.flags.writeable and tabulated.next_terrain_heights(0, 3) is heights
    calls: list[np.ndarray] = []

    def terrain(steps):
        calls.append(np.asarray(steps))
        return 0.02 * np.asarray(steps, dtype=float)

    sloped = GaitSchedule(step_period=0.8, terrain_heights=terrain)
    for _ in range(2):
        np.testing.assert_allclose(sloped.next_terrain_heights(1, 2), [0.04, 0.06])
    assert [int(step) for step in calls] == [2, 3, 2, 3]  # step by step, at each call
