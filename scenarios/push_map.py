"""The push-recovery capability map: the max-push search of every cell of a grid of push directions and phases.

Each cell (direction, phase) is today's max-push search (:mod:`scenarios.max_push`): bracket and bisection on
``[0, max_force]`` to the resolution, with the same verdicts; its push starts at the phase of the step in
progress at the paper's push time (:mod:`scenarios.phase`). Several maps (one per :class:`MapSet`: strategies,
planner, ...) share one grid and run side by side, every open cell's bisection advancing one force per round
(:func:`scenarios.max_push.bisect_side_by_side`). Every cell is stored the moment its search ends
(:mod:`scenarios.push_map_store`), so a rerun skips it.

Figures of a map, from each cell's max recovered push as a velocity change v = F T / m [m/s]:

* the worst cell: the smallest v (the first in direction-then-phase order among equals);
* the mean: v averaged over the cells;
* the capability area [m^2/s^2]: for each phase, the area of the polygon whose vertex k is the point at distance
  v(direction_k, phase) from the origin in direction_k (the velocity changes recovered from, drawn in the
  horizontal plane), i.e. (1/2) sin(2 pi / N) sum_k v_k v_(k+1) for N evenly spaced directions (cyclic); then
  averaged over the phases. It needs at least three directions (else None). A robot that recovers the same v in
  every direction has the area of the regular N-gon of circumradius v, which tends to pi v^2.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from planner import Strategies
from scenarios.errors import ConfigError
from scenarios.max_push import (MaxPushQuery, MaxPushResult, SearchRange, Trial, TrialRunner, bisect_side_by_side,
                                solvers_text)
from scenarios.push_map_store import CellStore, cell_configuration, code_version
from scenarios.registry import PUSH_TEST_DURATION_S, PUSH_TEST_TIME_S
from scenarios.result import Verdict

DEFAULT_DIRECTIONS = 8
"""Directions of a map (every 45 deg from 0 deg)."""
DEFAULT_PHASES = 4
"""Phases of a map (0, 0.25, 0.5, 0.75)."""
FULL_TURN_DEG = 360.0
"""A full turn [deg]."""
MIN_AREA_DIRECTIONS = 3
"""Directions the capability area needs (fewer span no polygon)."""
POLL_INTERVAL_S = 0.25
"""How often a running round looks at a stop request [s]."""
PUSH_MAP_SCENARIOS = ("push", "walk")
"""The stepping scenarios a map pushes."""


@dataclass(frozen=True)
class PushMapGrid:
    """The cells of a map: ``directions`` evenly spaced from 0 deg, ``phases`` evenly spaced in [0, 1).

    Attributes:
        directions: number of push directions [-].
        phases: number of push phases [-].
    """

    directions: int = DEFAULT_DIRECTIONS
    phases: int = DEFAULT_PHASES

    def __post_init__(self) -> None:
        for name in ("directions", "phases"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"--{name} must be a positive integer, got {value!r}")

    @property
    def directions_deg(self) -> tuple[float, ...]:
        """The push directions [deg]: 0, 360/N, ..."""
        return tuple(FULL_TURN_DEG * index / self.directions for index in range(self.directions))

    @property
    def phase_values(self) -> tuple[float, ...]:
        """The push phases [-]: 0, 1/M, ..."""
        return tuple(index / self.phases for index in range(self.phases))

    @property
    def cells(self) -> list[tuple[float, float]]:
        """Every (direction [deg], phase [-]), direction by direction."""
        return [(direction, phase) for direction in self.directions_deg for phase in self.phase_values]


@dataclass(frozen=True)
class MapSet:
    """What one map pushes (every cell alike but for its direction and phase).

    Attributes:
        planner: ``nmpc`` or ``lip``.
        strategies: the NMPC's strategies (None: the scenario's; always None with the LIP baseline).
        feet: ``finite`` or ``point``.
        scenario: the stepping scenario pushed.
        seed: seed of the initial perturbation.
        push_duration_s: push length [s].
        nmpc_solver: the QP back-end of the NMPC's SQP (None: the closed loop's; always None with the LIP
            baseline).
        wbc_solver: the whole-body QP's back-end (None: the closed loop's).
    """

    planner: str = "nmpc"
    strategies: Strategies | None = None
    feet: str = "finite"
    scenario: str = "push"
    seed: int = 0
    push_duration_s: float = PUSH_TEST_DURATION_S
    nmpc_solver: str | None = None
    wbc_solver: str | None = None

    def query(self, direction_deg: float, phase: float) -> MaxPushQuery:
        """The max-push search of the cell (direction [deg], phase [-])."""
        return MaxPushQuery(direction_deg=direction_deg, strategies=self.strategies, feet=self.feet,
                            planner=self.planner, push_time_s=PUSH_TEST_TIME_S, push_duration_s=self.push_duration_s,
                            scenario=self.scenario, seed=self.seed, push_phase=phase,
                            nmpc_solver=self.nmpc_solver, wbc_solver=self.wbc_solver)

    @property
    def label(self) -> str:
        """What the map pushes, in words: strategies (or the LIP baseline), feet, scenario, and the QP solvers
        asked for."""
        who = self.query(0.0, 0.0).strategies_label or f"{self.planner} baseline"
        return f"{who}, {self.feet} feet, {self.scenario}{solvers_text(self.nmpc_solver, self.wbc_solver)}"


def cell_json(result: MaxPushResult) -> dict[str, Any]:
    """A cell's figures: its search (every force with its verdict) and the reasons of the forces not recovered."""
    return {**result.to_json(), "fall_reasons": [trial.reason for trial in result.trials if not trial.recovered]}


