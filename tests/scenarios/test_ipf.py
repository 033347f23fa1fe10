"""The paper's IPF simulations (Section IV-A) with the behaviour asserted."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scenarios.errors import ConfigError
from scenarios.ipf import (
    DCM_TOLERANCE_M,
    PUSH_SETTLE_S,
    IpfScenario,
    ipf_scenarios,
    run_ipf_scenario,
)
from scenarios.ipf_result import IpfResult
from scenarios.result import Verdict
from sim.push import Push

COM_HEIGHT_M = 0.47
"""The IPF scenarios' nominal CoM height h_c [m]."""
STAIR_RISE_M = 0.05
"""Rise of each of the three stairs of ipf-stairs-push [m]."""


@pytest.fixture(scope="module")
def stairs() -> IpfResult:
    return run_ipf_scenario("ipf-stairs-push")


@pytest.fixture(scope="module")
def point_feet() -> IpfResult:
    return run_ipf_scenario("ipf-point-feet", duration_s=2.0)


def test_scenarios_are_typed_and_registered() -> None:
    from scenarios.registry import SCENARIOS, Scenario

    by_name = {s.name: s for s in ipf_scenarios()}
    assert set(by_name) == {"ipf-stairs-push", "ipf-point-feet"}
    for name, scenario in by_name.items():
        assert isinstance(scenario, IpfScenario) and isinstance(scenario, Scenario)
        assert SCENARIOS[name] == scenario
    stairs, point = by_name["ipf-stairs-push"], by_name["ipf-point-feet"]
    assert stairs.push == Push.from_vector((180.0, 100.0), 2.0, 0.1, body=stairs.push.body)
    assert (stairs.feet, stairs.duration_s, stairs.compare_hard_cop) == ("finite", 6.4, False)
    assert (point.feet, point.push, point.compare_hard_cop) == ("point", None, True)
    assert point.config.effective_cop_bounds == ((0.0, 0.0), (0.0, 0.0))


def test_bad_requests_name_the_value() -> None:
    with pytest.raises(ConfigError, match="ipf-nope"):
        run_ipf_scenario("ipf-nope")
    with pytest.raises(ConfigError, match="duration_s"):
        run_ipf_scenario("ipf-stairs-push", duration_s=0.01)


def test_series_have_the_documented_rates_and_shapes(stairs: IpfResult) -> None:
    plant, updates = stairs.plant, stairs.updates
    assert plant.t.size == 640 and updates.t.size == 64  # 6.4 s at 100 Hz and 10 Hz
    np.testing.assert_allclose(np.diff(plant.t), 0.01, atol=1e-9)
    np.testing.assert_allclose(np.diff(updates.t), 0.1, atol=1e-9)
    for name in ("com_pos", "com_vel", "support_location"):
        assert getattr(plant, name).shape == (640, 3), name
    for name in ("cop", "dcm", "theta"):
        assert getattr(plant, name).shape == (640, 2), name
    nf = stairs.scenario.config.num_future_steps
    assert updates.step_locations.shape == updates.step_locations_ref.shape == (64, nf, 3)
    assert stairs.simulated_s == pytest.approx(6.4)


def test_stairs_push_is_stable_and_dcm_bounded(stairs: IpfResult) -> None:
    assert not stairs.diverged, stairs.divergence_reason
    assert stairs.verdict is Verdict.RECOVERED
    assert len(stairs.steps) == 7
    assert stairs.dcm_offset_within_bounds
    for step in stairs.steps:
        b, off = step.bounds, step.final_dcm_offset
        assert b[0] - DCM_TOLERANCE_M <= off[0] <= b[1] + DCM_TOLERANCE_M
        assert b[2] - DCM_TOLERANCE_M <= off[1] <= b[3] + DCM_TOLERANCE_M
        # the bounds (11) are a real region, not a point: the DCM offset constraint is active in both axes
        assert b[1] - b[0] > 0.01 and b[3] - b[2] > 0.005
    assert stairs.updates.qp_failures == 0


