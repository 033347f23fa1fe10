"""The benchmarks run and report what they say: the hip bound and the G1 tick against their sources, the revision
comparisons (wall time, instructions, the same results tick for tick) with their options."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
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
    sys.modules[name] = module  # a dataclass looks its module up while it is being defined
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


def test_side_names_name_the_baseline_revision_or_interpreter() -> None:
    _load("search_wall_time")  # puts benchmarks/ on the path
    import benchmark_revisions

    assert benchmark_revisions.side_names("accf3ae", None) == ("accf3ae", "this tree")
    assert benchmark_revisions.side_names(None, "/usr/bin/python3.11") == ("/usr/bin/python3.11", "this interpreter")


def test_search_wall_time_exports_the_baseline_and_reads_each_commands_figures(tmp_path) -> None:
    bench = _load("search_wall_time")
    import benchmark_revisions

    trees, executables = benchmark_revisions.paired_sides("HEAD", None, tmp_path)
    tree = trees["baseline"]
    assert (tree / "run_sim.py").is_file() and (tree / "scenarios" / "push_branches.py").is_file()
    assert trees["this"] == BENCHMARKS.parent and executables == {"baseline": sys.executable, "this": sys.executable}
    max_push = tmp_path / "max_push.json"
    max_push.write_text(json.dumps({"results": [{"max_push_N": 256.2}, {"max_push_N": 87.5}]}))
    assert bench._figures("max-push", max_push) == [256.2, 87.5]
    gate = tmp_path / "gate.json"
    gate.write_text(json.dumps({"checks": [{"name": "forward", "measured": 256.2}, {"name": "stairs", "measured": None}]}))
    assert bench._figures("gate", gate) == {"forward": 256.2, "stairs": None}
    assert bench._figures("gate", tmp_path / "missing.json") is None  # a run that wrote nothing
    with pytest.raises(SystemExit):
        bench.main(["--rounds", "0"])
    with pytest.raises(SystemExit, match="--baseline 'no-such-revision' is not a commit"):
        bench.main(["--baseline", "no-such-revision"])


CALLGRIND_SAMPLE = """events: Ir
ob=(1) /usr/lib/libpython3.11.so
fl=(1) ceval.c
fn=(1) eval
10 500
cob=(2) /site-packages/numpy/_core/_multiarray_umath.so
cfi=(2) umath.c
cfn=(2) add
calls=3 0
11 9000
+1 20
ob=(2)
fl=(2)
fn=(2)
5 700
ob=(3) /site-packages/daqp.cpython-311-x86_64-linux-gnu.so
fn=(3) daqp_solve
* 40
"""


def test_controller_instructions_counts_each_librarys_own_instructions(tmp_path) -> None:
    bench = _load("controller_instructions")
    out = tmp_path / "callgrind.out"
    out.write_text(CALLGRIND_SAMPLE)
    own = bench.self_instructions(out)
    # a call's inclusive cost (9000) is the callee's, counted where the callee's own lines are
    assert own == {"/usr/lib/libpython3.11.so": 520, "/site-packages/numpy/_core/_multiarray_umath.so": 700,
                   "/site-packages/daqp.cpython-311-x86_64-linux-gnu.so": 40}
    assert [bench.group_of(name) for name in own] == ["python interpreter", "numpy", "daqp"]
    assert bench.group_of("/x/numpy.libs/libscipy_openblas64_-1.so") == "blas"
    assert bench.group_of("/opt/lib/libfoo.so.2") == "libfoo.so.2"
    from collections import Counter

    longer = own + Counter({"/site-packages/daqp.cpython-311-x86_64-linux-gnu.so": 400})
    assert bench.per_tick(own, longer, 4) == {"daqp": 100.0}


def _refuses(bench, monkeypatch, bad_options: list[list[str]], good_options: list[str]) -> None:
    """An instruction-count benchmark refuses each of ``bad_options``, an unknown baseline, and no valgrind."""
    for bad in bad_options:
        with pytest.raises(SystemExit):
            bench.main(bad)
    with pytest.raises(SystemExit, match="--baseline 'no-such-revision' is not a commit"):
        bench.main(["--baseline", "no-such-revision"])
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(SystemExit, match="valgrind"):
        bench.main(good_options)


def test_controller_instructions_refuses_without_valgrind_or_with_no_ticks(monkeypatch) -> None:
    _refuses(_load("controller_instructions"), monkeypatch, [["--ticks", "0"], ["--warmup", "0"]], ["--ticks", "5"])


def test_controller_instructions_options_reach_the_counts_and_the_json(monkeypatch, tmp_path) -> None:
    """--ticks and --warmup go to each tree's count, --baseline adds an exported revision and the ratio; all of it
    is in the JSON (the counting itself replaced: it needs valgrind and a minute)."""
    bench = _load("controller_instructions")
    calls = []

    def fake_count(tree, work, ticks, warmup):
        calls.append((tree, ticks, warmup, (tree / "run_sim.py").is_file()))
        return {"daqp": 200.0 if tree == bench.ROOT else 100.0, "numpy": 50.0}

    monkeypatch.setattr(bench, "count", fake_count)
    monkeypatch.setattr(shutil, "which", lambda name: "/usr/bin/" + name)
    out = tmp_path / "instructions.json"
    bench.main(["--ticks", "7", "--warmup", "3", "--baseline", "HEAD", "--json", str(out)])
    written = json.loads(out.read_text())
    assert (written["ticks"], written["warmup"]) == (7, 3)
    assert {(ticks, warmup) for _, ticks, warmup, _ in calls} == {(7, 3)}
    assert sorted(written["instructions_per_tick"]) == ["HEAD", "this tree"]
    exported = [call for call in calls if call[0] != bench.ROOT]
    assert len(exported) == 1 and exported[0][3]  # the revision, exported with its files
    assert written["instructions_per_tick"]["this tree"]["total"] == 250.0
    assert written["ratio_to_baseline"] == pytest.approx(250.0 / 150.0)
    bench.main(["--ticks", "7", "--json", str(out)])
    assert "ratio_to_baseline" not in json.loads(out.read_text())


def test_controller_instructions_fills_the_kernels_cache_before_the_counted_replays(monkeypatch, tmp_path) -> None:
    """The inputs are recorded, then replayed once outside valgrind (what numba's cache lacks for the replay is
    compiled there, not in one of the counted replays; numba compiles for one generic CPU in every run), then
    replayed short and long under callgrind; the per-tick figure is the difference over the ticks between them
    (the running replaced)."""
    from collections import Counter

    bench = _load("controller_instructions")
    commands: list[list[str]] = []
    envs: list[dict[str, str]] = []
    monkeypatch.setattr(bench, "_run", lambda what, command, env: (commands.append(command), envs.append(env)))
    monkeypatch.setattr(bench, "self_instructions",
                        lambda out: Counter({"/lib/daqp.so": 1000.0 * int(out.name.split(".")[1])}))
    assert bench.count(bench.ROOT, tmp_path, 10, 2) == {"daqp": 1000.0}
    capture, warm, *counted = commands
    assert capture[3] == "capture" and capture[5] == "12"
    assert warm[0] == sys.executable and warm[3:] == ["replay", capture[4], "12"]
    assert sorted(command[-1] for command in counted) == ["12", "2"]
    assert all(command[0] == "valgrind" for command in counted)
    # one CPU for numba in every run: the cache the warm-up fills is the one the counted replays read
    assert {env["NUMBA_CPU_NAME"] for env in envs} == {"generic"}


@pytest.mark.slow
def test_controller_instructions_replays_the_controller_under_callgrind(tmp_path) -> None:
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed")
    bench = _load("controller_instructions")
    result = bench.main(["--ticks", "10", "--warmup", "2", "--json", str(tmp_path / "instructions.json")])
    counted = result["instructions_per_tick"]["this tree"]
    assert json.loads((tmp_path / "instructions.json").read_text()) == json.loads(json.dumps(result))
    assert (result["ticks"], result["warmup"]) == (10, 2)
    # the controller's tick runs the interpreter, numpy, Pinocchio and the QP solver, each for thousands of
    # instructions
    for group in ("python interpreter", "numpy", "pinocchio", "daqp"):
        assert counted["by_group"][group] > 1e4
    assert counted["total"] == pytest.approx(sum(counted["by_group"].values()))


def test_nmpc_instructions_counts_the_kernels_apart_and_refuses_bad_durations(monkeypatch) -> None:
    bench = _load("nmpc_instructions")
    assert bench.kernel_group("???") == "compiled kernels (numba)"
    assert bench.kernel_group("/site-packages/quadprog.cpython-311-x86_64-linux-gnu.so") == "quadprog"
    _refuses(bench, monkeypatch, [["--short", "0"], ["--short", "2", "--long", "2"], ["--long", "-1"],
                                  ["--solver", "osqp"]], [])


def test_nmpc_instructions_divides_the_difference_of_two_runs_by_the_updates_between(monkeypatch, tmp_path) -> None:
    """The two runs of each tree (their simulated times from --short and --long, each primed with the long run, with
    the back-end of --solver, default DAQP), the warm-up run outside valgrind, the per-update difference by group,
    the baseline's ratio, all in the JSON (valgrind replaced)."""
    bench = _load("nmpc_instructions")
    commands = []

    def fake_run(what, command, env):
        commands.append(command)
        assert env["NUMBA_CPU_NAME"] == "generic"  # the warm-up's cache is the counted runs' under valgrind
        if command[0] == "valgrind":
            duration = float(command[-2])
            out = Path(next(a for a in command if a.startswith("--callgrind-out-file=")).split("=", 1)[1])
            assert command[-3] == "2.5"  # primed with the long run
            per_update = 3000 if command[-4] == str(bench.ROOT) else 6000
            out.write_text("")  # parsed by the stub below
            seen[out] = {"/x/quadprog.so": int(500 + per_update * duration * 10), "???": int(40 * duration * 10)}

    seen: dict = {}
    monkeypatch.setattr(bench, "_run", fake_run)
    monkeypatch.setattr(bench, "self_instructions", lambda out: __import__("collections").Counter(seen[out]))
    monkeypatch.setattr(shutil, "which", lambda name: "/usr/bin/" + name)
    out = tmp_path / "nmpc.json"
    result = bench.main(["--short", "0.5", "--long", "2.5", "--baseline", "HEAD", "--json", str(out)])
    assert json.loads(out.read_text()) == json.loads(json.dumps(result))
    assert (result["short_s"], result["long_s"], result["solver"]) == (0.5, 2.5, "daqp")
    this = result["instructions_per_update"]["this tree"]["by_group"]
    assert this == {"quadprog": 3000.0, "compiled kernels (numba)": 40.0}
    assert result["ratio_to_baseline"] == pytest.approx(3040.0 / 6040.0)
    warmups = [c for c in commands if c[0] != "valgrind"]
    assert len(warmups) == 2 and {tuple(c[-3:]) for c in warmups} == {("2.5", "0.1", "daqp")}  # one per tree, first
    assert sorted(float(c[-2]) for c in commands if c[0] == "valgrind") == [0.5, 0.5, 2.5, 2.5]
    assert {c[-1] for c in commands} == {"daqp"}
    commands.clear()
    result = bench.main(["--short", "0.5", "--long", "2.5", "--solver", "quadprog"])
    assert result["solver"] == "quadprog" and {c[-1] for c in commands} == {"quadprog"}


