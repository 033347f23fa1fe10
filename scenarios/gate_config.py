"""The push gate's TOML file: a list of checks, each refused by name when a key is unknown, missing or of the
wrong type.

Schema (units in the key names; ``gates/default.toml`` is the project's own gate)::

    [[check]]
    name = "forward"                  # str, unique: the JUnit test case
    kind = "max_push"                 # "max_push" | "ladder" | "recovered" | "ratio"
    # the search (max_push, ladder, ratio; the SEARCH_KEYS below):
    direction_deg = 0.0               # float [deg], required: 0 = +x forward, 90 = +y left
    push_time_s = 2.4                 # float >= 0 [s]: push start; exactly one of push_time_s and push_phase
    push_phase = 0.5                  # float in [0, 1): push at this phase of the step in progress at 2.4 s
    push_duration_s = 0.1             # float > 0 [s], required: push length
    resolution_N = 5.0                # float > 0 [N], required: width of the final bracket
    max_force_N = 400.0               # float > 0 [N]: upper end of the searched range (default 400)
    strategies = "ankle,hip,step,height"  # str, the NMPC's (default the scenario's); not with planner "lip"
    planner = "nmpc"                  # "nmpc" | "lip" (default "nmpc")
    feet = "finite"                   # "finite" | "point" (default "finite")
    scenario = "push"                 # a max-push scenario (default push, point-feet with point feet)
    seed = 0                          # int (default 0)
    nmpc_solver = "proxqp"            # "quadprog" | "proxqp" | "daqp": the NMPC's QP back-end (default the
                                      # closed loop's, daqp); not with planner "lip"
    wbc_solver = "proxqp"             # "daqp" | "proxqp": the whole-body QP's (default the closed loop's, daqp)
    # kind "max_push": exactly one of
    min_force_N = 195.0               # float >= 0 [N]: the max push must be at least this
    min_delta_v_mps = 0.6             # float >= 0 [m/s]: ... as a velocity change F T / m
    # kind "ladder" (no strategies, no planner: the NMPC's strategy sets, weakest first):
    rungs = ["ankle", "ankle,hip", "ankle,hip,step,height"]
    margin_N = 5.0                    # float >= 0 [N]: each rung >= the rung below - margin_N
    min_gain_N = 5.0                  # float >= 0 [N], optional: top rung > bottom rung + min_gain_N
    # kind "ratio" (the search keys above are shared; each side may set any of them):
    numerator = { planner = "nmpc", strategies = "ankle,hip,step,height" }
    denominator = { planner = "lip" }
    min_ratio = 1.0                   # float > 0: max push of numerator / denominator >= min_ratio
    # kind "recovered" (a closed-loop scenario must end "recovered"):
    scenario = "stairs"               # str, required: a stepping or standing scenario
    planner, feet, strategies, seed, nmpc_solver, wbc_solver  # as above, default the scenario's
    duration_s = 10.4                 # float > 0 [s] (default the scenario's)
    push_force_N, push_direction_deg, push_time_s, push_duration_s  # each changes one field of the
                                      # scenario's push; push_force_N = 0: no push

Every key of a check is applied. Violations raise :class:`~scenarios.errors.ConfigError` with one line naming the
check and the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controller.config import WBC_QP_BACKENDS
from planner import Strategies
from planner.config import QP_SOLVER_NAMES
from scenarios.errors import ConfigError
from scenarios.toml_file import load_toml
from scenarios.experiment import PLANNERS, SCENARIO_PUSH, Experiment
from scenarios.max_push import DEFAULT_MAX_FORCE, MAX_PUSH_SCENARIOS, MaxPushQuery, solvers_text
from scenarios.registry import PUSH_TEST_DURATION_S, PUSH_TEST_TIME_S, SCENARIOS, StandingScenario, SteppingScenario
from sim.push import Push
from sim.scene import FEET_TYPES

DEFAULT_GATE_CONFIG = Path(__file__).resolve().parents[1] / "gates" / "default.toml"
"""The project's own gate file."""
CHECK_KINDS = ("max_push", "ladder", "recovered", "ratio")
"""The kinds of check."""
CLOSED_LOOP_SCENARIOS = tuple(name for name, spec in SCENARIOS.items()
                              if isinstance(spec, (SteppingScenario, StandingScenario)))
"""Scenarios a ``recovered`` check can run."""

