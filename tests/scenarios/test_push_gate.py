"""CI gate on push recovery: the largest forward push recovered with all strategies must not fall below the
threshold kept in ``tests/push_gate.toml``, and the paper's strategy ladder (IV-B1) must be ordered.

Each search runs the closed loop (NMPC at 10 Hz + whole-body QP at 1 kHz in MuJoCo) for every force tried,
spread over two worker processes.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from planner import Strategies
from scenarios.max_push import DEFAULT_RESOLUTION, MaxPushQuery, push_trial, sweep_max_push

GATE = tomllib.loads((Path(__file__).with_name("push_gate.toml")).read_text())["gate"]


def query(strategies: str) -> MaxPushQuery:
    return MaxPushQuery(
        direction_deg=float(GATE["direction_deg"]),
        strategies=Strategies.from_names(strategies),
        feet=GATE["feet"],
        planner="nmpc",
        push_time_s=float(GATE["push_time_s"]),
        push_duration_s=float(GATE["push_duration_s"]),
    )


@pytest.fixture(scope="module")
def ladder():
    names = GATE["ladder"]
    results = sweep_max_push([query(strategies) for strategies in names], push_trial, processes=2)
    return dict(zip(names, results))


pytestmark = pytest.mark.gate


def test_max_forward_push_with_all_strategies_meets_the_gate(ladder):
    result = ladder[GATE["strategies"]]
    tried = ", ".join(f"{force:g} N {'recovered' if ok else 'fell'}" for force, ok in result.tried)
    assert result.max_push_N >= GATE["min_max_push_N"], (
        f"max recoverable push {result.max_push_N:g} N is below the gate {GATE['min_max_push_N']:g} N ({tried})"
    )


def test_strategy_ladder_is_ordered(ladder):
    """Each rung recovers at least what the rung below it does, to the search resolution: two searches whose true
    limits are equal can end one bisection step apart (measured: {ankle} 143.8 N, {ankle, hip} 140.7 N). The full
    set must beat {ankle} by more than that."""
    figures = [ladder[strategies].max_push_N for strategies in GATE["ladder"]]
    ladder_text = dict(zip(GATE["ladder"], figures))
    for lower, upper in zip(figures, figures[1:]):
        assert upper >= lower - DEFAULT_RESOLUTION, f"ladder {ladder_text} is not ordered"
    assert figures[-1] > figures[0] + DEFAULT_RESOLUTION, f"all strategies add nothing over the first: {ladder_text}"