def test_same_results_finds_the_first_differing_tick_and_field() -> None:
    compare = _load("same_results").compare
    base = {"verdict": np.array("recovered"), "torque": np.zeros((5, 2)), "v_dot": np.full((5, 3), np.nan)}
    assert compare(base, {name: value.copy() for name, value in base.items()})["identical"]  # NaN equals NaN
    new = {name: value.copy() for name, value in base.items()}
    new["torque"][3, 1] = 1e-15
    new["v_dot"][4, 0] = 2.0
    found = compare(base, new)
    assert not found["identical"] and found["first_difference"] == {"tick": 3, "field": "torque"}
    shorter = {name: value[:4] for name, value in base.items() if name != "verdict"} | {"verdict": np.array("fell")}
    found = compare(base, shorter)
    assert not found["identical"] and found["ticks"] == [5, 4] and found["new_verdict"] == "fell"


def test_same_results_compares_a_run_of_this_tree_with_a_revision(tmp_path) -> None:
    bench = _load("same_results")
    out = bench.main(["--baseline", "HEAD", "--cases", "stand", "--json", str(tmp_path / "same.json")])
    stand = out["cases"]["stand"]
    assert stand["ticks"] == [300, 300] and stand["base_verdict"] == stand["new_verdict"] == "recovered"
    clean = subprocess.run(["git", "-C", str(BENCHMARKS.parent), "diff", "--quiet", "HEAD"]).returncode == 0
    if clean:  # as in CI: this tree is HEAD, so every tick is the same (with local edits it may not be)
        assert stand["identical"], stand
    assert json.loads((tmp_path / "same.json").read_text())["cases"]["stand"] == stand
    with pytest.raises(SystemExit, match="--cases 'walk-on-the-moon'"):
        bench.main(["--cases", "walk-on-the-moon"])
    with pytest.raises(SystemExit, match="--baseline 'no-such-revision' is not a commit"):
        bench.main(["--baseline", "no-such-revision", "--cases", "stand"])


