"""What a command does: a closed-loop run, an IPF simulation or a max-push search, each planned (and checked)
before it starts, run, written and summarised."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from cli.options import search_range
from cli.outputs import OutputPlan, atomic_path, plan_outputs, write_json
from cli.requests import closed_loop_experiment, max_push_queries, read_config
from cli.summary import max_push_summary, run_summary
from scenarios.errors import ConfigError
from scenarios.experiment import Experiment
from scenarios.max_push import MaxPushQuery, MaxPushResult, SearchRange, push_trial, sweep_max_push, with_mass
from scenarios.registry import SCENARIOS, StandingScenario, SteppingScenario
from scenarios.result import RunResult
from scenarios.run import resolve_for_robot, robot_facts, run_experiment

Files = list[tuple[str, Path]]


class Job(Protocol):
    """One command, ready to run."""

    label: str

    def run(self, progress: Callable[[float], None], stop: Callable[[], bool]) -> Any: ...

    def write(self, outcome: Any) -> Files: ...

    def summary(self, outcome: Any, files: Files) -> str: ...

    def interrupted(self, outcome: Any) -> bool: ...

    # optional: ``exit_status(outcome) -> int``, the status of a job that ran to the end (default 0)


@dataclass
class ClosedLoopJob:
    """A closed-loop run (stepping or standing)."""

    experiment: Experiment
    plan: OutputPlan
    command_line: str
    label: str = "run"

    def run(self, progress: Callable[[float], None], stop: Callable[[], bool]) -> RunResult:
        return run_experiment(self.experiment, progress=progress, stop_requested=stop, command_line=self.command_line)

    def write(self, result: RunResult) -> Files:
        files: Files = []
        plan = self.plan
        if plan.json is not None:
            files.append(("figures", write_json(plan.json, result.to_json())))
        if plan.recording is None and plan.plot is None and plan.video is None and not plan.viewer:
            return files
        from sim.scene import load_model

        spec = SCENARIOS[result.scenario]
        model = load_model(feet=result.feet, terrain=spec.terrain if isinstance(spec, SteppingScenario) else None)
        if plan.recording is not None:
            from viz import record_closed_loop

            with atomic_path(plan.recording) as temporary:
                record_closed_loop(result, temporary, model)
            files.append(("recording", plan.recording))
        if plan.plot is not None:
            from viz import plot_closed_loop

            with atomic_path(plan.plot) as temporary:
                plot_closed_loop(result, temporary, model)
            files.append(("plot", plan.plot))
        files += self._replay(result, model)
        return files

    def _replay(self, result: RunResult, model: Any) -> Files:
        series = result.loop.series
        if series is None:
            return []
        files: Files = []
        if self.plan.video is not None:
            from cli.video import render_video

            with atomic_path(self.plan.video) as temporary:
                render_video(model, series.qpos, series.t, temporary)
            files.append(("video", self.plan.video))
        if self.plan.viewer:
            from cli.viewer import replay

            replay(model, series.t, series.qpos)
        return files

    def summary(self, result: RunResult, files: Files) -> str:
        return run_summary(result, files)

    def interrupted(self, result: RunResult) -> bool:
        return result.interrupted


@dataclass
class IpfJob:
    """An IPF simulation of the paper's Section IV-A."""

    name: str
    duration_s: float | None
    seed: int
    plan: OutputPlan
    label: str = "ipf"

    def run(self, progress: Callable[[float], None], stop: Callable[[], bool]) -> Any:
        from scenarios.ipf import run_ipf_scenario

        return run_ipf_scenario(self.name, duration_s=self.duration_s, seed=self.seed)

    def write(self, result: Any) -> Files:
        files: Files = []
        if self.plan.json is not None:
            files.append(("figures", write_json(self.plan.json, result.to_json())))
        if self.plan.recording is not None:
            from viz import record_ipf

            with atomic_path(self.plan.recording) as temporary:
                record_ipf(result, temporary)
            files.append(("recording", self.plan.recording))
        if self.plan.plot is not None:
            from viz import plot_ipf

            with atomic_path(self.plan.plot) as temporary:
                plot_ipf(result, temporary)
            files.append(("plot", self.plan.plot))
        return files

    def summary(self, result: Any, files: Files) -> str:
        from cli.summary import ipf_summary

        return ipf_summary(result, files)

    def interrupted(self, result: Any) -> bool:
        return False


@dataclass
class MaxPushOutcome:
    """The searches of a max-push command and how long they took."""

    results: list[MaxPushResult]
    wall_time_s: float
    interrupted: bool


@dataclass
class MaxPushJob:
    """A max-push search over one or more directions."""

    queries: list[MaxPushQuery]
    processes: int
    plan: OutputPlan
    search: SearchRange = field(default_factory=SearchRange)
    label: str = "max-push"

    def run(self, progress: Callable[[float], None], stop: Callable[[], bool]) -> MaxPushOutcome:
        start = time.perf_counter()
        results = sweep_max_push(self.queries, push_trial, processes=self.processes,
                                 max_force=self.search.max_force_N, resolution=self.search.resolution_N,
                                 progress=progress, stop_requested=stop)
        return MaxPushOutcome(with_mass(results, robot_facts().mass_kg), time.perf_counter() - start, stop())

    def write(self, outcome: MaxPushOutcome) -> Files:
        files: Files = []
        if self.plan.json is not None:
            document = {"scenario": "max-push", "interrupted": outcome.interrupted,
                        "wall_time_s": outcome.wall_time_s, "max_force_N": self.search.max_force_N,
                        "resolution_N": self.search.resolution_N,
                        "results": [r.to_json() for r in outcome.results]}
            files.append(("figures", write_json(self.plan.json, document)))
        if self.plan.plot is not None:
            from viz import plot_max_push

            with atomic_path(self.plan.plot) as temporary:
                plot_max_push(outcome.results, temporary)
            files.append(("plot", self.plan.plot))
        return files

    def summary(self, outcome: MaxPushOutcome, files: Files) -> str:
        return max_push_summary(outcome.results, files, outcome.wall_time_s, self.search)

    def interrupted(self, outcome: MaxPushOutcome) -> bool:
        return outcome.interrupted


def make_job(args: argparse.Namespace, command_line: str) -> Job:
    """The job of the parsed command, every option checked (ConfigError otherwise)."""
    if args.command == "gate":
        from cli.gate import gate_job

        return gate_job(args)
    if args.command == "push-map":
        from cli.push_map import push_map_job

        return push_map_job(args, command_line)
    if args.command == "max-push":
        queries = max_push_queries(args)
        search = search_range(args)
        for query in queries:  # refuse now what the search would refuse at its first run
            resolve_for_robot(query.experiment(search.max_force_N))
        return MaxPushJob(queries, args.processes or 2, plan_outputs(args, "max-push", recording=False), search)
    spec = SCENARIOS[args.command]
    if isinstance(spec, (SteppingScenario, StandingScenario)):
        experiment = closed_loop_experiment(args, spec, read_config(args))
        resolve_for_robot(experiment)  # refuse before the run starts
        return ClosedLoopJob(experiment, plan_outputs(args, spec.name), command_line, label=spec.name)
    if args.duration is not None and args.duration <= 0.0:
        raise ConfigError(f"--duration {args.duration!r} must be a positive time")
    return IpfJob(spec.name, args.duration, args.seed or 0, plan_outputs(args, spec.name), label=spec.name)
