"""Pushes given as the benchmark literature gives them: at a phase of the step, with a velocity change.

A step starts with its double support and ends at the next touch-down; the phase of a time is the fraction of the
step in progress that has passed (0 = the start of its double support). The two reference sources time their
steps differently: the NMPC's step j starts at ``stepping_start_time_s + j T`` with its double support; the LIP
baseline lifts its first foot at ``initial_standing`` and its double supports precede each lift-off. A phase is
therefore converted with the timeline of the planner that will run.
"""

from __future__ import annotations

import math

from scenarios.config import ClosedLoopConfig
from scenarios.errors import ConfigError
from scenarios.registry import PUSH_TEST_TIME_S, SteppingScenario
from scenarios.sources import LIP_POINT_FEET_GAIT

_TIME_TOLERANCE_S = 1e-9
"""Round-off tolerance on times [s]."""


def _timeline(spec: SteppingScenario, planner: str, config: ClosedLoopConfig) -> tuple[float, float]:
    """(start of step 0, period) of the planner's steps [s]."""
    if planner == "lip":
        from controller.config import GaitConfig

        gait = LIP_POINT_FEET_GAIT if spec.feet == "point" else GaitConfig(step_period=spec.step_period)
        return gait.initial_standing - gait.double_support_fraction * gait.step_period, gait.step_period
    return config.stepping_start_time_s, spec.step_period


def step_at(spec: SteppingScenario, planner: str, config: ClosedLoopConfig, time_s: float) -> tuple[int, float]:
    """(index, start time [s]) of the step in progress at ``time_s`` (nominal timing)."""
    start, period = _timeline(spec, planner, config)
    index = max(math.floor((time_s - start) / period + _TIME_TOLERANCE_S), 0)
    return index, start + index * period


def push_phase(spec: SteppingScenario, planner: str, config: ClosedLoopConfig, time_s: float) -> float | None:
    """The phase in [0, 1) of the step in progress at ``time_s``; None before stepping starts."""
    start, period = _timeline(spec, planner, config)
    if time_s < start - _TIME_TOLERANCE_S:
        return None
    _, step_start = step_at(spec, planner, config, time_s)
    return min(max((time_s - step_start) / period, 0.0), 1.0 - _TIME_TOLERANCE_S)


def time_at_phase(spec: SteppingScenario, planner: str, config: ClosedLoopConfig, phase: float,
                  reference_time_s: float = PUSH_TEST_TIME_S) -> float:
    """The time [s] at ``phase`` of the step in progress at ``reference_time_s`` (default: the paper's push
    time, 2.4 s)."""
    if not (math.isfinite(phase) and 0.0 <= phase < 1.0):
        raise ConfigError(f"push phase must be in [0, 1), got {phase!r}")
    _, start = step_at(spec, planner, config, reference_time_s)
    return start + phase * _timeline(spec, planner, config)[1]


def force_for_delta_v(delta_v_mps: float, duration_s: float, mass_kg: float) -> float:
    """The force [N] that changes the velocity of ``mass_kg`` by ``delta_v_mps`` in ``duration_s``: m dv / T."""
    if not (math.isfinite(delta_v_mps) and delta_v_mps >= 0.0):
        raise ConfigError(f"push velocity change must be >= 0 m/s, got {delta_v_mps!r}")
    return mass_kg * delta_v_mps / duration_s