def test_json_keeps_the_old_keys_and_adds_the_verdict(stairs: IpfResult) -> None:
    out = stairs.to_json()
    text = json.dumps(out, allow_nan=False)  # strict JSON: no NaN / inf
    assert json.loads(text)["verdict"] == "recovered" and "7 steps" in out["verdict_reason"]
    assert out["completed_steps"] == 7 and out["diverged"] is False and out["divergence_reason"] == ""
    assert out["push"] == {"start_s": 2.0, "duration_s": 0.1, "force_N": pytest.approx([180.0, 100.0, 0.0])}
    assert out["cop_bounds"] == [[-0.1, 0.1], [-0.05, 0.05]]
    assert len(out["series"]["t"]) == 640 and len(out["series"]["update_t"]) == 64
    assert out["series"]["planned_final_dcm_offset"] == stairs.updates.final_dcm_offset.tolist()
    assert [s["landing"] for s in out["steps"]] == [s.landing.tolist() for s in stairs.steps]


def test_stairs_push_slacks_tiny_without_push_grow_then_vanish(stairs: IpfResult) -> None:
    figures = stairs.figures
    # measured: no push 7.5e-5 m, before 7.9e-7 m, push window 0.064 m, last 1 s 4.1e-7 m
    assert figures.max_cop_slack_no_push_m < 1e-3
    assert figures.max_cop_slack_before_push_m < 1e-4
    assert figures.max_cop_slack_push_window_m > 0.03
    assert figures.max_cop_slack_last_1s_m < 1e-4
    assert figures.max_cop_slack_m == pytest.approx(figures.max_cop_slack_push_window_m)
    # the largest slack is at an update inside the push window
    slacks = np.abs(stairs.updates.slacks).max(axis=1)
    t_max = stairs.updates.t[int(np.argmax(slacks))]
    assert stairs.push.time_s <= t_max < stairs.push.end_s + PUSH_SETTLE_S


def test_stairs_push_com_height_follows_stairs(stairs: IpfResult) -> None:
    plant = stairs.plant
    com, support, t = plant.com_pos, plant.support_location, plant.t
    assert support[-1, 2] == pytest.approx(3 * STAIR_RISE_M)  # three 5 cm stairs climbed
    assert stairs.final_com_pos[2] == pytest.approx(3 * STAIR_RISE_M + COM_HEIGHT_M, abs=5e-3)
    assert stairs.figures.max_com_height_error_last_1s_m < 5e-3
    # the CoM rises by each stair: height above the ground changes little, the absolute height a lot
    assert (com[:, 2] - com[0, 2]).max() > 0.14
    # just before every step end the CoM is h_c above the stance foot (it tracks the stair heights)
    for step in stairs.steps:
        i = int(np.searchsorted(t, step.t_end)) - 1
        assert com[i, 2] - support[i, 2] - COM_HEIGHT_M == pytest.approx(0.0, abs=0.01), step.t_end
    # without push the height error stays below the 5 cm stair (smooth transitions, measured 0.042 m); with
    # the push the height strategy is used (measured 0.085 m), inside the +-0.1 m band
    err = np.abs(com[:, 2] - support[:, 2] - COM_HEIGHT_M)
    quiet = (t < 2.0) | (t > 3.1)
    assert np.max(err[quiet]) < STAIR_RISE_M + 1e-3
    assert np.max(err[~quiet]) > 0.05
    assert np.max(err) < 0.1 + 1e-6


def test_stairs_push_uses_hip_and_cop_after_push(stairs: IpfResult) -> None:
    figures = stairs.figures
    before = np.asarray(figures.max_abs_theta_before_push_rad)
    after = np.asarray(figures.max_abs_theta_push_window_rad)
    assert after.max() > 0.1 and after.max() > 100.0 * before.max()  # measured 0.41 rad vs 7e-5 rad
    cop_before = np.asarray(figures.max_cop_offset_before_push_m)
    cop_after = np.asarray(figures.max_cop_offset_push_window_m)
    assert np.all(cop_after > 2.0 * cop_before)  # measured (0.34, 0.25) m vs (0.073, 0.048) m


