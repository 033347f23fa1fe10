"""Whole-body controller timing: per-tick time and the real-time factor of a 10 s stepping run.

Per tick (1 kHz): kinematics + dynamics (Pinocchio ``computeAllTerms`` + drift pass), QP build
(reference -> command, tasks, constraints) and QP solve (the configured back-end, DAQP by default), measured inside
the closed loop of ``scenarios.run.run_loop`` (MuJoCo, the LIP/DCM stepping baseline). The
real-time factor is simulated time / wall time of the whole loop, MuJoCo included, on one core
.

Usage: ``python benchmarks/wbc_timing.py [--duration 10] [--feet finite] [--repeat 1] [--json out.json]``.
With ``--repeat N`` the run is repeated N times and the median over the runs of each figure is
reported (the machine is shared: single runs vary by 10-20 %).
Targets (the speed issue): model update + build + solve <= 110 us (median); the closed loop with the NMPC
(``benchmarks/loop_timing.py``) at a real-time factor >= 3.
"""

from __future__ import annotations

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from controller.config import GaitConfig, WbcConfig  # noqa: E402
from controller.lip_reference import LipSteppingReference  # noqa: E402
from scenarios.run import build_loop, run_loop  # noqa: E402
from scenarios.sources import LIP_POINT_FEET_GAIT  # noqa: E402

TARGET_MEDIAN_TICK_US = 110.0
"""Speed-issue target for the median controller tick (model update + QP build + solve) [us]."""
TARGET_REAL_TIME_FACTOR = 3.0
"""Speed-issue target for the real-time factor [-]."""


def _median_of(values: list[float]) -> float:
    return float(statistics.median(values))


def _stepping_run(feet: str, duration_s: float) -> dict:
    """One LIP stepping run; its timing figures under the run JSON's names."""
    setup = build_loop(feet)
    initial = setup.initial
    gait = LIP_POINT_FEET_GAIT if feet == "point" else GaitConfig()
    source = LipSteppingReference(gait, initial.com, initial.soles, WbcConfig().contact, initial.dt,
                                  point_feet=(feet == "point"), gravity=initial.gravity)
    run, _ = run_loop(setup, source, duration_s, record_series=False)
    timing = run.timing
    parts = {"kinematics_dynamics": timing.kinematics_dynamics_us, "qp_build": timing.qp_build_us,
             "qp_solve": timing.qp_solve_us}
    return {
        "controller_rate_hz": run.controller_rate_hz, "sim_time_s": run.outcome.sim_time_s, "fell": run.fell,
        "real_time_factor": run.outcome.real_time_factor,
        "wbc_step_ms": {"median": timing.wbc_step_ms.median, "p99": timing.wbc_step_ms.p99},
        "wbc_step_parts_us": {name: {"median": value.median, "p99": value.p99} for name, value in parts.items()},
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated stepping time [s]")
    parser.add_argument("--feet", choices=("finite", "point"), default="finite")
    parser.add_argument("--repeat", type=int, default=1, help="number of runs; medians over the runs are reported")
    parser.add_argument("--json", type=Path, default=None, help="write the results to this file")
    args = parser.parse_args(argv)
    runs = [_stepping_run(args.feet, args.duration) for _ in range(max(args.repeat, 1))]
    run = runs[0]
    part_names = list(run["wbc_step_parts_us"])
    parts = {name: {stat: _median_of([r["wbc_step_parts_us"][name][stat] for r in runs]) for stat in ("median", "p99")}
             for name in part_names}
    tick_us = {stat: _median_of([r["wbc_step_ms"][stat] * 1e3 for r in runs]) for stat in ("median", "p99")}
    rtf = _median_of([r["real_time_factor"] for r in runs])
    result = {
        "scenario": "step-in-place",
        "feet": args.feet,
        "controller_rate_hz": run["controller_rate_hz"],
        "sim_time_s": run["sim_time_s"],
        "fell": any(r["fell"] for r in runs),
        "runs": len(runs),
        "tick_us": tick_us,
        "tick_parts_us": parts,
        "real_time_factor": rtf,
        "per_run": [{"tick_median_us": r["wbc_step_ms"]["median"] * 1e3, "tick_p99_us": r["wbc_step_ms"]["p99"] * 1e3,
                     "real_time_factor": r["real_time_factor"]} for r in runs],
        "targets": {"median_tick_us": TARGET_MEDIAN_TICK_US, "real_time_factor": TARGET_REAL_TIME_FACTOR},
        "meets_targets": bool(tick_us["median"] <= TARGET_MEDIAN_TICK_US and rtf >= TARGET_REAL_TIME_FACTOR),
    }
    label = f" (median of {len(runs)} runs)" if len(runs) > 1 else ""
    print(f"tick (kinematics + dynamics + QP build + solve){label}: median {tick_us['median']:.0f} us, "
          f"p99 {tick_us['p99']:.0f} us")
    for name, stats in parts.items():
        print(f"  {name:20s} median {stats['median']:6.0f} us   p99 {stats['p99']:6.0f} us")
    print(f"real-time factor of a {run['sim_time_s']:.1f} s stepping run: {rtf:.2f}")
    if len(runs) > 1:
        print("  per run: " + ", ".join(f"{r['tick_median_us']:.0f} us / RTF {r['real_time_factor']:.2f}"
                                        for r in result["per_run"]))
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