def test_nmpc_qp_parts_replays_the_recorded_qps_and_counts_their_rows(tmp_path) -> None:
    from planner.qp_solvers import QuadprogSolver

    solve = QuadprogSolver.solve
    bench = _load("nmpc_qp_parts")
    out = bench.main(["--duration", "0.35", "--json", str(tmp_path / "parts.json")])
    assert json.loads((tmp_path / "parts.json").read_text()) == json.loads(json.dumps(out))
    assert QuadprogSolver.solve is solve  # the recording is undone
    config = bench.stepping_in_place_scenario().config
    rows = out["rows"]
    assert out["qps"] >= 6 and out["qps"] % 3 == 0  # N_s = 3 QPs per update, forced
    assert rows["variables"] == 5 * config.horizon_steps + 3 * config.num_future_steps + 4
    assert rows["inequality_rows"] > rows["single_variable_rows"] > 0
    assert rows["equality_rows"] + rows["inequality_rows"] <= rows["quadprog_rows_median"]
    # within an update only the linearised CoP rows (17) change: 4 per sample
    assert rows["rows_changed_between_iterations_median"] == 4 * config.horizon_steps
    # the least-distance form transforms only those rows again, from one QP to the next
    assert out["daqp_solver"]["rows_transformed_median"] == 4 * config.horizon_steps
    for figures in (out["quadprog"], out["daqp"], out["daqp_solver"]):
        assert all(value >= 0.0 for value in figures.values())


