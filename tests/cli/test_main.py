"""The command line never runs another experiment than asked: every option is applied (read back from the JSON)
or refused with one line and exit status 2 before the run starts; Ctrl-C keeps what was produced."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def run_cli(*args: str, env: dict[str, str] | None = None, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "run_sim.py"), *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=600)


def run_main(capsys, *args: str) -> tuple[int, str, str]:
    """``run_sim.py ARGS`` in this process: (exit status, stdout, stderr)."""
    from cli.main import main

    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def run_json(tmp_path: Path, *args: str) -> dict:
    path = tmp_path / "out.json"
    out = run_cli(*args, "--json", str(path), "--no-output", "--quiet")
    assert out.returncode == 0, out.stderr
    return json.loads(path.read_text())


def test_help_lists_scenarios_and_a_scenarios_help_its_defaults():
    out = run_cli("--help")
    assert out.returncode == 0
    for name in ("step-in-place", "push", "walk", "stairs", "passage", "point-feet", "max-push", "stand",
                 "ipf-stairs-push", "ipf-point-feet"):
        assert f"  {name} " in out.stdout
    push = run_cli("push", "--help")
    assert push.returncode == 0
    assert "150 N toward 0 deg at 2.4 s for 0.1 s" in push.stdout and "duration   10 s" in push.stdout
    assert "0.8 s period" in push.stdout and "feet       finite" in push.stdout
    passage = run_cli("passage", "--help").stdout
    assert "0.3 s period" in passage and "feet       point" in passage and "not on this terrain" in passage


@pytest.mark.parametrize(
    "args, message",
    [
        (("moonwalk",), "moonwalk"),
        (("push", "--push-force", "nan"), "--push-force: must be finite"),
        (("push", "--push-duration", "-0.1"), "--push-duration: must be a positive time"),
        (("push", "--push-duration", "0"), "--push-duration: must be a positive time"),
        (("push", "--strategies", "ankle,teleport"), "teleport"),
        (("push", "--strategies", ""), "--strategies"),
        (("push", "--push-direction", "0,90"), "--push-direction: must be a number"),
        (("stairs", "--planner", "lip"), "LIP baseline"),
        (("push", "--duration", "2"), "does not fall inside the 2 s run"),
        (("push", "--push-time", "5", "--duration", "3"), "does not fall inside the 3 s run"),
        (("push", "--push-force", "1e9"), "times the robot's weight"),
        (("push", "--push-force", "0", "--push-time", "1.0"), "--push-time has no effect"),
        (("step-in-place", "--push-time", "1.0"), "has no push to change"),
        (("stand", "--strategies", "ankle"), "unrecognized arguments: --strategies"),
        (("ipf-stairs-push", "--push-force", "10"), "unrecognized arguments: --push-force"),
        (("push", "--planner", "lip", "--strategies", "ankle"), "NMPC only"),
        (("push", "--plot", "out.txt"), "--plot"),
        (("push", "--rrd", "out.mp4"), "must end in .rrd"),
        (("push", "--video", "out.avi"), "must end in .mp4"),
        (("push", "--push-phase", "1.0"), "--push-phase: must be a fraction of the step in [0, 1)"),
        (("push", "--push-phase", "0.5", "--push-time", "2.0"), "--push-time: not allowed with argument --push-phase"),
        (("push", "--push-dv", "-0.2"), "--push-dv: must be >= 0"),
        (("push", "--push-dv", "nan"), "--push-dv: must be finite"),
        (("push", "--push-dv", "0.5", "--push-force", "10"), "--push-force: not allowed with argument --push-dv"),
        (("max-push", "--push-phase", "1.5"), "--push-phase: must be a fraction of the step in [0, 1)"),
        (("max-push", "--scenario", "stairs"), "--scenario: invalid choice: 'stairs'"),
        (("push", "--nmpc-solver", "osqp"), "--nmpc-solver: invalid choice: 'osqp'"),
        (("push", "--wbc-solver", "quadprog"), "--wbc-solver: invalid choice: 'quadprog'"),
        (("stand", "--nmpc-solver", "proxqp"), "unrecognized arguments: --nmpc-solver"),
        (("push", "--planner", "lip", "--nmpc-solver", "proxqp"), "--nmpc-solver ([solvers] nmpc) applies to the NMPC only"),
        (("max-push", "--planner", "lip", "--nmpc-solver", "proxqp"), "--nmpc-solver applies to the NMPC only"),
        (("max-push", "--wbc-solver", "osqp"), "--wbc-solver: invalid choice: 'osqp'"),
        (("max-push", "--resolution", "0"), "--resolution must be in (0, --max-force 400) N, got 0.0 N"),
        (("max-push", "--resolution", "-1"), "--resolution: must be >= 0"),
        (("max-push", "--max-force", "50", "--resolution", "60"), "--resolution must be in (0, --max-force 50) N"),
        (("max-push", "--max-force", "0"), "--max-force must be a positive force, got 0.0 N"),
        (("max-push", "--max-force", "1e9"), "times the robot's weight"),
    ],
)
def test_bad_input_is_refused_in_one_line_before_the_run(capsys, args, message):
    start = time.perf_counter()
    status, out, err = run_main(capsys, *args, "--quiet")
    assert status == 2, out + err
    assert message in err
    assert len(err.strip().splitlines()) == 1, err
    assert time.perf_counter() - start < 5.0  # refused before the simulation (a run takes 8 s or more)


def test_output_paths_are_checked_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    status, _, err = run_main(capsys, "stand", "--json", str(blocker / "out.json"), "--quiet")
    assert status == 2 and "is not a directory" in err
    fake = tmp_path / "fake_site"
    fake.mkdir()
    (fake / "imageio_ffmpeg.py").write_text("raise ImportError('not installed')\n")
    env = {**os.environ, "PYTHONPATH": str(fake)}
    out = run_cli("stand", "--video", str(tmp_path / "v.mp4"), "--quiet", env=env)
    assert out.returncode == 2 and 'pip install -e ".[video]"' in out.stderr


def test_viewer_without_display_says_why():
    env = {key: value for key, value in os.environ.items() if key not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = run_cli("stand", "--viewer", "--quiet", env=env)
    assert out.returncode == 2 and "DISPLAY" in out.stderr


def test_push_options_compose_field_by_field(tmp_path):
    result = run_json(tmp_path, "stand", "--duration", "1.0", "--push-force", "30", "--push-time", "0.2",
                      "--push-duration", "0.3")
    assert result["push"]["force_N"] == 30.0 and result["push"]["time_s"] == 0.2
    assert result["push"]["duration_s"] == 0.3 and result["push"]["direction_deg"] == 0.0
    assert result["push"]["delta_v_mps"] == pytest.approx(9.0 / 30.854, rel=1e-4)
    assert result["verdict"] in ("recovered", "not_recovered") and result["verdict_reason"]
    none = run_json(tmp_path, "stand", "--duration", "0.3", "--push-force", "0")
    assert none["push"] is None


@pytest.mark.slow
def test_the_push_scenario_takes_each_push_field_alone(tmp_path):
    result = run_json(tmp_path, "push", "--push-time", "1.0", "--push-duration", "0.3", "--push-direction", "90",
                      "--duration", "5.3")
    push = result["push"]
    assert (push["force_N"], push["direction_deg"], push["time_s"], push["duration_s"]) == (150.0, 90.0, 1.0, 0.3)
    assert push["side"] in ("inward", "outward")
    assert result["duration_requested_s"] == 5.3 and result["command_line"].startswith("run_sim.py push")
    assert result["schema_version"] == 2 and result["version"] and result["git_commit"]


def test_config_file_sets_the_run_and_the_command_line_overrides_it(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('scenario = "stand"\nduration_s = 0.4\n[push]\nforce_N = 10.0\ntime_s = 0.05\n')
    result = run_json(tmp_path, "--config", str(config))
    assert result["scenario"] == "stand" and result["sim_time_s"] == pytest.approx(0.4, abs=2e-3)
    assert result["push"]["force_N"] == pytest.approx(10.0) and result["push"]["time_s"] == 0.05
    overridden = run_json(tmp_path, "--config", str(config), "--push-force", "20", "--duration", "0.3")
    assert overridden["push"]["force_N"] == 20.0 and overridden["duration_requested_s"] == 0.3
    mismatch = run_cli("push", "--config", str(config), "--quiet")
    assert mismatch.returncode == 2 and "sets scenario 'stand'" in mismatch.stderr
    short = tmp_path / "short.toml"
    short.write_text("[gait]\nstep_period_s = 0.05\n")
    out = run_cli("step-in-place", "--config", str(short), "--quiet")
    assert out.returncode == 2 and "shorter than the NMPC interval" in out.stderr


def test_a_run_writes_its_recording_and_plot_under_runs_by_default(tmp_path):
    out = run_cli("stand", "--duration", "0.2", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    written = sorted(path.suffix for path in (tmp_path / "runs").iterdir())
    assert written == [".png", ".rrd"]
    assert "verdict" in out.stdout and "rerun runs/stand-" in out.stdout
    assert not list(tmp_path.glob("MUJOCO_LOG.TXT"))


def test_ctrl_c_stops_cleanly_and_keeps_a_consistent_json(tmp_path):
    path = tmp_path / "interrupted.json"
    process = subprocess.Popen([sys.executable, str(ROOT / "run_sim.py"), "stand", "--duration", "60", "--json",
                                str(path), "--no-output", "--quiet"], cwd=tmp_path, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    time.sleep(6.0)  # imports (~2 s), then a few seconds of simulation
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert len(stderr.strip().splitlines()) == 1 and "interrupted" in stderr and "Traceback" not in stderr
    result = json.loads(path.read_text())
    assert result["interrupted"] is True and result["verdict"] == "not_recovered"
    assert 0.0 < result["sim_time_s"] < 60.0
    assert not list(tmp_path.glob(".*partial*"))


@pytest.mark.slow
def test_push_velocity_change_and_phase_convert_exactly(tmp_path):
    result = run_json(tmp_path, "push", "--push-dv", "0.4", "--push-phase", "0.5", "--duration", "2.8")
    push = result["push"]
    assert push["time_s"] == pytest.approx(2.6) and push["phase"] == pytest.approx(0.5)
    assert push["force_N"] == pytest.approx(result["mass_kg"] * 0.4 / 0.1)
    assert push["delta_v_mps"] == pytest.approx(0.4)
    assert push["side"] == "forward"


@pytest.mark.slow
def test_the_timing_strategy_reaches_the_nmpc(tmp_path):
    result = run_json(tmp_path, "push", "--strategies", "ankle,hip,step,height,timing", "--push-force", "60",
                      "--push-direction", "270", "--duration", "3.0")
    assert result["strategies"] == "ankle,hip,step,height,timing"
    nmpc = result["nmpc"]
    assert any(nmpc["timing_searched"]) and min(nmpc["touchdown_time"][25:]) < 3.0  # the step at 2.2-3.0 s shortened


def test_max_push_phase_and_scenario_reach_every_search():
    """``max-push --push-phase`` and ``--scenario`` set each direction's search (whose JSON carries them:
    tests/scenarios/test_max_push.py); without them the paper's push at 2.4 s on the push scenario."""
    from cli.requests import max_push_queries
    from cli.options import build_parser

    args = build_parser().parse_args(["max-push", "--push-direction", "90,270", "--push-phase", "0.5",
                                      "--scenario", "walk"])
    queries = max_push_queries(args)
    assert [(q.direction_deg, q.push_phase, q.scenario) for q in queries] == [(90.0, 0.5, "walk"),
                                                                              (270.0, 0.5, "walk")]
    assert queries[0].push_start_s() == pytest.approx(2.6)  # phase 0.5 of the step in progress at 2.4 s
    default = max_push_queries(build_parser().parse_args(["max-push"]))[0]
    assert (default.push_phase, default.scenario, default.push_start_s()) == (None, "push", 2.4)


