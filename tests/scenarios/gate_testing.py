"""Fakes of the gate's runners: a synthetic robot whose max push is a known threshold per search, and scenario
verdicts by name. Module-level, so that process pools can run them."""

from __future__ import annotations

from planner import Strategies
from scenarios.experiment import Experiment
from scenarios.gate import ScenarioRun
from scenarios.max_push import MaxPushQuery, Trial
from scenarios.result import Verdict

ALL = Strategies().label
THRESHOLDS_N = {
    ("nmpc", "ankle", 0.0): 143.0,
    ("nmpc", "ankle,hip", 0.0): 135.0,
    ("nmpc", ALL, 0.0): 201.0,
    ("nmpc", ALL, 270.0): 57.0,
    ("lip", None, 0.0): 188.0,
}
"""Largest force each synthetic search recovers [N] (any other search: 100 N)."""
VERDICTS = {"stairs": Verdict.RECOVERED, "passage": Verdict.RECOVERED, "walk": Verdict.FELL}
"""Verdict of each fake closed-loop run (any other scenario: not_recovered)."""


def threshold_of(query: MaxPushQuery) -> float:
    return THRESHOLDS_N.get((query.planner, query.strategies_label, query.direction_deg), 100.0)


def fake_trial(query: MaxPushQuery, force_N: float) -> Trial:
    """The synthetic robot: recovers every push up to its threshold."""
    recovered = force_N <= threshold_of(query)
    return Trial(force_N, Verdict.RECOVERED if recovered else Verdict.FELL, "synthetic")


def fake_scenario(experiment: Experiment) -> ScenarioRun:
    verdict = VERDICTS.get(experiment.scenario, Verdict.NOT_RECOVERED)
    return ScenarioRun(experiment, verdict, f"synthetic {verdict.value}", 1.0)
