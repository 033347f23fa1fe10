"""The 100 Hz series of a run (sim/series.py through scenarios.run.run_loop): the momentum chain is sampled only
when asked for, and leaving it out changes no other sample; a run whose series are not kept samples the time and
the CoM alone, the same numbers, and its verdict is the same."""

from __future__ import annotations

import numpy as np
import pytest

from controller.standing_reference import StandingReference
from scenarios import Experiment, run_experiment
from scenarios.run import build_loop, run_loop
from sim.momentum import MOMENTUM_FIELDS
from sim.push import PushSchedule
from sim.scene import load_model
from sim.series import LoopSeries, SeriesObserver

DURATION_S = 0.1
"""Simulated time of each run [s]: 10 samples at 100 Hz."""


def _series(sample_momentum: bool, full_series: bool = True) -> LoopSeries:
    setup = build_loop()
    source = StandingReference(setup.initial.com, setup.initial.soles)
    run, _ = run_loop(setup, source, DURATION_S, sample_momentum=sample_momentum, full_series=full_series)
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


def test_a_series_for_the_verdict_alone_samples_the_time_and_the_com_and_nothing_else():
    full, verdict = _series(False), _series(True, full_series=False)  # the momentum chain goes with the rest
    np.testing.assert_array_equal(verdict.t, full.t)
    np.testing.assert_array_equal(verdict.com, full.com)
    assert full.t.size == round(DURATION_S * 100)
    for name in LoopSeries.__dataclass_fields__:
        if name not in ("t", "com"):
            assert getattr(verdict, name).shape[0] == 0, name
    with pytest.raises(ValueError, match="verdict_only"):
        SeriesObserver(PushSchedule(load_model()), 9.81, sample_momentum=True, verdict_only=True)


def test_a_run_whose_series_are_not_kept_has_the_same_verdict_and_final_speed():
    kept, dropped = (run_experiment(Experiment("push", push=None, duration_s=1.5, record_series=record))
                     for record in (True, False))
    assert dropped.loop.series is None and kept.loop.series is not None
    assert (dropped.verdict, dropped.verdict_reason, dropped.final_com_speed_mps) == (
        kept.verdict, kept.verdict_reason, kept.final_com_speed_mps)
    assert kept.final_com_speed_mps is not None