def cell_from_json(query: MaxPushQuery, document: dict[str, Any], mass_kg: float | None) -> MaxPushResult:
    """The search of a stored cell."""
    trials = [Trial(float(t["force_N"]), Verdict(t["verdict"]), str(t["reason"])) for t in document["trials"]]
    above = document["fallen_above_N"]
    return MaxPushResult(query, float(document["max_push_N"]), trials,
                         fallen_above_N=None if above is None else float(above), mass_kg=mass_kg)


@dataclass
class PushMap:
    """One map: the search of every finished cell.

    Attributes:
        map_set: what was pushed.
        grid: the cells.
        search: force range and resolution.
        cells: the finished searches by (direction [deg], phase [-]).
        mass_kg: the robot's mass, for the velocity changes [kg].
    """

    map_set: MapSet
    grid: PushMapGrid
    search: SearchRange
    cells: dict[tuple[float, float], MaxPushResult] = field(default_factory=dict)
    mass_kg: float | None = None

    @property
    def complete(self) -> bool:
        return all(cell in self.cells for cell in self.grid.cells)

    def delta_v(self, cell: tuple[float, float]) -> float:
        """The cell's max recovered push as a velocity change [m/s] (NaN: not finished or no mass)."""
        result = self.cells.get(cell)
        value = None if result is None else result.max_delta_v_mps
        return math.nan if value is None else value

    def delta_v_grid(self) -> np.ndarray:
        """Max recovered delta-v [m/s], shape (directions, phases); NaN where a cell is missing."""
        return np.array([[self.delta_v((d, p)) for p in self.grid.phase_values] for d in self.grid.directions_deg])

    def worst_cell(self) -> tuple[float, float] | None:
        """The finished cell of the smallest max delta-v (the first in grid order among equals)."""
        finished = [cell for cell in self.grid.cells if math.isfinite(self.delta_v(cell))]
        return min(finished, key=self.delta_v) if finished else None

    def mean_delta_v(self) -> float | None:
        """Max delta-v averaged over the finished cells [m/s]."""
        values = [self.delta_v(cell) for cell in self.grid.cells if math.isfinite(self.delta_v(cell))]
        return float(np.mean(values)) if values else None

    def capability_area(self) -> float | None:
        """Area of the capability region [m^2/s^2] (module docstring); None with fewer than three directions or a
        cell missing."""
        if self.grid.directions < MIN_AREA_DIRECTIONS or not self.complete:
            return None
        grid = self.delta_v_grid()
        if not np.all(np.isfinite(grid)):
            return None
        wedge = 0.5 * math.sin(2.0 * math.pi / self.grid.directions)
        per_phase = wedge * np.sum(grid * np.roll(grid, -1, axis=0), axis=0)
        return float(np.mean(per_phase))

    def summary_json(self) -> dict[str, Any]:
        worst = self.worst_cell()
        return {"worst_cell": None if worst is None else {"direction_deg": worst[0], "phase": worst[1],
                                                          "max_push_N": self.cells[worst].max_push_N,
                                                          "max_delta_v_mps": self.delta_v(worst)},
                "mean_max_delta_v_mps": self.mean_delta_v(), "capability_area_m2ps2": self.capability_area(),
                "cells_finished": len(self.cells), "cells": len(self.grid.cells)}

    def to_json(self) -> dict[str, Any]:
        return {"label": self.map_set.label, "planner": self.map_set.planner,
                "strategies": self.map_set.query(0.0, 0.0).strategies_label, "feet": self.map_set.feet,
                "scenario": self.map_set.scenario, "seed": self.map_set.seed,
                "push_duration_s": self.map_set.push_duration_s,
                "solvers": self.map_set.query(0.0, 0.0).solver_names(),
                "complete": self.complete,
                "summary": self.summary_json(),
                "cells": [cell_json(self.cells[cell]) for cell in self.grid.cells if cell in self.cells],
                "missing_cells": [{"direction_deg": d, "phase": p} for d, p in self.grid.cells
                                  if (d, p) not in self.cells]}


