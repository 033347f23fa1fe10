"""What a user asks for (an :class:`Experiment`), checked and completed before anything runs.

:func:`resolve` applies every option or refuses it with a :class:`~scenarios.errors.ConfigError` whose one-line
message names it: an option that does not apply to the scenario, a push that would not happen inside the run, a
force or a gait beyond the documented physical ranges. What it returns is exactly what will run.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Literal

from planner import Strategies
from scenarios.config import CLOSED_LOOP_PRESETS, FOOT_TYPE_FIELDS, ClosedLoopConfig
from scenarios.errors import ConfigError
from scenarios.registry import Scenario, StandingScenario, SteppingScenario, scenario
from sim.push import Push
from sim.scene import FEET_TYPES

PLANNERS = ("nmpc", "lip")
"""Reference generators of the stepping scenarios: the paper's NMPC, or the LIP/DCM stepping baseline."""
SCENARIO_PUSH: Literal["scenario"] = "scenario"
"""``Experiment.push`` value meaning the scenario's own push."""
MAX_PUSH_FORCE_WEIGHTS = 20.0
"""A push may be at most this many times the robot's weight (beyond it nothing but a blow-up is tested) [-]."""
MIN_STEP_PERIOD_S = 0.1
"""Shortest step period: the NMPC's sampling time (one update per step at least) [s]."""


@dataclass(frozen=True)
class Experiment:
    """One run, as asked for.

    Attributes:
        scenario: a name of ``scenarios.registry.SCENARIOS`` (stepping or standing).
        planner: ``nmpc`` or ``lip`` for stepping scenarios (None: ``nmpc``); standing scenarios take none.
        feet: ``finite`` or ``point`` (None: the scenario's).
        strategies: the NMPC's balance strategies (None: the scenario's); only with the NMPC.
        duration_s: simulated time [s] (None: the scenario's, extended to end the recovery time after its push).
        push: the push to apply, None for none, or ``"scenario"`` for the scenario's own.
        seed: seed of the small initial joint-velocity perturbation (0: none).
        step_period_s: step duration T [s] (None: the scenario's).
        step_length_m: forward step [m] (None: the scenario's).
        weights_preset: NMPC weights (``planner.WEIGHT_PRESETS``; None: the closed loop's).
        record_series: keep the 100 Hz and NMPC series in the result.
        push_phase: start the push at this phase in [0, 1) of the step in progress at the paper's push time
            (2.4 s), instead of at its own time (:mod:`scenarios.phase`; stepping scenarios).
        push_delta_v_mps: give the push the force that changes the robot's velocity by this much over its
            duration, m dv / T, instead of its own force [m/s].
        nmpc_solver: the QP back-end of the NMPC's SQP (``planner.config.QP_SOLVER_NAMES``; None: the closed
            loop's, DAQP); only with the NMPC.
        wbc_solver: the whole-body QP's back-end (``controller.config.WBC_QP_BACKENDS``; None: the closed loop's,
            DAQP).
    """

    scenario: str
    planner: str | None = None
    feet: str | None = None
    strategies: Strategies | None = None
    duration_s: float | None = None
    push: Push | None | Literal["scenario"] = SCENARIO_PUSH
    seed: int = 0
    step_period_s: float | None = None
    step_length_m: float | None = None
    weights_preset: str | None = None
    record_series: bool = True
    push_phase: float | None = None
    push_delta_v_mps: float | None = None
    nmpc_solver: str | None = None
    wbc_solver: str | None = None


