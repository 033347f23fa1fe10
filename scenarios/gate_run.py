"""Running a gate: every max-push search and closed-loop run its checks need, each once, spread over a pool of
worker processes, and every check judged as soon as what it needs has finished.

A search shared by several checks (the ladder's top rung and the forward check, say) runs once. Searches advance
one trial at a time (bisection), side by side: whenever a worker is free it takes the next force of a search
whose last trial is back, or else a closed-loop run. Which forces a search tries depends only on its own
verdicts, never on the scheduling, so a gate's figures do not change with the number of workers. Each trial runs
in a fresh process (see the note in ``sim/closed_loop.py``).
"""

from __future__ import annotations

import contextlib
import math
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass, field

from scenarios.errors import ConfigError
from scenarios.experiment import Experiment
from scenarios.gate import CheckOutcome, CheckStatus, ScenarioRun, evaluate_check
from scenarios.gate_config import Check, GateConfig, SearchSpec, check_experiments, check_searches
from scenarios.max_push import MaxPushResult, Trial, TrialRunner, push_trial
from scenarios.push_branches import timed, trial_pool

POLL_INTERVAL_S = 0.25
"""How often the scheduler looks at a stop request while the workers run [s]."""

ScenarioRunner = Callable[[Experiment], ScenarioRun]
"""Runs a closed-loop experiment and returns its verdict (module-level for process pools)."""


def scenario_run(experiment: Experiment) -> ScenarioRun:
    """Run ``experiment`` in closed loop (in this process) and return its verdict."""
    from scenarios.run import run_experiment

    result = run_experiment(experiment)
    return ScenarioRun(experiment, result.verdict, result.verdict_reason, result.loop.outcome.sim_time_s)


@dataclass
class Bisection:
    """One max-push search, advanced one trial at a time: both ends of the range first, then the midpoint of the
    bracket [largest force recovered, smallest force not recovered], rounded to 0.1 N, until the bracket is no
    wider than the resolution (the rule of ``scenarios.max_push``'s side-by-side searches).

    Attributes:
        spec: the search.
        trials: the forces tried, the two ends first.
        low: largest force recovered so far [N].
        high: smallest force not recovered above ``low`` [N] (None: the range's end was recovered).
        outstanding: trials submitted and not back.
        wall_time_s: worker time of its trials [s].
        failed: a trial raised (the search ends with what it has).
    """

    spec: SearchSpec
    trials: list[Trial] = field(default_factory=list)
    low: float = 0.0
    high: float | None = None
    outstanding: int = 0
    wall_time_s: float = 0.0
    failed: bool = False

    def __post_init__(self) -> None:
        self.high = self.spec.max_force_N

    def start(self) -> list[float]:
        """The first two forces: both ends of the range [N]."""
        return [0.0, self.spec.max_force_N]

    def record(self, trial: Trial, wall_time_s: float) -> None:
        """Take the verdict of one trial."""
        self.trials.append(trial)
        self.wall_time_s += wall_time_s
        if len(self.trials) < 2:
            return
        if len(self.trials) == 2:
            self.trials.sort(key=lambda t: t.force_N)
            zero, top = self.trials
            if not zero.recovered:
                self.low, self.high = 0.0, 0.0
            elif top.recovered:
                self.low, self.high = self.spec.max_force_N, None
            return
        if trial.recovered:
            self.low = trial.force_N
        else:
            self.high = trial.force_N

    def next_force(self) -> float | None:
        """The next force to try [N], or None when the bracket is narrow enough (or the ends are not back)."""
        if self.failed or len(self.trials) < 2 or self.outstanding or self.high is None:
            return None
        if self.high - self.low <= self.spec.resolution_N:
            return None
        force = round((self.low + self.high) / 2.0, 1)
        return force if self.low < force < self.high else None

    @property
    def finished(self) -> bool:
        if self.failed:
            return not self.outstanding
        return len(self.trials) >= 2 and not self.outstanding and self.next_force() is None

    @property
    def expected_runs(self) -> int:
        """Trials the search needs (exact once finished)."""
        if self.finished:
            return len(self.trials)
        return 2 + math.ceil(math.log2(self.spec.max_force_N / self.spec.resolution_N))

    def result(self, mass_kg: float | None) -> MaxPushResult:
        return MaxPushResult(self.spec.query(), self.low, list(self.trials), fallen_above_N=self.high,
                             mass_kg=mass_kg)


@dataclass
class GateOutcome:
    """A gate run: every check judged, and what ran.

    Attributes:
        checks: the checks, in the file's order.
        searches: every search run, each once.
        runs: every closed-loop run, each once.
        wall_time_s: wall time of the gate [s].
        interrupted: a stop request ended it before every check could be judged.
    """

    checks: list[CheckOutcome]
    searches: list[MaxPushResult]
    runs: list[ScenarioRun]
    wall_time_s: float
    interrupted: bool

    @property
    def passed(self) -> bool:
        """Every check passed."""
        return not self.interrupted and all(check.passed for check in self.checks)

    def count(self, status: CheckStatus) -> int:
        return sum(check.status is status for check in self.checks)