def test_the_solver_options_reach_the_run_and_its_json(tmp_path):
    """--wbc-solver and --nmpc-solver run the back-ends asked for: the JSON and the summary name them; a
    [solvers] file sets them and the command line overrides it."""
    result = run_json(tmp_path, "stand", "--wbc-solver", "proxqp", "--duration", "0.3")
    assert result["wbc_qp_backend"] == "proxqp"
    assert run_json(tmp_path, "stand", "--duration", "0.3")["wbc_qp_backend"] == "daqp"
    config = tmp_path / "solvers.toml"
    config.write_text('[solvers]\nnmpc = "daqp"\nwhole_body = "proxqp"\n')
    from_file = run_json(tmp_path, "push", "--config", str(config), "--push-force", "0", "--duration", "0.8",
                         "--nmpc-solver", "proxqp")
    assert (from_file["nmpc_qp_solver"], from_file["wbc_qp_backend"]) == ("proxqp", "proxqp")
    off_plan = from_file["nmpc"]["dcm_error"]  # the first update has no plan to compare with: null
    assert off_plan[0] == [None, None] and len(off_plan) == len(from_file["nmpc"]["t"]) == 8
    # the same norm as the report's (math.hypot can differ from numpy's in the last bit)
    assert from_file["max_dcm_error_m"] == float(np.linalg.norm(np.array(off_plan[1:]), axis=1).max()) > 0.0
    out = run_cli("stand", "--wbc-solver", "proxqp", "--duration", "0.3", "--no-output")
    assert out.returncode == 0 and "whole-body QP  proxqp," in out.stdout


