"""Plan output (planner/plan.py): state_at continuity and consistency with the samples; the statistics' labels."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcStatus, PlanStats

from planner_testing import walking_state


@pytest.fixture(scope="module")
def plan_and_config():
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait)
    return nmpc.update(walking_state(cfg, gait, time=0.3, extra_velocity=(0.1, 0.0))), cfg


def test_state_at_is_continuous_and_hits_the_samples(plan_and_config) -> None:
    plan, _ = plan_and_config
    s0 = plan.state_at(plan.time)
    np.testing.assert_allclose(s0.com_pos, plan.com_pos0)
    np.testing.assert_allclose(s0.com_acc, plan.com_acc[0])
    samples = plan.state_at(plan.times)
    # measured 4.9e-17 m, 2.4e-16 m/s, 5.1e-20 rad
    np.testing.assert_allclose(samples.com_pos, plan.com_pos, rtol=0, atol=1e-15)
    np.testing.assert_allclose(samples.com_vel, plan.com_vel, rtol=0, atol=1e-15)
    np.testing.assert_allclose(samples.theta, plan.theta, rtol=0, atol=1e-15)
    eps = 1e-7
    before = plan.state_at(plan.times[:-1] - eps)
    after = plan.state_at(plan.times[:-1] + eps)
    # across each sample over 2e-7 s: measured 7.1e-8 m (|v| 2e-7) and 4.2e-7 m/s (|a| 2e-7), no jump
    assert np.max(np.abs(after.com_pos - before.com_pos)) < 2e-7
    assert np.max(np.abs(after.com_vel - before.com_vel)) < 1e-6
    # finite-difference velocity inside an interval matches the returned velocity
    t = plan.time + 0.25 * plan.dt
    fd = (plan.state_at(t + 1e-6).com_pos - plan.state_at(t - 1e-6).com_pos) / 2e-6
    np.testing.assert_allclose(fd, plan.state_at(t).com_vel, rtol=0, atol=3e-11)  # measured 7.6e-12 m/s
    with pytest.raises(ValueError, match="outside the plan"):
        plan.state_at(plan.horizon_end + 0.05)
    with pytest.raises(ValueError, match="outside the plan"):
        plan.state_at(np.array([plan.time - 0.01]))
    # times up to the tolerance past either end are in the plan (the array path: that end included), beyond not
    from planner.plan import _TIME_TOLERANCE

    edges = np.array([plan.time - _TIME_TOLERANCE, plan.horizon_end + _TIME_TOLERANCE])
    inside = edges + np.array([0.5, -0.5]) * _TIME_TOLERANCE  # the scalar path, whose rounding differs at the ends
    np.testing.assert_allclose(plan.state_at(edges).com_pos, [plan.state_at(float(t)).com_pos for t in inside],
                               rtol=0, atol=1e-8)
    with pytest.raises(ValueError, match="outside the plan"):
        plan.state_at(np.array([plan.horizon_end + 2.0 * _TIME_TOLERANCE]))
    # the scalar fast path and the vectorised path agree
    times = plan.time + np.array([0.0, 0.0371, 0.5, plan.horizon_end - plan.time])
    vec = plan.state_at(times)
    for i, t_i in enumerate(times):
        one = plan.state_at(float(t_i))
        for name in ("com_pos", "com_vel", "com_acc", "theta", "theta_rate", "theta_acc"):
            np.testing.assert_allclose(getattr(one, name), getattr(vec, name)[i], rtol=0, atol=1e-15)  # measured 0


def test_channels_at_is_state_at_in_one_array(plan_and_config) -> None:
    plan, _ = plan_and_config
    for t in plan.time + np.array([0.0, 0.0371, 0.5, 0.77, plan.horizon_end - plan.time]):
        sample = plan.state_at(float(t))
        expected = np.array([
            np.concatenate([sample.com_pos, sample.theta]), np.concatenate([sample.com_vel, sample.theta_rate]),
            np.concatenate([sample.com_acc, sample.theta_acc])])
        np.testing.assert_allclose(plan.channels_at(float(t)), expected, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="outside the plan"):
        plan.channels_at(plan.horizon_end + 0.05)


def test_channels_at_returns_a_new_array_each_call(plan_and_config) -> None:
    """The propagation matrix is one buffer of the plan: what a call returns is the caller's, a later call at
    another time changes neither it nor the next call's numbers."""
    plan, _ = plan_and_config
    t_a, t_b = plan.time + 0.0371, plan.time + 0.77
    first = plan.channels_at(t_a)
    kept = first.copy()
    other = plan.channels_at(t_b)
    assert other is not first
    np.testing.assert_array_equal(first, kept)
    np.testing.assert_array_equal(plan.channels_at(t_a), kept)  # bit for bit the same numbers again
    tau = 0.0371
    np.testing.assert_array_equal(plan._propagation_matrix(tau),
                                  [[1.0, tau, 0.5 * tau * tau], [0.0, 1.0, tau], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize(
    "status, relaxed, label",
    [
        (NmpcStatus.SOLVED, False, "solved"),
        (NmpcStatus.SOLVED, True, "solved_relaxed"),
        (NmpcStatus.MAX_ITERATIONS, True, "max_iterations_relaxed"),
        (NmpcStatus.QP_FAILED_PARTIAL, False, "qp_failed_partial"),
        (NmpcStatus.QP_FAILED_PARTIAL, True, "qp_failed_partial_relaxed"),
        (NmpcStatus.QP_FAILED_FALLBACK, False, "qp_failed_fallback"),
    ],
)
def test_stats_label_is_the_json_status_string(status: NmpcStatus, relaxed: bool, label: str) -> None:
    stats = PlanStats(iterations=1, solve_time_s=0.0, epsilon=0.0, status=status, relaxed=relaxed)
    assert stats.label == label
    assert stats.converged == (status is NmpcStatus.SOLVED)
    assert json.loads(json.dumps(stats.to_dict()))["status"] == label


def test_stats_status_from_a_string_and_plan_to_dict(plan_and_config) -> None:
    assert PlanStats(1, 0.0, 0.0, "max_iterations").status is NmpcStatus.MAX_ITERATIONS
    with pytest.raises(ValueError, match="'converged'"):
        PlanStats(1, 0.0, 0.0, "converged")
    plan, _ = plan_and_config
    out = json.loads(json.dumps(plan.to_dict()))
    assert out["stats"]["status"] == plan.stats.label and out["stats"]["relaxed"] is False
    np.testing.assert_array_equal(out["com_pos"], plan.com_pos)
