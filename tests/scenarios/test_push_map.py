"""The push map without simulation: the grid, the phase-to-time conversion, the per-cell bisection (the max-push
rule) on a synthetic robot whose threshold depends on direction and phase, the figures, the shared 0 N trial, and
the store: an interrupted map resumes with only its missing cells."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from executor_testing import StallingExecutor, first_submissions
from planner import Strategies
from scenarios.errors import ConfigError
from scenarios.max_push import MaxPushQuery, Trial, _InlineExecutor, find_max_push
from scenarios.push_map import MapSet, PushMapGrid, SearchRange, run_push_maps
from scenarios.push_map_store import CellStore, cell_configuration, cell_key, code_version
from scenarios.result import Verdict

MASS_KG = 30.0
"""A round mass for the velocity changes of the synthetic robot [kg]."""


def threshold_N(direction_deg: float, phase: float) -> float:
    """The synthetic robot's largest recovered push [N]: weak sideways, weaker late in the step."""
    return 60.0 + 140.0 * abs(math.cos(math.radians(direction_deg))) - 40.0 * phase


def fake_trial(query: MaxPushQuery, force_N: float) -> Trial:
    recovered = force_N < threshold_N(query.direction_deg, query.push_phase)
    return Trial(force_N, Verdict.RECOVERED if recovered else Verdict.FELL, "" if recovered else "synthetic fall")


def strong_at_180(query: MaxPushQuery, force_N: float) -> Trial:
    """Recovers every backward push (a cell that ends with its first round, both ends), else as fake_trial."""
    if query.direction_deg == 180.0:
        return Trial(force_N, Verdict.RECOVERED, "")
    return fake_trial(query, force_N)


