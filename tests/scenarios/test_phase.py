"""Pushes at a phase of the step and as a velocity change, converted exactly, for both planners' timelines."""

from __future__ import annotations

import pytest

from scenarios.config import ClosedLoopConfig
from scenarios.errors import ConfigError
from scenarios.experiment import Experiment, resolve
from scenarios.phase import force_for_delta_v, push_phase, time_at_phase
from scenarios.registry import SCENARIOS
from sim.push import Push

PUSH = SCENARIOS["push"]
CONFIG = ClosedLoopConfig()
WEIGHT_N, MASS_KG = 302.68, 30.854


def test_phase_and_time_convert_both_ways_on_the_nmpc_timeline():
    """The NMPC's step 2 runs from 2.2 s (its double support until 2.36 s) to 3.0 s: 2.4 s is phase 0.25."""
    assert push_phase(PUSH, "nmpc", CONFIG, 2.4) == pytest.approx(0.25)
    for phase, time in ((0.0, 2.2), (0.25, 2.4), (0.5, 2.6), (0.75, 2.8)):
        assert time_at_phase(PUSH, "nmpc", CONFIG, phase) == pytest.approx(time)
        assert push_phase(PUSH, "nmpc", CONFIG, time) == pytest.approx(phase)
    assert push_phase(PUSH, "nmpc", CONFIG, 0.3) is None  # before stepping starts


def test_the_lip_baseline_is_pushed_at_its_own_phase():
    """The LIP lifts its feet at 0.6 + 0.8 k s after a 0.16 s double support: its step in progress at 2.4 s
    started at 2.04 s, so the same 2.4 s is 0.45 of its step (the diagnosis: 0.2 s into its swing)."""
    assert push_phase(PUSH, "lip", CONFIG, 2.4) == pytest.approx(0.45)
    assert time_at_phase(PUSH, "lip", CONFIG, 0.25) == pytest.approx(2.24)


def test_experiments_take_phase_and_velocity_change():
    resolved = resolve(Experiment("push", push_phase=0.5, push_delta_v_mps=0.5), WEIGHT_N, MASS_KG)
    assert resolved.push.time_s == pytest.approx(2.6)
    assert resolved.push.force_N == pytest.approx(MASS_KG * 0.5 / 0.1)  # m dv / T
    assert resolved.push.force_N == pytest.approx(force_for_delta_v(0.5, 0.1, MASS_KG))
    lip = resolve(Experiment("push", planner="lip", push_phase=0.5), WEIGHT_N, MASS_KG)
    assert lip.push.time_s == pytest.approx(2.44)
    with pytest.raises(ConfigError, match="stepping scenarios"):
        resolve(Experiment("stand", push_phase=0.5, push=Push(10.0, 0.0, 1.0, 0.1)), WEIGHT_N, MASS_KG)
    with pytest.raises(ConfigError, match="in \\[0, 1\\)"):
        resolve(Experiment("push", push_phase=1.0), WEIGHT_N, MASS_KG)
    with pytest.raises(ConfigError, match="mass"):
        resolve(Experiment("push", push_delta_v_mps=0.5), WEIGHT_N)