def test_the_nmpc_runs_on_daqp_by_default_and_on_the_solver_asked_for(tmp_path):
    """The closed loop's NMPC back-end is DAQP with quadprog as its backup; --nmpc-solver quadprog runs quadprog
    alone (its backup would be itself): both read back from the run's JSON."""
    default = run_json(tmp_path, "push", "--push-force", "0", "--duration", "0.5")
    assert (default["nmpc_qp_solver"], default["nmpc_backup_qp_solver"]) == ("daqp", "quadprog")
    asked = run_json(tmp_path, "push", "--push-force", "0", "--duration", "0.5", "--nmpc-solver", "quadprog")
    assert (asked["nmpc_qp_solver"], asked["nmpc_backup_qp_solver"]) == ("quadprog", None)
    assert asked["nmpc_updates"] == default["nmpc_updates"] > 0


def _synthetic_trial(query, force_N: float):
    """A trial that recovers up to 123 N (no simulation)."""
    from scenarios.max_push import Trial
    from scenarios.result import Verdict

    return Trial(force_N, Verdict.RECOVERED if force_N <= 123.0 else Verdict.FELL, "synthetic")


@pytest.mark.parametrize(("args", "max_force", "resolution"),
                         [((), 400.0, 5.0), (("--resolution", "1", "--max-force", "300"), 300.0, 1.0)])
