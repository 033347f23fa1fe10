#!/usr/bin/env python3
"""Command line of the versatile-locomotion stack: run a scenario headless and write its figures as JSON.

Examples:
    python run_sim.py                                   # the default scenario (standing balance)
    python run_sim.py stand --json out.json
    python run_sim.py step-in-place --planner lip --json out.json
    python run_sim.py ipf-stairs-push --json out.json   # the paper's IPF simulation (Section IV-A)

Exit status: 0 when the run completed (whether the robot fell or not), 2 for bad arguments or input.
"""

from __future__ import annotations

import os

# One OpenBLAS thread, set before numpy loads: small matrices, and a fixed summation order keeps runs deterministic.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

DEFAULT_SCENARIO = "push"


@dataclass(frozen=True)
class ScenarioEntry:
    """A CLI scenario: its one-line description and the function running it from the parsed options."""

    description: str
    run: Callable[[argparse.Namespace], dict[str, Any]]


def _push_options(args: argparse.Namespace) -> dict[str, float] | None:
    if args.push_force is None or args.push_force == 0.0:
        return None
    return {
        "force_N": args.push_force,
        "direction_deg": args.push_direction,
        "time_s": args.push_time,
        "duration_s": args.push_duration,
    }


def _run_wbc(scenario: str) -> Callable[[argparse.Namespace], dict[str, Any]]:
    def run(args: argparse.Namespace) -> dict[str, Any]:
        from sim.loop import run_wbc_scenario

        return run_wbc_scenario(
            scenario,
            planner="lip",
            feet=args.feet or "finite",
            duration_s=args.duration,
            push=_push_options(args),
            seed=args.seed,
            progress=args.progress,
        )

    return run


def _run_closed_loop(scenario: str) -> Callable[[argparse.Namespace], dict[str, Any]]:
    def run(args: argparse.Namespace) -> dict[str, Any]:
        from sim.closed_loop import run_closed_loop

        return run_closed_loop(
            scenario,
            planner=args.planner,
            feet=args.feet,
            strategies=args.strategies,
            duration_s=args.duration,
            push=_push_options(args),
            seed=args.seed,
            progress=args.progress,
            step_period=args.step_period,
            step_length=args.step_length,
            weights_preset=args.weights_preset,
        )

    return run


def _run_max_push(args: argparse.Namespace) -> dict[str, Any]:
    from sim.closed_loop import push_verdict
    from sim.max_push import MaxPushQuery, sweep_max_push

    directions = args.push_direction_list or [args.push_direction]
    queries = [
        MaxPushQuery(
            direction_deg=direction,
            strategies=args.strategies,
            feet=args.feet or "finite",
            planner=args.planner,
            push_time_s=args.push_time,
            push_duration_s=args.push_duration,
            options=(("scenario", "point-feet" if args.feet == "point" else "push"), ("seed", args.seed)),
        )
        for direction in directions
    ]
    results = sweep_max_push(queries, push_verdict, processes=args.processes, progress=args.progress)
    return {"scenario": "max-push", "results": [result.to_json() for result in results]}


def _run_ipf(scenario: str) -> Callable[[argparse.Namespace], dict[str, Any]]:
    def run(args: argparse.Namespace) -> dict[str, Any]:
        from planner.ipf_scenarios import run_ipf_scenario

        return run_ipf_scenario(scenario, duration_s=args.duration, seed=args.seed)

    return run


def _closed_loop_entries() -> dict[str, ScenarioEntry]:
    from sim.closed_loop import SCENARIOS as CLOSED_LOOP

    return {name: ScenarioEntry(spec.description, _run_closed_loop(name)) for name, spec in CLOSED_LOOP.items()}


SCENARIOS: dict[str, ScenarioEntry] = {
    **_closed_loop_entries(),
    "max-push": ScenarioEntry(
        "largest recovered 0.1 s pelvis push (bracketing + bisection to 5 N in [0, 400] N), both cores", _run_max_push
    ),
    "stand": ScenarioEntry("stand on both feet from the 'stand' keyframe (whole-body QP alone)", _run_wbc("stand")),
    "sway": ScenarioEntry("lateral CoM sway +-3 cm at 0.5 Hz in double support (whole-body QP alone)", _run_wbc("sway")),
    "ipf-stairs-push": ScenarioEntry(
        "paper IV-A1: NMPC on the nonlinear IPF, 5 cm stairs and a 180 N / 100 N push at 2 s", _run_ipf("ipf-stairs-push")
    ),
    "ipf-point-feet": ScenarioEntry(
        "paper IV-A2: NMPC on the IPF with point feet, 0.2 s steps, hard vs soft CoP constraints",
        _run_ipf("ipf-point-feet"),
    ),
}


