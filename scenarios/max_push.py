"""Largest recoverable push: bracket the verdict on [0, 400] N, then shrink the bracket to the resolution.

The search assumes the verdict is monotone in the force (recovered below some threshold, fallen above). It first
evaluates the bracket ends (0 N, i.e. the scenario without push, and the upper bound), then shrinks the bracket
``[largest force recovered, smallest force fallen]`` by evaluating ``parallel_candidates`` evenly spaced interior
forces per round (one = bisection; two, on two cores, shrink it three-fold per round) until it is no wider than
``resolution``. Every force tried is kept with its verdict.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import CancelledError, Executor, wait
from dataclasses import dataclass, field
from typing import Any

from planner import Strategies
from scenarios.errors import ConfigError
from scenarios.experiment import Experiment
from scenarios.registry import PUSH_TEST_DURATION_S, PUSH_TEST_TIME_S, scenario
from scenarios.result import Verdict
from sim.push import Push

MAX_PUSH_SCENARIOS = ("push", "step-in-place", "walk", "point-feet")
"""The stepping scenarios a max-push search can push."""
DEFAULT_MAX_FORCE = 400.0
"""Upper end (N) of the searched force range."""
DEFAULT_RESOLUTION = 5.0
"""Width (N) of the final bracket."""


def solvers_text(nmpc: str | None, whole_body: str | None) -> str:
    """QP back-ends in words, for labels: ``", QP proxqp (NMPC) / daqp (whole body)"``, only those given ("" for
    none)."""
    named = [f"{name} ({part})" for name, part in ((nmpc, "NMPC"), (whole_body, "whole body")) if name is not None]
    return f", QP {' / '.join(named)}" if named else ""


@dataclass(frozen=True)
class MaxPushQuery:
    """What is pushed and how: one max-push search.

    Attributes:
        direction_deg: push direction [deg], 0 = +x forward, 90 = +y left.
        strategies: the NMPC's balance strategies (None: the scenario's); ignored by the LIP baseline.
        feet: ``finite`` or ``point``.
        planner: ``nmpc`` or ``lip``.
        push_time_s: push start [s].
        push_duration_s: push length [s].
        scenario: the stepping scenario pushed.
        seed: seed of the initial perturbation.
        push_phase: push at this phase of the step in progress at the paper's push time instead of at
            ``push_time_s`` (:mod:`scenarios.phase`).
        nmpc_solver: the QP back-end of the NMPC's SQP (None: the closed loop's); not with the LIP baseline.
        wbc_solver: the whole-body QP's back-end (None: the closed loop's).
    """

    direction_deg: float = 0.0
    strategies: Strategies | None = None
    feet: str = "finite"
    planner: str = "nmpc"
    push_time_s: float = PUSH_TEST_TIME_S
    push_duration_s: float = PUSH_TEST_DURATION_S
    scenario: str = "push"
    seed: int = 0
    push_phase: float | None = None
    nmpc_solver: str | None = None
    wbc_solver: str | None = None

    def __post_init__(self) -> None:
        if not math.isfinite(self.direction_deg):
            raise ConfigError(f"push direction must be finite, got {self.direction_deg!r} deg")
        if not (math.isfinite(self.push_time_s) and self.push_time_s >= 0.0):
            raise ConfigError(f"push time must be >= 0, got {self.push_time_s!r} s")
        if not (math.isfinite(self.push_duration_s) and self.push_duration_s > 0.0):
            raise ConfigError(f"push duration must be > 0, got {self.push_duration_s!r} s")
        if self.push_phase is not None and not (math.isfinite(self.push_phase) and 0.0 <= self.push_phase < 1.0):
            raise ConfigError(f"push phase must be in [0, 1), got {self.push_phase!r}")

    def push(self, force_N: float) -> Push:
        """The push of ``force_N`` [N] this search tries."""
        return Push(force_N, self.direction_deg, self.push_time_s, self.push_duration_s)

    def experiment(self, force_N: float) -> Experiment:
        """The run that tries ``force_N`` [N] (no series kept)."""
        strategies = None if self.planner == "lip" else self.strategies
        return Experiment(self.scenario, planner=self.planner, feet=self.feet, strategies=strategies,
                          push=self.push(force_N), seed=self.seed, record_series=False, push_phase=self.push_phase,
                          nmpc_solver=self.nmpc_solver, wbc_solver=self.wbc_solver)

    def push_start_s(self) -> float:
        """When the push starts [s]: ``push_time_s``, or the time of ``push_phase`` in the scenario's schedule."""
        if self.push_phase is None:
            return self.push_time_s
        from scenarios.run import resolve_for_robot

        resolved = resolve_for_robot(self.experiment(1.0))
        assert resolved.push is not None
        return resolved.push.time_s

    def solver_names(self) -> dict[str, str | None]:
        """The QP back-ends the trials run, as resolved: ``{"nmpc": ..., "whole_body": ...}`` (``nmpc`` None for
        the LIP baseline)."""
        from scenarios.run import resolve_for_robot

        return resolve_for_robot(self.experiment(1.0)).solver_names()

    @property
    def strategies_label(self) -> str | None:
        """The strategies as a comma list (None for the LIP baseline)."""
        if self.planner == "lip":
            return None
        return (self.strategies or scenario(self.scenario).strategies).label


