"""The max-push search: exact on a synthetic monotone verdict, parallel equals sequential."""

from __future__ import annotations

import threading

import pytest

from executor_testing import StallingExecutor
from scenarios.errors import ConfigError
from scenarios.max_push import MaxPushQuery, Trial, bisect_side_by_side, find_max_push, sweep_max_push
from scenarios.result import Verdict


def threshold_verdict(query: MaxPushQuery, force: float) -> Trial:
    """Synthetic robot: survives pushes up to a direction-dependent threshold (N)."""
    threshold = {0.0: 137.0, 90.0: 212.5, 180.0: -1.0}.get(query.direction_deg, 1000.0)
    return Trial(force, Verdict.RECOVERED if force <= threshold else Verdict.FELL, "synthetic")


@pytest.mark.parametrize("candidates", [1, 2, 3])
def test_search_brackets_the_threshold_to_the_resolution(candidates):
    result = find_max_push(MaxPushQuery(direction_deg=0.0), threshold_verdict, parallel_candidates=candidates)
    assert result.max_push_N <= 137.0 < result.fallen_above_N
    assert result.fallen_above_N - result.max_push_N <= 5.0
    assert all(recovered == (force <= 137.0) for force, recovered in result.tried)
    assert result.tried[:2] == [(0.0, True), (400.0, False)]


def test_search_reports_progress():
    """After each round, the share of the runs a search of that range and resolution needs that it has run."""
    from scenarios.max_push import _expected_runs

    fractions: list[float] = []
    result = find_max_push(MaxPushQuery(direction_deg=0.0), threshold_verdict, parallel_candidates=2,
                           progress=fractions.append)
    expected = _expected_runs(400.0, 5.0, 2)  # the two ends, then 4 rounds of 2 candidates
    assert expected == 10 and len(result.trials) == 2 + 2 * len(fractions)
    assert fractions == [min(1.0, (2 + 2 * (round_ + 1)) / expected) for round_ in range(len(fractions))]
    assert fractions[0] < 1.0


def test_search_edges():
    always = find_max_push(MaxPushQuery(direction_deg=45.0), threshold_verdict)
    assert always.max_push_N == 400.0 and always.fallen_above_N is None
    never = find_max_push(MaxPushQuery(direction_deg=180.0), threshold_verdict)
    assert never.max_push_N == 0.0 and len(never.tried) == 2


@pytest.mark.slow
def test_sweep_in_processes_matches_sequential():
    queries = [MaxPushQuery(direction_deg=0.0), MaxPushQuery(direction_deg=90.0)]
    parallel = sweep_max_push(queries, threshold_verdict, processes=2)
    sequential = sweep_max_push(queries, threshold_verdict, processes=1)
    assert [r.max_push_N for r in parallel] == [r.max_push_N for r in sequential]
    assert parallel[1].max_push_N <= 212.5 < parallel[1].fallen_above_N
    json_row = parallel[0].to_json()
    assert json_row["direction_deg"] == 0.0 and json_row["tried"][0] == [0.0, True]
    assert json_row["trials"][1] == {"force_N": 400.0, "verdict": "fell", "reason": "synthetic"}


def test_a_stop_request_ends_the_search_with_the_bracket_so_far():
    calls = []
    result = find_max_push(MaxPushQuery(direction_deg=0.0), threshold_verdict,
                           stop_requested=lambda: calls.append(1) or len(calls) > 2)
    assert len(result.trials) == 4  # the two ends and two bisection steps
    assert result.max_push_N <= 137.0 < result.fallen_above_N
    assert result.fallen_above_N - result.max_push_N > 5.0


def test_bad_query_is_rejected():
    with pytest.raises(ConfigError, match="-0.1"):
        MaxPushQuery(push_duration_s=-0.1)
    with pytest.raises(ConfigError, match="nan"):
        MaxPushQuery(direction_deg=float("nan"))
    with pytest.raises(ConfigError, match="processes"):
        sweep_max_push([MaxPushQuery()], threshold_verdict, processes=0)


def test_a_search_at_a_phase_reports_when_its_push_starts():
    """Phase 0.5 of the step in progress at 2.4 s (step 2, 2.2-3.0 s) is 2.6 s; the JSON gives that time."""
    query = MaxPushQuery(direction_deg=90.0, push_phase=0.5)
    assert query.push_start_s() == pytest.approx(2.6)
    result = find_max_push(query, lambda q, force: Trial(force, Verdict.RECOVERED if force < 50.0 else Verdict.FELL))
    document = result.to_json()
    assert document["push_time_s"] == pytest.approx(2.6) and document["push_phase"] == 0.5
    assert MaxPushQuery(push_time_s=1.5).push_start_s() == 1.5


def test_a_search_json_names_the_solvers_its_trials_run():
    def verdict(query: MaxPushQuery, force: float) -> Trial:
        return Trial(force, Verdict.RECOVERED if force < 50.0 else Verdict.FELL)

    default = find_max_push(MaxPushQuery(), verdict).to_json()
    assert default["solvers"] == {"nmpc": "daqp", "whole_body": "daqp"}
    asked = find_max_push(MaxPushQuery(nmpc_solver="proxqp", wbc_solver="proxqp"), verdict).to_json()
    assert asked["solvers"] == {"nmpc": "proxqp", "whole_body": "proxqp"}
    lip = find_max_push(MaxPushQuery(planner="lip", wbc_solver="proxqp"), verdict).to_json()
    assert lip["solvers"] == {"nmpc": None, "whole_body": "proxqp"}


def test_a_sweep_in_one_process_reports_each_searchs_progress_in_its_share():
    """One worker runs the searches one after the other: the first reports within [0, 1/2], the second within
    [1/2, 1], each its own fractions shifted by its index and scaled by the number of searches."""
    queries = [MaxPushQuery(direction_deg=0.0), MaxPushQuery(direction_deg=90.0)]
    fractions: list[float] = []
    results = sweep_max_push(queries, threshold_verdict, processes=1, progress=fractions.append)
    alone = [[], []]
    for query, own in zip(queries, alone):
        find_max_push(query, threshold_verdict, progress=own.append)
    assert [r.max_push_N for r in results] == [find_max_push(q, threshold_verdict).max_push_N for q in queries]
    assert fractions == [f / 2 for f in alone[0]] + [(1 + f) / 2 for f in alone[1]]
    assert alone[0] and alone[1] and fractions == sorted(fractions)


def test_a_stop_inside_a_round_keeps_the_searches_that_completed_it_after_one_that_did_not():
    """The first search's round is cut short by the stop; the second search, listed after it, ran its round
    (both ends, 400 N recovered: its bracket is final) and keeps it, reported as finished."""
    stalled, strong = MaxPushQuery(direction_deg=0.0), MaxPushQuery(direction_deg=45.0)
    executor = StallingExecutor(lambda args: args[0] != stalled)  # the first search's runs never start
    stop = threading.Event()
    threading.Timer(0.1, stop.set).start()
    finished: list[tuple[int, float]] = []
    results = bisect_side_by_side([stalled, strong], threshold_verdict, executor, stop_requested=stop.is_set,
                                  on_finished=lambda index, result: finished.append((index, result.max_push_N)),
                                  poll_interval_s=0.01)
    assert executor.pending and all(future.cancelled() for future in executor.pending)
    assert results[0].tried == [] and results[0].fallen_above_N == 400.0
    assert results[1].tried == [(0.0, True), (400.0, True)] and results[1].fallen_above_N is None
    assert finished == [(1, 400.0)]
