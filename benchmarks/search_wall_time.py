"""Wall time of a max-push search or of the push gate, this tree against a baseline revision, paired.

The speed issue's wall-time targets (``max-push --push-direction 0`` and the CI push gate halved) compare two
trees on a shared, noisy machine, where two runs back to back can differ by 2x. So the two trees run *at the same
time*, each pinned to its own core with one worker process (``--processes 1``), and the cores are swapped in the
next round: both see the same load, and the ratio of a round holds where absolute times do not. The baseline is
exported with ``git archive`` into a temporary directory and run with this interpreter.

    python benchmarks/search_wall_time.py --baseline accf3ae --command max-push --rounds 2 --json out.json
    python benchmarks/search_wall_time.py --baseline accf3ae --command gate

Needs Linux, ``taskset`` and two cores. Prints each round's wall times and ratio, and the figures each tree
measured (the max push, or the gate's checks), which must agree to a bisection step.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from benchmark_revisions import check_revision, export  # noqa: E402
COMMANDS = {
    "max-push": ["max-push", "--push-direction", "0", "--processes", "1", "--no-output"],
    "gate": ["gate", "--processes", "1", "--no-output"],
}
"""The run_sim.py command lines timed (one worker process each)."""
POLL_INTERVAL_S = 0.05
"""How often the runs are looked at [s] (the resolution of their wall times)."""
TARGET_RATIO = 0.5
"""Speed-issue target: this tree's wall time over the baseline's (halved)."""


def _figures(command: str, path: Path) -> object:
    """What the run measured, from its JSON: the max push [N], or each gate check's measured value."""
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    if command == "max-push":
        results = data.get("results", [data])
        return [result.get("max_push_N") for result in results]
    return {check.get("name"): check.get("measured") for check in data.get("checks", [])}


def run_pair(command: str, trees: dict[str, Path], cores: dict[str, int], scratch: Path, round_index: int) -> dict:
    """Run ``command`` in every tree at once, tree ``name`` pinned to ``cores[name]``; wall times and figures."""
    processes, started, outputs = {}, {}, {}
    for name, tree in trees.items():
        outputs[name] = scratch / f"{name}-{round_index}.json"
        argv = ["taskset", "-c", str(cores[name]), sys.executable, "run_sim.py", *COMMANDS[command],
                "--json", str(outputs[name])]
        log = open(scratch / f"{name}-{round_index}.log", "w")  # noqa: SIM115 - closed when the run ends
        started[name] = time.perf_counter()
        processes[name] = (subprocess.Popen(argv, cwd=tree, stdout=log, stderr=subprocess.STDOUT), log)
    wall, codes = {}, {}
    while len(codes) < len(processes):  # each run's own end, whichever ends first
        for name, (process, log) in processes.items():
            if name not in codes and process.poll() is not None:
                wall[name] = time.perf_counter() - started[name]
                codes[name] = process.returncode
                log.close()
        time.sleep(POLL_INTERVAL_S)
    return {"wall_s": wall, "cores": dict(cores), "exit_codes": codes,
            "figures": {name: _figures(command, outputs[name]) for name in trees}}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="accf3ae", help="git revision to compare against (default accf3ae, "
                        "the code the speed issue measured)")
    parser.add_argument("--command", choices=sorted(COMMANDS), default="max-push", help="what is timed")
    parser.add_argument("--rounds", type=int, default=2, help="rounds, the cores swapped each round (default 2)")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error(f"--rounds must be >= 1, got {args.rounds}")
    check_revision(args.baseline)
    if not sys.platform.startswith("linux") or shutil.which("taskset") is None:
        parser.error("needs Linux and taskset (each tree is pinned to its own core)")
    if len(os.sched_getaffinity(0)) < 2:
        parser.error(f"needs two cores, this process may use {len(os.sched_getaffinity(0))}")
    first, second = sorted(os.sched_getaffinity(0))[:2]
    with tempfile.TemporaryDirectory(prefix="search-wall-time-") as scratch_name:
        scratch = Path(scratch_name)
        trees = {"baseline": export(args.baseline, scratch), "this": ROOT}
        rounds = []
        for index in range(args.rounds):
            cores = {"baseline": first, "this": second} if index % 2 == 0 else {"baseline": second, "this": first}
            outcome = run_pair(args.command, trees, cores, scratch, index)
            outcome["ratio"] = outcome["wall_s"]["this"] / outcome["wall_s"]["baseline"]
            rounds.append(outcome)
            print(f"round {index + 1}: baseline {outcome['wall_s']['baseline']:.1f} s (core {cores['baseline']}), "
                  f"this tree {outcome['wall_s']['this']:.1f} s (core {cores['this']}): {outcome['ratio']:.2f}x; "
                  f"figures {outcome['figures']['baseline']} -> {outcome['figures']['this']}"
                  + ("" if not any(outcome["exit_codes"].values()) else f"; exit codes {outcome['exit_codes']}"))
    ratio = statistics.median(r["ratio"] for r in rounds)
    print(f"{args.command}: this tree takes {ratio:.2f}x the wall time of {args.baseline} (median of {args.rounds}; "
          f"target <= {TARGET_RATIO:g})")
    out = {"command": args.command, "baseline": args.baseline, "rounds": rounds, "median_ratio": ratio,
           "target_ratio": TARGET_RATIO}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
