"""Step timing in the closed loop (NMPC 10 Hz + whole-body QP 1 kHz in MuJoCo): a lateral push that the paper's
fixed timing does not survive is recovered by shortening the step in progress."""

from __future__ import annotations

import numpy as np
import pytest

from planner import Strategies
from scenarios import Experiment, PushSide, Verdict, run_experiment
from sim.push import Push

OUTWARD_PUSH = Push(force_N=100.0, direction_deg=270.0, time_s=2.4, duration_s=0.1)
"""100 N to the right at 2.4 s, standing on the left foot: toward the swing foot (outward), 0.32 m/s. Measured:
fixed timing falls at 3.19 s (its limit is 56.2 N), timing recovers (its limit is 175.0 N, 2026-12-24)."""
NOMINAL_TOUCHDOWN_S = 3.0
"""Scheduled touch-down of the step in progress at the push (step 2: 2.2-3.0 s) [s]."""


STRONG_OUTWARD_PUSH = Push(force_N=168.8, direction_deg=270.0, time_s=2.4, duration_s=0.1)
"""168.8 N outward, 0.55 m/s. Measured: with the search triggered only by the DCM's distance from the plan
(698723d) the default strategies fall at 4.13 s; the DCM is 13 mm off the plan at the first update after the
recovery step, under the 15 mm trigger, so the step that needs retiming is not searched (docs/tuning.md, "Ninth
pass"). Searching the step after a retimed one recovers it (the search's limit is 175.0 N)."""


def _run(strategies: str, push: Push = OUTWARD_PUSH):
    return run_experiment(Experiment("push", strategies=Strategies.from_names(strategies), push=push))


@pytest.mark.slow
def test_an_outward_push_fixed_timing_does_not_survive_is_recovered_with_timing():
    fixed, timed = _run("ankle,hip,step,height"), _run("ankle,hip,step,height,timing")
    assert fixed.push.side is PushSide.OUTWARD and timed.push.side is PushSide.OUTWARD
    assert fixed.verdict is Verdict.FELL, fixed.verdict_reason
    assert timed.verdict is Verdict.RECOVERED, timed.verdict_reason
    series = timed.nmpc.series
    after = (series.t > OUTWARD_PUSH.time_s) & (series.t < NOMINAL_TOUCHDOWN_S)
    assert series.timing_searched[after].any()
    assert series.touchdown_time[after].min() < NOMINAL_TOUCHDOWN_S - 0.2  # measured: touch-down at 2.6 s
    assert not np.isin(fixed.nmpc.series.touchdown_time, [2.6]).any()  # fixed timing keeps the schedule


@pytest.mark.slow
def test_the_step_after_the_recovery_step_is_searched_and_the_strong_outward_push_recovered():
    result = _run("ankle,hip,step,height,timing", STRONG_OUTWARD_PUSH)
    assert result.verdict is Verdict.RECOVERED, result.verdict_reason
    series = result.nmpc.series
    first_touchdown = series.touchdown_time[series.t > STRONG_OUTWARD_PUSH.time_s][0]
    assert first_touchdown < NOMINAL_TOUCHDOWN_S - 0.2  # the recovery step lands early: measured 2.6 s
    next_step = (series.t >= first_touchdown - 1e-9) & (series.t < first_touchdown + 0.5)
    assert next_step.sum() == 5 and series.timing_searched[next_step].all()
