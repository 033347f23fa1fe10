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
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

DEFAULT_MAX_FORCE = 400.0
"""Upper end (N) of the searched force range."""
DEFAULT_RESOLUTION = 5.0
"""Width (N) of the final bracket."""


@dataclass(frozen=True)
class MaxPushQuery:
    """What is pushed and how: one max-push search.

    Attributes:
        direction_deg: push direction (deg, 0 = +x forward, 90 = +y left).
        strategies: comma-separated balance strategies (ankle, hip, step, height).
        feet: ``finite`` or ``point``.
        planner: ``nmpc`` or ``lip``.
        push_time_s: push start (s).
        push_duration_s: push length (s).
        options: further scenario options passed to the run (JSON-like values).
    """

    direction_deg: float = 0.0
    strategies: str = "ankle,hip,step,height"
    feet: str = "finite"
    planner: str = "nmpc"
    push_time_s: float = 2.4
    push_duration_s: float = 0.1
    options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if not math.isfinite(self.direction_deg):
            raise ValueError(f"push direction must be finite, got {self.direction_deg!r} deg")
        if not (math.isfinite(self.push_time_s) and self.push_time_s >= 0.0):
            raise ValueError(f"push time must be >= 0, got {self.push_time_s!r} s")
        if not (math.isfinite(self.push_duration_s) and self.push_duration_s > 0.0):
            raise ValueError(f"push duration must be > 0, got {self.push_duration_s!r} s")


@dataclass
class MaxPushResult:
    """Outcome of one search: the largest force recovered and every (force N, recovered) tried, in order."""

    query: MaxPushQuery
    max_push_N: float
    tried: list[tuple[float, bool]] = field(default_factory=list)
    fallen_above_N: float | None = None

    def to_json(self) -> dict[str, Any]:
        query = asdict(self.query)
        options = dict(query.pop("options"))
        return {
            **query,
            "options": options,
            "max_push_N": self.max_push_N,
            "fallen_above_N": self.fallen_above_N,
            "tried": [[force, recovered] for force, recovered in self.tried],
        }


Verdict = Callable[[MaxPushQuery, float], bool]
"""A function running the scenario of a query with a push of the given force (N) and returning whether it recovered."""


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


def _evaluate(executor: Executor, verdict: Verdict, query: MaxPushQuery, forces: Sequence[float]) -> list[bool]:
    futures = [executor.submit(verdict, query, force) for force in forces]
    return [bool(future.result()) for future in futures]


def find_max_push(
    query: MaxPushQuery,
    verdict: Verdict,
    *,
    max_force: float = DEFAULT_MAX_FORCE,
    resolution: float = DEFAULT_RESOLUTION,
    parallel_candidates: int = 1,
    executor: Executor | None = None,
    progress: Callable[[float], None] | None = None,
) -> MaxPushResult:
    """Search the largest recovered push force of ``query`` in ``[0, max_force]`` to ``resolution``.

    Args:
        query: the scenario and push being searched.
        verdict: runs one push and returns whether the robot recovered (module-level for process pools).
        max_force: upper end of the searched range (N).
        resolution: final bracket width (N).
        parallel_candidates: forces evaluated per round (use the number of cores).
        executor: where the runs execute; default in this process.
        progress: called with the estimated completed fraction after every round.
    """
    if not (math.isfinite(max_force) and max_force > 0.0):
        raise ValueError(f"max_force must be a positive force, got {max_force!r} N")
    if not (math.isfinite(resolution) and 0.0 < resolution < max_force):
        raise ValueError(f"resolution must be in (0, max_force), got {resolution!r} N")
    if parallel_candidates < 1:
        raise ValueError(f"parallel_candidates must be >= 1, got {parallel_candidates!r}")
    executor = executor if executor is not None else _InlineExecutor()
    expected = _expected_runs(max_force, resolution, parallel_candidates)
    report = progress or (lambda fraction: None)
    tried: list[tuple[float, bool]] = []
    ends = [0.0, max_force]
    for force, recovered in zip(ends, _evaluate(executor, verdict, query, ends)):
        tried.append((force, recovered))
    if not tried[0][1]:
        return MaxPushResult(query, 0.0, tried, fallen_above_N=0.0)
    if tried[1][1]:
        return MaxPushResult(query, max_force, tried, fallen_above_N=None)
    low, high = 0.0, max_force
    while high - low > resolution:
        count = parallel_candidates
        # Round the candidates to 0.1 N so the forces tried read well in reports.
        candidates = [round(low + (high - low) * (index + 1) / (count + 1), 1) for index in range(count)]
        candidates = [force for force in dict.fromkeys(candidates) if low < force < high]
        if not candidates:
            break
        verdicts = _evaluate(executor, verdict, query, candidates)
        tried.extend(zip(candidates, verdicts))
        report(min(1.0, len(tried) / expected))
        for force, recovered in zip(candidates, verdicts):
            if recovered:
                low = max(low, force)
        high = min([force for force, recovered in zip(candidates, verdicts) if not recovered and force > low] + [high])
    return MaxPushResult(query, low, tried, fallen_above_N=high)


