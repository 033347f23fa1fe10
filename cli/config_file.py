"""The ``--config`` TOML file: every key it accepts is applied, every other key is refused by name.

Schema (every key optional; a key not set keeps the command line's value, or the scenario's default; units in the
names; the command line overrides the file)::

    scenario = "step-in-place"   # str: a run_sim.py scenario name
    duration_s = 6.0             # float > 0 [s]
    seed = 0                     # int
    feet = "finite"              # "finite" | "point"
    planner = "nmpc"             # "nmpc" | "lip"

    [gait]
    step_period_s = 0.8          # float > 0 [s]
    step_length_m = 0.0          # float [m], forward displacement per step

    [push]
    force_N = 150.0              # float >= 0 [N] (0 = no push)
    direction_deg = 0.0          # float [deg], 0 = +x forward, 90 = +y left
    time_s = 2.4                 # float >= 0 [s]
    duration_s = 0.1             # float > 0 [s]

    [strategies]                 # the NMPC's; a strategy not set stays on
    ankle = true                 # bool
    hip = true                   # bool
    step = true                  # bool
    height = true                # bool

    [weights]
    preset = "finite-feet-dynamic"  # a planner.WEIGHT_PRESETS name

    [solvers]                    # the QP back-ends; one not set keeps the closed loop's
    nmpc = "quadprog"            # "quadprog" | "proxqp" | "daqp" (the NMPC's SQP; NMPC only)
    whole_body = "daqp"          # "daqp" | "proxqp"

Example files: ``configs/*.toml``. Unknown keys or sections and values of the wrong type or out of range raise a
:class:`~scenarios.errors.ConfigError` naming the key and what it must be.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from controller.config import WBC_QP_BACKENDS
from planner import WEIGHT_PRESETS, Strategies
from planner.config import QP_SOLVER_NAMES
from scenarios.errors import ConfigError
from scenarios.toml_file import load_toml
from scenarios.experiment import PLANNERS
from scenarios.registry import SCENARIOS
from sim.scene import FEET_TYPES

_TYPE_NAMES = {float: "a number (float)", int: "an integer", bool: "a boolean (true/false)", str: "a string"}


def _spec(kind: type, unit: str = "", *, check: str | None = None, choices: tuple[str, ...] = ()) -> Any:
    """A config field: absent (None) by default, with its expected type, unit and value check in the metadata."""
    return field(default=None, metadata={"type": kind, "unit": unit, "check": check, "choices": choices})


def _check_value(key: str, value: Any, meta: Mapping[str, Any]) -> Any:
    kind = meta["type"]
    unit = f" [{meta['unit']}]" if meta["unit"] else ""
    expected = f"{_TYPE_NAMES[kind]}{unit}"
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, kind)
    if not ok:
        raise ConfigError(f"config key {key!r} must be {expected}, got {type(value).__name__} {value!r}")
    if kind is float:
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"config key {key!r} must be finite{unit}, got {value!r}")
    check = meta["check"]
    if check == "positive" and not value > 0:
        raise ConfigError(f"config key {key!r} must be > 0{unit}, got {value!r}")
    if check == "non_negative" and not value >= 0:
        raise ConfigError(f"config key {key!r} must be >= 0{unit}, got {value!r}")
    if meta["choices"] and value not in meta["choices"]:
        raise ConfigError(f"config key {key!r} must be one of {', '.join(map(repr, meta['choices']))}, got {value!r}")
    return value


def _parse_section(cls: type, table: Any, prefix: str) -> Any:
    if not isinstance(table, Mapping):
        raise ConfigError(f"config key {prefix!r} must be a table ([{prefix}]), got {type(table).__name__} {table!r}")
    known = {f.name: f for f in fields(cls) if "type" in f.metadata}
    values = {}
    for key, value in table.items():
        name = f"{prefix}.{key}" if prefix else key
        if key not in known:
            where = f" of [{prefix}]" if prefix else ""
            extra = "" if prefix else f"; sections: {', '.join(f'[{s}]' for s in _SECTIONS)}"
            raise ConfigError(f"unknown config key {name!r}; known keys{where}: {', '.join(sorted(known))}{extra}")
        values[key] = _check_value(name, value, known[key].metadata)
    return cls(**values)


def _set_values(obj: Any) -> dict[str, Any]:
    return {f.name: getattr(obj, f.name) for f in fields(obj) if "type" in f.metadata and getattr(obj, f.name) is not None}


@dataclass(frozen=True)
class GaitSection:
    """[gait]: step timing and geometry.

    Attributes:
        step_period_s: duration of one step [s].
        step_length_m: forward displacement per step [m].
    """

    step_period_s: float | None = _spec(float, "s", check="positive")
    step_length_m: float | None = _spec(float, "m")


@dataclass(frozen=True)
class PushSection:
    """[push]: one horizontal push on the pelvis.

    Attributes:
        force_N: magnitude [N] (0 = no push).
        direction_deg: direction [deg], 0 = +x forward, 90 = +y left.
        time_s: start time [s].
        duration_s: length [s].
    """

    force_N: float | None = _spec(float, "N", check="non_negative")
    direction_deg: float | None = _spec(float, "deg")
    time_s: float | None = _spec(float, "s", check="non_negative")
    duration_s: float | None = _spec(float, "s", check="positive")


@dataclass(frozen=True)
class StrategiesSection:
    """[strategies]: the balance strategies switched on (true) or off (false); one not set keeps the scenario's
    setting.

    Attributes:
        ankle: CoP modulation in the foot.
        hip: upper-body rotation.
        step: footstep adjustment.
        height: CoM height variation.
        timing: step-duration adaptation.
    """

    ankle: bool | None = _spec(bool)
    hip: bool | None = _spec(bool)
    step: bool | None = _spec(bool)
    height: bool | None = _spec(bool)
    timing: bool | None = _spec(bool)

    @property
    def empty(self) -> bool:
        """Whether no strategy is set."""
        return all(getattr(self, f.name) is None for f in fields(self))

    def names(self, default: Strategies) -> str:
        """Comma list of the enabled strategies (a strategy not set as in ``default``)."""
        return ",".join(f.name for f in fields(self)
                        if (getattr(self, f.name) if getattr(self, f.name) is not None else getattr(default, f.name)))


WEIGHT_PRESET_NAMES = tuple(WEIGHT_PRESETS)
"""Weight presets (the two columns of the paper's Table II, and both re-weighted for the dynamic simulation)."""


@dataclass(frozen=True)
class WeightsSection:
    """[weights]: cost-weight preset.

    Attributes:
        preset: "finite-feet" or "point-feet" (Table II), or "finite-feet-dynamic" / "point-feet-dynamic" (the
            closed loop's defaults).
    """

    preset: str | None = _spec(str, choices=WEIGHT_PRESET_NAMES)


@dataclass(frozen=True)
class SolversSection:
    """[solvers]: the QP back-ends (one not set keeps the closed loop's).

    Attributes:
        nmpc: the QP back-end of the NMPC's SQP ("quadprog", "proxqp" or "daqp"); only with the NMPC.
        whole_body: the whole-body QP's back-end ("daqp" or "proxqp").
    """

    nmpc: str | None = _spec(str, choices=QP_SOLVER_NAMES)
    whole_body: str | None = _spec(str, choices=WBC_QP_BACKENDS)


_SECTIONS: dict[str, type] = {
    "gait": GaitSection,
    "push": PushSection,
    "strategies": StrategiesSection,
    "weights": WeightsSection,
    "solvers": SolversSection,
}


@dataclass(frozen=True)
class ScenarioConfig:
    """A scenario file: top-level run options and the sections (None = not set in the file).

    Attributes:
        scenario: scenario name.
        duration_s: simulated duration [s].
        seed: random seed.
        feet: "finite" or "point".
        planner: reference generator name.
        gait, push, strategies, weights, solvers: the sections.
    """

    scenario: str | None = _spec(str, choices=tuple(SCENARIOS))
    duration_s: float | None = _spec(float, "s", check="positive")
    seed: int | None = _spec(int)
    feet: str | None = _spec(str, choices=FEET_TYPES)
    planner: str | None = _spec(str, choices=PLANNERS)
    gait: GaitSection = field(default_factory=GaitSection)
    push: PushSection = field(default_factory=PushSection)
    strategies: StrategiesSection = field(default_factory=StrategiesSection)
    weights: WeightsSection = field(default_factory=WeightsSection)
    solvers: SolversSection = field(default_factory=SolversSection)

    def to_dict(self) -> dict[str, Any]:
        """Only the keys set: ``{"scenario": ..., "gait": {"step_period_s": ...}, ...}`` (empty sections omitted)."""
        out: dict[str, Any] = _set_values(self)
        for name in _SECTIONS:
            values = _set_values(getattr(self, name))
            if values:
                out[name] = values
        return out


def parse_scenario_config(data: Mapping[str, Any]) -> ScenarioConfig:
    """Validate a parsed TOML document against the schema (see the module docstring).

    Raises:
        ConfigError: unknown key or section, wrong type or bad value (the key and expected type are named).
    """
    top = {k: v for k, v in data.items() if k not in _SECTIONS}
    base = _parse_section(ScenarioConfig, top, "")
    sections = {name: _parse_section(cls, data[name], name) for name, cls in _SECTIONS.items() if name in data}
    return ScenarioConfig(**{**_set_values(base), **sections})


def load_scenario_config(path: Path | str) -> ScenarioConfig:
    """Read and check a TOML scenario file.

    Raises:
        ConfigError: no such file, not valid TOML, or a key, type or value the schema refuses (named).
    """
    return load_toml(path, "file", lambda document, _: parse_scenario_config(document))
