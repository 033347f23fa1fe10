"""Experiments above the planner, the controller and the simulation: the scenario registry, the NMPC-to-controller
bridge, closed-loop runs and their verdicts, the max-push search and the paper's IPF simulations.

Run one with :func:`run_experiment` (``Experiment("push")``); the command line is ``run_sim.py``.
"""

from scenarios.config import CLOSED_LOOP_PRESETS, ClosedLoopConfig, HipAlone, RecoveryCriteria
from scenarios.errors import ConfigError
from scenarios.experiment import Experiment, ResolvedExperiment, resolve
from scenarios.registry import DEFAULT_PUSH, DEFAULT_SCENARIO, SCENARIOS, Scenario, StandingScenario, SteppingScenario
from scenarios.result import AppliedPush, PushSide, RunResult, Verdict
from scenarios.run import build_loop, run_experiment, run_loop

__all__ = [
    "AppliedPush",
    "CLOSED_LOOP_PRESETS",
    "ClosedLoopConfig",
    "ConfigError",
    "DEFAULT_PUSH",
    "DEFAULT_SCENARIO",
    "Experiment",
    "HipAlone",
    "PushSide",
    "RecoveryCriteria",
    "ResolvedExperiment",
    "RunResult",
    "SCENARIOS",
    "Scenario",
    "StandingScenario",
    "SteppingScenario",
    "Verdict",
    "build_loop",
    "resolve",
    "run_experiment",
    "run_loop",
]