@dataclass(frozen=True)
class ResolvedExperiment:
    """An experiment with every choice made, ready to run.

    Attributes:
        experiment: what was asked.
        spec: the scenario, with the gait overrides applied.
        planner: ``nmpc``, ``lip`` or ``standing``.
        feet: ``finite`` or ``point``.
        strategies: the NMPC's strategies, None without NMPC.
        duration_s: simulated time [s].
        push: the push to apply, or None.
        config: the closed-loop configuration.
        num_steps: steps scheduled (0 for standing).
    """

    experiment: Experiment
    spec: Scenario
    planner: str
    feet: str
    strategies: Strategies | None
    duration_s: float
    push: Push | None
    config: ClosedLoopConfig = field(default_factory=ClosedLoopConfig)
    num_steps: int = 0

    def solver_names(self) -> dict[str, str | None]:
        """The QP back-ends that run: ``{"nmpc": ..., "whole_body": ...}`` (``nmpc`` None without the NMPC)."""
        return {"nmpc": self.config.bridge.solver if self.planner == "nmpc" else None,
                "whole_body": self.config.wbc.solver.backend}


def _closed_loop_config(spec: SteppingScenario, feet: str, weights_preset: str | None) -> ClosedLoopConfig:
    config = CLOSED_LOOP_PRESETS[spec.preset]
    if feet != spec.feet:  # the NMPC of the other foot type (and what it adds where the hip holds alone)
        other = CLOSED_LOOP_PRESETS["point-feet" if feet == "point" else "finite-feet"]
        config = replace(config, **{name: getattr(other, name) for name in FOOT_TYPE_FIELDS})
    return config.with_weights(weights_preset) if weights_preset is not None else config


def _check_gait(spec: SteppingScenario, config: ClosedLoopConfig) -> None:
    if not (math.isfinite(spec.step_period) and spec.step_period >= MIN_STEP_PERIOD_S):
        raise ConfigError(f"step period {spec.step_period!r} s is shorter than the NMPC interval "
                          f"{MIN_STEP_PERIOD_S:g} s")
    low, high = config.nmpc.limits.step_x_range
    if not (math.isfinite(spec.step_length) and low <= spec.step_length <= high):
        raise ConfigError(f"step length {spec.step_length!r} m is outside the reach of a step, [{low:g}, {high:g}] m")


def _requested_push(experiment: Experiment, spec: Scenario, mass_kg: float | None,
                    phase_time: Callable[[float], float] | None) -> Push | None:
    """The push asked for: the scenario's or the experiment's, with the velocity change and the phase applied."""
    push = spec.push if experiment.push == SCENARIO_PUSH else experiment.push
    if push is None:
        if experiment.push_phase is not None or experiment.push_delta_v_mps is not None:
            raise ConfigError(f"a push phase or velocity change needs a push; scenario {spec.name!r} has none here")
        return None
    if experiment.push_delta_v_mps is not None:
        if mass_kg is None:
            raise ConfigError("a push velocity change needs the robot's mass")
        from scenarios.phase import force_for_delta_v

        push = replace(push, force_N=force_for_delta_v(experiment.push_delta_v_mps, push.duration_s, mass_kg))
    if experiment.push_phase is not None:
        if phase_time is None:
            raise ConfigError(f"--push-phase applies to stepping scenarios, not to {spec.name!r}")
        push = replace(push, time_s=phase_time(experiment.push_phase))
    return None if push.force_N == 0.0 else push


def _resolve_push(push: Push | None, spec: Scenario, duration: float | None, weight_N: float,
                  recovery_s: float) -> tuple[Push | None, float]:
    if duration is None:
        duration = spec.duration_s if push is None else max(spec.duration_s, push.end_s + recovery_s)
    if not (math.isfinite(duration) and duration > 0.0):
        raise ConfigError(f"duration {duration!r} s must be a positive time")
    if push is None:
        return None, duration
    if push.end_s > duration + 1e-9:
        raise ConfigError(f"the push from {push.time_s:g} s to {push.end_s:g} s does not fall inside the "
                          f"{duration:g} s run")
    if push.force_N > MAX_PUSH_FORCE_WEIGHTS * weight_N:
        raise ConfigError(f"push force {push.force_N:g} N is beyond {MAX_PUSH_FORCE_WEIGHTS:g} times the robot's "
                          f"weight ({MAX_PUSH_FORCE_WEIGHTS * weight_N:.0f} N)")
    return push, duration