@dataclass(frozen=True)
class Trial:
    """One force tried: its verdict and why.

    Attributes:
        force_N: the push force [N].
        verdict: recovered, fell, diverged or not_recovered.
        reason: the verdict in words.
    """

    force_N: float
    verdict: Verdict
    reason: str = ""

    @property
    def recovered(self) -> bool:
        return self.verdict is Verdict.RECOVERED


@dataclass
class MaxPushResult:
    """Outcome of one search: the largest force recovered and every force tried, in order.

    Attributes:
        query: what was searched.
        max_push_N: largest force recovered [N].
        trials: every force tried with its verdict.
        fallen_above_N: smallest force not recovered above ``max_push_N`` [N] (None: the upper end recovered).
        mass_kg: the robot's mass, for the velocity change [kg].
    """

    query: MaxPushQuery
    max_push_N: float
    trials: list[Trial] = field(default_factory=list)
    fallen_above_N: float | None = None
    mass_kg: float | None = None

    @property
    def tried(self) -> list[tuple[float, bool]]:
        """(force, recovered) of every trial."""
        return [(trial.force_N, trial.recovered) for trial in self.trials]

    @property
    def max_delta_v_mps(self) -> float | None:
        """The largest recovered push as a velocity change [m/s]."""
        if self.mass_kg is None:
            return None
        return self.query.push(self.max_push_N).delta_v(self.mass_kg)

    def to_json(self) -> dict[str, Any]:
        q = self.query
        return {
            "direction_deg": q.direction_deg, "strategies": q.strategies_label, "feet": q.feet, "planner": q.planner,
            "push_time_s": q.push_start_s(), "push_duration_s": q.push_duration_s, "push_phase": q.push_phase,
            "options": {"scenario": q.scenario, "seed": q.seed}, "solvers": q.solver_names(),
            "max_push_N": self.max_push_N, "max_delta_v_mps": self.max_delta_v_mps,
            "fallen_above_N": self.fallen_above_N,
            "tried": [[force, recovered] for force, recovered in self.tried],
            "trials": [{"force_N": t.force_N, "verdict": t.verdict.value, "reason": t.reason} for t in self.trials],
        }


TrialRunner = Callable[[MaxPushQuery, float], Trial]
"""Runs the scenario of a query with a push of the given force [N] and returns the trial (module-level for
process pools)."""


class _InlineExecutor(Executor):
    """Runs submitted calls at once in this process (deterministic, for one core or tests)."""

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        from concurrent.futures import Future

        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:  # noqa: BLE001 - handed to the caller through the future
            future.set_exception(error)
        return future


def _evaluate(executor: Executor, run: TrialRunner, query: MaxPushQuery, forces: Sequence[float]) -> list[Trial]:
    futures = [executor.submit(run, query, force) for force in forces]
    return [future.result() for future in futures]


def find_max_push(
    query: MaxPushQuery,
    run: TrialRunner,
    *,
    max_force: float = DEFAULT_MAX_FORCE,
    resolution: float = DEFAULT_RESOLUTION,
    parallel_candidates: int = 1,
    executor: Executor | None = None,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
) -> MaxPushResult:
    """Search the largest recovered push force of ``query`` in ``[0, max_force]`` to ``resolution``.

    Args:
        query: the scenario and push being searched.
        run: runs one push and returns its trial (module-level for process pools).
        max_force: upper end of the searched range [N].
        resolution: final bracket width [N].
        parallel_candidates: forces evaluated per round (use the number of cores).
        executor: where the runs execute; default in this process.
        progress: called with the estimated completed fraction after every round.
        stop_requested: checked before every round; when it returns True the search ends with the bracket so far.
    """
    _check_search(max_force, resolution, parallel_candidates)
    executor = executor if executor is not None else _InlineExecutor()
    expected = _expected_runs(max_force, resolution, parallel_candidates)
    report = progress or (lambda fraction: None)
    trials = _evaluate(executor, run, query, [0.0, max_force])
    if not trials[0].recovered:
        return MaxPushResult(query, 0.0, trials, fallen_above_N=0.0)
    if trials[1].recovered:
        return MaxPushResult(query, max_force, trials, fallen_above_N=None)
    low, high = 0.0, max_force
    stop = stop_requested or (lambda: False)
    while high - low > resolution and not stop():
        count = parallel_candidates
        # Round the candidates to 0.1 N so the forces tried read well in reports.
        candidates = [round(low + (high - low) * (index + 1) / (count + 1), 1) for index in range(count)]
        candidates = [force for force in dict.fromkeys(candidates) if low < force < high]
        if not candidates:
            break
        new = _evaluate(executor, run, query, candidates)
        trials.extend(new)
        report(min(1.0, len(trials) / expected))
        low = max([low] + [trial.force_N for trial in new if trial.recovered])
        high = min([high] + [trial.force_N for trial in new if not trial.recovered and trial.force_N > low])
    return MaxPushResult(query, low, trials, fallen_above_N=high)


