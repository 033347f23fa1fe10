"""From parsed options and a ``--config`` file to the experiment that will run: nothing is guessed.

The command line overrides the file, the file overrides the scenario's defaults. Each push option changes one
field of the scenario's push; ``--push-force 0`` means no push.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Literal

from cli.config_file import ScenarioConfig, load_scenario_config
from planner import Strategies
from scenarios.errors import ConfigError
from scenarios.experiment import SCENARIO_PUSH, Experiment
from scenarios.max_push import MaxPushQuery
from scenarios.registry import PUSH_TEST_DURATION_S, PUSH_TEST_TIME_S, Scenario
from sim.push import Push


@dataclass(frozen=True)
class _Given:
    """A value from the command line or the file, with the name to report it by."""

    value: object
    name: str


def _pick(cli_value: object, cli_name: str, file_value: object, file_name: str) -> _Given | None:
    if cli_value is not None:
        return _Given(cli_value, cli_name)
    if file_value is not None:
        return _Given(file_value, f"{file_name} (--config)")
    return None


def _value(given: _Given | None) -> object:
    return None if given is None else given.value


def compose_push(spec: Scenario, force: _Given | None, direction: _Given | None, time: _Given | None,
                 duration: _Given | None) -> Push | None | Literal["scenario"]:
    """The push the options ask for: the scenario's, changed field by field; None for ``--push-force 0``."""
    given = [item for item in (force, direction, time, duration) if item is not None]
    if not given:
        return SCENARIO_PUSH
    if force is not None and force.value == 0.0:
        others = [item.name for item in (direction, time, duration) if item is not None]
        if others:
            raise ConfigError(f"{', '.join(others)} has no effect: {force.name} 0 means no push")
        return None
    base = spec.push
    if base is None:
        if force is None:
            raise ConfigError(f"scenario {spec.name!r} has no push to change: give --push-force to push, "
                              f"({', '.join(item.name for item in given)} given)")
        base = Push(float(force.value), 0.0, PUSH_TEST_TIME_S, PUSH_TEST_DURATION_S)  # type: ignore[arg-type]
    return Push(
        float(force.value) if force is not None else base.force_N,  # type: ignore[arg-type]
        float(direction.value) if direction is not None else base.direction_deg,  # type: ignore[arg-type]
        float(time.value) if time is not None else base.time_s,  # type: ignore[arg-type]
        float(duration.value) if duration is not None else base.duration_s,  # type: ignore[arg-type]
    )


def read_config(args: argparse.Namespace) -> ScenarioConfig:
    """The ``--config`` file of the command (an empty configuration without one)."""
    path = getattr(args, "config", None)
    return load_scenario_config(path) if path is not None else ScenarioConfig()


def _strategies(args: argparse.Namespace, config: ScenarioConfig, spec: Scenario) -> Strategies | None:
    if getattr(args, "strategies", None) is not None:
        return args.strategies
    section = config.strategies
    if section.empty:
        return None
    try:
        return Strategies.from_names(section.names(getattr(spec, "strategies", Strategies())))
    except ValueError as error:
        raise ConfigError(f"[strategies] (--config): {error}") from None


def closed_loop_experiment(args: argparse.Namespace, spec: Scenario, config: ScenarioConfig) -> Experiment:
    """The closed-loop experiment of the parsed options and the file."""
    if config.scenario is not None and config.scenario != spec.name:
        raise ConfigError(f"--config sets scenario {config.scenario!r} but the command runs {spec.name!r}")
    section = config.push
    dv, phase = getattr(args, "push_dv", None), getattr(args, "push_phase", None)
    force = _Given(1.0, "--push-dv") if dv is not None else None  # the force follows from dv when resolved
    push = compose_push(
        spec,
        force or _pick(args.push_force, "--push-force", section.force_N, "[push] force_N"),
        _pick(args.push_direction, "--push-direction", section.direction_deg, "[push] direction_deg"),
        _pick(args.push_time, "--push-time", section.time_s, "[push] time_s"),
        _pick(args.push_duration, "--push-duration", section.duration_s, "[push] duration_s"),
    )
    seed = _value(_pick(args.seed, "--seed", config.seed, "seed"))
    if phase is not None and push is None:
        raise ConfigError("--push-phase has no effect: --push-force 0 means no push")
    if phase is not None and push == SCENARIO_PUSH and spec.push is None:
        raise ConfigError(f"scenario {spec.name!r} has no push to change: give --push-force or --push-dv to push")
    return Experiment(
        scenario=spec.name,
        planner=_value(_pick(getattr(args, "planner", None), "--planner", config.planner, "planner")),  # type: ignore[arg-type]
        feet=_value(_pick(getattr(args, "feet", None), "--feet", config.feet, "feet")),  # type: ignore[arg-type]
        strategies=_strategies(args, config, spec),
        duration_s=_value(_pick(args.duration, "--duration", config.duration_s, "duration_s")),  # type: ignore[arg-type]
        push=push,
        seed=0 if seed is None else int(seed),  # type: ignore[arg-type]
        step_period_s=config.gait.step_period_s,
        step_length_m=config.gait.step_length_m,
        weights_preset=config.weights.preset,
        push_phase=phase,
        push_delta_v_mps=dv,
        nmpc_solver=_value(_pick(getattr(args, "nmpc_solver", None), "--nmpc-solver", config.solvers.nmpc,
                                 "[solvers] nmpc")),  # type: ignore[arg-type]
        wbc_solver=_value(_pick(getattr(args, "wbc_solver", None), "--wbc-solver", config.solvers.whole_body,
                                "[solvers] whole_body")),  # type: ignore[arg-type]
    )


def max_push_queries(args: argparse.Namespace) -> list[MaxPushQuery]:
    """One search per direction of ``--push-direction``."""
    feet = args.feet or "finite"
    planner = args.planner or "nmpc"
    if planner == "lip" and args.strategies is not None:
        raise ConfigError("--strategies applies to the NMPC only, not to --planner lip")
    if planner == "lip" and args.nmpc_solver is not None:
        raise ConfigError("--nmpc-solver applies to the NMPC only, not to --planner lip")
    return [
        MaxPushQuery(
            direction_deg=direction, strategies=args.strategies, feet=feet, planner=planner,
            push_time_s=PUSH_TEST_TIME_S if args.push_time is None else args.push_time,
            push_duration_s=PUSH_TEST_DURATION_S if args.push_duration is None else args.push_duration,
            scenario=args.scenario or ("point-feet" if feet == "point" else "push"), seed=args.seed or 0,
            push_phase=args.push_phase, nmpc_solver=args.nmpc_solver, wbc_solver=args.wbc_solver,
        )
        for direction in (args.push_direction or [0.0])
    ]
