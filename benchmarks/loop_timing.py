"""Closed-loop timing with the NMPC: real-time factor and where a tick's time goes, on the 150 N push run.

Runs ``python run_sim.py push`` (stepping in place, 150 N forward at 2.4 s, the NMPC at 10 Hz, 10 s) in this
process, ``--repeat`` times, and reports the median over the runs of: the real-time factor (simulated time over
the loop's wall time, MuJoCo included), the wall times of the loop and of the whole run (its set-up included),
the whole tick, the controller's parts (model update, QP build, QP solve), the reference source (NMPC updates
included) and the rest of the tick, outside the controller (state conversion, contact sensing, observers, pushes,
the MuJoCo step and the checks). Pin it to one core:

    taskset -c 1 python benchmarks/loop_timing.py --repeat 3 --json out.json

With ``--baseline REV`` it compares this tree against the revision REV, paired (``benchmark_revisions``): both
trees run this script at the same time, each pinned to its own core, the cores swapped every round
(``--rounds``); each round gives the ratio of every figure, this tree over the baseline, and their geometric mean
over the rounds is reported: a core that runs slower than the other for a while (a shared machine's cores do,
by up to 1.6x) weighs on both trees in turn, and over an even number of rounds a steady difference between the
cores cancels. The baseline runs this script (copied into its exported tree), so both are measured the same
way; each tree first loads its compiled kernels, untimed:

    python benchmarks/loop_timing.py --baseline 9f37b41 --rounds 4 --json out.json

With ``--baseline-python PATH`` the pairing compares two interpreters instead: this tree runs under PATH (which
must have the project's dependencies installed) as the baseline, and under this interpreter. Every JSON gives the
interpreter it ran under (``python``: version, path, whether it runs from a shared libpython):

    python benchmarks/loop_timing.py --baseline-python ../other-venv/bin/python --rounds 6

Targets (the speed issue): real-time factor >= 3 on one core; outside the controller <= 80 us per tick;
model update + build + solve <= 110 us.
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import statistics
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from scenarios import Experiment, run_experiment  # noqa: E402

TARGET_REAL_TIME_FACTOR = 3.0
"""Speed-issue target: real-time factor of the 150 N push run on one core [-]."""
TARGET_OUTSIDE_CONTROLLER_US = 80.0
"""Speed-issue target: median time of a tick outside the controller and the reference [us]."""
TARGET_CONTROLLER_US = 110.0
"""Speed-issue target: median model update + QP build + QP solve [us]."""


def one_run() -> dict:
    """Figures of one push run (the run JSON's names), and the wall times of the loop and of the whole run (its
    set-up included: the model, the controller, the NMPC and, in a fresh process, the loading of its kernels)."""
    start = time.perf_counter()
    result = run_experiment(Experiment("push", record_series=False))
    run_time_s = time.perf_counter() - start
    loop = result.loop
    timing = loop.timing
    return {
        "verdict": result.verdict.value,
        "real_time_factor": loop.outcome.real_time_factor,
        "loop_wall_time_s": loop.outcome.wall_time_s,
        "run_wall_time_s": run_time_s,
        "tick_us": timing.tick_us.median,
        "model_update_us": timing.kinematics_dynamics_us.median,
        "qp_build_us": timing.qp_build_us.median,
        "qp_solve_us": timing.qp_solve_us.median,
        "controller_us": timing.wbc_step_ms.median * 1e3,
        "reference_us": timing.reference_us.median,
        "outside_controller_us": timing.outside_controller_us.median,
        "nmpc_update_ms": result.nmpc.solve_ms_median,
    }


def interpreter() -> dict:
    """The interpreter this process runs under: its version and path, whether it runs from a shared libpython (a
    build configured with ``--enable-shared``; None where the process's memory map cannot be read) and its
    configure arguments."""
    maps = Path("/proc/self/maps")
    shared = "libpython" in maps.read_text() if maps.exists() else None
    return {"version": platform.python_version(), "executable": sys.executable, "libpython_shared": shared,
            "configure_args": sysconfig.get_config_var("CONFIG_ARGS")}


PAIRED_FIGURES = ("real_time_factor", "tick_us", "controller_us", "reference_us", "outside_controller_us",
                  "nmpc_update_ms")
"""The figures whose ratio (this tree over the baseline) a paired round reports."""


def paired(args: argparse.Namespace, cores: tuple[int, int]) -> dict:
    """This tree against ``args.baseline`` (a revision) or under ``args.baseline_python`` (an interpreter),
    ``args.rounds`` paired rounds of ``args.repeat`` runs per side (the script runs alone in each tree: the
    pairing's helpers are imported here, a baseline's copy may not have them)."""
    from benchmark_revisions import (
        paired_sides,
        round_cores,
        run_at_once,
        side_names,
        warm_up,
    )

    here = Path(__file__).resolve()
    baseline, this = side_names(args.baseline, args.baseline_python)
    rounds = []
    with tempfile.TemporaryDirectory(prefix="loop-timing-") as scratch_name:
        scratch = Path(scratch_name)
        trees, executables = paired_sides(args.baseline, args.baseline_python, scratch)
        if args.baseline is not None:
            shutil.copyfile(here, trees["baseline"] / "benchmarks" / here.name)
        warm_up_codes = warm_up(trees, cores, scratch, executables)
        for index in range(args.rounds):
            outputs = {name: scratch / f"{name}-{index}.json" for name in trees}
            argvs = {name: [executables[name], str(Path("benchmarks") / here.name), "--repeat", str(args.repeat),
                            "--json", str(outputs[name])] for name in trees}
            core_of = round_cores(index, cores)
            _, codes = run_at_once(argvs, trees, core_of, {name: scratch / f"{name}-{index}.log" for name in trees})
            figures = {name: json.loads(outputs[name].read_text()) if outputs[name].exists() else None
                       for name in trees}
            medians = {name: None if figures[name] is None else figures[name]["median"] for name in trees}
            interpreters = {name: None if figures[name] is None else figures[name].get("python") for name in trees}
            ratios = None if None in medians.values() else {
                key: medians["this"][key] / medians["baseline"][key] for key in PAIRED_FIGURES}
            rounds.append({"cores": core_of, "exit_codes": codes, "medians": medians, "ratios": ratios,
                           "python": interpreters})
            _print_round(index, rounds[-1])
    complete = [r["ratios"] for r in rounds if r["ratios"] is not None]
    mean_ratios = {key: statistics.geometric_mean(r[key] for r in complete) for key in PAIRED_FIGURES} \
        if complete else None
    if mean_ratios is not None:
        print(f"{this} over {baseline}, geometric mean of {len(complete)} round(s): "
              + ", ".join(f"{key} {value:.3f}x" for key, value in mean_ratios.items()))
    return {"baseline": args.baseline, "baseline_python": args.baseline_python, "repeat": args.repeat,
            "warm_up_exit_codes": warm_up_codes, "rounds": rounds, "mean_ratios": mean_ratios}


def _print_round(index: int, outcome: dict) -> None:
    """One line per paired round: each tree's real-time factor and tick, and their ratios."""
    medians, ratios, cores = outcome["medians"], outcome["ratios"], outcome["cores"]
    if ratios is None:
        print(f"round {index + 1}: no figures from {[n for n, m in medians.items() if m is None]} "
              f"(exit codes {outcome['exit_codes']})")
        return
    base, this = medians["baseline"], medians["this"]
    print(f"round {index + 1}: baseline (core {cores['baseline']}) real-time factor {base['real_time_factor']:.2f}, "
          f"tick {base['tick_us']:.0f} us; this (core {cores['this']}) {this['real_time_factor']:.2f}, "
          f"{this['tick_us']:.0f} us; ratios real-time factor {ratios['real_time_factor']:.3f}x, "
          f"tick {ratios['tick_us']:.3f}x")


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs; the median of each figure is reported")
    parser.add_argument("--baseline", help="git revision to compare against, paired (both trees at once, one core "
                        "each, swapped every round)")
    parser.add_argument("--baseline-python", help="another Python interpreter (with the project's dependencies) to "
                        "run this tree under, paired the same way")
    parser.add_argument("--rounds", type=int, default=2, help="paired rounds with --baseline or --baseline-python "
                        "(default 2)")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error(f"--repeat must be >= 1, got {args.repeat}")
    if args.rounds < 1:
        parser.error(f"--rounds must be >= 1, got {args.rounds}")
    if args.baseline is not None or args.baseline_python is not None:
        from benchmark_revisions import pinning_cores, resolve_baseline

        args.baseline, args.baseline_python = resolve_baseline(parser, args.baseline, args.baseline_python)
        out = paired(args, pinning_cores(parser))
        if args.json:
            args.json.write_text(json.dumps(out, indent=2))
        return out
    runs = [one_run() for _ in range(args.repeat)]
    numeric = [key for key, value in runs[0].items() if isinstance(value, float)]
    median = {key: statistics.median(run[key] for run in runs) for key in numeric}
    print(f"push 150 N, {args.repeat} run(s), verdicts {', '.join(run['verdict'] for run in runs)}")
    print(f"real-time factor {median['real_time_factor']:.2f} (target >= {TARGET_REAL_TIME_FACTOR:g}); wall time of the "
          f"loop {median['loop_wall_time_s']:.2f} s, of the whole run {median['run_wall_time_s']:.2f} s")
    print(f"tick {median['tick_us']:.0f} us: model update {median['model_update_us']:.0f}, QP build "
          f"{median['qp_build_us']:.0f}, QP solve {median['qp_solve_us']:.0f} (together {median['controller_us']:.0f}, "
          f"target <= {TARGET_CONTROLLER_US:g}), reference {median['reference_us']:.0f}, outside the controller "
          f"{median['outside_controller_us']:.0f} (target <= {TARGET_OUTSIDE_CONTROLLER_US:g}) us (medians)")
    out = {"runs": runs, "median": median, "python": interpreter(),
           "targets": {"real_time_factor": TARGET_REAL_TIME_FACTOR,
                       "outside_controller_us": TARGET_OUTSIDE_CONTROLLER_US, "controller_us": TARGET_CONTROLLER_US}}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