class SharedNoPushExecutor(Executor):
    """An executor that runs the 0 N trial of a map once for all its cells.

    Without a push the run does not depend on the push's direction or phase, so every cell of a map shares one
    0 N verdict (each cell still lists it among its trials). Other forces pass through.
    """

    def __init__(self, inner: Executor) -> None:
        self.inner = inner
        self._no_push: dict[tuple[Any, MaxPushQuery], Future] = {}

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        if len(args) == 2 and isinstance(args[0], MaxPushQuery) and args[1] == 0.0 and not kwargs:
            key = (fn, replace(args[0], direction_deg=0.0, push_phase=None, push_time_s=PUSH_TEST_TIME_S))
            future = self._no_push.get(key)
            if future is None or future.cancelled():
                future = self._no_push[key] = self.inner.submit(fn, *args)
            return future
        return self.inner.submit(fn, *args, **kwargs)


@dataclass
class PushMapOutcome:
    """The maps of a command and what ran.

    Attributes:
        maps: one per set, in the order given.
        ran: cells searched by this run.
        reused: cells read from the store.
        code_version: the code version the cells are keyed by.
        interrupted: a stop request ended the run with cells missing.
    """

    maps: list[PushMap]
    ran: int
    reused: int
    code_version: str
    interrupted: bool


def run_push_maps(
    sets: Sequence[MapSet],
    grid: PushMapGrid,
    run: TrialRunner,
    executor: Executor,
    *,
    search: SearchRange = SearchRange(),
    store: CellStore | None = None,
    recompute: bool = False,
    mass_kg: float | None = None,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
    on_cell: Callable[[PushMap, MaxPushResult, bool], None] | None = None,
    version: str | None = None,
    poll_interval_s: float | None = POLL_INTERVAL_S,
) -> PushMapOutcome:
    """Search every cell of ``grid`` for every set, the stored cells skipped (unless ``recompute``).

    Args:
        sets: one map each.
        grid: the directions and phases.
        run: runs one push and returns its trial (module-level for process pools).
        executor: where the trials run.
        search: force range and resolution.
        store: where finished cells are kept (None: nowhere).
        recompute: search every cell again (and overwrite its stored copy).
        mass_kg: the robot's mass, for the velocity changes [kg].
        progress: completed fraction of the cells to search.
        stop_requested: once True, the trials not started are cancelled and the cells not finished stay missing.
        on_cell: called with each cell as soon as it is finished: (map, search, read from the store).
        version: the code version of the keys (default :func:`code_version`).
        poll_interval_s: how often a running round looks at ``stop_requested`` [s].
    """
    version = version if version is not None else code_version()
    maps = [PushMap(map_set, grid, search, mass_kg=mass_kg) for map_set in sets]
    tell = on_cell or (lambda push_map, result, stored: None)
    todo: list[tuple[PushMap, tuple[float, float], MaxPushQuery, dict[str, Any]]] = []
    for push_map in maps:
        for cell in grid.cells:
            query = push_map.map_set.query(*cell)
            configuration = cell_configuration(query, search.max_force_N, search.resolution_N, version)
            stored = None if (store is None or recompute) else store.load(configuration)
            if stored is None:
                todo.append((push_map, cell, query, configuration))
                continue
            push_map.cells[cell] = cell_from_json(query, stored, mass_kg)
            tell(push_map, push_map.cells[cell], True)
    reused = sum(len(m.cells) for m in maps)

    def finished(index: int, result: MaxPushResult) -> None:
        push_map, cell, _, configuration = todo[index]
        result.mass_kg = mass_kg
        push_map.cells[cell] = result
        if store is not None:
            store.save(configuration, cell_json(result))
        tell(push_map, result, False)

    if todo:
        bisect_side_by_side([item[2] for item in todo], run, SharedNoPushExecutor(executor),
                            max_force=search.max_force_N, resolution=search.resolution_N, progress=progress,
                            stop_requested=stop_requested, on_finished=finished, poll_interval_s=poll_interval_s)
    ran = sum(len(m.cells) for m in maps) - reused
    return PushMapOutcome(maps, ran, reused, version, interrupted=not all(m.complete for m in maps))
