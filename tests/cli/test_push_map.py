"""``run_sim.py push-map``: every option applied or refused in one line (exit 2) before the run; map.json, map.csv
and the figures written; a rerun reads the finished cells back; ``--force`` searches again. A synthetic robot and
an in-process executor replace the closed loop, except in the slow end-to-end test of both engines."""

from __future__ import annotations

import contextlib
import csv
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import pytest

import cli.push_map
from scenarios.max_push import MaxPushQuery, Trial, _InlineExecutor
from scenarios.result import Verdict

ROOT = Path(__file__).resolve().parents[2]
RUNS: list[tuple[float, float | None, float]] = []
"""The synthetic trials run: (direction, phase, force)."""


def threshold_N(direction_deg: float, phase: float) -> float:
    """The synthetic robot's largest recovered push [N]."""
    return 80.0 + 100.0 * max(math.cos(math.radians(direction_deg)), 0.0) - 20.0 * phase


def fake_trial(query: MaxPushQuery, force_N: float) -> Trial:
    RUNS.append((query.direction_deg, query.push_phase, force_N))
    if force_N < threshold_N(query.direction_deg, query.push_phase):
        return Trial(force_N, Verdict.RECOVERED, "synthetic: recovered")
    return Trial(force_N, Verdict.FELL, "synthetic: torso tilted")


@pytest.fixture(autouse=True)
def synthetic_robot(monkeypatch):
    RUNS.clear()
    monkeypatch.setattr(cli.push_map, "TRIAL_RUNNER", fake_trial)
    monkeypatch.setattr(cli.push_map, "EXECUTOR_FACTORY", lambda: contextlib.nullcontext(_InlineExecutor()))


def run_main(capsys, *args: str) -> tuple[int, str, str]:
    from cli.main import main

    status = main(["push-map", *args])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.mark.parametrize(
    "args, message",
    [
        (("--ray-address", "auto"), "--ray-address applies to --engine ray only"),
        (("--engine", "local", "--ray-address", "10.0.0.1:6379"), "--ray-address applies to --engine ray only"),
        (("--directions", "0"), "--directions: must be >= 1"),
        (("--phases", "two"), "--phases: must be an integer"),
        (("--strategies", "ankle;ankle"), "--strategies: a value given twice"),
        (("--strategies", "ankle,hip;hip,ankle"), "--strategies: the same strategies twice"),
        (("--strategies", "ankle;teleport"), "teleport"),
        (("--strategies", "ankle;"), "--strategies: an empty value"),
        (("--planner", "nmpc;mpc"), "--planner: unknown planner 'mpc'"),
        (("--planner", "lip", "--strategies", "ankle"), "NMPC only"),
        (("--max-force", "100", "--resolution", "100"), "--resolution must be in (0, --max-force 100) N"),
        (("--max-force", "0"), "--max-force must be a positive force"),
        (("--max-force", "1e9"), "times the robot's weight"),
        (("--scenario", "stairs"), "--scenario: invalid choice"),
        (("--push-time", "2.0"), "unrecognized arguments: --push-time"),
        (("--push-duration", "0"), "--push-duration: must be a positive time"),
        (("--feet", "hand"), "--feet: invalid choice: 'hand'"),
        (("--engine", "dask"), "--engine: invalid choice: 'dask'"),
        (("--seed", "one"), "--seed: invalid int value: 'one'"),
        (("--nmpc-solver", "osqp"), "--nmpc-solver: invalid choice: 'osqp'"),
        (("--wbc-solver", "quadprog"), "--wbc-solver: invalid choice: 'quadprog'"),
        (("--planner", "lip", "--nmpc-solver", "proxqp"), "--nmpc-solver applies to the NMPC only"),
    ],
)
def test_bad_options_are_refused_in_one_line_before_the_run(capsys, tmp_path, args, message):
    status, out, err = run_main(capsys, *args, "--out", str(tmp_path / "map"), "--quiet")
    assert status == 2, out + err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert RUNS == [] and not (tmp_path / "map").exists()  # refused before any trial ran