def check_search_range(max_force: float, resolution: float, names: tuple[str, str] = ("max_force", "resolution")
                       ) -> None:
    """Refuse a searched range [N] that is not a positive force, or a resolution [N] outside (0, max_force);
    ``names`` are how the two are called in the message (the option names on the command line)."""
    max_name, resolution_name = names
    if not (math.isfinite(max_force) and max_force > 0.0):
        raise ConfigError(f"{max_name} must be a positive force, got {max_force!r} N")
    if not (math.isfinite(resolution) and 0.0 < resolution < max_force):
        raise ConfigError(f"{resolution_name} must be in (0, {max_name} {max_force:g}) N, got {resolution!r} N")


@dataclass(frozen=True)
class SearchRange:
    """The force range and resolution of a max-push search (of each cell of a push map).

    Attributes:
        max_force_N: upper end of the searched range [N].
        resolution_N: final bracket width [N].
    """

    max_force_N: float = DEFAULT_MAX_FORCE
    resolution_N: float = DEFAULT_RESOLUTION

    def __post_init__(self) -> None:
        check_search_range(self.max_force_N, self.resolution_N, names=("--max-force", "--resolution"))


def _check_search(max_force: float, resolution: float, parallel_candidates: int) -> None:
    check_search_range(max_force, resolution)
    if parallel_candidates < 1:
        raise ConfigError(f"parallel_candidates must be >= 1, got {parallel_candidates!r}")


def _expected_runs(max_force: float, resolution: float, candidates: int) -> int:
    """Runs a search needs: the two bracket ends, then rounds shrinking the bracket (candidates + 1)-fold."""
    rounds = math.ceil(math.log(max_force / resolution) / math.log(candidates + 1))
    return 2 + rounds * candidates


def bisect_side_by_side(
    queries: Sequence[MaxPushQuery],
    run: TrialRunner,
    executor: Executor,
    *,
    max_force: float = DEFAULT_MAX_FORCE,
    resolution: float = DEFAULT_RESOLUTION,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
    on_finished: Callable[[int, MaxPushResult], None] | None = None,
    poll_interval_s: float | None = None,
) -> list[MaxPushResult]:
    """Bisection of several queries at once, round by round: the first round evaluates both ends of the range of
    every search, each later round the current midpoint (rounded to 0.1 N) of every open search.

    Which forces a search tries depends only on its own verdicts, so the results do not depend on the executor.

    Args:
        queries: the searches.
        run: runs one push and returns its trial (module-level for process pools).
        executor: where the runs execute (all the round's runs are submitted at once).
        max_force: upper end of the searched range [N].
        resolution: final bracket width [N].
        progress: called after every round with the completed fraction (a finished search counts whole).
        stop_requested: checked before every round but the first (the ends always run); once True no further
            round starts.
        on_finished: called with (index, result) of each search as soon as its bracket is final.
        poll_interval_s: also check ``stop_requested`` this often while a round runs [s]; once True, the runs not
            yet started are cancelled and the searches whose round did not complete stay open (their trials of
            that round are dropped). None: rounds always complete (the max-push behaviour).

    Returns:
        Every search's result: the final bracket of the finished ones, the bracket so far of the others.
    """
    _check_search(max_force, resolution, 1)
    stop = stop_requested or (lambda: False)
    report = progress or (lambda fraction: None)
    tell = on_finished or (lambda index, result: None)
    count = len(queries)
    trials: list[list[Trial]] = [[] for _ in queries]
    low = [0.0] * count
    high: list[float | None] = [max_force] * count
    expected = _expected_runs(max_force, resolution, 1)
    todo = {index: [0.0, max_force] for index in range(count)}
    first_round = True  # the ends of the range always run (as the max-push searches always did)
    while todo and (first_round or not stop()):
        first_round = False
        back = _run_round(executor, run, queries, todo, stop, poll_interval_s)
        closed = []
        for index, forces in todo.items():
            if index not in back:
                continue  # cut short by a stop request: the search stays open
            new = back[index]
            trials[index] += new
            if len(new) == 2:  # the ends of the range
                at_zero, at_max = new
                if not at_zero.recovered:
                    high[index] = 0.0
                elif at_max.recovered:
                    low[index], high[index] = max_force, None
            elif new[0].recovered:
                low[index] = forces[0]
            else:
                high[index] = forces[0]
            if high[index] is None or high[index] - low[index] <= resolution:  # type: ignore[operator]
                closed.append(index)
        for index in closed:
            tell(index, MaxPushResult(queries[index], low[index], trials[index], fallen_above_N=high[index]))
        if len(back) < len(todo):
            break
        todo = {index: [round((low[index] + high[index]) / 2.0, 1)]  # type: ignore[operator]
                for index in todo if index not in closed}
        done = sum(1.0 if index not in todo else min(1.0, len(trials[index]) / expected) for index in range(count))
        report(done / max(1, count))
    return [MaxPushResult(query, low[i], trials[i], fallen_above_N=high[i]) for i, query in enumerate(queries)]