def _expected_runs(max_force: float, resolution: float, candidates: int) -> int:
    """Runs a search needs: the two bracket ends, then rounds shrinking the bracket (candidates + 1)-fold."""
    rounds = math.ceil(math.log(max_force / resolution) / math.log(candidates + 1))
    return 2 + rounds * candidates


def _parallel_searches(
    queries: Sequence[MaxPushQuery], verdict: Verdict, pool: Executor, max_force: float, resolution: float,
    progress: Callable[[float], None],
) -> list[MaxPushResult]:
    """Bisection of several queries at once: every round evaluates the current midpoint of each open search."""
    tried: list[list[tuple[float, bool]]] = [[] for _ in queries]
    ends = [pool.submit(verdict, query, force) for query in queries for force in (0.0, max_force)]
    low = [0.0] * len(queries)
    high: list[float | None] = [max_force] * len(queries)
    open_searches = []
    for index, query in enumerate(queries):
        at_zero, at_max = bool(ends[2 * index].result()), bool(ends[2 * index + 1].result())
        tried[index] += [(0.0, at_zero), (max_force, at_max)]
        if not at_zero:
            high[index] = 0.0
        elif at_max:
            low[index], high[index] = max_force, None
        else:
            open_searches.append(index)
    while open_searches:
        forces = {index: round((low[index] + high[index]) / 2.0, 1) for index in open_searches}  # type: ignore[operator]
        futures = {index: pool.submit(verdict, queries[index], force) for index, force in forces.items()}
        for index, future in futures.items():
            recovered = bool(future.result())
            tried[index].append((forces[index], recovered))
            if recovered:
                low[index] = forces[index]
            else:
                high[index] = forces[index]
        open_searches = [i for i in open_searches if high[i] - low[i] > resolution]  # type: ignore[operator]
        done = sum(len(runs) for runs in tried)
        progress(min(1.0, done / (len(queries) * _expected_runs(max_force, resolution, 1))))
    return [MaxPushResult(query, low[i], tried[i], fallen_above_N=high[i]) for i, query in enumerate(queries)]


def sweep_max_push(
    queries: Sequence[MaxPushQuery],
    verdict: Verdict,
    *,
    processes: int = 2,
    max_force: float = DEFAULT_MAX_FORCE,
    resolution: float = DEFAULT_RESOLUTION,
    progress: Callable[[float], None] | None = None,
) -> list[MaxPushResult]:
    """Max push of several queries, all runs spread over ``processes`` worker processes.

    With one query the workers evaluate ``processes`` candidate forces per round; with several, the queries'
    searches share the pool round by round.
    """
    if processes < 1:
        raise ValueError(f"processes must be >= 1, got {processes!r}")
    # A fresh process per run: a verdict must never depend on which runs a worker did before (see the note in
    # sim/closed_loop.py), so the search stays reproducible.
    with ProcessPoolExecutor(max_workers=processes, max_tasks_per_child=1) as pool:
        if processes == 1:
            return [
                find_max_push(query, verdict, max_force=max_force, resolution=resolution, executor=pool,
                              progress=None if progress is None else
                              (lambda f, i=index: progress((i + f) / len(queries))))
                for index, query in enumerate(queries)
            ]
        if len(queries) == 1:
            return [
                find_max_push(
                    queries[0], verdict, max_force=max_force, resolution=resolution,
                    parallel_candidates=processes, executor=pool, progress=progress,
                )
            ]
        # Several searches side by side, round by round: each round submits the candidates of every search.
        return _parallel_searches(queries, verdict, pool, max_force, resolution, progress or (lambda fraction: None))
