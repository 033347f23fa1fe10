"""The hip-bound and G1-tick benchmarks run and report what they say (figures against their sources)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from controller.config import WBC_QP_BACKENDS
from planner import NmpcConfig
from planner.flywheel_bound import Flywheel1D, flywheel_push_bound
from scenarios.flywheel import upper_body_flywheel
from scenarios.run import robot_facts

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_hip_bound_reports_the_closed_form_of_the_robots_flywheels(tmp_path) -> None:
    out = _load("hip_bound").main(["--json", str(tmp_path / "bound.json")])
    assert json.loads((tmp_path / "bound.json").read_text()) == json.loads(json.dumps(out))
    forward = out["rows"][0]
    derived, facts, nmpc = upper_body_flywheel(), robot_facts(), NmpcConfig()
    expected = flywheel_push_bound(Flywheel1D(derived.inertia_y, derived.pitch_range[1], derived.pitch_torque),
                                   facts.mass_kg, nmpc.com_height, facts.gravity, 0.1, 0.1)
    assert forward["flywheel"].startswith("pitch forward")
    assert forward["one NMPC update later"]["push_force_N"] == pytest.approx(expected.push_force_N)
    assert forward["at the push"]["push_force_N"] > forward["one NMPC update later"]["push_force_N"] > 0.0


def test_g1_tick_runs_every_backend_and_support(tmp_path) -> None:
    rows = _load("g1_tick").main(["--ticks", "5", "--warmup", "2", "--json", str(tmp_path / "g1.json")])
    assert {(row["backend"], row["support"]) for row in rows} == {
        (backend, support) for backend in WBC_QP_BACKENDS for support in ("double", "single")}
    for row in rows:
        assert row["failures"] == 0 and row["tick_us"] > row["qp_solve_us"] > 0.0


def test_search_wall_time_exports_the_baseline_and_reads_each_commands_figures(tmp_path) -> None:
    bench = _load("search_wall_time")
    tree = bench.export("HEAD", tmp_path)
    assert (tree / "run_sim.py").is_file() and (tree / "scenarios" / "push_branches.py").is_file()
    max_push = tmp_path / "max_push.json"
    max_push.write_text(json.dumps({"results": [{"max_push_N": 256.2}, {"max_push_N": 87.5}]}))
    assert bench._figures("max-push", max_push) == [256.2, 87.5]
    gate = tmp_path / "gate.json"
    gate.write_text(json.dumps({"checks": [{"name": "forward", "measured": 256.2}, {"name": "stairs", "measured": None}]}))
    assert bench._figures("gate", gate) == {"forward": 256.2, "stairs": None}
    assert bench._figures("gate", tmp_path / "missing.json") is None  # a run that wrote nothing
    with pytest.raises(SystemExit):
        bench.main(["--rounds", "0"])