def _run_round(executor: Executor, run: TrialRunner, queries: Sequence[MaxPushQuery], todo: dict[int, list[float]],
               stop: Callable[[], bool], poll_interval_s: float | None) -> dict[int, list[Trial]]:
    """The trials of one round, by search; a search whose runs did not all complete (cancelled) is left out."""
    futures = {index: [executor.submit(run, queries[index], force) for force in forces]
               for index, forces in todo.items()}
    if poll_interval_s is not None:
        pending = {future for group in futures.values() for future in group}
        while pending:
            _, pending = wait(pending, timeout=poll_interval_s)
            if pending and stop():
                for future in pending:
                    future.cancel()
                break
    back: dict[int, list[Trial]] = {}
    for index, group in futures.items():
        try:
            back[index] = [future.result() for future in group]
        except CancelledError:
            continue
    return back


def sweep_max_push(
    queries: Sequence[MaxPushQuery],
    run: TrialRunner,
    *,
    processes: int = 2,
    max_force: float = DEFAULT_MAX_FORCE,
    resolution: float = DEFAULT_RESOLUTION,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
) -> list[MaxPushResult]:
    """Max push of several queries, all runs spread over ``processes`` worker processes.

    With one query the workers evaluate ``processes`` candidate forces per round; with several, the queries'
    searches share the pool round by round. ``stop_requested`` ends every search after its current round (the
    workers ignore Ctrl-C: the caller decides).
    """
    if processes < 1:
        raise ConfigError(f"processes must be >= 1, got {processes!r}")
    _check_search(max_force, resolution, 1)
    # Trials fork from one run paused at the push, itself a fresh process under a fixed hash seed; other runners
    # run whole in fresh processes: the search is repeatable (scenarios/workers.py, scenarios/push_branches.py).
    from scenarios.push_branches import trial_pool

    stop = stop_requested or (lambda: False)
    with trial_pool(processes) as pool:
        if processes == 1:
            results = [
                find_max_push(query, run, max_force=max_force, resolution=resolution, executor=pool,
                              progress=None if progress is None else
                              (lambda f, i=index: progress((i + f) / len(queries))), stop_requested=stop)
                for index, query in enumerate(queries)
            ]
        elif len(queries) == 1:
            results = [find_max_push(queries[0], run, max_force=max_force, resolution=resolution,
                                     parallel_candidates=processes, executor=pool, progress=progress,
                                     stop_requested=stop)]
        else:  # several searches side by side, round by round
            results = bisect_side_by_side(queries, run, pool, max_force=max_force, resolution=resolution,
                                          progress=progress, stop_requested=stop)
    return results


def push_trial(query: MaxPushQuery, force_N: float) -> Trial:
    """Run the query's scenario with a push of ``force_N`` [N] (in this process) and return its trial."""
    from scenarios.run import run_experiment

    result = run_experiment(query.experiment(force_N))
    return Trial(force_N, result.verdict, result.verdict_reason)


def with_mass(results: list[MaxPushResult], mass_kg: float) -> list[MaxPushResult]:
    """The results with the robot's mass set (for their velocity changes)."""
    for result in results:
        result.mass_kg = mass_kg
    return results