def test_nmpc_qp_parts_refuses_a_run_too_short_to_replay() -> None:
    bench = _load("nmpc_qp_parts")
    for duration in ("0", "-1", "0.1"):
        with pytest.raises(SystemExit):
            bench.main(["--duration", duration])


def test_hip_targets_brackets_each_gain_and_says_whether_the_target_is_certain(tmp_path, monkeypatch) -> None:
    """Each target's gain and the range its two search brackets allow, from the searches side by side in the
    benchmark's order (baseline, then with the hip); the queries carry the issue's strategy sets."""
    from scenarios.max_push import MaxPushResult

    bench = _load("hip_targets")
    figures = {  # (direction, with hip, step) -> (max push, smallest force fallen)
        (0.0, False, False): (143.8, 144.6), (0.0, True, False): (164.5, 165.3),
        (0.0, False, True): (185.1, 185.9), (0.0, True, True): (180.4, 181.2),
        (90.0, False, False): (68.0, 68.8), (90.0, True, False): (78.1, 78.9),
        (270.0, False, False): (44.5, 45.3), (270.0, True, False): (53.9, 54.7),
    }
    seen = {}

    def sweep(queries, run, **options):
        seen.update(options)
        return [MaxPushResult(q, figures[key][0], fallen_above_N=figures[key][1])
                for q in queries for key in [(q.direction_deg, q.strategies.hip, q.strategies.step)]]

    monkeypatch.setattr(bench, "sweep_max_push", sweep)
    out = bench.main(["--resolution", "1", "--processes", "1", "--json", str(tmp_path / "hip.json")])
    assert json.loads((tmp_path / "hip.json").read_text()) == json.loads(json.dumps(out))
    assert seen["resolution"] == 1.0 and seen["processes"] == 1
    assert (out["resolution_N"], out["processes"]) == (1.0, 1)  # read back from the JSON, as written
    forward, stepping, inward, outward = out["targets"]
    assert forward["gain_N"] == pytest.approx(20.7) and forward["met"] and not forward["certain"]
    assert forward["gain_range_N"] == pytest.approx([19.9, 21.5])
    assert stepping["gain_N"] == pytest.approx(-4.7) and not stepping["met"] and stepping["certain"]
    assert inward["met"] and not inward["certain"]  # +10.1 N, between +9.3 and +10.9
    assert not outward["met"] and not outward["certain"]  # +9.4 N, between +8.6 and +10.2
    assert (forward["baseline"], forward["with_hip"]) == ("ankle", "ankle,hip")
    assert (stepping["baseline"], stepping["with_hip"]) == ("ankle,step", "ankle,hip,step")
    # the ceilings are benchmarks/hip_bound.py's for the closed loop's flywheel (the model's pitch and roll)
    bound = _load("hip_bound").main([])
    by_name = {row["flywheel"]: row for row in bound["rows"]}
    for row, name in ((forward, "pitch forward (derived; forward push)"), (inward, "roll (derived, either side)"),
                      (outward, "roll (derived, either side)")):
        assert row["ceiling_N"] == {
            "at_push_N": pytest.approx(by_name[name]["at the push"]["push_force_N"]),
            "one_update_later_N": pytest.approx(by_name[name]["one NMPC update later"]["push_force_N"])}
        assert row["above_ceiling"] == (row["min_gain_N"] > row["ceiling_N"]["at_push_N"])
    assert stepping["ceiling_N"] is None and stepping["above_ceiling"] is None
    assert forward["above_ceiling"] and not inward["above_ceiling"]  # +20 N over 19.8 N; +10 N under 17.3 N


