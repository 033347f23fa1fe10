"""Max-push trials branched from one run paused at the push (scenarios.push_branches): the pause, the swapped
push, the routing of the executor, and branched trials against whole runs in fresh workers."""

from __future__ import annotations

import math
from concurrent.futures import Future
from dataclasses import replace

import pytest

from scenarios import Experiment
from scenarios.errors import ConfigError
from scenarios.max_push import MaxPushQuery, Trial, push_trial
from scenarios.push_branches import (
    BranchServer,
    PushBranchExecutor,
    serve,
    timed,
    trial_pool,
)
from scenarios.registry import scenario
from scenarios.result import Verdict
from scenarios.run import build_loop, run_loop
from scenarios.sources import standing_source
from scenarios.workers import run_pool
from sim.push import Push, PushSchedule
from sim.scene import load_model

DT = 0.001
"""The closed loop's step [s]."""


@pytest.mark.parametrize("time_s", [0.0, 0.0004, 0.0005, 0.0006, 0.3, 1.0, 2.4, 2.4 + 1e-12, 2.4 - 1e-12, 3.33333])
def test_the_first_active_step_is_the_first_step_the_push_acts_in(time_s):
    push = Push(10.0, 0.0, time_s, 0.1)
    first = push.first_active_step(DT)
    assert push.is_active(first * DT, DT)
    assert not any(push.is_active(step * DT, DT) for step in range(first))


def test_a_push_between_two_steps_never_acts_before_its_first_active_step():
    push = Push(10.0, 0.0, 0.0102, 0.0003)  # shorter than a step, between two
    first = push.first_active_step(DT)
    assert not any(push.is_active(step * DT, DT) for step in range(first + 1))


def test_a_replaced_push_acts_from_then_on_and_a_push_that_would_have_acted_earlier_is_refused():
    import mujoco

    model = load_model()
    data = mujoco.MjData(model)
    schedule = PushSchedule(model, [Push(10.0, 0.0, 0.005, 0.002)])
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, schedule.pushes[0].body)
    with pytest.raises(ValueError, match="acts from step 3, before step 5"):
        schedule.replace_push(0, Push(10.0, 0.0, 0.003, 0.002), from_step=5)
    schedule.replace_push(0, Push(30.0, 90.0, 0.005, 0.002), from_step=5)
    data.time = 0.005
    assert schedule.apply(data)
    assert data.xfrc_applied[body, :3].tolist() == pytest.approx([0.0, 30.0, 0.0], abs=1e-12)
    with pytest.raises(ValueError, match="already acted for 1 steps"):
        schedule.replace_push(0, Push(20.0, 0.0, 0.005, 0.002), from_step=6)


def _standing_run(push: Push, duration_s: float, at_push=None):
    setup = build_loop()
    source = standing_source(scenario("stand"), setup.initial)
    run, observer = run_loop(setup, source, duration_s, (push,), record_series=False, at_push=at_push)
    return run, observer


def test_a_run_branched_at_its_push_is_the_run_of_the_new_push_bit_for_bit():
    asked, applied = Push(5.0, 0.0, 0.05, 0.02), Push(60.0, 45.0, 0.05, 0.02)
    calls = []

    def at_push() -> Push:
        calls.append(1)
        return applied

    branched, observer = _standing_run(asked, 0.1, at_push)
    direct, _ = _standing_run(applied, 0.1)
    assert calls == [1]
    assert observer.pushes.pushes[0] == applied and observer.pushes.applied_steps == [20]
    assert branched.com_final.tolist() == direct.com_final.tolist()  # nothing before the push depended on it
    assert branched.torque.max_torque_step_Nm == direct.torque.max_torque_step_Nm


def test_a_branched_run_refuses_a_new_push_that_starts_before_the_pause():
    with pytest.raises(ValueError, match="before step 50"):
        _standing_run(Push(5.0, 0.0, 0.05, 0.02), 0.1, lambda: Push(5.0, 0.0, 0.01, 0.02))