def _positive_time(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a positive time in seconds, got {text!r}")
    return value


def _non_negative(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite value >= 0, got {text!r}")
    return value


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def _directions(text: str) -> list[float]:
    try:
        values = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be degrees or a comma list of degrees, got {text!r}") from None
    if not values or not all(math.isfinite(value) for value in values):
        raise argparse.ArgumentTypeError(f"must be finite degrees, got {text!r}")
    return values


def build_parser() -> argparse.ArgumentParser:
    scenario_lines = "\n".join(f"  {name:<18} {entry.description}" for name, entry in SCENARIOS.items())
    parser = argparse.ArgumentParser(
        prog="run_sim.py",
        description="Run a versatile-locomotion scenario headless.",
        epilog=f"scenarios:\n{scenario_lines}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "scenario", nargs="?", default=DEFAULT_SCENARIO, choices=list(SCENARIOS), metavar="SCENARIO",
        help=f"scenario to run (default: {DEFAULT_SCENARIO}); see the list below",
    )
    parser.add_argument("--json", type=Path, metavar="PATH", help="write the run's figures to this JSON file")
    parser.add_argument("--duration", type=_positive_time, metavar="S", help="simulated duration in seconds")
    parser.add_argument(
        "--planner", choices=("nmpc", "lip"), default="nmpc",
        help="reference generator: nmpc (the paper's NMPC at 10 Hz) or lip (built-in DCM/LIP stepping baseline)",
    )
    parser.add_argument("--feet", choices=("finite", "point"), default=None, help="foot type (default: the scenario's)")
    parser.add_argument(
        "--strategies", default="ankle,hip,step,height", metavar="LIST",
        help="NMPC balance strategies, comma-separated from ankle, hip, step, height",
    )
    parser.add_argument("--processes", type=int, default=2, metavar="N", help="worker processes of max-push (cores)")
    parser.add_argument("--push-force", type=_non_negative, metavar="N", help="push magnitude in newtons (0 = none)")
    parser.add_argument(
        "--push-direction", type=_directions, default=[0.0], metavar="DEG",
        help="push direction in degrees (0 = +x forward, 90 = +y left); max-push takes a comma list",
    )
    parser.add_argument("--push-time", type=_non_negative, default=2.4, metavar="S", help="push start time in seconds")
    parser.add_argument("--push-duration", type=_non_negative, default=0.1, metavar="S", help="push duration in seconds")
    parser.add_argument("--seed", type=int, default=0, help="random seed (runs are deterministic for a seed)")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors (no progress bar)")
    parser.add_argument("--rrd", type=Path, metavar="PATH", help="write a Rerun recording (open it with `rerun PATH`)")
    parser.add_argument("--plot", type=Path, metavar="PATH", help="write a multi-panel PNG figure of the run")
    parser.add_argument("--config", type=Path, metavar="PATH", help="TOML scenario file (see sim/cli_support.py)")
    parser.add_argument("--viewer", action="store_true", help="replay the run in the MuJoCo viewer (needs a display)")
    parser.add_argument("--video", type=Path, metavar="PATH", help="render an MP4 at 30 fps offscreen (EGL/OSMesa)")
    return parser


def _max_push_lines(result: dict[str, Any]) -> str:
    lines = []
    for row in result.get("results", []):
        tried = ", ".join(f"{force:g} {'ok' if ok else 'fell'}" for force, ok in row["tried"])
        lines.append(
            f"  direction {row['direction_deg']:g} deg, {row['strategies']} ({row['planner']}, {row['feet']} feet): "
            f"max push {row['max_push_N']:g} N   [{tried}]"
        )
    return "\n".join(lines)


def _jsonable(value: Any) -> Any:
    """JSON encoder fallback for numpy scalars and arrays."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


CONFIG_TO_OPTIONS = {"duration_s": "duration", "seed": "seed", "feet": "feet", "planner": "planner"}
"""Top-level keys of a TOML scenario file and the CLI options they set."""
RUNS_DIR = Path("runs")
"""Where the default run writes its recording and plot (git-ignored)."""


def _apply_config(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Options from ``--config``: the file sets what the command line left at its default."""
    from sim.cli_support import load_scenario_config

    config = load_scenario_config(args.config)
    gait = config.get("gait", {})
    unsupported = sorted(set(gait) - {"step_period_s", "step_length_m"})
    if "terrain" in config or unsupported:
        what = ", ".join(["[terrain]"] * ("terrain" in config) + [f"[gait] {key}" for key in unsupported])
        raise ValueError(
            f"{args.config}: {what} not applied yet (terrain comes with the scenario, the step width from the "
            "robot's stance, the double support is 20 %); remove them"
        )
    args.step_period = gait.get("step_period_s", args.step_period)
    args.step_length = gait.get("step_length_m", args.step_length)
    args.weights_preset = config.get("weights", {}).get("preset", args.weights_preset)
    if "scenario" in config:
        if config["scenario"] not in SCENARIOS:
            raise ValueError(f"{args.config}: unknown scenario {config['scenario']!r}")
        if args.scenario == DEFAULT_SCENARIO:
            args.scenario = config["scenario"]
    for key, option in CONFIG_TO_OPTIONS.items():
        if key in config and getattr(args, option) == parser.get_default(option):
            setattr(args, option, config[key])
    push = config.get("push", {})
    for key, option in (("force_N", "push_force"), ("direction_deg", "push_direction"), ("time_s", "push_time"),
                        ("duration_s", "push_duration")):
        if key in push:
            setattr(args, option, push[key])
    if "strategies" in config:
        enabled = [name for name, on in config["strategies"].items() if on]
        args.strategies = ",".join("step" if name == "stepping" else name for name in enabled)


def _outputs(args: argparse.Namespace, result: dict[str, Any]) -> tuple[Path | None, Path | None]:
    """Write the recording, plot, video and viewer replay asked for; returns (recording, plot) paths."""
    recording = plot = None
    if args.scenario == "max-push":
        if args.plot is not None:
            from sim.plots import plot_max_push

            plot = plot_max_push(result["results"], args.plot)
        return None, plot
    is_ipf = args.scenario.startswith("ipf-")
    model = None
    if not is_ipf:
        from sim.closed_loop import SCENARIOS as CLOSED_LOOP
        from sim.scene import load_model

        spec = CLOSED_LOOP.get(args.scenario)
        model = load_model(feet=result.get("feet", "finite"), terrain=spec.terrain if spec is not None else None)
    if args.rrd is not None:
        from sim.recording import record_closed_loop_result, record_ipf_result

        recording = record_ipf_result(result, args.rrd) if is_ipf else record_closed_loop_result(result, args.rrd, model)
    if args.plot is not None:
        from sim.plots import plot_closed_loop_result, plot_ipf_result

        plot = plot_ipf_result(result, args.plot) if is_ipf else plot_closed_loop_result(
            result, args.plot, torque_limits=model.actuator_ctrlrange[:, 1])
    series = result.get("series") or {}
    if (args.video is not None or args.viewer) and (is_ipf or not series.get("qpos")):
        raise ValueError("--video and --viewer need a MuJoCo scenario run with its time series")
    if args.video is not None:
        import numpy as np

        from sim.cli_support import render_video

        render_video(model, np.asarray(series["qpos"]), np.asarray(series["t"]), args.video)
    if args.viewer:
        _replay_in_viewer(model, series)
    return recording, plot


def _replay_in_viewer(model, series: dict[str, Any]) -> None:
    import time

    import mujoco

    from sim.cli_support import launch_viewer

    data = mujoco.MjData(model)
    with launch_viewer(model, data) as viewer:
        start = time.perf_counter()
        for t, qpos in zip(series["t"], series["qpos"]):
            data.qpos[:] = qpos
            mujoco.mj_kinematics(model, data)
            viewer.sync()
            delay = t - (time.perf_counter() - start)
            if delay > 0:
                time.sleep(delay)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    default_run = not (sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.step_period = args.step_length = args.weights_preset = None
    if args.config is not None:
        try:
            _apply_config(args, parser)
        except (ValueError, FileNotFoundError) as error:
            print(f"run_sim.py: error: {error}", file=sys.stderr)
            return 2
    if isinstance(args.push_direction, (int, float)):  # set by a config file
        args.push_direction = [float(args.push_direction)]
    args.push_direction_list = args.push_direction
    args.push_direction = args.push_direction[0]
    if args.viewer:
        from sim.cli_support import viewer_available

        available, why = viewer_available()
        if not available:
            print(f"run_sim.py: error: --viewer: {why}", file=sys.stderr)
            return 2
    if default_run:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        args.rrd = RUNS_DIR / f"{args.scenario}-{stamp}.rrd"
        args.plot = RUNS_DIR / f"{args.scenario}-{stamp}.png"
    if args.processes < 1:
        parser.error(f"--processes must be >= 1, got {args.processes}")
    if args.scenario != "max-push" and len(args.push_direction_list) > 1:
        parser.error("several --push-direction values are only meaningful for max-push")
    from sim.cli_support import ProgressBar

    progress = ProgressBar(args.scenario, quiet=args.quiet)
    args.progress = progress
    try:
        with progress:
            result = SCENARIOS[args.scenario].run(args)
        recording, plot = _outputs(args, result)
    except (ValueError, FileNotFoundError) as error:
        print(f"run_sim.py: error: {error}", file=sys.stderr)
        return 2
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1, default=_jsonable))
    if not args.quiet:
        if args.scenario == "max-push":
            print(f"{args.scenario}:")
            print(_max_push_lines(result))
            if plot is not None:
                print(f"  plot written to {plot}")
        else:
            from sim.cli_support import format_summary

            print(format_summary(result, recording=recording, plot=plot))
        if args.json is not None:
            print(f"  figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
