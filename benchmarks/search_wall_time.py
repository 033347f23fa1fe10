"""Wall time of a max-push search or of the push gate, this tree against a baseline revision (or under another
interpreter), paired.

The speed issue's wall-time targets (``max-push --push-direction 0`` and the CI push gate halved) compare two
trees on a shared, noisy machine, so the two trees run paired (``benchmark_revisions``): at the same time, each
pinned to its own core with one worker process (``--processes 1``), the cores swapped in the next round. The
baseline is exported with ``git archive`` into a temporary directory and run with this interpreter; both trees
first load their compiled kernels, untimed (the exported one compiles them into its cache).

    python benchmarks/search_wall_time.py --baseline accf3ae --command max-push --rounds 2 --json out.json
    python benchmarks/search_wall_time.py --baseline accf3ae --command gate

With ``--baseline-python PATH`` the baseline is this tree run by the interpreter PATH (with the project's
dependencies installed) instead of a revision:

    python benchmarks/search_wall_time.py --baseline-python ../other-venv/bin/python --command max-push

Needs Linux, ``taskset`` and two cores. Prints each round's wall times and ratio, and the figures each tree
measured (the max push, or the gate's checks), which must agree to a bisection step.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from benchmark_revisions import (  # noqa: E402
    paired_sides,
    pinning_cores,
    resolve_baseline,
    round_cores,
    run_at_once,
    side_names,
    warm_up,
)

COMMANDS = {
    "max-push": ["max-push", "--push-direction", "0", "--processes", "1", "--no-output"],
    "gate": ["gate", "--processes", "1", "--no-output"],
}
"""The run_sim.py command lines timed (one worker process each)."""
DEFAULT_BASELINE = "accf3ae"
"""The revision compared against by default: the code the speed issue measured."""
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


def run_pair(command: str, trees: dict[str, Path], executables: dict[str, str], cores: dict[str, int], scratch: Path,
             round_index: int) -> dict:
    """Run ``command`` in every tree at once, tree ``name`` run by ``executables[name]`` and pinned to
    ``cores[name]``; wall times and figures."""
    outputs = {name: scratch / f"{name}-{round_index}.json" for name in trees}
    argvs = {name: [executables[name], "run_sim.py", *COMMANDS[command], "--json", str(outputs[name])]
             for name in trees}
    wall, codes = run_at_once(argvs, trees, cores, {name: scratch / f"{name}-{round_index}.log" for name in trees})
    return {"wall_s": wall, "cores": dict(cores), "exit_codes": codes,
            "figures": {name: _figures(command, outputs[name]) for name in trees}}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", help=f"git revision to compare against (default {DEFAULT_BASELINE}, the code "
                        "the speed issue measured)")
    parser.add_argument("--baseline-python", help="another Python interpreter (with the project's dependencies) to "
                        "run this tree under as the baseline, instead of a revision")
    parser.add_argument("--command", choices=sorted(COMMANDS), default="max-push", help="what is timed")
    parser.add_argument("--rounds", type=int, default=2, help="rounds, the cores swapped each round (default 2)")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error(f"--rounds must be >= 1, got {args.rounds}")
    args.baseline, args.baseline_python = resolve_baseline(parser, args.baseline, args.baseline_python,
                                                           DEFAULT_BASELINE)
    baseline, this = side_names(args.baseline, args.baseline_python)
    pair = pinning_cores(parser)
    with tempfile.TemporaryDirectory(prefix="search-wall-time-") as scratch_name:
        scratch = Path(scratch_name)
        trees, executables = paired_sides(args.baseline, args.baseline_python, scratch)
        warm_up_codes = warm_up(trees, pair, scratch, executables)
        rounds = []
        for index in range(args.rounds):
            cores = round_cores(index, pair)
            outcome = run_pair(args.command, trees, executables, cores, scratch, index)
            outcome["ratio"] = outcome["wall_s"]["this"] / outcome["wall_s"]["baseline"]
            rounds.append(outcome)
            print(f"round {index + 1}: baseline {outcome['wall_s']['baseline']:.1f} s (core {cores['baseline']}), "
                  f"{this} {outcome['wall_s']['this']:.1f} s (core {cores['this']}): {outcome['ratio']:.2f}x; "
                  f"figures {outcome['figures']['baseline']} -> {outcome['figures']['this']}"
                  + ("" if not any(outcome["exit_codes"].values()) else f"; exit codes {outcome['exit_codes']}"))
    ratio = statistics.median(r["ratio"] for r in rounds)
    print(f"{args.command}: {this} takes {ratio:.2f}x the wall time of {baseline} (median of {args.rounds}; "
          f"target <= {TARGET_RATIO:g})")
    out = {"command": args.command, "baseline": args.baseline, "baseline_python": args.baseline_python,
           "warm_up_exit_codes": warm_up_codes, "rounds": rounds,
           "median_ratio": ratio,
           "target_ratio": TARGET_RATIO}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