class _Connection:
    """An in-process stand-in for a pipe end: what the server would receive, and what it sent."""

    def __init__(self, incoming):
        self.incoming, self.sent = list(incoming), []

    def recv(self):
        if not self.incoming:
            raise EOFError
        return self.incoming.pop(0)

    def send(self, message):
        self.sent.append(message)


class _Ended:
    verdict, verdict_reason = Verdict.FELL, "fell at 1.00 s (pelvis_height: ...)"


def test_a_server_whose_run_ends_before_its_push_gives_every_push_that_verdict(monkeypatch):
    import scenarios.run

    monkeypatch.setattr(scenarios.run, "run_experiment", lambda experiment, at_push: _Ended())
    pushes = [Push(100.0, 0.0, 2.4, 0.1), Push(50.0, 0.0, 2.4, 0.1)]
    connection = _Connection([*pushes, None])
    serve(Experiment("push", push=pushes[0]), connection)
    assert connection.sent == [("trial", Trial(100.0, Verdict.FELL, _Ended.verdict_reason)),
                               ("trial", Trial(50.0, Verdict.FELL, _Ended.verdict_reason))]


def test_a_server_whose_run_fails_before_its_push_sends_the_error_to_every_push(monkeypatch):
    import scenarios.run

    def failing(experiment, at_push):
        raise RuntimeError("the scene would not load")

    monkeypatch.setattr(scenarios.run, "run_experiment", failing)
    connection = _Connection([Push(100.0, 0.0, 2.4, 0.1), Push(50.0, 0.0, 2.4, 0.1)])
    serve(Experiment("push", push=Push(100.0, 0.0, 2.4, 0.1)), connection)
    assert [kind for kind, _ in connection.sent] == ["error", "error"]
    assert all("the scene would not load" in text for _, text in connection.sent)


class _Recording:
    """An inner executor that records what it is given."""

    def __init__(self):
        self.calls = []

    def submit(self, fn, /, *args, **kwargs):
        self.calls.append((fn, args))
        future: Future = Future()
        future.set_result("inner")
        return future


def test_the_executor_sends_trials_to_branches_and_everything_else_to_its_pool(monkeypatch):
    inner = _Recording()
    executor = PushBranchExecutor(1, inner)
    branched = []
    monkeypatch.setattr(executor, "_trial", lambda query, force: branched.append(force) or Trial(force, Verdict.FELL))
    query = MaxPushQuery()
    try:
        assert executor.submit(push_trial, query, 100.0).result() == Trial(100.0, Verdict.FELL)
        trial, wall = executor.submit(timed, push_trial, query, 120.0).result()
        assert trial == Trial(120.0, Verdict.FELL) and wall >= 0.0
        assert executor.submit(math.sqrt, 4.0).result() == "inner"
        assert executor.submit(timed, math.sqrt, 4.0).result() == "inner"
    finally:
        executor.shutdown()
    assert branched == [100.0, 120.0]
    assert [fn for fn, _ in inner.calls] == [math.sqrt, timed]


def test_a_trial_without_a_push_runs_whole_and_a_force_the_run_refuses_is_refused():
    inner = _Recording()
    executor = PushBranchExecutor(1, inner)
    query = MaxPushQuery()
    try:
        assert executor.submit(push_trial, query, 0.0).result() == "inner"  # 0 N: no push, another run
        assert executor.submit(push_trial, replace(query, direction_deg=90.0), 0.0).result() == "inner"  # the same
        assert executor.submit(push_trial, replace(query, seed=1), 0.0).result() == "inner"  # another run
        with pytest.raises(ConfigError, match="beyond"):
            executor.submit(push_trial, query, 7000.0).result()  # 20 weights: 6.05 kN
    finally:
        executor.shutdown()
    assert inner.calls == [(push_trial, (query, 0.0)), (push_trial, (replace(query, seed=1), 0.0))]