def test_max_push_search_range_changes_the_search_and_its_json(monkeypatch, tmp_path, capsys, args, max_force,
                                                               resolution):
    """``max-push --max-force / --resolution`` set the search's range (the push map's defaults without them): the
    search tries the range's end and stops at a bracket no wider than the resolution, and the JSON and the summary
    name the range."""
    import contextlib

    import scenarios.push_branches
    from scenarios.max_push import _InlineExecutor

    monkeypatch.setattr("cli.jobs.push_trial", _synthetic_trial)
    monkeypatch.setattr(scenarios.push_branches, "trial_pool", lambda processes: contextlib.nullcontext(_InlineExecutor()))
    path = tmp_path / "search.json"
    status, out, err = run_main(capsys, "max-push", *args, "--processes", "1", "--json", str(path), "--no-output")
    assert status == 0, out + err
    document = json.loads(path.read_text())
    assert (document["max_force_N"], document["resolution_N"]) == (max_force, resolution)
    (result,) = document["results"]
    assert [force for force, _ in result["tried"][:2]] == [0.0, max_force]
    assert result["max_push_N"] <= 123.0 < result["fallen_above_N"]
    assert result["fallen_above_N"] - result["max_push_N"] <= resolution
    assert result["fallen_above_N"] - result["max_push_N"] > resolution / 2.0  # no bisection step more than asked
    assert f"to {resolution:g} N in [0, {max_force:g}] N" in out


def test_max_push_solver_options_reach_every_search():
    from cli.requests import max_push_queries
    from cli.options import build_parser

    args = build_parser().parse_args(["max-push", "--push-direction", "0,90", "--nmpc-solver", "daqp",
                                      "--wbc-solver", "proxqp"])
    queries = max_push_queries(args)
    assert [(q.nmpc_solver, q.wbc_solver) for q in queries] == [("daqp", "proxqp")] * 2
    experiment = queries[1].experiment(50.0)
    assert (experiment.nmpc_solver, experiment.wbc_solver) == ("daqp", "proxqp")
    assert queries[0].solver_names() == {"nmpc": "daqp", "whole_body": "proxqp"}
    default = max_push_queries(build_parser().parse_args(["max-push", "--planner", "lip"]))[0]
    assert default.solver_names() == {"nmpc": None, "whole_body": "daqp"}