@pytest.mark.parametrize(("args", "message"), [(("--resolution", "0"), "--resolution must be in (0, --max-force 400) N"),
                                              (("--resolution", "500"), "--resolution must be in (0, --max-force 400) N"),
                                              (("--processes", "0"), "--processes must be >= 1, got 0")])
def test_hip_targets_refuses_a_bad_option_in_one_line_before_any_search(monkeypatch, capsys, args, message) -> None:
    bench = _load("hip_targets")
    monkeypatch.setattr(bench, "sweep_max_push", lambda *a, **k: pytest.fail("a search ran"))
    with pytest.raises(SystemExit) as exit_info:
        bench.main(list(args))
    assert exit_info.value.code == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert message in error and "Traceback" not in error


def test_hip_targets_leaves_the_gain_range_open_where_a_search_recovered_its_ranges_end() -> None:
    from scenarios.max_push import MaxPushQuery, MaxPushResult

    bench = _load("hip_targets")
    target = bench.TARGETS[0]
    baseline = MaxPushResult(MaxPushQuery(strategies=target.baseline), 143.8, fallen_above_N=144.6)
    unbounded = MaxPushResult(MaxPushQuery(strategies=target.with_hip), 400.0, fallen_above_N=None)
    row = bench.target_row(target, baseline, unbounded)
    assert row["gain_range_N"] == [pytest.approx(255.4), None] and row["met"] and row["certain"]
    row = bench.target_row(target, MaxPushResult(MaxPushQuery(strategies=target.baseline), 400.0), unbounded)
    assert row["gain_range_N"] == [None, None] and not row["met"] and not row["certain"]


def test_loop_timing_pairs_the_trees_swaps_their_cores_and_means_the_ratios(tmp_path, monkeypatch) -> None:
    """With --baseline both trees load their kernels first, then run the script at once each round, pinned to
    swapped cores; the baseline runs this tree's copy of the script; each round's ratios, this over baseline, and
    their geometric mean are reported (a steady difference between the cores cancels over two rounds)."""
    bench = _load("loop_timing")
    import benchmark_revisions

    here = (BENCHMARKS / "loop_timing.py").read_text()
    calls = []
    core_speed = {0: 1.0, 1: 1.25}  # core 1 takes 1.25x as long; the tree under test is 0.8x the baseline

    def run_at_once(argvs, trees, cores, logs):
        calls.append({name: (argv, cores[name]) for name, argv in argvs.items()})
        assert (trees["baseline"] / "benchmarks" / "loop_timing.py").read_text() == here
        for name, argv in argvs.items():
            if "--json" in argv:
                tick = 500.0 * core_speed[cores[name]] * (0.8 if name == "this" else 1.0)
                median = {key: tick * 1e-3 for key in bench.PAIRED_FIGURES}
                median.update(tick_us=tick, real_time_factor=1e3 / tick)
                Path(argv[argv.index("--json") + 1]).write_text(json.dumps({"median": median}))
        return {name: 1.0 for name in argvs}, {name: 0 for name in argvs}

    monkeypatch.setattr(benchmark_revisions, "run_at_once", run_at_once)
    monkeypatch.setattr(benchmark_revisions, "pinning_cores", lambda parser: (0, 1))
    out = bench.main(["--baseline", "HEAD", "--rounds", "2", "--repeat", "1", "--json", str(tmp_path / "pair.json")])
    assert json.loads((tmp_path / "pair.json").read_text()) == json.loads(json.dumps(out))
    assert out["warm_up_exit_codes"] == {"baseline": 0, "this": 0}
    warm_up, *rounds = calls
    assert all(argv[-2:] == ["-c", benchmark_revisions.WARM_UP] for argv, _ in warm_up.values())
    assert [{name: core for name, (_, core) in call.items()} for call in rounds] == [
        {"baseline": 0, "this": 1}, {"baseline": 1, "this": 0}]
    assert all(argv[1:5] == ["benchmarks/loop_timing.py", "--repeat", "1", "--json"]
               for call in rounds for argv, _ in call.values())
    assert [r["ratios"]["tick_us"] for r in out["rounds"]] == pytest.approx([1.0, 0.64])
    assert out["mean_ratios"]["tick_us"] == pytest.approx(0.8)
    assert out["mean_ratios"]["real_time_factor"] == pytest.approx(1.25)
    with pytest.raises(SystemExit, match="--baseline 'no-such-revision' is not a commit"):
        bench.main(["--baseline", "no-such-revision"])
    with pytest.raises(SystemExit):
        bench.main(["--rounds", "0"])


