"""Instructions per NMPC update, by library: the update's cost counted, not timed.

The NMPC benchmark's stepping in place (``benchmarks/nmpc_timing.py``: N_s = 3 SQP iterations forced, with the
QP back-end of ``--solver``, default the closed loop's DAQP) runs under ``valgrind --tool=callgrind`` twice, for
``--short`` and ``--long`` simulated seconds, each after the same priming run of ``--long`` seconds, and the
difference of each library's own instructions is divided by the updates between them (imports, set-up, the priming
run and the loading of the compiled kernels in it cancel). The groups are those of
``benchmarks/controller_instructions.py``, with the compiled kernels (numba's code, compiled for a generic x86-64
CPU here: ``NUMBA_ENV``; it has no object file) as their own group. A count does not move with the machine's
load, so a revision compares with this tree on a shared machine:

    python benchmarks/nmpc_instructions.py [--solver quadprog] [--baseline REV] [--json out.json]

Needs valgrind.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]
from controller_instructions import (  # noqa: E402
    _run, add_revision_options, count_trees, group_of, report, self_instructions)
from planner.qp_solvers import QP_SOLVERS  # noqa: E402

UPDATES_PER_SECOND = 10
"""NMPC updates per simulated second (the 10 Hz of the paper)."""
NUMBA_ENV = {"NUMBA_CPU_NAME": "generic"}
"""numba compiles for a generic x86-64 CPU in every run. numba keys its cache by the host CPU, and under valgrind
the host reads as another CPU (haswell with 29 features, where this machine's is znver3 with 46). With the host's
CPU, the runs under valgrind miss the cache the warm-up filled and compile the kernels themselves, and that
compilation did not cancel between the short and the long run: about 21 M instructions per update in llvmlite and
the interpreter were counted as the update's. With one CPU name for all runs the counted runs load what the
warm-up compiled."""
RUN_SCRIPT = '''
import sys
from dataclasses import replace
tree, prime, duration, solver = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
sys.path[:0] = [tree, tree + "/benchmarks"]
from nmpc_timing import stepping_in_place_scenario
from scenarios.ipf import simulate_ipf
scenario = stepping_in_place_scenario()
scenario = replace(scenario, config=scenario.config.with_(sqp_max_iterations=3, sqp_epsilon=0.0,
                                                          sqp_termination="fixed_count"))
simulate_ipf(scenario, prime, solver)  # every kernel the runs call is loaded (or compiled) here
simulate_ipf(scenario, duration, solver)
'''
"""Runs the stepping-in-place NMPC benchmark, first for ``prime`` then for ``duration`` simulated seconds, with the
code of the tree given and the QP back-end named."""


def kernel_group(object_file: str) -> str:
    """:func:`group_of`, with the code that has no object file (numba's kernels) as its own group."""
    return "compiled kernels (numba)" if object_file in ("???", "") else group_of(object_file)


def count(tree: Path, work: Path, short_s: float, long_s: float, solver: str) -> dict[str, float]:
    """Instructions per update of each group, for the NMPC of ``tree`` (both runs at once)."""
    script = work / "run.py"
    script.write_text(RUN_SCRIPT)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONHASHSEED": "0", **NUMBA_ENV}

    def run(duration: float) -> Counter:
        out = work / f"callgrind.{duration}.out"
        _run(f"running {duration} s of the NMPC with {tree} under valgrind",
             ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, str(script), str(tree),
              str(long_s), str(duration), solver], env)
        return self_instructions(out)

    # a first run outside valgrind compiles what numba's cache lacks; each counted run primes itself with the long
    # run, so that both load the same kernels before the runs whose difference is counted
    _run(f"warming the kernels' cache of {tree}", [sys.executable, str(script), str(tree), str(long_s), "0.1", solver],
         env)
    with ThreadPoolExecutor(max_workers=2) as pool:
        short, long = pool.map(run, (short_s, long_s))
    updates = round((long_s - short_s) * UPDATES_PER_SECOND)
    groups: Counter = Counter()
    for name in set(short) | set(long):
        groups[kernel_group(name)] += long.get(name, 0) - short.get(name, 0)
    return {group: n / updates for group, n in groups.most_common() if abs(n) / updates >= 1.0}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--short", type=float, default=1.0, help="simulated time of the shorter run [s]")
    parser.add_argument("--long", type=float, default=3.0, help="simulated time of the longer run [s]")
    parser.add_argument("--solver", choices=tuple(QP_SOLVERS), default="daqp",
                        help="the QP back-end of the NMPC's SQP (default daqp, the closed loop's)")
    add_revision_options(parser)
    args = parser.parse_args(argv)
    if not 0.0 < args.short < args.long:
        parser.error(f"--short and --long must satisfy 0 < short < long, got {args.short} and {args.long}")
    # one tree after the other: each count runs its two runs at once
    results = count_trees("nmpc_instructions", args.baseline,
                          lambda tree, work: count(tree, work, args.short, args.long, args.solver),
                          at_once=False)
    settings = {"short_s": args.short, "long_s": args.long,
                "scenario": f"NMPC stepping in place, N_s = 3 forced, {args.solver}", "solver": args.solver}
    return report(results, "NMPC update", "instructions_per_update", settings, args.baseline, args.json)

if __name__ == "__main__":
    main()