_TYPE_NAMES = {float: "a number", int: "an integer", str: "a string", list: "an array of strings",
               dict: "a table"}


@dataclass(frozen=True)
class Key:
    """One key of a check: its type, unit, value check and default (``REQUIRED``: no default)."""

    kind: type
    unit: str = ""
    check: str | None = None
    choices: tuple[str, ...] = ()
    default: Any = None


REQUIRED = object()
"""``Key.default`` of a key that must be given."""

SEARCH_KEYS: dict[str, Key] = {
    "direction_deg": Key(float, "deg", default=REQUIRED),
    "push_time_s": Key(float, "s", "non_negative"),
    "push_phase": Key(float, check="phase"),
    "push_duration_s": Key(float, "s", "positive", default=REQUIRED),
    "resolution_N": Key(float, "N", "positive", default=REQUIRED),
    "max_force_N": Key(float, "N", "positive", default=DEFAULT_MAX_FORCE),
    "strategies": Key(str),
    "planner": Key(str, choices=PLANNERS, default="nmpc"),
    "feet": Key(str, choices=FEET_TYPES, default="finite"),
    "scenario": Key(str, choices=MAX_PUSH_SCENARIOS),
    "seed": Key(int, default=0),
    "nmpc_solver": Key(str, choices=QP_SOLVER_NAMES),
    "wbc_solver": Key(str, choices=WBC_QP_BACKENDS),
}
"""The keys of a max-push search (``SearchSpec``)."""
_OPTIONAL_SEARCH_KEYS = {key: Key(spec.kind, spec.unit, spec.check, spec.choices)
                         for key, spec in SEARCH_KEYS.items()}
"""The search keys, none required (the ratio's shared keys and its sides)."""
_COMMON = {"name": Key(str, default=REQUIRED), "kind": Key(str, choices=CHECK_KINDS, default=REQUIRED)}
_KIND_KEYS: dict[str, dict[str, Key]] = {
    "max_push": {**SEARCH_KEYS, "min_force_N": Key(float, "N", "non_negative"),
                 "min_delta_v_mps": Key(float, "m/s", "non_negative")},
    "ladder": {**{k: v for k, v in SEARCH_KEYS.items() if k not in ("strategies", "planner")},
               "rungs": Key(list, default=REQUIRED), "margin_N": Key(float, "N", "non_negative", default=REQUIRED),
               "min_gain_N": Key(float, "N", "non_negative")},
    "ratio": {**_OPTIONAL_SEARCH_KEYS,  # shared by both sides, each side may set any of them
              "numerator": Key(dict, default=REQUIRED), "denominator": Key(dict, default=REQUIRED),
              "min_ratio": Key(float, check="positive", default=REQUIRED)},
    "recovered": {"scenario": Key(str, choices=CLOSED_LOOP_SCENARIOS, default=REQUIRED),
                  "planner": Key(str, choices=PLANNERS), "feet": Key(str, choices=FEET_TYPES),
                  "strategies": Key(str), "seed": Key(int, default=0),
                  "duration_s": Key(float, "s", "positive"), "push_force_N": Key(float, "N", "non_negative"),
                  "push_direction_deg": Key(float, "deg"), "push_time_s": Key(float, "s", "non_negative"),
                  "push_duration_s": Key(float, "s", "positive"),
                  "nmpc_solver": SEARCH_KEYS["nmpc_solver"], "wbc_solver": SEARCH_KEYS["wbc_solver"]},
}