def test_loop_timing_pairs_two_interpreters_on_this_tree(tmp_path, monkeypatch) -> None:
    """With --baseline-python the baseline is this tree run by the other interpreter: both sides load their
    kernels and run the script with their own interpreter in this tree, on swapped cores; a missing interpreter,
    one without the project's dependencies, or both baselines at once are refused in one line."""
    bench = _load("loop_timing")
    import benchmark_revisions

    other = shutil.which("python3") or sys.executable
    root = BENCHMARKS.parent
    calls = []

    def run_at_once(argvs, trees, cores, logs):
        calls.append({name: (argv, cores[name]) for name, argv in argvs.items()})
        assert trees == {"baseline": root, "this": root}
        for name, argv in argvs.items():
            if "--json" in argv:
                tick = 600.0 if name == "baseline" else 480.0
                median = {key: tick * 1e-3 for key in bench.PAIRED_FIGURES}
                median.update(tick_us=tick, real_time_factor=1e3 / tick)
                python = {"executable": argv[0]}
                Path(argv[argv.index("--json") + 1]).write_text(json.dumps({"median": median, "python": python}))
        return {name: 1.0 for name in argvs}, {name: 0 for name in argvs}

    monkeypatch.setattr(benchmark_revisions, "run_at_once", run_at_once)
    monkeypatch.setattr(benchmark_revisions, "pinning_cores", lambda parser: (0, 1))
    monkeypatch.setattr(benchmark_revisions, "check_interpreter", lambda path: "/abs/other-python")
    out = bench.main(["--baseline-python", other, "--rounds", "2", "--repeat", "1", "--json", str(tmp_path / "p.json")])
    assert json.loads((tmp_path / "p.json").read_text()) == json.loads(json.dumps(out))  # read back below
    out = json.loads((tmp_path / "p.json").read_text())
    warm_up, *rounds = calls
    assert {name: argv[0] for name, (argv, _) in warm_up.items()} == {"baseline": "/abs/other-python",
                                                                      "this": sys.executable}
    assert all(call["baseline"][0][0] == "/abs/other-python" and call["this"][0][0] == sys.executable
               for call in rounds)
    assert [{name: core for name, (_, core) in call.items()} for call in rounds] == [
        {"baseline": 0, "this": 1}, {"baseline": 1, "this": 0}]
    assert out["baseline"] is None and out["baseline_python"] == "/abs/other-python"
    assert out["rounds"][0]["python"] == {"baseline": {"executable": "/abs/other-python"},
                                          "this": {"executable": sys.executable}}
    assert out["mean_ratios"]["tick_us"] == pytest.approx(0.8)
    with pytest.raises(SystemExit):
        bench.main(["--baseline", "HEAD", "--baseline-python", other])
    monkeypatch.undo()  # the real interpreter check; the runs still faked
    monkeypatch.setattr(benchmark_revisions, "run_at_once", run_at_once)
    calls.clear()
    with pytest.raises(SystemExit, match=r"^--baseline-python '/no/such/python' is not an executable$"):
        bench.main(["--baseline-python", "/no/such/python"])
    assert calls == []  # refused before anything ran


def test_check_interpreter_refuses_what_cannot_run_the_benchmarks(tmp_path) -> None:
    """An interpreter is taken when it imports the project's dependencies; a missing path, or one that cannot import
    them, is refused with a one-line error that names --baseline-python."""
    import benchmark_revisions

    assert benchmark_revisions.check_interpreter(sys.executable) == str(Path(shutil.which(sys.executable)).absolute())
    with pytest.raises(SystemExit, match=r"^--baseline-python '/no/such/python' is not an executable$"):
        benchmark_revisions.check_interpreter("/no/such/python")
    fake = tmp_path / "python"
    fake.write_text("#!/bin/sh\nexit 1\n")
    fake.chmod(0o755)
    with pytest.raises(SystemExit, match="cannot import the project's dependencies") as refused:
        benchmark_revisions.check_interpreter(str(fake))
    assert "\n" not in str(refused.value)