def test_stairs_push_plant_receives_the_push_impulse(stairs: IpfResult) -> None:
    """The push force acts over [2.0, 2.1) s and nowhere else: the recorded force and the slacks say so."""
    force = stairs.push_force
    acting = np.linalg.norm(force, axis=1) > 0.0
    np.testing.assert_allclose(stairs.plant.t[acting], 2.0 + 0.01 * np.arange(10), atol=1e-9)
    np.testing.assert_allclose(force[acting][0], [180.0, 100.0, 0.0], atol=1e-9)


def test_stairs_push_timing_and_termination_rule(stairs: IpfResult) -> None:
    updates = stairs.updates
    # wall time per update in ms (measured median 1.4 ms on a shared 2-core machine): the bounds catch a unit
    # error (s or us recorded as ms) while leaving room for a loaded machine; the tail is not asserted
    assert updates.solve_ms.shape == updates.t.shape and np.all(updates.solve_ms > 0.0)
    assert 0.2 < np.median(updates.solve_ms) < 20.0
    reported = stairs.to_json()["nmpc_solve_ms"]
    assert reported["median"] == pytest.approx(np.median(updates.solve_ms))
    assert reported["max"] == pytest.approx(updates.solve_ms.max())
    # the termination rule (12) stops before N_s = 3 in most updates (measured: 63 of 64)
    n_s = stairs.scenario.config.sqp_max_iterations
    assert n_s == 3
    assert np.mean(updates.iterations < n_s) > 0.9 and np.all(updates.iterations >= 1)
    assert stairs.qp_solver_inits == 1  # ProxQP object created once and reused


def test_zero_epsilon_forces_n_s_iterations() -> None:
    """sqp_epsilon=0 (Table I) disables the early stop: every update runs exactly N_s SQP iterations."""
    r = run_ipf_scenario("ipf-stairs-push", duration_s=1.0, sqp_max_iterations=2, sqp_epsilon=0.0)
    assert r.scenario.config.sqp_max_iterations == 2
    np.testing.assert_array_equal(r.updates.iterations, 2)


def test_stairs_push_quadprog_short() -> None:
    r = run_ipf_scenario("ipf-stairs-push", duration_s=3.2, solver="quadprog")
    assert r.solver == "quadprog" and r.qp_solver_inits is None
    assert not r.diverged and r.dcm_offset_within_bounds and r.updates.qp_failures == 0
    assert len(r.steps) == 3


def test_point_feet_soft_bounded_hard_fails(point_feet: IpfResult) -> None:
    r = point_feet
    assert not r.diverged and r.dcm_offset_within_bounds and r.updates.qp_failures == 0
    assert r.point_feet
    assert r.figures.max_com_distance_from_support_m < 0.2  # measured 0.077 m
    assert r.figures.max_cop_slack_m > 1e-3  # point feet walk only through the slacks (measured 0.014 m)
    comparison = r.comparison
    assert comparison is not None and comparison.soft_bounded(r) and comparison.hard_fails
    by_solver = {run.result.solver: run for run in comparison.runs}
    assert set(by_solver) == {"proxqp", "quadprog"}
    for run in comparison.runs:
        assert run.result.scenario.config.hard_cop and run.result.scenario.config.qp.backup_solver is None
    # hard constraints: the CoP sits on the point foot at every sample (no slack)
    assert by_solver["proxqp"].result.figures.max_cop_slack_m < 1e-9
    # with quadprog (Goldfarb-Idnani, the paper's solver family) the hard QPs are infeasible
    quadprog = by_solver["quadprog"]
    assert quadprog.result.updates.qp_failures > 0 and quadprog.failure_mode != "none"


def test_point_feet_json_has_the_comparison(point_feet: IpfResult) -> None:
    out = point_feet.to_json()
    json.dumps(out, allow_nan=False)
    assert out["comparison"]["hard_fails"] is True and out["comparison"]["soft_bounded"] is True
    assert set(out["comparison"]["hard_by_solver"]) == {"proxqp", "quadprog"}
    hard = out["hard_cop_run"]
    assert set(hard["series"]) == {"t", "com_pos", "cop", "update_t", "status"}
    assert hard["hard_cop"] is True and hard["max_cop_slack_m"] < 1e-9
    assert out["hard_cop_run_quadprog"]["qp_failures"] > 0