@dataclass(frozen=True)
class SearchSpec:
    """One max-push search: the query and the search's range and resolution. Equal specs are one search.

    Attributes:
        direction_deg: push direction [deg].
        push_time_s: push start [s] (None with ``push_phase``).
        push_phase: push at this phase of the step in progress at the paper's push time (None with
            ``push_time_s``).
        push_duration_s: push length [s].
        resolution_N: width of the final bracket [N].
        max_force_N: upper end of the searched range [N].
        strategies: the NMPC's strategies (None for the LIP baseline).
        planner: ``nmpc`` or ``lip``.
        feet: ``finite`` or ``point``.
        scenario: the stepping scenario pushed.
        seed: seed of the initial perturbation.
        nmpc_solver: the NMPC's QP back-end (None: the closed loop's).
        wbc_solver: the whole-body QP's back-end (None: the closed loop's).
    """

    direction_deg: float
    push_time_s: float | None
    push_phase: float | None
    push_duration_s: float
    resolution_N: float
    max_force_N: float
    strategies: Strategies | None
    planner: str
    feet: str
    scenario: str
    seed: int
    nmpc_solver: str | None = None
    wbc_solver: str | None = None

    def query(self) -> MaxPushQuery:
        """The max-push query of this search: the one place the check's push fields map onto the query."""
        return MaxPushQuery(direction_deg=self.direction_deg, strategies=self.strategies, feet=self.feet,
                            planner=self.planner,
                            push_time_s=PUSH_TEST_TIME_S if self.push_time_s is None else self.push_time_s,
                            push_duration_s=self.push_duration_s, scenario=self.scenario, seed=self.seed,
                            push_phase=self.push_phase, nmpc_solver=self.nmpc_solver, wbc_solver=self.wbc_solver)

    @property
    def label(self) -> str:
        """What is searched, in words."""
        who = self.strategies.label if self.strategies is not None else f"{self.planner} baseline"
        when = f"phase {self.push_phase:g}" if self.push_phase is not None else f"{self.push_time_s:g} s"
        return (f"{self.direction_deg:g} deg at {when}, {who}, {self.feet} feet, {self.scenario}"
                f"{solvers_text(self.nmpc_solver, self.wbc_solver)}")


@dataclass(frozen=True)
class MaxPushCheck:
    """The max push of a search is at least a force [N] or a velocity change [m/s] (one of the two is set)."""

    name: str
    search: SearchSpec
    min_force_N: float | None = None
    min_delta_v_mps: float | None = None


@dataclass(frozen=True)
class LadderCheck:
    """The strategy ladder is ordered: each rung >= the rung below - ``margin_N``, and the top rung beats the
    bottom one by more than ``min_gain_N`` (when set)."""

    name: str
    rungs: tuple[SearchSpec, ...]
    margin_N: float
    min_gain_N: float | None = None


@dataclass(frozen=True)
class RecoveredCheck:
    """A closed-loop scenario ends with the verdict ``recovered``."""

    name: str
    experiment: Experiment


@dataclass(frozen=True)
class RatioCheck:
    """max push(numerator) / max push(denominator) >= ``min_ratio``."""

    name: str
    numerator: SearchSpec
    denominator: SearchSpec
    min_ratio: float


Check = MaxPushCheck | LadderCheck | RecoveredCheck | RatioCheck
"""A check of the gate."""


def check_searches(check: Check) -> tuple[SearchSpec, ...]:
    """The searches a check needs."""
    if isinstance(check, MaxPushCheck):
        return (check.search,)
    if isinstance(check, LadderCheck):
        return check.rungs
    if isinstance(check, RatioCheck):
        return (check.numerator, check.denominator)
    return ()


def check_experiments(check: Check) -> tuple[Experiment, ...]:
    """The closed-loop runs a check needs."""
    return (check.experiment,) if isinstance(check, RecoveredCheck) else ()


@dataclass(frozen=True)
class GateConfig:
    """The checks of a gate file, in the file's order.

    Attributes:
        checks: the checks.
        path: the file read (None when built in Python).
    """

    checks: tuple[Check, ...]
    path: Path | None = None

    def searches(self) -> list[SearchSpec]:
        """Every search the checks need, each once (a search shared by checks runs once)."""
        return list(dict.fromkeys(spec for check in self.checks for spec in check_searches(check)))

    def experiments(self) -> list[Experiment]:
        """Every closed-loop run the checks need, each once."""
        return list(dict.fromkeys(e for check in self.checks for e in check_experiments(check)))


# ---------------------------------------------------------------------------------------------------------------
# parsing
# ---------------------------------------------------------------------------------------------------------------
def _value(where: str, key: str, value: Any, spec: Key) -> Any:
    unit = f" [{spec.unit}]" if spec.unit else ""
    if spec.kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif spec.kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif spec.kind is list:
        ok = isinstance(value, list) and all(isinstance(item, str) for item in value)
    else:
        ok = isinstance(value, spec.kind)
    if not ok:
        raise ConfigError(f"{where}: key {key!r} must be {_TYPE_NAMES[spec.kind]}{unit}, got "
                          f"{type(value).__name__} {value!r}")
    if spec.kind is float:
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: key {key!r} must be finite{unit}, got {value!r}")
    if spec.check == "positive" and not value > 0:
        raise ConfigError(f"{where}: key {key!r} must be > 0{unit}, got {value!r}")
    if spec.check == "non_negative" and not value >= 0:
        raise ConfigError(f"{where}: key {key!r} must be >= 0{unit}, got {value!r}")
    if spec.check == "phase" and not 0.0 <= value < 1.0:
        raise ConfigError(f"{where}: key {key!r} must be in [0, 1), got {value!r}")
    if spec.choices and value not in spec.choices:
        raise ConfigError(f"{where}: key {key!r} must be one of {', '.join(map(repr, spec.choices))}, got {value!r}")
    return value