def test_the_grid_spaces_directions_from_0_deg_and_phases_in_0_1():
    grid = PushMapGrid(8, 4)
    assert grid.directions_deg == (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
    assert grid.phase_values == (0.0, 0.25, 0.5, 0.75)
    assert len(grid.cells) == 32 and grid.cells[:2] == [(0.0, 0.0), (0.0, 0.25)]
    assert PushMapGrid(3, 1).directions_deg == pytest.approx((0.0, 120.0, 240.0))
    for bad in ({"directions": 0}, {"phases": 0}, {"phases": 1.5}):
        with pytest.raises(ConfigError, match=f"--{next(iter(bad))}"):
            PushMapGrid(**bad)


def test_a_cells_phase_becomes_the_push_time_of_the_step_in_progress_at_2_4_s():
    """Stepping in place, 0.8 s steps: the step in progress at 2.4 s runs 2.2-3.0 s."""
    times = [MapSet().query(90.0, phase).push_start_s() for phase in PushMapGrid(1, 4).phase_values]
    assert times == pytest.approx([2.2, 2.4, 2.6, 2.8])
    query = MapSet(strategies=Strategies.from_names("ankle")).query(45.0, 0.5)
    assert (query.direction_deg, query.push_phase, query.strategies_label) == (45.0, 0.5, "ankle")


def test_each_cell_is_the_max_push_bisection_of_its_direction_and_phase():
    grid = PushMapGrid(4, 2)
    outcome = run_push_maps([MapSet()], grid, fake_trial, _InlineExecutor(), mass_kg=MASS_KG, version="test")
    push_map = outcome.maps[0]
    assert push_map.complete and outcome.ran == 8 and outcome.reused == 0 and not outcome.interrupted
    for (direction, phase), result in push_map.cells.items():
        limit = threshold_N(direction, phase)
        assert result.max_push_N < limit <= result.fallen_above_N
        assert result.fallen_above_N - result.max_push_N <= 5.0
        alone = find_max_push(MapSet().query(direction, phase), fake_trial)
        assert result.tried == alone.tried  # the same forces as max-push, in the same order
        assert result.max_delta_v_mps == pytest.approx(result.max_push_N * 0.1 / MASS_KG)
    worst = push_map.worst_cell()
    assert worst in ((90.0, 0.5), (270.0, 0.5))  # sideways, late in the step
    assert worst == (90.0, 0.5)  # the first of the two equal ones in grid order
    values = [push_map.delta_v(cell) for cell in grid.cells]
    assert push_map.mean_delta_v() == pytest.approx(np.mean(values))


def test_the_capability_area_is_the_mean_over_phases_of_the_delta_v_polygon():
    grid = PushMapGrid(8, 2)
    push_map = run_push_maps([MapSet()], grid, fake_trial, _InlineExecutor(), mass_kg=MASS_KG,
                             version="test").maps[0]
    areas = []
    for phase in grid.phase_values:  # shoelace formula on the Cartesian vertices
        angles = np.radians(grid.directions_deg)
        radii = np.array([push_map.delta_v((d, phase)) for d in grid.directions_deg])
        x, y = radii * np.cos(angles), radii * np.sin(angles)
        areas.append(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    assert push_map.capability_area() == pytest.approx(np.mean(areas))
    two = run_push_maps([MapSet()], PushMapGrid(2, 1), fake_trial, _InlineExecutor(), mass_kg=MASS_KG,
                        version="test").maps[0]
    assert two.capability_area() is None and two.mean_delta_v() is not None


def test_the_no_push_trial_runs_once_per_map():
    calls: list[tuple[str | None, float]] = []

    def counting(query: MaxPushQuery, force_N: float) -> Trial:
        calls.append((query.strategies_label, force_N))
        return fake_trial(query, force_N)

    sets = [MapSet(strategies=Strategies.from_names("ankle")), MapSet()]
    outcome = run_push_maps(sets, PushMapGrid(4, 2), counting, _InlineExecutor(), mass_kg=MASS_KG, version="t")
    assert sorted(label for label, force in calls if force == 0.0) == ["ankle", "ankle,hip,step,height,timing"]
    for push_map in outcome.maps:
        assert all(result.trials[0].force_N == 0.0 and result.trials[0].recovered
                   for result in push_map.cells.values())


def test_an_interrupted_map_resumes_with_only_its_missing_cells(tmp_path):
    store = CellStore(tmp_path / "cells")
    grid = PushMapGrid(2, 1)  # 0 deg needs a bisection, 180 deg ends with its first round
    stop = threading.Event()
    first = run_push_maps([MapSet()], grid, strong_at_180, _InlineExecutor(), store=store, mass_kg=MASS_KG,
                          version="v1", stop_requested=stop.is_set, on_cell=lambda m, r, stored: stop.set())
    assert first.interrupted and list(first.maps[0].cells) == [(180.0, 0.0)]
    assert len(list(store.root.glob("*.json"))) == 1 and not list(store.root.glob(".*"))

    ran: list[tuple[float, float]] = []

    def counting(query: MaxPushQuery, force_N: float) -> Trial:
        ran.append((query.direction_deg, force_N))
        return strong_at_180(query, force_N)

    told: list[tuple[float, bool]] = []
    second = run_push_maps([MapSet()], grid, counting, _InlineExecutor(), store=store, mass_kg=MASS_KG,
                           version="v1", on_cell=lambda m, r, stored: told.append((r.query.direction_deg, stored)))
    assert not second.interrupted and (second.ran, second.reused) == (1, 1)
    assert {direction for direction, _ in ran} == {0.0}
    assert told == [(180.0, True), (0.0, False)]
    assert second.maps[0].cells[(180.0, 0.0)].tried == first.maps[0].cells[(180.0, 0.0)].tried
    assert second.maps[0].cells[(180.0, 0.0)].mass_kg == MASS_KG

    ran.clear()
    again = run_push_maps([MapSet()], grid, counting, _InlineExecutor(), store=store, mass_kg=MASS_KG, version="v1")
    assert ran == [] and again.reused == 2
    run_push_maps([MapSet()], grid, counting, _InlineExecutor(), store=store, mass_kg=MASS_KG, version="v1",
                  recompute=True)
    assert {direction for direction, _ in ran} == {0.0, 180.0}
    ran.clear()
    run_push_maps([MapSet()], grid, counting, _InlineExecutor(), store=store, mass_kg=MASS_KG, version="v2")
    assert {direction for direction, _ in ran} == {0.0, 180.0}  # other code: nothing reused


def test_a_cell_key_changes_with_anything_that_decides_its_verdicts():
    query = MapSet().query(0.0, 0.25)
    base = cell_key(cell_configuration(query, 400.0, 5.0, "v"))
    assert base == cell_key(cell_configuration(MapSet().query(0.0, 0.25), 400.0, 5.0, "v"))
    others = [cell_configuration(MapSet().query(0.0, 0.5), 400.0, 5.0, "v"),
              cell_configuration(MapSet(seed=1).query(0.0, 0.25), 400.0, 5.0, "v"),
              cell_configuration(MapSet(planner="lip").query(0.0, 0.25), 400.0, 5.0, "v"),
              cell_configuration(query, 300.0, 5.0, "v"), cell_configuration(query, 400.0, 10.0, "v"),
              cell_configuration(query, 400.0, 5.0, "w")]
    assert len({base, *(cell_key(c) for c in others)}) == len(others) + 1
    assert code_version().startswith("0.1.0")


def test_a_stored_cell_of_another_configuration_is_not_read(tmp_path):
    store = CellStore(tmp_path)
    configuration = cell_configuration(MapSet().query(0.0, 0.0), 400.0, 5.0, "v")
    store.save(configuration, {"max_push_N": 1.0})
    assert store.load(configuration) == {"max_push_N": 1.0}
    store.path(configuration).write_text("{not json")
    assert store.load(configuration) is None


def test_a_stop_request_cancels_the_trials_not_started_and_keeps_the_finished_cells():
    executor = StallingExecutor(first_submissions(2))  # the shared 0 N trial and 400 N at 0 deg; no other 400 N
    grid = PushMapGrid(4, 1)
    stop = threading.Event()
    threading.Timer(0.2, stop.set).start()
    outcome = run_push_maps([MapSet()], grid, strong_at_180, executor, mass_kg=MASS_KG, version="t",
                            stop_requested=stop.is_set, poll_interval_s=0.02)
    assert outcome.interrupted and outcome.ran == 0  # the round was cut short: no cell counts
    assert executor.pending and all(future.cancelled() for future in executor.pending)


def test_bad_search_ranges_are_refused_naming_the_option():
    with pytest.raises(ConfigError, match="--resolution"):
        SearchRange(100.0, 100.0)
    with pytest.raises(ConfigError, match="--max-force"):
        SearchRange(0.0, 5.0)
