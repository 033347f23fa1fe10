"""``run_sim.py push-map``: the push-recovery capability map, one max-push search per (direction, phase) cell, on
the local cores or on Ray; every finished cell stored at once, so a rerun of the same command resumes.

The grid, the figures and the store: :mod:`scenarios.push_map`; the engines: :mod:`scenarios.push_map_engines`;
usage and the output schema: docs/push_map.md.
"""

from __future__ import annotations

import argparse
import csv
import io
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ContextManager, TextIO

from cli.outputs import RUNS_DIR, _check_writable, atomic_path, write_json
from cli.progress import write_line
from scenarios.errors import ConfigError
from scenarios.experiment import PLANNERS
from scenarios.max_push import DEFAULT_MAX_FORCE, DEFAULT_RESOLUTION, MaxPushResult, TrialRunner, push_trial
from scenarios.push_map import (DEFAULT_DIRECTIONS, DEFAULT_PHASES, PUSH_MAP_SCENARIOS, MapSet, PushMap,
                                PushMapGrid, PushMapOutcome, SearchRange, run_push_maps)
from scenarios.push_map_engines import ENGINES, check_engine, open_engine
from scenarios.push_map_store import CellStore
from scenarios.registry import PUSH_TEST_DURATION_S
from sim.scene import FEET_TYPES

PUSH_MAP = "push-map"
"""The command's name."""
SET_SEPARATOR = ";"
"""Separates the values of --strategies and --planner that give one map each."""
SHARED_STORE = RUNS_DIR / "push-map-cells"
"""Where the cells are stored when no --out is given (shared by every such run: the keys tell them apart)."""
CELLS_FOLDER = "cells"
"""The store's folder inside --out."""
OUTPUT_NAMES = {"figures": "map.json", "table": "map.csv", "plot": "map.png", "comparison": "compare.png"}
"""The files written in the output folder."""
SCHEMA_VERSION = 1
"""Version of map.json's layout."""
CSV_COLUMNS = ("map", "label", "planner", "strategies", "feet", "scenario", "direction_deg", "phase", "push_time_s",
               "push_duration_s", "max_push_N", "max_delta_v_mps", "fallen_above_N", "trials", "tried",
               "fall_reasons")
"""The columns of map.csv, one row per cell."""

TRIAL_RUNNER: TrialRunner = push_trial
"""Runs one trial (tests replace it by a synthetic robot)."""
EXECUTOR_FACTORY: Callable[[], ContextManager[Executor]] | None = None
"""When set, where the trials run instead of the engine (tests: an in-process executor)."""

Files = list[tuple[str, Path]]


# ---------------------------------------------------------------------------------------------------------------
# options
# ---------------------------------------------------------------------------------------------------------------
def _items(text: str, option: str) -> list[str]:
    items = [item.strip() for item in text.split(SET_SEPARATOR)]
    if not all(items):
        raise argparse.ArgumentTypeError(f"an empty value in {text!r} ({option} takes values separated by ';')")
    if len(set(items)) < len(items):
        raise argparse.ArgumentTypeError(f"a value given twice in {text!r}")
    return items


def strategy_sets(text: str) -> list[Any]:
    from cli.options import strategies

    sets = [strategies(item) for item in _items(text, "--strategies")]
    if len({s.label for s in sets}) < len(sets):
        raise argparse.ArgumentTypeError(f"the same strategies twice in {text!r}")
    return sets