def _table(where: str, table: Mapping[str, Any], keys: Mapping[str, Key]) -> dict[str, Any]:
    """The values of ``table``, checked against ``keys``, defaults filled in (absent optional keys: None)."""
    for key in table:
        if key not in keys:
            raise ConfigError(f"{where}: unknown key {key!r}; known keys: {', '.join(sorted(keys))}")
    values = {}
    for key, spec in keys.items():
        if key in table:
            values[key] = _value(where, key, table[key], spec)
        elif spec.default is REQUIRED:
            raise ConfigError(f"{where}: missing key {key!r}")
        else:
            values[key] = spec.default
    return values


def _strategies(where: str, names: str | None, planner: str, default: Strategies) -> Strategies | None:
    if planner == "lip":
        if names is not None:
            raise ConfigError(f"{where}: key 'strategies' applies to the NMPC only, not to planner 'lip'")
        return None
    try:
        return Strategies.from_names(names) if names is not None else default
    except ValueError as error:
        raise ConfigError(f"{where}: key 'strategies': {error}") from None


def _nmpc_solver(where: str, name: str | None, planner: str | None) -> str | None:
    if name is not None and planner == "lip":
        raise ConfigError(f"{where}: key 'nmpc_solver' applies to the NMPC only, not to planner 'lip'")
    return name


def _search(where: str, values: Mapping[str, Any]) -> SearchSpec:
    """The search of checked ``values`` (the SEARCH_KEYS; a key absent or None takes its default)."""
    full = {}
    for key, spec in SEARCH_KEYS.items():
        value = values.get(key)
        if value is None and spec.default is REQUIRED:
            raise ConfigError(f"{where}: missing key {key!r}")
        full[key] = spec.default if value is None else value
    if full["resolution_N"] >= full["max_force_N"]:
        raise ConfigError(f"{where}: key 'resolution_N' {full['resolution_N']:g} N must be below max_force_N "
                          f"{full['max_force_N']:g} N")
    if (full["push_time_s"] is None) == (full["push_phase"] is None):
        raise ConfigError(f"{where}: give exactly one of 'push_time_s' and 'push_phase'"
                          + (" (both given)" if full["push_time_s"] is not None else ""))
    scenario = full["scenario"] or ("point-feet" if full["feet"] == "point" else "push")
    default_strategies = SCENARIOS[scenario].strategies  # type: ignore[attr-defined]
    return SearchSpec(
        direction_deg=full["direction_deg"], push_time_s=full["push_time_s"], push_phase=full["push_phase"],
        push_duration_s=full["push_duration_s"], resolution_N=full["resolution_N"], max_force_N=full["max_force_N"],
        strategies=_strategies(where, full["strategies"], full["planner"], default_strategies),
        planner=full["planner"], feet=full["feet"], scenario=scenario, seed=full["seed"],
        nmpc_solver=_nmpc_solver(where, full["nmpc_solver"], full["planner"]), wbc_solver=full["wbc_solver"])


def _max_push(where: str, name: str, values: dict[str, Any]) -> MaxPushCheck:
    given = [key for key in ("min_force_N", "min_delta_v_mps") if values[key] is not None]
    if len(given) != 1:
        raise ConfigError(f"{where}: give exactly one of 'min_force_N' and 'min_delta_v_mps'"
                          + (" (both given)" if given else ""))
    return MaxPushCheck(name, _search(where, values), values["min_force_N"], values["min_delta_v_mps"])


def _ladder(where: str, name: str, values: dict[str, Any]) -> LadderCheck:
    rungs = values["rungs"]
    if len(rungs) < 2:
        raise ConfigError(f"{where}: key 'rungs' must list at least two strategy sets, got {rungs!r}")
    specs = tuple(_search(f"{where}: rung {rung!r}", {**values, "strategies": rung, "planner": "nmpc"})
                  for rung in rungs)
    if len(set(specs)) != len(specs):
        raise ConfigError(f"{where}: key 'rungs' lists a strategy set twice: {rungs!r}")
    return LadderCheck(name, specs, values["margin_N"], values["min_gain_N"])


