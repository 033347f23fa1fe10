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


def _run(strategies: str):
    return run_experiment(Experiment("push", strategies=Strategies.from_names(strategies), push=OUTWARD_PUSH))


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
