"""Closed-loop timing with the NMPC: real-time factor and where a tick's time goes, on the 150 N push run.

Runs ``python run_sim.py push`` (stepping in place, 150 N forward at 2.4 s, the NMPC at 10 Hz, 10 s) in this
process, ``--repeat`` times, and reports the median over the runs of: the real-time factor (simulated time over
the loop's wall time, MuJoCo included), the wall times of the loop and of the whole run (its set-up included),
the whole tick, the controller's parts (model update, QP build, QP solve), the reference source (NMPC updates
included) and the rest of the tick, outside the controller (state conversion, contact sensing, observers, pushes,
the MuJoCo step and the checks). Pin it to one core:

    taskset -c 1 python benchmarks/loop_timing.py --repeat 3 --json out.json

Targets (the speed issue): real-time factor >= 3 on one core; outside the controller <= 80 us per tick;
model update + build + solve <= 110 us.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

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


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs; the median of each figure is reported")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error(f"--repeat must be >= 1, got {args.repeat}")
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
    out = {"runs": runs, "median": median,
           "targets": {"real_time_factor": TARGET_REAL_TIME_FACTOR,
                       "outside_controller_us": TARGET_OUTSIDE_CONTROLLER_US, "controller_us": TARGET_CONTROLLER_US}}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