def _ratio(where: str, name: str, values: dict[str, Any]) -> RatioCheck:
    sides = []
    for side in ("numerator", "denominator"):
        own = _table(f"{where}: {side}", values[side], _OPTIONAL_SEARCH_KEYS)
        merged = {key: own[key] if own[key] is not None else values[key] for key in SEARCH_KEYS}
        sides.append(_search(f"{where}: {side}", merged))
    if sides[0] == sides[1]:
        raise ConfigError(f"{where}: numerator and denominator are the same search")
    return RatioCheck(name, sides[0], sides[1], values["min_ratio"])


def _push(where: str, scenario: str, values: Mapping[str, Any]) -> Push | None | str:
    """The push of a recovered check: the scenario's, changed field by field (None: no push)."""
    fields = {"push_force_N": "force_N", "push_direction_deg": "direction_deg", "push_time_s": "time_s",
              "push_duration_s": "duration_s"}
    given = {field: values[key] for key, field in fields.items() if values[key] is not None}
    if not given:
        return SCENARIO_PUSH
    if given.get("force_N") == 0.0:
        if len(given) > 1:
            raise ConfigError(f"{where}: push_force_N = 0 means no push; the other push keys have no effect")
        return None
    base = SCENARIOS[scenario].push
    if base is None:
        if "force_N" not in given:
            raise ConfigError(f"{where}: scenario {scenario!r} has no push to change: give push_force_N")
        base = Push(given["force_N"], 0.0, PUSH_TEST_TIME_S, PUSH_TEST_DURATION_S)
    return Push(**{name: given.get(name, getattr(base, name)) for name in fields.values()})


def _recovered(where: str, name: str, values: dict[str, Any]) -> RecoveredCheck:
    planner = values["planner"]
    strategies = None
    if values["strategies"] is not None:
        strategies = _strategies(where, values["strategies"], planner or "nmpc", Strategies())
    experiment = Experiment(values["scenario"], planner=planner, feet=values["feet"], strategies=strategies,
                            duration_s=values["duration_s"], push=_push(where, values["scenario"], values),
                            seed=values["seed"], record_series=False,
                            nmpc_solver=_nmpc_solver(where, values["nmpc_solver"], planner),
                            wbc_solver=values["wbc_solver"])
    return RecoveredCheck(name, experiment)


def _check(index: int, table: Any) -> Check:
    where = f"check {index + 1}"
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where}: must be a table ([[check]]), got {type(table).__name__} {table!r}")
    common = _table(where, {key: table[key] for key in _COMMON if key in table}, _COMMON)
    name, kind = common["name"], common["kind"]
    if not name.strip():
        raise ConfigError(f"{where}: key 'name' must not be empty")
    where = f"check {name!r}"
    values = _table(where, {key: value for key, value in table.items() if key not in _COMMON}, _KIND_KEYS[kind])
    if kind == "max_push":
        return _max_push(where, name, values)
    if kind == "ladder":
        return _ladder(where, name, values)
    if kind == "ratio":
        return _ratio(where, name, values)
    return _recovered(where, name, values)


def parse_gate_config(data: Mapping[str, Any], path: Path | None = None) -> GateConfig:
    """Check a parsed TOML document against the schema (see the module docstring).

    Raises:
        ConfigError: unknown, missing or mistyped key, or a duplicate check name (named).
    """
    unknown = [key for key in data if key != "check"]
    if unknown:
        raise ConfigError(f"unknown key {unknown[0]!r}; a gate file holds [[check]] tables only")
    tables = data.get("check")
    if not isinstance(tables, list) or not tables:
        raise ConfigError("no checks: the gate file needs at least one [[check]] table")
    checks = tuple(_check(index, table) for index, table in enumerate(tables))
    names = [check.name for check in checks]
    twice = next((name for name in names if names.count(name) > 1), None)
    if twice is not None:
        raise ConfigError(f"check name {twice!r} is used twice: names must be unique (they are the test cases)")
    return GateConfig(checks, path)


def load_gate_config(path: Path | str) -> GateConfig:
    """Read and check a gate file.

    Raises:
        ConfigError: no such file, not valid TOML, or a key the schema refuses; the message starts with the path.
    """
    return load_toml(path, "gate file", parse_gate_config)