def test_search_wall_time_pairs_two_interpreters_on_this_tree(tmp_path, monkeypatch) -> None:
    """With --baseline-python the search runs in this tree under both interpreters, on swapped cores, and the
    ratio is this interpreter's wall time over the other's; giving a revision too is refused."""
    bench = _load("search_wall_time")
    calls = []

    def run_at_once(argvs, trees, cores, logs):
        calls.append({name: (argv[0], trees[name], cores[name]) for name, argv in argvs.items()})
        return {"baseline": 40.0, "this": 30.0}, {name: 0 for name in argvs}

    monkeypatch.setattr(bench, "run_at_once", run_at_once)
    monkeypatch.setattr(bench, "pinning_cores", lambda parser: (0, 1))
    import benchmark_revisions

    monkeypatch.setattr(benchmark_revisions, "check_interpreter", lambda path: "/abs/other-python")
    monkeypatch.setattr(benchmark_revisions, "run_at_once", run_at_once)  # the warm-up's
    bench.main(["--baseline-python", "other", "--rounds", "2", "--json", str(tmp_path / "s.json")])
    out = json.loads((tmp_path / "s.json").read_text())
    warm_up, *rounds = calls
    root = BENCHMARKS.parent
    assert all(call == {"baseline": ("/abs/other-python", root, core), "this": (sys.executable, root, 1 - core)}
               for call, core in zip(rounds, (0, 1)))
    assert {name: executable for name, (executable, _, _) in warm_up.items()} == {
        "baseline": "/abs/other-python", "this": sys.executable}
    assert out["baseline"] is None and out["baseline_python"] == "/abs/other-python"
    assert out["median_ratio"] == pytest.approx(0.75)
    with pytest.raises(SystemExit):
        bench.main(["--baseline", "HEAD", "--baseline-python", "other"])
    monkeypatch.undo()  # the real interpreter check; the runs still faked
    monkeypatch.setattr(bench, "run_at_once", run_at_once)
    monkeypatch.setattr(benchmark_revisions, "run_at_once", run_at_once)
    calls.clear()
    with pytest.raises(SystemExit, match=r"^--baseline-python '/no/such/python' is not an executable$"):
        bench.main(["--baseline-python", "/no/such/python"])
    assert calls == []  # refused before anything ran


def test_nmpc_timing_interleaves_the_back_ends_and_gives_each_runs_median(monkeypatch) -> None:
    """Each repeat runs every back-end once, in turn; a run's first update and first QP are left out of the times;
    each run's median is reported beside the median over all runs."""
    bench = _load("nmpc_timing")
    order: list[str] = []

    class Updates:
        def __init__(self, times_ms):
            self.solve_ms = np.array(times_ms)
            self.epsilon = np.array([1e-9, np.nan, 2e-9])
            self.delta_max = np.array([np.nan, 3e-9, 4e-9])
            self.iterations = np.array([3, 3, 2])
            self.qp_failures = 0

    class Result:
        def __init__(self, times_ms, diverged=False):
            self.updates, self.diverged = Updates(times_ms), diverged

    def fake_run(ns, solver, duration_s, sqp_epsilon, termination, stepping_in_place):
        order.append(solver)
        base = {"a": 1.0, "b": 2.0}[solver] * len(order)  # each run of a solver slower than its last
        for cls in bench.QP_SOLVERS.values():  # what a QP solve records while the run is timed
            cls.solve(None, None)
        return Result([50.0, base, base + 0.2], diverged=solver == "b" and len(order) == 4)

    class Timed:
        def __init__(self, seconds):
            self.solve_time_s = seconds

    for i, cls in enumerate(bench.QP_SOLVERS.values()):
        monkeypatch.setattr(cls, "solve", lambda self, problem, _s=1e-5 * (i + 1): Timed(_s))
    monkeypatch.setattr(bench, "_run_once", fake_run)
    out = bench.measure_solvers(3, ("a", "b"), 2, None, 0.0)
    assert order == ["a", "b", "a", "b"]
    assert out["a"]["t_ms_median_per_repeat"] == [1.1, 3.1]
    assert out["b"]["t_ms_median_per_repeat"] == [4.1, 8.1]
    assert out["a"]["t_ms_median"] == pytest.approx(2.1)  # 1.0, 1.2, 3.0, 3.2: the 50 ms first updates left out
    assert out["b"]["diverged"] and not out["a"]["diverged"]
    assert out["a"]["sqp_iterations_min"] == 2 and out["a"]["eps_median"] == pytest.approx(1.5e-9)
    assert out["a"]["qp_us_median"] == pytest.approx(np.median([20.0, 30.0] * 2))  # each run's first QP left out
    assert bench.measure(3, "a", 1, None, 0.0)["t_ms_median_per_repeat"] == [5.1]