def planners(text: str) -> list[str]:
    items = _items(text, "--planner")
    unknown = [item for item in items if item not in PLANNERS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown planner {unknown[0]!r}; choose from {', '.join(PLANNERS)}")
    return items


def add_push_map_parser(sub: Any) -> None:
    """Register ``push-map`` and its options."""
    from cli.options import add_search_options, add_solver_options, positive_int, positive_time

    parser = sub.add_parser(
        PUSH_MAP, help="push-recovery capability map: max push over a grid of directions and step phases",
        description=f"Max-push search (bisection, by default in [0, {DEFAULT_MAX_FORCE:g}] N to "
                    f"{DEFAULT_RESOLUTION:g} N, the max-push verdict) of every cell of a "
                    "grid of push directions and step phases, cells in parallel, every finished cell stored at "
                    "once (a rerun resumes); writes map.json, map.csv and a polar heat map.")
    grid = parser.add_argument_group("grid")
    grid.add_argument("--directions", type=positive_int, metavar="N",
                      help=f"N directions evenly spaced from 0 deg (default {DEFAULT_DIRECTIONS})")
    grid.add_argument("--phases", type=positive_int, metavar="M",
                      help=f"M push phases evenly spaced in [0, 1) of the step in progress at 2.4 s "
                           f"(default {DEFAULT_PHASES})")
    what = parser.add_argument_group("what is pushed (';' between values gives one map per value)")
    what.add_argument("--strategies", type=strategy_sets, metavar="LIST[;LIST...]",
                      help="the NMPC's strategies, e.g. 'ankle,hip,step,height;ankle,hip,step,height,timing' "
                           "(default the scenario's)")
    what.add_argument("--planner", type=planners, metavar="P[;P...]", help="nmpc (default), lip, or 'nmpc;lip'")
    what.add_argument("--feet", choices=FEET_TYPES, default=None,
                      help="foot type (default finite; point pushes the point-feet scenario unless --scenario)")
    what.add_argument("--scenario", choices=PUSH_MAP_SCENARIOS, default=None, help="stepping scenario (default push)")
    what.add_argument("--seed", type=int, metavar="N", help="seed of the initial perturbation (default 0)")
    what.add_argument("--push-duration", type=positive_time, metavar="S",
                      help=f"push length [s] (default {PUSH_TEST_DURATION_S:g})")
    add_solver_options(parser, nmpc=True)
    add_search_options(parser)
    engine = parser.add_argument_group("engine")
    engine.add_argument("--engine", choices=ENGINES, default=None,
                        help="local: a process pool, one process per core (default); ray: Ray tasks")
    engine.add_argument("--ray-address", metavar="ADDR",
                        help="with --engine ray: an existing cluster, auto or HOST:PORT (default: a local Ray)")
    out = parser.add_argument_group("outputs")
    out.add_argument("--out", type=Path, metavar="DIR",
                     help="output folder, cells stored in DIR/cells (default runs/push-map-<stamp>/, cells in "
                          f"{SHARED_STORE}/)")
    out.add_argument("--force", action="store_true", help="search every cell again, even those stored")
    out.add_argument("--verbose", action="store_true", help="a line per finished cell")
    out.add_argument("--quiet", action="store_true", help="print nothing but errors (no progress bar)")


def _map_sets(args: argparse.Namespace) -> list[MapSet]:
    chosen_planners = args.planner or ["nmpc"]
    if args.strategies is not None and "nmpc" not in chosen_planners:
        raise ConfigError("--strategies applies to the NMPC only, not to --planner lip")
    if args.nmpc_solver is not None and "nmpc" not in chosen_planners:
        raise ConfigError("--nmpc-solver applies to the NMPC only, not to --planner lip")
    feet = args.feet or "finite"
    scenario = args.scenario or ("point-feet" if feet == "point" else "push")
    duration = PUSH_TEST_DURATION_S if args.push_duration is None else args.push_duration
    sets: list[MapSet] = []
    for planner in chosen_planners:
        for strategies in (args.strategies or [None]) if planner == "nmpc" else [None]:
            sets.append(MapSet(planner=planner, strategies=strategies, feet=feet, scenario=scenario,
                               seed=args.seed or 0, push_duration_s=duration,
                               nmpc_solver=args.nmpc_solver if planner == "nmpc" else None,
                               wbc_solver=args.wbc_solver))
    return sets


def _output_folder(args: argparse.Namespace) -> tuple[Path, CellStore]:
    if args.out is None:
        return RUNS_DIR / f"{PUSH_MAP}-{time.strftime('%Y%m%d-%H%M%S')}", CellStore(SHARED_STORE)
    if args.out.exists() and not args.out.is_dir():
        raise ConfigError(f"--out {args.out}: is not a directory")
    _check_writable("--out", args.out / OUTPUT_NAMES["figures"])
    return args.out, CellStore(args.out / CELLS_FOLDER)


def _check_runnable(sets: list[MapSet], grid: PushMapGrid, search: SearchRange) -> float:
    """Refuse now what the first trial of a cell would refuse; returns the robot's mass [kg]."""
    from scenarios.run import resolve_for_robot, robot_facts

    for map_set in sets:
        for phase in grid.phase_values:
            resolve_for_robot(map_set.query(0.0, phase).experiment(search.max_force_N))
    return robot_facts().mass_kg


def push_map_job(args: argparse.Namespace, command_line: str = "") -> "PushMapJob":
    """The job of the parsed options, every option applied or refused (ConfigError naming it)."""
    from cli.gate import available_cores
    from cli.options import search_range

    engine = args.engine or "local"
    check_engine(engine, args.ray_address)
    grid = PushMapGrid(args.directions or DEFAULT_DIRECTIONS, args.phases or DEFAULT_PHASES)
    search = search_range(args)
    sets = _map_sets(args)
    mass_kg = _check_runnable(sets, grid, search)
    folder, store = _output_folder(args)
    return PushMapJob(sets, grid, search, engine, args.ray_address, available_cores(), folder, store,
                      recompute=bool(args.force), verbose=bool(args.verbose), quiet=bool(args.quiet),
                      mass_kg=mass_kg, command_line=command_line)


# ---------------------------------------------------------------------------------------------------------------
# the job
# ---------------------------------------------------------------------------------------------------------------
@dataclass
class PushMapRun:
    """The outcome of the command and how long it took."""

    outcome: PushMapOutcome
    wall_time_s: float


def cell_line(push_map: PushMap, result: MaxPushResult, stored: bool = False) -> str:
    """One line per finished cell (``--verbose``)."""
    q = result.query
    dv = result.max_delta_v_mps
    dv_text = "" if dv is None else f" (delta-v {dv:.3f} m/s)"
    return (f"push-map: {push_map.map_set.label}: {q.direction_deg:g} deg, phase {q.push_phase:g}: max push "
            f"{result.max_push_N:g} N{dv_text}, {len(result.trials)} trials" + (" (stored)" if stored else ""))


@dataclass
class PushMapJob:
    """A push map (one or more sets on one grid)."""

    sets: list[MapSet]
    grid: PushMapGrid
    search: SearchRange
    engine: str
    ray_address: str | None
    processes: int
    folder: Path
    store: CellStore
    recompute: bool = False
    verbose: bool = False
    quiet: bool = False
    mass_kg: float | None = None
    command_line: str = ""
    log: TextIO | None = None
    label: str = PUSH_MAP

    def _tell(self, push_map: PushMap, result: MaxPushResult, stored: bool) -> None:
        if not self.verbose or self.quiet:
            return
        write_line(self.log, cell_line(push_map, result, stored))

    def _executor(self) -> ContextManager[Executor]:
        if EXECUTOR_FACTORY is not None:
            return EXECUTOR_FACTORY()
        return open_engine(self.engine, self.processes, self.ray_address)

    def run(self, progress: Callable[[float], None], stop: Callable[[], bool]) -> PushMapRun:
        start = time.perf_counter()
        with self._executor() as executor:
            outcome = run_push_maps(self.sets, self.grid, TRIAL_RUNNER, executor, search=self.search,
                                    store=self.store, recompute=self.recompute, mass_kg=self.mass_kg,
                                    progress=progress, stop_requested=stop, on_cell=self._tell)
        return PushMapRun(outcome, time.perf_counter() - start)

    def document(self, run: PushMapRun) -> dict[str, Any]:
        """map.json."""
        from scenarios.result import Provenance

        outcome = run.outcome
        return {"scenario": PUSH_MAP, "schema_version": SCHEMA_VERSION, "code_version": outcome.code_version,
                "git_commit": Provenance.here().git_commit, "command_line": self.command_line, "engine": self.engine,
                "interrupted": outcome.interrupted, "wall_time_s": run.wall_time_s, "cells_searched": outcome.ran,
                "cells_from_store": outcome.reused, "store": str(self.store.root), "mass_kg": self.mass_kg,
                "grid": {"directions_deg": list(self.grid.directions_deg), "phases": list(self.grid.phase_values)},
                "max_force_N": self.search.max_force_N, "resolution_N": self.search.resolution_N,
                "maps": [push_map.to_json() for push_map in outcome.maps]}

    def write(self, run: PushMapRun) -> Files:
        folder = self.folder
        files: Files = [("figures", write_json(folder / OUTPUT_NAMES["figures"], self.document(run)))]
        table = folder / OUTPUT_NAMES["table"]
        with atomic_path(table) as temporary:
            temporary.write_text(map_csv(run.outcome.maps))
        files.append(("table", table))
        from viz.push_map_plot import plot_push_map

        maps = run.outcome.maps
        if any(m.cells for m in maps):
            files.append(("plot", plot_push_map(maps[:1], folder / OUTPUT_NAMES["plot"])))
            if len(maps) > 1:
                files.append(("comparison", plot_push_map(maps, folder / OUTPUT_NAMES["comparison"])))
        return files

    def summary(self, run: PushMapRun, files: Files) -> str:
        return push_map_summary(run.outcome, self.grid, run.wall_time_s, files, self.store.root)

    def interrupted(self, run: PushMapRun) -> bool:
        return run.outcome.interrupted


# ---------------------------------------------------------------------------------------------------------------
# outputs
# ---------------------------------------------------------------------------------------------------------------
def map_csv(maps: list[PushMap]) -> str:
    """map.csv: one row per finished cell of every map."""
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for number, push_map in enumerate(maps, start=1):
        s = push_map.map_set
        for cell in push_map.grid.cells:
            result = push_map.cells.get(cell)
            if result is None:
                continue
            q = result.query
            tried = " ".join(f"{t.force_N:g}:{t.verdict.value}" for t in result.trials)
            reasons = " | ".join(t.reason for t in result.trials if not t.recovered)
            writer.writerow([number, s.label, s.planner, q.strategies_label or "", s.feet, s.scenario, cell[0],
                             cell[1], f"{q.push_start_s():.6g}", q.push_duration_s, result.max_push_N,
                             f"{push_map.delta_v(cell):.6g}", "" if result.fallen_above_N is None
                             else result.fallen_above_N, len(result.trials), tried, reasons])
    return text.getvalue()


def _map_line(number: int, push_map: PushMap) -> str:
    worst = push_map.worst_cell()
    if worst is None:
        return f"  map {number} ({push_map.map_set.label}): no cell finished"
    mean, area = push_map.mean_delta_v(), push_map.capability_area()
    area_text = (f"area {area:.4f} m^2/s^2" if area is not None else
                 "area - (needs every cell and >= 3 directions)")
    missing = len(push_map.grid.cells) - len(push_map.cells)
    return (f"  map {number} ({push_map.map_set.label}): worst {push_map.delta_v(worst):.3f} m/s "
            f"({push_map.cells[worst].max_push_N:g} N) at {worst[0]:g} deg, phase {worst[1]:g}; "
            f"mean {mean:.3f} m/s; {area_text}" + (f"; {missing} cells missing" if missing else ""))


def _count(n: int, what: str) -> str:
    return f"{n} {what}" + ("" if n == 1 else "s")


def push_map_summary(outcome: PushMapOutcome, grid: PushMapGrid, wall_time_s: float, files: Files = (),
                     store: Path | None = None) -> str:
    """The summary: the grid, what ran, and per map the worst cell, the mean and the capability area."""
    cells = len(grid.cells)
    head = (f"push-map: {_count(grid.directions, 'direction')} x {_count(grid.phases, 'phase')} = {cells} cells per map, "
            f"{len(outcome.maps)} map{'s' if len(outcome.maps) != 1 else ''}; {outcome.ran} cells searched, "
            f"{outcome.reused} from the store" + (f" ({store})" if store is not None else ""))
    lines = [head, *(_map_line(i, m) for i, m in enumerate(outcome.maps, start=1)),
             f"  wall time {wall_time_s:.1f} s"]
    lines += [f"  {label}: {path}" for label, path in files]
    return "\n".join(lines)