def test_out_must_be_a_writable_folder(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    status, _, err = run_main(capsys, "--out", str(blocker), "--quiet")
    assert status == 2 and "--out" in err and "is not a directory" in err


def test_engine_ray_without_ray_names_the_extra(capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    status, _, err = run_main(capsys, "--engine", "ray", "--out", str(tmp_path), "--quiet")
    assert status == 2 and err.strip() == 'run_sim.py: error: --engine ray needs the ray extra: pip install -e ".[ray]"'


def test_a_map_writes_json_csv_and_png_and_a_rerun_reads_it_back(capsys, tmp_path):
    out_dir = tmp_path / "map"
    status, out, err = run_main(capsys, "--directions", "4", "--phases", "2", "--out", str(out_dir), "--verbose")
    assert status == 0, err
    assert {p.name for p in out_dir.iterdir()} == {"map.json", "map.csv", "map.png", "cells"}
    assert len(list((out_dir / "cells").glob("*.json"))) == 8
    document = json.loads((out_dir / "map.json").read_text())
    assert document["grid"] == {"directions_deg": [0.0, 90.0, 180.0, 270.0], "phases": [0.0, 0.5]}
    assert (document["max_force_N"], document["resolution_N"], document["cells_searched"]) == (400.0, 5.0, 8)
    push_map = document["maps"][0]
    assert push_map["complete"] and push_map["strategies"] == "ankle,hip,step,height,timing"
    cells = {(c["direction_deg"], c["push_phase"]): c for c in push_map["cells"]}
    for (direction, phase), cell in cells.items():
        limit = threshold_N(direction, phase)
        assert cell["max_push_N"] < limit <= cell["fallen_above_N"]
        assert cell["max_delta_v_mps"] == pytest.approx(cell["max_push_N"] * 0.1 / document["mass_kg"])
        assert cell["push_time_s"] == pytest.approx(2.2 + 0.8 * phase)
        assert all(t["verdict"] in ("recovered", "fell") for t in cell["trials"])
        assert cell["fall_reasons"] and set(cell["fall_reasons"]) == {"synthetic: torso tilted"}
    worst = push_map["summary"]["worst_cell"]
    assert (worst["direction_deg"], worst["phase"]) == (90.0, 0.5)
    rows = list(csv.DictReader((out_dir / "map.csv").open()))
    assert len(rows) == 8 and float(rows[0]["max_push_N"]) == cells[(0.0, 0.0)]["max_push_N"]
    assert rows[0]["tried"].startswith("0:recovered 400:fell")
    assert "worst" in out and "90 deg, phase 0.5" in out and "area" in out and "8 cells searched" in out
    assert sum("push-map: " in line and "max push" in line for line in err.splitlines()) == 8  # --verbose

    RUNS.clear()
    status, out, err = run_main(capsys, "--directions", "4", "--phases", "2", "--out", str(out_dir), "--quiet")
    assert status == 0 and RUNS == []
    again = json.loads((out_dir / "map.json").read_text())
    assert again["cells_searched"] == 0 and again["cells_from_store"] == 8
    assert again["maps"] == document["maps"]

    status, _, _ = run_main(capsys, "--directions", "4", "--phases", "2", "--out", str(out_dir), "--quiet",
                            "--force")
    assert status == 0 and {(d, p) for d, p, _ in RUNS} == {(d, p) for d in (0.0, 90.0, 180.0, 270.0)
                                                             for p in (0.0, 0.5)}


def test_several_sets_give_one_map_each_and_a_comparison(capsys, tmp_path):
    status, out, err = run_main(capsys, "--directions", "2", "--phases", "1", "--planner", "nmpc;lip",
                                "--strategies", "ankle;ankle,hip,step,height", "--max-force", "200",
                                "--resolution", "20", "--out", str(tmp_path), "--quiet")
    assert status == 0, err
    document = json.loads((tmp_path / "map.json").read_text())
    assert [(m["planner"], m["strategies"]) for m in document["maps"]] == [
        ("nmpc", "ankle"), ("nmpc", "ankle,hip,step,height"), ("lip", None)]
    assert (tmp_path / "compare.png").stat().st_size > 0 and (tmp_path / "map.png").stat().st_size > 0
    assert all(t["force_N"] <= 200.0 for m in document["maps"] for c in m["cells"] for t in c["trials"])
    assert all(c["fallen_above_N"] - c["max_push_N"] <= 20.0 for m in document["maps"] for c in m["cells"])


def test_ctrl_c_keeps_the_finished_cells_and_exits_130(capsys, tmp_path, monkeypatch):
    import cli.main

    class StopAfterFirstCell(cli.main.StopRequest):
        """A Ctrl-C as soon as the first cell is stored."""

        def __call__(self) -> bool:
            return any((tmp_path / "cells").glob("*.json"))

    monkeypatch.setattr(cli.main, "StopRequest", StopAfterFirstCell)
    grid = ("--directions", "2", "--phases", "1", "--max-force", "150")  # 0 deg recovers 150 N: done first
    status, out, err = run_main(capsys, *grid, "--out", str(tmp_path), "--quiet")
    assert status == 130 and "interrupted" in err
    document = json.loads((tmp_path / "map.json").read_text())
    assert document["interrupted"] and len(document["maps"][0]["cells"]) == 1
    assert len(document["maps"][0]["missing_cells"]) == 1
    monkeypatch.undo()
    monkeypatch.setattr(cli.push_map, "TRIAL_RUNNER", fake_trial)
    monkeypatch.setattr(cli.push_map, "EXECUTOR_FACTORY", lambda: contextlib.nullcontext(_InlineExecutor()))
    assert document["maps"][0]["cells"][0]["direction_deg"] == 0.0
    RUNS.clear()
    status, _, _ = run_main(capsys, *grid, "--out", str(tmp_path), "--quiet")
    assert status == 0 and {direction for direction, _, _ in RUNS} == {180.0}  # only the missing cell


def test_feet_scenario_seed_duration_and_engine_reach_every_trial_and_the_json(capsys, tmp_path, monkeypatch):
    """Each option changes what the trials push (the queries they receive) and is read back from map.json."""
    queries: list[MaxPushQuery] = []

    def recording_trial(query: MaxPushQuery, force_N: float) -> Trial:
        queries.append(query)
        return fake_trial(query, force_N)

    monkeypatch.setattr(cli.push_map, "TRIAL_RUNNER", recording_trial)
    status, _, err = run_main(capsys, "--directions", "1", "--phases", "1", "--feet", "point", "--scenario", "walk",
                              "--seed", "7", "--push-duration", "0.2", "--engine", "local", "--max-force", "200",
                              "--resolution", "50", "--out", str(tmp_path), "--quiet")
    assert status == 0, err
    assert queries and {(q.feet, q.scenario, q.seed, q.push_duration_s) for q in queries} == {("point", "walk", 7, 0.2)}
    document = json.loads((tmp_path / "map.json").read_text())
    assert document["engine"] == "local"
    push_map = document["maps"][0]
    assert (push_map["feet"], push_map["scenario"], push_map["seed"], push_map["push_duration_s"]) == (
        "point", "walk", 7, 0.2)
    cell = push_map["cells"][0]
    assert cell["push_duration_s"] == 0.2 and cell["options"] == {"scenario": "walk", "seed": 7}
    # the velocity change uses the given duration: F T / m with T = 0.2 s
    assert cell["max_delta_v_mps"] == pytest.approx(cell["max_push_N"] * 0.2 / document["mass_kg"])

    queries.clear()
    status, _, err = run_main(capsys, "--directions", "1", "--phases", "1", "--feet", "point", "--max-force", "200",
                              "--resolution", "50", "--out", str(tmp_path / "point"), "--quiet")
    assert status == 0, err
    assert {q.scenario for q in queries} == {"point-feet"}  # --feet point alone pushes the point-feet scenario


def test_the_solver_options_reach_every_trial_the_json_and_the_cell_keys(capsys, tmp_path, monkeypatch):
    """--nmpc-solver and --wbc-solver set every cell's search (the LIP map takes the whole-body one only), are
    read back from map.json and the labels, and a cell searched with other solvers is another stored cell."""
    from scenarios.push_map_store import cell_configuration, cell_key

    queries: list[MaxPushQuery] = []

    def recording_trial(query: MaxPushQuery, force_N: float) -> Trial:
        queries.append(query)
        return fake_trial(query, force_N)

    monkeypatch.setattr(cli.push_map, "TRIAL_RUNNER", recording_trial)
    status, _, err = run_main(capsys, "--directions", "1", "--phases", "1", "--planner", "nmpc;lip",
                              "--nmpc-solver", "proxqp", "--wbc-solver", "proxqp", "--max-force", "200",
                              "--resolution", "50", "--out", str(tmp_path), "--quiet")
    assert status == 0, err
    assert {(q.planner, q.nmpc_solver, q.wbc_solver) for q in queries} == {("nmpc", "proxqp", "proxqp"),
                                                                           ("lip", None, "proxqp")}
    maps = json.loads((tmp_path / "map.json").read_text())["maps"]
    assert [m["solvers"] for m in maps] == [{"nmpc": "proxqp", "whole_body": "proxqp"},
                                            {"nmpc": None, "whole_body": "proxqp"}]
    assert maps[0]["label"].endswith(", QP proxqp (NMPC) / proxqp (whole body)")
    asked = next(q for q in queries if q.planner == "nmpc")
    keys = {cell_key(cell_configuration(query, 200.0, 50.0, "v")) for query in
            (asked, replace(asked, nmpc_solver=None), replace(asked, wbc_solver="daqp"))}
    assert len(keys) == 3