def _final_state(result, push) -> list:
    """What a trial reports in these tests: the final CoM and the applied push (module level: pickled)."""
    return [*result.loop.com_final.tolist(), result.verdict.value, result.push.push, result.push.applied_ticks]


def _whole_run(experiment: Experiment) -> list:
    from scenarios.run import run_experiment

    result = run_experiment(experiment)
    return _final_state(result, result.push.push)


SHORT_RUN = Experiment("push", push=Push(120.0, 90.0, 1.0, 0.1), duration_s=1.6, record_series=False)
"""A lateral push inside a short run (contacts and a push amplify any round-off difference)."""


@pytest.mark.slow
def test_branched_trials_equal_whole_runs_in_fresh_workers_bit_for_bit():
    forces = (120.0, 60.0)
    server = BranchServer(SHORT_RUN, _final_state)
    try:
        branched = [server.run(replace(SHORT_RUN.push, force_N=force)) for force in (*forces, forces[0])]
    finally:
        server.close()
    with run_pool(2) as pool:
        whole = list(pool.map(_whole_run, [replace(SHORT_RUN, push=replace(SHORT_RUN.push, force_N=force))
                                           for force in forces]))
    assert branched[:2] == whole  # exact: the same as a fresh worker, pause and fork included
    assert branched[2] == branched[0]  # a trial does not consume the paused run
    assert [state[-1] for state in branched] == [100, 100, 100]  # every push acted for its 0.1 s


@pytest.mark.slow
def test_a_search_on_branches_tries_the_forces_of_a_search_on_whole_runs():
    query = MaxPushQuery()
    forces = (150.0, 400.0)
    with trial_pool(2) as branches, run_pool(2) as whole:
        on_branches = [branches.submit(push_trial, query, force) for force in forces]
        on_whole = [whole.submit(push_trial, query, force) for force in forces]
        assert [f.result() for f in on_branches] == [f.result() for f in on_whole]


class _FakeServer:
    def __init__(self):
        self.closed = False

    def close(self):
        self.closed = True


def test_idle_servers_are_shared_by_runs_equal_up_to_their_push_and_the_oldest_go_beyond_the_cap(monkeypatch):
    import scenarios.push_branches as branches

    monkeypatch.setattr(branches, "MAX_IDLE_SERVERS", 2)
    executor = PushBranchExecutor(1, _Recording())
    servers = [_FakeServer() for _ in range(3)]
    try:
        for server, before_push in zip(servers, ("a", "b", "a")):
            executor._give_back(before_push, server)
        assert servers[0].closed and not servers[1].closed and not servers[2].closed  # the least recently used
        assert executor._take("a", SHORT_RUN) is servers[2]
    finally:
        executor.shutdown()
    assert servers[1].closed  # shutting down closes the rest


def _before_push(query: MaxPushQuery, force_N: float):
    """The key the executor shares servers by, captured from its ``_take``."""
    captured = []
    executor = PushBranchExecutor(1, _Recording())
    executor._take = lambda before_push, experiment: captured.append(before_push) or _Answering()
    try:
        executor._trial(query, force_N)
    finally:
        executor.shutdown()
    return captured[0]


class _Answering:
    def run(self, push):
        return Trial(push.force_N, Verdict.FELL)

    def close(self):
        pass


def test_searches_share_a_server_when_their_runs_differ_only_in_the_push():
    forward = _before_push(MaxPushQuery(direction_deg=0.0), 100.0)
    assert _before_push(MaxPushQuery(direction_deg=90.0), 150.0) == forward
    assert _before_push(MaxPushQuery(direction_deg=0.0, push_time_s=2.0), 100.0) != forward
    assert _before_push(MaxPushQuery(direction_deg=0.0, seed=1), 100.0) != forward
    assert _before_push(MaxPushQuery(direction_deg=0.0, planner="lip"), 100.0) != forward