def test_loop_parts_times_every_part_outside_the_controller_and_leaves_the_loop_as_it_was() -> None:
    import mujoco

    from sim import closed_loop

    loop_parts = _load("loop_parts")
    run = closed_loop.ClosedLoop.run
    out = loop_parts.one_run(series=False, duration_s=0.05)
    assert closed_loop.ClosedLoop.run is run and closed_loop.mujoco is mujoco
    assert out["ticks"] == 50
    parts = out["parts_us"]
    assert {"MuJoCo's step", "measured state", "push schedule", "state conversion", "health check_state",
            "health check_step", "health check_torque", "observer SeriesObserver", "observer TorqueObserver"} <= set(parts)
    assert all(value > 0.0 for value in parts.values())
    assert 0.0 < sum(parts.values()) < out["outside_controller_mean_us"]
    assert out["rest_us"] == pytest.approx(out["outside_controller_mean_us"] - sum(parts.values()))
    assert loop_parts.timer_cost_us(200) > 0.0


def test_loop_parts_options_reach_the_run_and_the_json_and_a_bad_duration_is_refused(tmp_path, capsys) -> None:
    loop_parts = _load("loop_parts")
    figures = {}
    for series in (False, True):
        path = tmp_path / f"parts-{series}.json"
        loop_parts.main([*(["--series"] if series else []), "--duration", "0.05", "--json", str(path)])
        figures[series] = json.loads(path.read_text())
    assert figures[False]["ticks"] == figures[True]["ticks"] == 50
    assert (figures[False]["series"], figures[True]["series"]) == (False, True)
    assert (figures[False]["series_samples"], figures[True]["series_samples"]) == (0, 5)  # kept only with --series
    with pytest.raises(SystemExit):
        loop_parts.main(["--duration", "-1"])
    assert "--duration must be > 0 s, got -1" in capsys.readouterr().err.strip().splitlines()[-1]


def test_mutation_score_groups_the_experiments_and_the_command_line_and_runs_their_tests(capsys) -> None:
    """The bridge keeps its own group; the rest of scenarios/ and cli/ fall in the new one; every group's package
    has test stages, and a scenarios/ mutant that passes the scenarios' tests runs the command line's too. A module
    of no group is refused; the summary of a run of equivalent survivors alone prints (it used to fail)."""
    score = _load("mutation_score")
    experiments = "the experiments and the command line (scenarios/ but the bridge, cli/)"
    assert score._group_of("scenarios/nmpc_reference.py") == "the bridge (scenarios/nmpc_reference.py)"
    assert score._group_of("scenarios/verdict.py") == score._group_of("cli/main.py") == experiments
    for patterns in score.GROUPS.values():
        assert all(pattern.split("/")[0] in score.TEST_STAGES for pattern in patterns)
    assert score.TEST_STAGES["scenarios"][-1][-1] == "tests/cli"
    assert score.TEST_STAGES["cli"][0][-1] == "tests/cli"
    assert score._group_of("viz/recorder.py") == "the outputs (viz/: recordings and plots)"
    assert score._group_of("planner/step_timing.py").startswith("planner, the model and the step timing")
    assert score._group_of("controller/lip_reference.py").startswith("controller, the reference path")
    assert score.TEST_STAGES["viz"][0][-1] == "tests/viz"
    with pytest.raises(KeyError):
        score._group_of("models/coman_mjcf/derive.py")
    earlier = {"mutants": [{"module": "viz/style.py", "outcome": "survived"}, {"module": "viz/read.py",
                                                                               "outcome": "killed"},
                           {"module": "viz/geometry.py", "outcome": "survived"}]}
    assert score._modules_of(score._survivors(earlier)) == ["viz/geometry.py", "viz/style.py"]  # a re-run's own
    equivalent = score.Mutant("cli/main.py", "core/NumberReplacer", 0, 1, 0, "x = 1", outcome="survived",
                              equivalent="a reason")
    figures = score.report([equivalent])
    out = capsys.readouterr().out
    assert "no mutant but equivalent ones with the 1 equivalent mutants left out" in out
    assert figures["overall"]["score_without_equivalent"] is None


def test_mutation_score_refuses_to_rerun_a_run_without_survivors(tmp_path, capsys) -> None:
    """An empty re-run would otherwise fall through to a sample of the default modules: refused in one line."""
    earlier = tmp_path / "all_killed.json"
    earlier.write_text(json.dumps({"mutants": [{"id": "viz/style.py:core/NumberReplacer:0", "module": "viz/style.py",
                                                "outcome": "killed"}]}))
    with pytest.raises(SystemExit):
        _load("mutation_score").main(["--rerun-survivors", str(earlier)])
    assert "--rerun-survivors" in capsys.readouterr().err.strip().splitlines()[-1]
