"""The paper's IPF simulations (Section IV-A) with the behaviour asserted."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner.ipf_scenarios import IPF_SCENARIOS, run_ipf_scenario


@pytest.fixture(scope="module")
def stairs() -> dict:
    return run_ipf_scenario("ipf-stairs-push")


def test_scenarios_are_listed() -> None:
    assert set(IPF_SCENARIOS) == {"ipf-stairs-push", "ipf-point-feet"}
    assert all(isinstance(v, str) and v for v in IPF_SCENARIOS.values())
    with pytest.raises(ValueError, match="ipf-nope"):
        run_ipf_scenario("ipf-nope")


def test_stairs_push_is_stable_and_dcm_bounded(stairs: dict) -> None:
    assert not stairs["diverged"], stairs["divergence_reason"]
    assert stairs["completed_steps"] == 7
    assert stairs["dcm_offset_within_bounds"]
    for step in stairs["steps"]:
        b, off = step["bounds"], step["final_dcm_offset"]
        assert b[0] - 1e-4 <= off[0] <= b[1] + 1e-4 and b[2] - 1e-4 <= off[1] <= b[3] + 1e-4
    assert stairs["qp_failures"] == 0
    json.dumps(stairs, allow_nan=False)  # JSON-ready (strict: no NaN / inf)


def test_stairs_push_slacks_tiny_without_push_grow_then_vanish(stairs: dict) -> None:
    assert stairs["max_cop_slack_no_push_m"] < 1e-3
    assert stairs["max_cop_slack_before_push_m"] < 1e-4
    assert stairs["max_cop_slack_push_window_m"] > 10.0 * max(stairs["max_cop_slack_before_push_m"], 1e-5)
    assert stairs["max_cop_slack_last_1s_m"] < 1e-4
    assert stairs["max_cop_slack_m"] == pytest.approx(stairs["max_cop_slack_push_window_m"])


def test_stairs_push_com_height_follows_stairs(stairs: dict) -> None:
    com = np.asarray(stairs["series"]["com_pos"])
    support = np.asarray(stairs["series"]["support_location"])
    t = np.asarray(stairs["series"]["t"])
    assert support[-1, 2] == pytest.approx(0.15)  # three 5 cm stairs climbed
    assert stairs["final_com_pos"][2] == pytest.approx(0.15 + 0.47, abs=5e-3)
    assert stairs["max_com_height_error_last_1s_m"] < 5e-3
    # the CoM rises by each stair: height above the ground changes little, the absolute height a lot
    rise = com[:, 2] - com[0, 2]
    assert rise.max() > 0.14
    # just before every step end the CoM is h_c above the stance foot (it tracks the stair heights)
    for step in stairs["steps"]:
        i = int(np.searchsorted(t, step["t_end"])) - 1
        assert com[i, 2] - support[i, 2] - 0.47 == pytest.approx(0.0, abs=0.01), step["t_end"]
    # without push the height error never exceeds the 5 cm stair (smooth transitions); with the push the
    # height strategy is used, inside the +-0.1 m band
    err = np.abs(com[:, 2] - support[:, 2] - 0.47)
    quiet = (t < 2.0) | (t > 3.1)
    assert np.max(err[quiet]) < 0.05 + 1e-3
    assert np.max(err[~quiet]) > 0.01
    assert np.max(err) < 0.1 + 1e-6


def test_stairs_push_uses_hip_and_cop_after_push(stairs: dict) -> None:
    before = np.asarray(stairs["max_abs_theta_before_push_rad"])
    after = np.asarray(stairs["max_abs_theta_push_window_rad"])
    assert after.max() > 0.02 and after.max() > 10.0 * before.max()
    cop_before = np.asarray(stairs["max_cop_offset_before_push_m"])
    cop_after = np.asarray(stairs["max_cop_offset_push_window_m"])
    assert np.all(cop_after > cop_before)


def test_stairs_push_timing_reported(stairs: dict) -> None:
    ms = stairs["nmpc_solve_ms"]
    assert 0.0 < ms["median"] <= ms["p99"]
    assert 1 <= stairs["sqp_iterations"]["median"] <= 3 and stairs["sqp_iterations"]["max"] <= 3
    assert stairs["qp_solver_inits"] == 1  # ProxQP object created once and reused


def test_stairs_push_quadprog_short() -> None:
    r = run_ipf_scenario("ipf-stairs-push", duration_s=3.2, solver="quadprog")
    assert not r["diverged"] and r["dcm_offset_within_bounds"] and r["qp_failures"] == 0


def test_point_feet_soft_bounded_hard_fails() -> None:
    r = run_ipf_scenario("ipf-point-feet", duration_s=2.0)
    cmp = r["comparison"]
    assert not r["diverged"] and r["dcm_offset_within_bounds"] and r["qp_failures"] == 0
    assert cmp["soft_bounded"]
    assert r["max_com_distance_from_support_m"] < 0.2
    assert r["max_cop_slack_m"] > 1e-3  # point feet walk only through the slacks
    assert cmp["hard_fails"]
    # with quadprog (Goldfarb-Idnani, the paper's solver family) the hard QPs are infeasible
    qp = cmp["hard_by_solver"]["quadprog"]
    assert qp["qp_failures"] > 0 and qp["failure_mode"] != "none"
    assert r["hard_cop_run"]["max_cop_slack_m"] < 1e-9
    json.dumps(r, allow_nan=False)