def _stepping(experiment: Experiment, spec: SteppingScenario, feet: str, weight_N: float,
              mass_kg: float | None) -> ResolvedExperiment:
    planner = experiment.planner or "nmpc"
    if planner not in PLANNERS:
        raise ConfigError(f"unknown planner {planner!r}; choose one of {', '.join(PLANNERS)}")
    if planner == "lip" and not spec.lip_supported:
        raise ConfigError(f"the LIP baseline has no terrain model; scenario {spec.name!r} needs --planner nmpc")
    if planner == "lip" and (experiment.strategies is not None or experiment.weights_preset is not None):
        raise ConfigError("--strategies and [weights] apply to the NMPC only, not to --planner lip")
    if planner == "lip" and experiment.nmpc_solver is not None:
        raise ConfigError("--nmpc-solver ([solvers] nmpc) applies to the NMPC only, not to --planner lip")
    config = _closed_loop_config(spec, feet, experiment.weights_preset).with_solvers(experiment.nmpc_solver,
                                                                                       experiment.wbc_solver)
    overrides = {"feet": feet, "step_period": experiment.step_period_s, "step_length": experiment.step_length_m}
    spec = replace(spec, **{key: value for key, value in overrides.items() if value is not None})
    _check_gait(spec, config)
    from scenarios.phase import time_at_phase

    requested = _requested_push(experiment, spec, mass_kg, lambda phase: time_at_phase(spec, planner, config, phase))
    push, duration = _resolve_push(requested, spec, experiment.duration_s, weight_N,
                                   config.recovery.time_after_push_s)
    num_steps = math.ceil((duration - config.stepping_start_time_s) / spec.step_period) + 1
    strategies = (experiment.strategies or spec.strategies) if planner == "nmpc" else None
    return ResolvedExperiment(experiment, spec, planner, feet, strategies, duration, push,
                              config.for_strategies(strategies), num_steps)


def _standing(experiment: Experiment, spec: StandingScenario, feet: str, weight_N: float,
              mass_kg: float | None) -> ResolvedExperiment:
    given = {"--planner": experiment.planner, "--strategies": experiment.strategies,
             "step period": experiment.step_period_s, "step length": experiment.step_length_m,
             "[weights]": experiment.weights_preset, "--nmpc-solver ([solvers] nmpc)": experiment.nmpc_solver}
    for option, value in given.items():
        if value is not None:
            raise ConfigError(f"{option} does not apply to {spec.name!r}: it runs the whole-body QP alone")
    if feet != "finite":
        raise ConfigError(f"scenario {spec.name!r} stands on finite feet; point feet cannot stand still")
    push, duration = _resolve_push(_requested_push(experiment, spec, mass_kg, None), spec, experiment.duration_s,
                                   weight_N, ClosedLoopConfig().recovery.time_after_push_s)
    return ResolvedExperiment(experiment, spec, "standing", feet, None, duration, push,
                              ClosedLoopConfig().with_solvers(whole_body=experiment.wbc_solver).for_strategies(None))


def resolve(experiment: Experiment, weight_N: float, mass_kg: float | None = None) -> ResolvedExperiment:
    """Check ``experiment`` and make every choice, for a robot of weight ``weight_N`` [N] and mass ``mass_kg``
    [kg] (needed by a push given as a velocity change).

    Raises:
        ConfigError: one line naming what cannot run as asked.
    """
    spec = scenario(experiment.scenario)
    feet = experiment.feet or spec.feet
    if feet not in FEET_TYPES:
        raise ConfigError(f"unknown feet {feet!r}; choose one of {', '.join(FEET_TYPES)}")
    if not isinstance(experiment.seed, int) or isinstance(experiment.seed, bool):
        raise ConfigError(f"seed must be an integer, got {experiment.seed!r}")
    if isinstance(spec, SteppingScenario):
        return _stepping(experiment, spec, feet, weight_N, mass_kg)
    if isinstance(spec, StandingScenario):
        return _standing(experiment, spec, feet, weight_N, mass_kg)
    raise ConfigError(f"scenario {spec.name!r} is an IPF simulation: run it with scenarios.ipf.run_ipf_scenario")
