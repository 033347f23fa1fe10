"""Fuzz the command line: random runs over scenario, push, gait and config values, out-of-range ones included.

Every run must end with a verdict (``recovered``, ``fell``, ``diverged``, ``not_recovered``) in a JSON without NaN,
or with a refused-input error: one line on stderr and exit status 2. Anything else (a traceback, another exit
status, a missing or non-finite JSON) is a crash, and its command is listed.

Usage: ``python benchmarks/fuzz.py --runs 500 --seed 0 --json out.json [--jobs 2] [--max-duration 4]``.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
VERDICTS = ("recovered", "fell", "diverged", "not_recovered")
"""What a completed run may conclude."""
SCENARIOS = ("push", "step-in-place", "walk", "stairs", "passage", "point-feet", "stand", "sway")
"""The closed-loop scenarios drawn."""
RUN_TIMEOUT_S = 600.0
"""A run taking longer than this is a crash (a hang) [s]."""
ODD_VALUE_PROBABILITY = 0.08
"""Chance that a drawn value is out of range, zero or not finite."""


@dataclass(frozen=True)
class Case:
    """One fuzzed command: its options and the TOML file it writes (or None)."""

    args: tuple[str, ...]
    config: str | None


def _number(rng: np.random.Generator, typical: tuple[float, float], odd: tuple[float, ...]) -> str:
    """A value in the typical range most of the time, an odd one (out of range, zero, NaN) otherwise."""
    if rng.random() < ODD_VALUE_PROBABILITY:
        return repr(float(rng.choice(odd)))
    return f"{rng.uniform(*typical):.3f}"


def _push_options(rng: np.random.Generator, duration: float, has_push: bool) -> list[str]:
    options: list[str] = []
    if rng.random() < 0.7:
        options += ["--push-force", _number(rng, (0.0, 250.0), (0.0, -10.0, 1e9, math.nan, 5e3))]
    elif not has_push and rng.random() > ODD_VALUE_PROBABILITY:
        return options  # changing a push that is not there is refused: only now and then
    if rng.random() < 0.5:
        options += ["--push-direction", _number(rng, (0.0, 360.0), (math.inf, -720.0))]
    if rng.random() < 0.8:  # mostly inside the run, so that runs with pushes happen
        options += ["--push-time", _number(rng, (0.0, 0.8 * duration), (duration + 1.0, -1.0))]
    if rng.random() < 0.4:
        options += ["--push-duration", _number(rng, (0.02, 0.3), (0.0, -0.1, 5.0))]
    return options


def _config(rng: np.random.Generator) -> str | None:
    """A random TOML file: gait values, weights, strategies, the NMPC's solver, and now and then an unknown or
    mistyped key."""
    if rng.random() < 0.7:
        return None
    lines = ["[gait]", f"step_period_s = {float(rng.choice([0.05, 0.3, 0.5, 0.6, 0.8, 0.8, 1.0, 2.5])):g}"]
    if rng.random() < 0.5:
        lines.append(f"step_length_m = {float(rng.choice([-0.3, 0.0, 0.1, 0.2, 0.6])):g}")
    if rng.random() < 0.3:
        lines += ["[weights]", f'preset = "{rng.choice(["finite-feet", "point-feet-dynamic", "heavy"])}"']
    if rng.random() < 0.3:
        lines += ["[strategies]", f"hip = {'true' if rng.random() < 0.5 else 'false'}",
                  f"height = {'true' if rng.random() < 0.5 else 'false'}"]
    if rng.random() < 0.1:
        lines += ["[solvers]", f'nmpc = "{rng.choice(["quadprog", "proxqp", "daqp", "osqp"])}"']
    if rng.random() < 0.1:
        lines += ["[terrain]", 'kind = "stairs"']  # not a key of the schema: refused
    if rng.random() < 0.05:
        lines.append("step_width_m = 'wide'")
    return "\n".join(lines) + "\n"


def draw(rng: np.random.Generator, max_duration: float) -> Case:
    """One random command."""
    scenario = str(rng.choice(SCENARIOS))
    duration = float(rng.uniform(0.3, max_duration))
    args = [scenario, "--duration", f"{duration:.2f}" if rng.random() > 0.05 else "0",
            "--seed", str(int(rng.integers(0, 5)))]
    args += _push_options(rng, duration, scenario == "push")
    if scenario not in ("stand", "sway"):
        if rng.random() < 0.3:
            args += ["--planner", str(rng.choice(["nmpc", "lip"]))]
        if rng.random() < 0.3:
            args += ["--strategies", str(rng.choice(["ankle", "ankle,hip", "ankle,hip,step,height", "step",
                                                      "ankle,step", "hip,height", "", "ankle,teleport"]))]
        if rng.random() < 0.2:
            args += ["--feet", str(rng.choice(["finite", "point"]))]
        if rng.random() < 0.1:
            args += ["--nmpc-solver", str(rng.choice(["quadprog", "proxqp", "daqp", "cvxopt"]))]
    if rng.random() < 0.1:
        args += ["--wbc-solver", str(rng.choice(["daqp", "proxqp", "osqp"]))]
    return Case(tuple(args), _config(rng))


def _strict_json(path: Path) -> dict | None:
    """The JSON at ``path``, or None when missing or holding NaN / infinity."""
    def refuse(constant: str) -> float:
        raise ValueError(constant)

    try:
        return json.loads(path.read_text(), parse_constant=refuse)
    except (OSError, ValueError):
        return None


def run_case(case: Case, workdir: Path, index: int) -> dict:
    """Run one case and classify it."""
    out = workdir / f"run{index}.json"
    args = [*case.args, "--json", str(out), "--no-output", "--quiet"]
    if case.config is not None:
        config = workdir / f"run{index}.toml"
        config.write_text(case.config)
        args += ["--config", str(config)]
    command = " ".join(["python run_sim.py", *args])
    try:
        done = subprocess.run([sys.executable, str(ROOT / "run_sim.py"), *args], capture_output=True, text=True,
                              cwd=workdir, timeout=RUN_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return {"command": command, "outcome": "crash", "why": f"no end within {RUN_TIMEOUT_S:g} s"}
    stderr = done.stderr.strip()
    if done.returncode == 2 and stderr.count("\n") == 0 and "Traceback" not in stderr:
        return {"command": command, "outcome": "refused", "why": stderr}
    if done.returncode != 0:
        return {"command": command, "outcome": "crash", "why": f"exit {done.returncode}: {stderr[-400:]}"}
    result = _strict_json(out)
    if result is None:
        return {"command": command, "outcome": "nan_result", "why": "JSON missing or not finite"}
    if result.get("verdict") not in VERDICTS:
        return {"command": command, "outcome": "crash", "why": f"verdict {result.get('verdict')!r}"}
    return {"command": command, "outcome": result["verdict"], "why": result.get("verdict_reason", "")}


def fuzz(runs: int, seed: int, jobs: int, max_duration: float) -> dict:
    """Draw and run ``runs`` cases (``jobs`` at a time); the summary of their outcomes."""
    rng = np.random.default_rng(seed)
    cases = [draw(rng, max_duration) for _ in range(runs)]
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fuzz-") as folder, ThreadPoolExecutor(max_workers=jobs) as pool:
        outcomes = list(pool.map(lambda item: run_case(item[1], Path(folder), item[0]), enumerate(cases)))
    counts = Counter(outcome["outcome"] for outcome in outcomes)
    return {
        "runs": runs,
        "seed": seed,
        "wall_time_s": time.perf_counter() - start,
        "crashes": counts["crash"],
        "nan_results": counts["nan_result"],
        "refused": counts["refused"],
        "verdicts": {verdict: counts[verdict] for verdict in VERDICTS},
        "crash_commands": [o["command"] + "  # " + o["why"] for o in outcomes if o["outcome"] in ("crash", "nan_result")],
        "refusals": sorted(Counter(o["why"].split(":", 2)[-1].strip()[:80] for o in outcomes
                                   if o["outcome"] == "refused").items(), key=lambda item: -item[1]),
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20, help="number of random runs")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draws")
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (the cores)")
    parser.add_argument("--max-duration", type=float, default=4.0, help="longest simulated time drawn [s]")
    parser.add_argument("--json", type=Path, default=None, help="write the summary here")
    args = parser.parse_args(argv)
    summary = fuzz(args.runs, args.seed, args.jobs, args.max_duration)
    print(f"{summary['runs']} runs in {summary['wall_time_s']:.0f} s: {summary['crashes']} crashes, "
          f"{summary['nan_results']} NaN results, {summary['refused']} refused, verdicts {summary['verdicts']}")
    for command in summary["crash_commands"]:
        print(f"  crash: {command}")
    if args.json is not None:
        args.json.write_text(json.dumps(summary, indent=1))
    return summary


if __name__ == "__main__":
    main()