class _Scheduler:
    """The queue of trials and runs, what is out on the workers, and what came back."""

    def __init__(self, config: GateConfig, trial: TrialRunner, scenario: ScenarioRunner, mass_kg: float | None):
        self.config, self.trial, self.scenario, self.mass_kg = config, trial, scenario, mass_kg
        self.searches = {spec: Bisection(spec) for spec in config.searches()}
        self.trial_queue: deque[tuple[SearchSpec, float]] = deque(
            (spec, force) for spec, search in self.searches.items() for force in search.start())
        self.run_queue: deque[Experiment] = deque(config.experiments())
        self.runs: dict[Experiment, ScenarioRun] = {}
        self.run_wall_s: dict[Experiment, float] = {}
        self.out: dict[Future, tuple[SearchSpec, float] | Experiment] = {}
        self.errors: dict[SearchSpec | Experiment, tuple[str, str]] = {}
        self.done = 0
        self.judged: dict[str, CheckOutcome] = {}

    def submit(self, pool: Executor, capacity: int) -> None:
        """Hand out work while a worker is free: trials before runs (searches are the longest chains)."""
        while len(self.out) < capacity and (self.trial_queue or self.run_queue):
            if self.trial_queue:
                spec, force = self.trial_queue.popleft()
                self.searches[spec].outstanding += 1
                future = pool.submit(timed, self.trial, spec.query(), force)
                self.out[future] = (spec, force)
            else:
                experiment = self.run_queue.popleft()
                self.out[pool.submit(timed, self.scenario, experiment)] = experiment

    def _failed(self, task: tuple[SearchSpec, float] | Experiment, error: BaseException) -> None:
        """Keep the error of a trial or run (its one-line message and traceback); its search stops."""
        if isinstance(task, Experiment):
            key, what = task, f"the {task.scenario} run"
        else:
            key, what = task[0], f"the {task[1]:g} N trial of {task[0].label}"
            self.searches[task[0]].outstanding -= 1
            self.searches[task[0]].failed = True
        first_line = (str(error).strip().splitlines() or [""])[0]
        detail = "".join(traceback.format_exception(error))
        self.errors.setdefault(key, (f"{type(error).__name__} in {what}: {first_line}", detail))

    def collect(self, futures: set[Future]) -> None:
        for future in futures:
            task = self.out.pop(future)
            self.done += 1
            error = future.exception()
            if error is not None:
                self._failed(task, error)
                continue
            value, wall_time_s = future.result()
            if isinstance(task, Experiment):
                self.runs[task], self.run_wall_s[task] = value, wall_time_s
                continue
            search = self.searches[task[0]]
            search.outstanding -= 1
            search.record(value, wall_time_s)
            force = search.next_force()
            if force is not None:
                self.trial_queue.append((task[0], force))

    def fraction(self) -> float:
        expected = sum(s.expected_runs for s in self.searches.values()) + len(self.config.experiments())
        return min(1.0, self.done / max(1, expected))

    def finished_searches(self) -> dict[SearchSpec, MaxPushResult]:
        return {spec: s.result(self.mass_kg) for spec, s in self.searches.items() if s.finished}

    def judge(self, check: Check) -> CheckOutcome:
        wall = sum(self.searches[spec].wall_time_s for spec in check_searches(check))
        wall += sum(self.run_wall_s.get(experiment, 0.0) for experiment in check_experiments(check))
        return evaluate_check(check, self.finished_searches(), self.runs, wall, self.errors)

    def newly_judged(self) -> list[CheckOutcome]:
        """The checks whose searches and runs have all finished since the last call, judged."""
        finished = {spec for spec, s in self.searches.items() if s.finished}
        new = []
        for check in self.config.checks:
            ready = all(spec in finished for spec in check_searches(check)) and all(
                experiment in self.runs or experiment in self.errors for experiment in check_experiments(check))
            if ready and check.name not in self.judged:
                self.judged[check.name] = self.judge(check)
                new.append(self.judged[check.name])
        return new


@contextlib.contextmanager
def _pool(executor: Executor | None, processes: int) -> Iterator[Executor]:
    if executor is not None:
        yield executor
        return
    with trial_pool(processes) as pool:
        yield pool


def run_gate(
    config: GateConfig,
    *,
    trial: TrialRunner = push_trial,
    scenario: ScenarioRunner = scenario_run,
    processes: int = 2,
    mass_kg: float | None = None,
    executor: Executor | None = None,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
    on_check: Callable[[CheckOutcome], None] | None = None,
) -> GateOutcome:
    """Run every search and run of ``config`` once, on ``processes`` workers, and judge every check.

    Args:
        config: the gate.
        trial: runs one push of a search (module-level for process pools).
        scenario: runs one closed-loop experiment of a ``recovered`` check.
        processes: worker processes (the cores to use).
        mass_kg: the robot's mass, for velocity changes [kg].
        executor: where the work runs (default: a pool of ``processes`` fresh-per-task processes).
        progress: called with the estimated completed fraction after every trial or run.
        stop_requested: checked while the workers run; once True no more work is handed out, the work out is
            waited for, and the checks still missing something are ``not run``.
        on_check: called with each check as soon as it is judged.
    """
    if processes < 1:
        raise ConfigError(f"processes must be >= 1, got {processes!r}")
    start = time.perf_counter()
    stop = stop_requested or (lambda: False)
    report = progress or (lambda fraction: None)
    tell = on_check or (lambda outcome: None)
    scheduler = _Scheduler(config, trial, scenario, mass_kg)
    with _pool(executor, processes) as pool:
        while True:
            if not stop():
                scheduler.submit(pool, processes)
            if not scheduler.out:
                break
            done, _ = wait(set(scheduler.out), timeout=POLL_INTERVAL_S, return_when=FIRST_COMPLETED)
            scheduler.collect(done)
            if done:
                report(scheduler.fraction())
            for outcome in scheduler.newly_judged():
                tell(outcome)
    checks = [scheduler.judged.get(check.name) or scheduler.judge(check) for check in config.checks]
    interrupted = any(check.status is CheckStatus.NOT_RUN for check in checks)
    searches = [search.result(mass_kg) for search in scheduler.searches.values()]
    runs = [scheduler.runs[e] for e in config.experiments() if e in scheduler.runs]
    return GateOutcome(checks, searches, runs, time.perf_counter() - start, interrupted)
