"""The 100 Hz series of a run (sim/series.py through scenarios.run.run_loop): the momentum chain is sampled only
when asked for, and leaving it out changes no other sample."""

from __future__ import annotations

import numpy as np

from controller.standing_reference import StandingReference
from scenarios.run import build_loop, run_loop
from sim.momentum import MOMENTUM_FIELDS
from sim.series import LoopSeries

DURATION_S = 0.1
"""Simulated time of each run [s]: 10 samples at 100 Hz."""


def _series(sample_momentum: bool) -> LoopSeries:
    setup = build_loop()
    source = StandingReference(setup.initial.com, setup.initial.soles)
    run, _ = run_loop(setup, source, DURATION_S, sample_momentum=sample_momentum)
    assert run.series is not None
    return run.series


def test_the_momentum_chain_is_sampled_only_when_asked_for_and_nothing_else_changes():
    full, light = _series(True), _series(False)
    assert full.t.size == light.t.size == round(DURATION_S * 100)
    for name in MOMENTUM_FIELDS:
        assert getattr(full, name).shape[0] == full.t.size, name
        assert getattr(light, name).shape[0] == 0, name
    for name in LoopSeries.__dataclass_fields__:
        if name not in MOMENTUM_FIELDS:
            np.testing.assert_array_equal(getattr(full, name), getattr(light, name), err_msg=name)
