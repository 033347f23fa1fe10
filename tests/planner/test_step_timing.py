"""Step-duration adaptation (planner/step_timing.py): the candidates, the choice after a lateral DCM jump, the
nominal timing without one, and the chosen plan against the DCM relation (10) integrated explicitly."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planner import (
    DYNAMIC_FINITE_FEET,
    GaitSchedule,
    Nmpc,
    NmpcConfig,
    StepTimingConfig,
    StepTimingSearch,
    Strategies,
    dcm_offset_bounds,
    natural_frequency,
    periodic_lip_state,
)
from planner.state import NmpcState
from planner.step_timing import next_durations, timing_candidates, touchdown_bounds

GAIT = GaitSchedule(step_period=0.8, step_length=0.0, step_width=0.145, start_time=0.0)
"""Stepping in place with 0.8 s steps; step 0 stands on the left foot, its swing starts at 0.16 s."""


def _config() -> NmpcConfig:
    strategies = Strategies.from_names("ankle,hip,step,height,timing")
    return NmpcConfig.finite_feet(strategies=strategies, double_support_handover=True).with_(
        weights=DYNAMIC_FINITE_FEET, com_height=0.508)


def _mid_swing_state(config: NmpcConfig, lateral_velocity: float, time: float = 0.3, step: int = 0) -> NmpcState:
    """Left stance (step 0 or another even step), by default 0.14 s into the right swing, on the periodic gait
    plus a lateral CoM velocity [m/s]."""
    omega = natural_frequency(config.gravity, config.com_height)
    rel, vel = periodic_lip_state(GAIT, omega, "left")
    foot = np.array([0.0, 0.0725, 0.0])
    com = np.array([rel[0], foot[1] + rel[1], config.com_height])
    return NmpcState(time, com, np.array([vel[0], vel[1] + lateral_velocity, 0.0]), np.zeros(2), np.zeros(2), foot,
                     "left", step)


def test_candidates_respect_the_swing_bounds():
    config = StepTimingConfig()
    lower, upper = touchdown_bounds(GAIT, 0, 0.3, config)
    assert lower == pytest.approx(max(0.3 + 0.1, 0.16 + 0.2)) and upper == pytest.approx(0.16 + 0.84)
    candidates = timing_candidates(GAIT, 0, 0.3, config)
    assert candidates[0] == (pytest.approx(0.8), pytest.approx(0.8))  # the current timing first
    touchdowns = {t for t, _ in candidates}
    assert min(touchdowns) == pytest.approx(lower) and max(touchdowns) == pytest.approx(upper)
    assert {round(d, 6) for _, d in candidates} == {0.8, 0.6, 0.4}  # T, 0.75 T, 0.5 T (swing 0.24 s >= 0.2 s)
    # every pair of the grid once, the current one (first) included
    assert len(set(candidates)) == len(candidates) == len(touchdowns) * 3
    assert next_durations(GAIT, StepTimingConfig(min_swing_s=0.3)) == pytest.approx([0.8, 0.6])  # 0.4 s too short
    # a touch-down closer than min_time_to_touchdown_s is not moved
    assert timing_candidates(GAIT, 0, 0.75, config) == [(pytest.approx(0.8), pytest.approx(0.8))]


@pytest.mark.parametrize(("field", "value"), [
    ("steps_searched_after_change", -1), ("steps_searched_after_change", 1.0),
    ("steps_searched_after_change", True), ("slack_tolerance_m", -0.001), ("trigger_dcm_error_m", 0.0),
])
def test_the_search_settings_refuse_a_wrong_value_by_name(field: str, value: object):
    with pytest.raises(ValueError, match=f"StepTimingConfig.{field}"):
        StepTimingConfig(**{field: value})


def test_without_a_disturbance_the_timing_stays_nominal():
    config = _config()
    nmpc = Nmpc(config, GAIT)
    search = StepTimingSearch(config.step_timing)
    decision = search.update(nmpc, _mid_swing_state(config, 0.0), dcm_error_m=0.005)
    assert not decision.searched and decision.candidates == ()
    assert decision.touchdown_s == pytest.approx(0.8) and nmpc.gait.step_ends == ()
    # searched anyway (a DCM error above the trigger but an undisturbed state): the nominal timing wins
    searched = StepTimingSearch(config.step_timing).update(Nmpc(config, GAIT), _mid_swing_state(config, 0.0), 0.1)
    assert searched.searched and searched.touchdown_s == pytest.approx(0.8)
    assert searched.next_duration_s == pytest.approx(0.8)


def test_a_lateral_dcm_jump_shortens_the_step_within_its_bounds():
    """An outward push (toward the swing foot's side, -y) of 0.4 m/s mid-swing: the step ends earlier than the
    nominal 0.8 s, within the bounds, and the contact schedule's gait follows."""
    config = _config()
    nmpc = Nmpc(config, GAIT)
    search = StepTimingSearch(config.step_timing)
    state = _mid_swing_state(config, -0.4)
    decision = search.update(nmpc, state, dcm_error_m=0.1)
    assert decision.searched and len(decision.candidates) > 10
    lower, upper = touchdown_bounds(GAIT, 0, state.time, config.step_timing)
    assert lower - 1e-9 <= decision.touchdown_s < 0.8 - 0.05  # measured: 0.45 s
    assert min(abs(decision.next_duration_s - d) for d in (0.8, 0.6, 0.4)) < 1e-9
    assert nmpc.gait.step_end_time(0) == pytest.approx(decision.touchdown_s)
    chosen = [c for c in decision.candidates
              if c.touchdown_s == decision.touchdown_s and c.next_duration_s == decision.next_duration_s][0]
    assert chosen.feasible and chosen.slack_m <= config.step_timing.slack_tolerance_m
    nominal = [c for c in decision.candidates if c.touchdown_s == pytest.approx(0.8) and c.next_duration_s == 0.8][0]
    assert (not nominal.feasible) or nominal.cost > chosen.cost


def test_a_plan_that_needs_the_cop_beyond_the_sole_triggers_the_search_without_a_dcm_error():
    """0.4 m/s outward, but the DCM where the previous plan put it (0.005 m, below the trigger): the plan with the
    current timing needs the CoP 16 mm beyond the sole (measured), so the search runs, and decides as the
    DCM-triggered search does; at 0.2 m/s the current timing's plan is feasible and nothing is searched."""
    config = _config()
    state = _mid_swing_state(config, -0.4)
    by_slack = StepTimingSearch(config.step_timing).update(Nmpc(config, GAIT), state, dcm_error_m=0.005)
    by_dcm = StepTimingSearch(config.step_timing).update(Nmpc(config, GAIT), state, dcm_error_m=0.1)
    assert by_slack.searched and by_slack.touchdown_s < 0.8 - 0.05
    current = by_slack.candidates[0]
    assert (current.touchdown_s, current.next_duration_s) == (pytest.approx(0.8), pytest.approx(0.8))
    assert not current.feasible and current.slack_m > config.step_timing.slack_tolerance_m
    assert (by_slack.touchdown_s, by_slack.next_duration_s) == (by_dcm.touchdown_s, by_dcm.next_duration_s)
    calm = StepTimingSearch(config.step_timing).update(Nmpc(config, GAIT), _mid_swing_state(config, -0.2), 0.005)
    assert not calm.searched and calm.touchdown_s == pytest.approx(0.8)


def test_a_touchdown_too_close_to_move_is_not_searched_whatever_the_triggers():
    """0.05 s before the touch-down (under ``min_time_to_touchdown_s``), with the DCM 0.1 m off the plan: one
    solve with the current timing, nothing searched."""
    config = _config()
    decision = StepTimingSearch(config.step_timing).update(Nmpc(config, GAIT), _mid_swing_state(config, -0.4, 0.75),
                                                           dcm_error_m=0.1)
    assert not decision.searched and decision.candidates == ()
    assert (decision.touchdown_s, decision.next_duration_s) == (pytest.approx(0.8), pytest.approx(0.8))


def _right_stance_state(config: NmpcConfig, gait: GaitSchedule, step: int, after_liftoff_s: float) -> NmpcState:
    """Step ``step`` (a right stance) of ``gait``, ``after_liftoff_s`` into its swing, on the periodic gait."""
    omega = natural_frequency(config.gravity, config.com_height)
    rel, vel = periodic_lip_state(GAIT, omega, "right")
    foot = np.array([0.0, -0.0725, 0.0])
    com = np.array([rel[0], foot[1] + rel[1], config.com_height])
    return NmpcState(gait.liftoff_time(step) + after_liftoff_s, com, np.array([vel[0], vel[1], 0.0]), np.zeros(2),
                     np.zeros(2), foot, "right", step)


@pytest.mark.parametrize("steps_after", [0, 1])
def test_the_steps_after_a_changed_timing_are_searched_as_configured(steps_after: int):
    """Step 0's touch-down is moved by an outward push. The next step, undisturbed (DCM error 0.005 m, a feasible
    plan), is searched at every update when ``steps_searched_after_change`` is 1 and not when it is 0; a step
    further than that is not searched."""
    config = _config()
    config = config.with_(step_timing=dataclasses.replace(config.step_timing,
                                                          steps_searched_after_change=steps_after))
    nmpc, search = Nmpc(config, GAIT), StepTimingSearch(config.step_timing)
    assert search.update(nmpc, _mid_swing_state(config, -0.4), dcm_error_m=0.1).touchdown_s < 0.8 - 0.05
    decision = search.update(nmpc, _right_stance_state(config, nmpc.gait, 1, 0.1), dcm_error_m=0.005)
    assert decision.searched == (steps_after == 1)
    assert decision.searched or decision.candidates == ()
    if decision.searched:  # a local search: the current touch-down and its two neighbours on the grid
        current, grid = decision.touchdown_s, config.step_timing.touchdown_grid_s
        lower, upper = touchdown_bounds(nmpc.gait, 1, nmpc.gait.liftoff_time(1) + 0.1, config.step_timing)
        assert lower < current - grid and current + grid < upper
        assert sorted({round(c.touchdown_s, 9) for c in decision.candidates}) == pytest.approx(
            [current - grid, current, current + grid])
    assert decision.touchdown_s == pytest.approx(nmpc.gait.step_start_time(1) + GAIT.step_period)  # kept
    later = search.update(nmpc, _mid_swing_state(config, 0.0, nmpc.gait.liftoff_time(2) + 0.1, step=2),
                          dcm_error_m=0.005)
    assert not later.searched


def test_the_chosen_plan_satisfies_the_dcm_relation_at_its_own_step_end():
    """Integrate the chosen plan's piecewise-constant accelerations (Plan.state_at) to the new touch-down: the
    final DCM minus the next footstep is within the bounds (11) for the next step's duration, and equals the
    plan's own final offset (from the prediction rows) to round-off."""
    config = _config()
    nmpc = Nmpc(config, GAIT)
    decision = StepTimingSearch(config.step_timing).update(nmpc, _mid_swing_state(config, -0.4), dcm_error_m=0.1)
    plan = decision.plan
    omega = natural_frequency(config.gravity, config.com_height)
    at_touchdown = plan.state_at(decision.touchdown_s)
    final_dcm = at_touchdown.com_pos[:2] + at_touchdown.com_vel[:2] / omega
    offset = final_dcm - plan.step_locations[0, :2]
    bounds = dcm_offset_bounds(config.limits, decision.next_duration_s, omega, support_left=True)
    np.testing.assert_allclose(plan.dcm_bounds, bounds)
    assert bounds[0] - 1e-6 <= offset[0] <= bounds[1] + 1e-6 and bounds[2] - 1e-6 <= offset[1] <= bounds[3] + 1e-6
    np.testing.assert_allclose(offset, plan.final_dcm_offset, atol=1e-9)


def test_candidate_cost_is_the_full_cost_of_the_plan():
    """The cost that ranks candidates is the cost (4) with its constant terms: recomputed here from the plan's
    own trajectories (world frame), independently of the QP matrices."""
    config = _config()
    nmpc = Nmpc(config, GAIT)
    candidate = nmpc.solve(_mid_swing_state(config, -0.2))
    plan, w = candidate.plan, config.weights
    position = np.column_stack([plan.com_pos - plan.com_ref, plan.theta])
    velocity = np.column_stack([plan.com_vel, plan.theta_rate])
    acceleration = np.column_stack([plan.com_acc, plan.theta_acc])
    steps = plan.step_locations - plan.step_locations_ref
    expected = 0.5 * (np.sum(np.asarray(w.alpha) * position**2) + np.sum(np.asarray(w.beta) * velocity**2)
                      + np.sum(np.asarray(w.gamma) * acceleration**2) + np.sum(np.asarray(w.delta) * steps**2)
                      + w.slack * np.sum(plan.slacks**2))
    assert candidate.cost == pytest.approx(expected, rel=1e-9)


def test_a_candidates_score_adds_the_timing_cost_and_keeps_a_slack_at_the_tolerance_feasible():
    """The cost that ranks a timing is the plan's cost (4) plus timing_cost times the squared shifts of the
    touch-down and of the next step's duration from the nominal ones, early or late; a plan whose largest CoP slack
    equals the tolerance is feasible, one above it is not."""
    config = _config()
    candidate = Nmpc(config, GAIT).solve(_mid_swing_state(config, -0.2))
    timing = config.step_timing
    assert candidate.feasible
    search = StepTimingSearch(timing)
    for touchdown, duration in ((0.8, 0.8), (0.7, 0.8), (0.9, 0.65), (0.62, 0.95)):
        choice = search._score(GAIT, 0, candidate, touchdown, duration)
        shift = (touchdown - 0.8) ** 2 + (duration - 0.8) ** 2
        assert choice.cost == pytest.approx(candidate.cost + timing.timing_cost * shift, rel=1e-12, abs=0.0)
        assert (choice.touchdown_s, choice.next_duration_s) == (touchdown, duration)
    slack = float(np.abs(candidate.plan.slacks).max())
    assert slack > 0.0
    at_tolerance = StepTimingSearch(dataclasses.replace(timing, slack_tolerance_m=slack))
    assert at_tolerance._score(GAIT, 0, candidate, 0.8, 0.8).feasible
    below = StepTimingSearch(dataclasses.replace(timing, slack_tolerance_m=np.nextafter(slack, 0.0)))
    assert not below._score(GAIT, 0, candidate, 0.8, 0.8).feasible


def test_an_updates_solve_time_is_its_wall_time():
    import time

    config = _config()
    # not searched, searched, and a touch-down too close to move (0.05 s before it)
    for lateral_velocity, dcm_error, time_s in ((0.0, 0.005, 0.3), (-0.4, 0.1, 0.3), (-0.4, 0.1, 0.75)):
        search = StepTimingSearch(config.step_timing)
        start = time.perf_counter()
        decision = search.update(Nmpc(config, GAIT), _mid_swing_state(config, lateral_velocity, time_s), dcm_error)
        wall = time.perf_counter() - start
        assert decision.searched == (dcm_error > 0.05 and time_s < 0.7)
        assert 0.0 < decision.solve_time_s <= wall
