"""The closed loop (NMPC 10 Hz + whole-body QP 1 kHz in MuJoCo): push recovery and its verdict, deterministic."""

from __future__ import annotations

import pytest

from sim.closed_loop import SCENARIOS, parse_strategies, run_closed_loop, strategy_label

RUN_KEYS = ("scenario", "recovered", "fell", "fall_time_s", "fall_reason", "sim_time_s", "wall_time_s",
            "real_time_factor", "nmpc_solve_ms", "wbc_step_ms", "max_cop_slack_m", "strategies", "push")


@pytest.fixture(scope="module")
def pushed():
    return run_closed_loop("push", push={"force_N": 120.0, "direction_deg": 0.0, "time_s": 2.4, "duration_s": 0.1})


def test_forward_push_is_recovered_by_the_nmpc(pushed):
    assert pushed["recovered"], pushed["fall_reason"]
    assert pushed["sim_time_s"] >= 2.5 + 4.0
    assert pushed["final_com_speed_mps"] < 0.15
    assert pushed["nmpc_statuses"].get("qp_failed_fallback", 0) == 0
    for key in RUN_KEYS:
        assert key in pushed
    assert pushed["push"] == {"force_N": 120.0, "direction_deg": 0.0, "time_s": 2.4, "duration_s": 0.1}


def test_the_push_makes_the_nmpc_move_the_cop_forward(pushed):
    """The ankle strategy: after the push the planned and measured CoP move to the front of the sole."""
    nmpc = pushed["nmpc"]
    planned_after = max(cop[0] for t, cop in zip(nmpc["t"], nmpc["planned_cop"]) if 2.4 <= t <= 3.0)
    planned_before = max(cop[0] for t, cop in zip(nmpc["t"], nmpc["planned_cop"]) if t < 2.4)
    assert planned_after > planned_before + 0.05


def _final_com(duration: float) -> list[float]:
    return run_closed_loop("step-in-place", duration_s=duration, record_series=False)["com_final"]


# Repeated runs agree to round-off, which contacts amplify (see the note in sim/closed_loop.py): a bound well
# below any figure the project reports, far above the ~1e-4 m seen.
REPRODUCIBILITY_TOLERANCE_M = 2e-3


def test_run_is_reproducible():
    """The same run in two fresh processes and twice in this one ends in the same state (to round-off)."""
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=2, max_tasks_per_child=1) as pool:
        runs = list(pool.map(_final_com, [1.5, 1.5]))
    runs += [_final_com(1.5), _final_com(1.5)]
    spread = max(max(abs(a - b) for a, b in zip(run, runs[0])) for run in runs)
    assert spread < REPRODUCIBILITY_TOLERANCE_M


def test_huge_push_is_a_fall_not_a_crash():
    result = run_closed_loop("push", push={"force_N": 400.0, "direction_deg": 90.0, "time_s": 1.0, "duration_s": 0.1},
                             duration_s=3.0, record_series=False)
    assert result["fell"] and not result["recovered"]
    assert result["fall_reason"]


def test_strategy_names_and_scenarios():
    assert strategy_label(parse_strategies("ankle,step")) == "ankle,step"
    with pytest.raises(ValueError, match="teleport"):
        parse_strategies("ankle,teleport")
    with pytest.raises(ValueError, match="moonwalk"):
        run_closed_loop("moonwalk")
    assert {"step-in-place", "push", "walk", "stairs", "passage", "point-feet"} <= set(SCENARIOS)


def test_planner_terrain_heights_come_from_the_simulated_terrain():
    stairs = SCENARIOS["stairs"].foothold_heights(0.0, 8)
    assert stairs == pytest.approx((0.0, 0.0, 0.0, 0.05, 0.05, 0.10, 0.10, 0.15, 0.15))
    passage = SCENARIOS["passage"].foothold_heights(0.0, 17)
    assert passage[15] == 0.0 and passage[16] == pytest.approx(0.02)


def test_point_feet_step_in_place_for_ten_seconds():
    """Point feet cannot stand: the NMPC keeps them stepping (0.3 s steps) with the CoP on the foot."""
    result = run_closed_loop("point-feet", record_series=False)
    assert not result["fell"], result["fall_reason"]
    assert result["sim_time_s"] == pytest.approx(10.0)
    assert result["recovered"]
    assert result["max_cop_slack_m"] < 0.01  # a point foot realises no CoP away from it
    assert result["nmpc_statuses"].get("qp_failed_fallback", 0) == 0


def test_passage_is_walked_under_the_ceiling_and_up_the_step():
    """Point feet: through the 0.91 m passage (h_c lowered by 4 cm) without touching it, then up the 2 cm step."""
    from sim.closed_loop import PASSAGE

    result = run_closed_loop("passage")
    assert not result["fell"], result["fall_reason"]
    assert result["non_foot_contact_geoms"] == []
    series = result["series"]
    com_x = [com[0] for com in series["com"]]
    assert com_x[-1] > PASSAGE["step_edge"] + 0.3
    soles = series["sole_pos"][-1]
    assert min(sole[2] for sole in soles) == pytest.approx(PASSAGE["step_height"], abs=0.005)
    # Under the ceiling the planner lowers h_c by 4 cm (a touch of the ceiling would have been a fall, above).
    under = [ref[2] for ref, com in zip(series["com_ref"], series["com"])
             if PASSAGE["ceiling_start"] <= com[0] <= PASSAGE["ceiling_end"]]
    assert under and min(under) < series["com_ref"][0][2] - 0.03


def test_weight_presets_match_the_cli_choices():
    from sim.cli_support import WEIGHT_PRESETS as CLI_PRESETS
    from sim.closed_loop import DEFAULT_WEIGHTS, WEIGHT_PRESETS

    assert tuple(WEIGHT_PRESETS) == CLI_PRESETS
    assert set(DEFAULT_WEIGHTS.values()) <= set(WEIGHT_PRESETS)


def test_stairs_are_climbed():
    """Three 5 cm steps with the step-to gait: both feet end on the top level, nothing but the soles touched."""
    result = run_closed_loop("stairs")
    assert not result["fell"], result["fall_reason"]
    assert result["non_foot_contact_geoms"] == []
    soles = result["series"]["sole_pos"][-1]
    assert all(sole[2] == pytest.approx(0.15, abs=0.005) for sole in soles)
    assert result["max_cop_slack_m"] < 0.001
    # The touch-downs with a straight trailing leg are solved without the friction rows instead of falling back.
    assert result["qp_failures"] == 0 and result["qp_solved_without_friction"] > 0
