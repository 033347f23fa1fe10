"""The closed loop of the paper (NMPC 10 Hz + whole-body QP 1 kHz in MuJoCo): push recovery and its verdict, the
terrain scenarios, the LIP baseline, reproducibility."""

from __future__ import annotations


import numpy as np
import pytest

from planner import Strategies
from scenarios.experiment import Experiment
from scenarios.registry import PASSAGE, SCENARIOS
from scenarios.result import PushSide, Verdict
from scenarios.run import run_experiment
from sim.push import Push


@pytest.fixture(scope="module")
def pushed():
    return run_experiment(Experiment("push", push=Push(120.0, 0.0, 2.4, 0.1)))


@pytest.mark.slow
def test_forward_push_is_recovered_by_the_nmpc(pushed):
    assert pushed.verdict is Verdict.RECOVERED, pushed.verdict_reason
    assert pushed.sim_time_s == pytest.approx(10.0)
    assert pushed.final_com_speed_mps < 0.15
    assert pushed.nmpc.statuses.get("qp_failed_fallback", 0) == 0
    applied = pushed.push
    assert applied.push == Push(120.0, 0.0, 2.4, 0.1)
    assert applied.applied_ticks == 100  # 0.1 s at 1 kHz
    assert applied.delta_v_mps == pytest.approx(12.0 / 30.854, rel=1e-4)
    assert applied.side is PushSide.FORWARD and applied.stance_side == "left"  # step 2 stands on the left foot
    document = pushed.to_json()
    assert document["push"]["force_N"] == 120.0 and document["verdict"] == "recovered"
    assert document["schema_version"] == 2 and document["recovered"] is True


@pytest.mark.slow
def test_the_push_makes_the_nmpc_move_the_cop_forward(pushed):
    """The ankle strategy: after the push the planned CoP moves to the front of the sole."""
    series = pushed.nmpc.series
    after = series.planned_cop[(series.t >= 2.4) & (series.t <= 3.0), 0] - series.support_location[
        (series.t >= 2.4) & (series.t <= 3.0), 0]
    before = series.planned_cop[series.t < 2.4, 0] - series.support_location[series.t < 2.4, 0]
    assert after.max() > before.max() + 0.05


def test_huge_lateral_push_is_a_fall_not_a_crash():
    result = run_experiment(Experiment("push", push=Push(400.0, 90.0, 1.0, 0.1), duration_s=3.0,
                                       record_series=False))
    assert result.verdict is Verdict.FELL and result.fell
    assert "fell at" in result.verdict_reason and result.loop.outcome.termination.reason


@pytest.mark.slow
def test_point_feet_step_in_place_for_ten_seconds():
    """Point feet cannot stand: the NMPC keeps them stepping (0.3 s steps) with the CoP on the foot."""
    result = run_experiment(Experiment("point-feet", record_series=False))
    assert result.verdict is Verdict.RECOVERED, result.verdict_reason
    assert result.sim_time_s == pytest.approx(10.0)
    assert result.nmpc.max_cop_slack_m < 0.005  # measured 1 mm: a point foot realises no CoP away from it
    assert result.nmpc.statuses.get("qp_failed_fallback", 0) == 0


@pytest.mark.slow
def test_passage_is_walked_under_the_ceiling_and_up_the_step():
    """Point feet: through the 0.91 m passage (h_c lowered by 4 cm) without touching it, then up the 2 cm step."""
    result = run_experiment(Experiment("passage"))
    assert not result.fell, result.verdict_reason
    series = result.loop.series
    assert series.com[-1, 0] > PASSAGE["step_edge"] + 0.3
    assert series.sole_pos[-1, :, 2].min() == pytest.approx(PASSAGE["step_height"], abs=0.005)
    under = series.com_ref[(series.com[:, 0] >= PASSAGE["ceiling_start"]) & (series.com[:, 0] <= PASSAGE["ceiling_end"]), 2]
    assert under.size and under.min() < series.com_ref[0, 2] - 0.03


def test_the_passage_lowers_the_com_in_full_while_its_nominal_walk_is_under_the_ceiling():
    """The passage's geometry and its h_c schedule agree (no simulation): the ceiling ends before the 2 cm step
    (the paper walks the passage, then climbs the step), and the schedule holds its full lowering from before the
    nominal walk's support foot comes within one step length of the ceiling until after it is one step length
    past it (the support foot of step j at j step lengths from the start, stepping from 0.6 s). The closed loop
    walks slower than that, and its CoM is 0.1 m past the ceiling at 6.26 s, inside the hold (to 7.0 s); the slow
    test above runs it."""
    from scenarios.config import ClosedLoopConfig

    spec = SCENARIOS["passage"]
    assert PASSAGE["ceiling_start"] < PASSAGE["ceiling_end"] < PASSAGE["step_edge"]
    times = np.array([t for t, _ in spec.com_height_offsets])
    offsets = np.array([offset for _, offset in spec.com_height_offsets])
    lowering = offsets.min()
    assert lowering < 0.0 and offsets[0] == offsets[-1] == 0.0
    start, margin = ClosedLoopConfig().stepping_start_time_s, spec.step_length
    t = np.arange(0.0, spec.duration_s, 0.01)
    support_x = spec.step_length * np.maximum(np.floor((t - start) / spec.step_period), 0.0)
    near = (support_x >= PASSAGE["ceiling_start"] - margin) & (support_x <= PASSAGE["ceiling_end"] + margin)
    assert near.any()
    assert np.interp(t[near], times, offsets) == pytest.approx(lowering, abs=1e-12)


@pytest.mark.slow
def test_stairs_are_climbed():
    """Three 5 cm steps with the step-to gait: both feet end on the top level, nothing but the soles touched."""
    result = run_experiment(Experiment("stairs"))
    assert not result.fell, result.verdict_reason
    soles = result.loop.series.sole_pos[-1]
    assert np.allclose(soles[:, 2], 0.15, atol=0.005)
    assert result.nmpc.max_cop_slack_m < 0.001
    # The touch-downs with a straight trailing leg ask for tight but feasible QPs (docs/tuning.md): none falls back.
    assert result.loop.solver.qp_failures == 0


def test_planner_terrain_heights_come_from_the_simulated_terrain():
    stairs = SCENARIOS["stairs"].foothold_heights(0.0, 8)
    assert stairs == pytest.approx((0.0, 0.0, 0.0, 0.05, 0.05, 0.10, 0.10, 0.15, 0.15))
    passage = SCENARIOS["passage"].foothold_heights(0.0, 17)
    assert passage[15] == 0.0 and passage[16] == pytest.approx(0.02)


def test_lip_baseline_and_strategies_reach_the_run():
    lip = run_experiment(Experiment("step-in-place", planner="lip", duration_s=2.0, record_series=False))
    assert lip.planner == "lip" and lip.nmpc is None and lip.strategies is None
    assert lip.step_period_s == pytest.approx(0.8) and lip.loop.steps_completed == 1  # touch-downs at 1.24, 2.04 s
    ankle = run_experiment(Experiment("step-in-place", strategies=Strategies.from_names("ankle"), duration_s=1.0,
                                      record_series=False))
    assert ankle.strategies == "ankle"
