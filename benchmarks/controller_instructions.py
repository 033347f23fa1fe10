"""Instructions per whole-body controller tick, by library: where a compiled tick would pay, counted, not timed.

Timing the tick on this shared machine moves by 2x between runs, and inside the closed loop every part runs 2-7
times slower than alone (cold caches). Instruction counts do not move: ``valgrind --tool=callgrind`` counts the
same total for the same code and inputs whatever else the machine does. This benchmark records the controller's
inputs over a stretch of the ``push`` scenario without a push (stepping in place: the model update, the command,
the QP build and the solve each tick), replays them under callgrind twice, ``--warmup`` ticks and ``--warmup``
+ ``--ticks`` ticks, and divides the difference of each library's own instructions by ``--ticks`` (imports and
set-up cancel). The libraries are grouped: the Python interpreter, numpy, BLAS, Pinocchio, the QP solvers, libc.
MuJoCo is not in the replay: valgrind 3.19 cannot decode an instruction of MuJoCo 4.2's collision code.

    python benchmarks/controller_instructions.py [--ticks 400] [--baseline REV] [--json out.json]

With ``--baseline REV`` the same is counted for a revision of this repository (exported with ``git archive``,
recorded and replayed with its own code), both at once on the two cores. Needs valgrind.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from benchmark_revisions import check_revision, export  # noqa: E402
CAPTURE_START_TICK = 1000
"""First recorded tick (1.0 s: stepping in place has begun at 0.6 s)."""
GROUPS: tuple[tuple[str, str], ...] = (
    ("libpython", "python interpreter"), ("/bin/python", "python interpreter"), ("openblas", "blas"),
    ("_flapack", "blas"), ("numpy", "numpy"), ("eigenpy", "pinocchio"), ("boost_python", "pinocchio"),
    ("pinocchio", "pinocchio"), ("coal", "pinocchio"), ("daqp", "daqp"), ("quadprog", "quadprog"),
    ("proxsuite", "proxsuite"), ("mujoco", "mujoco"), ("libc.so", "libc and libm"), ("libm.so", "libc and libm"),
    ("libstdc++", "libc and libm"),
)
"""Object-file name fragments and the group they count to (first match; the rest keep their file name)."""
REPLAY_SCRIPT = '''
import pickle, sys
tree, mode, path, ticks = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
sys.path.insert(0, tree)
import controller.locomotion as locomotion
if mode == "capture":
    import sim.closed_loop as closed_loop
    from scenarios import Experiment, run_experiment
    start = int(sys.argv[5])
    states, references, configs = [], [], []
    update = locomotion.LocomotionController.update_model
    def update_model(self, q, v):
        states.append((q.copy(), v.copy()))
        return update(self, q, v)
    tick = closed_loop.ClosedLoop.tick
    def recorded_tick(self):
        ending = tick(self)
        if self.record is not None and start <= self.record.index < start + ticks:
            references.append(self.record.reference)
            configs[:] = [self.controller.wbc.config]
        return ending
    locomotion.LocomotionController.update_model = update_model
    closed_loop.ClosedLoop.tick = recorded_tick
    experiment = Experiment("push", push=None, duration_s=(start + ticks + 10) / 1000.0, record_series=False)
    run_experiment(experiment)
    states = states[1 + start: 1 + start + ticks]  # the first update is the loop's set-up
    pickle.dump({"wbc": configs[0], "states": states, "references": references}, open(path, "wb"))
else:
    from controller.robot_model import RobotModel
    from sim.scene import ROBOT_XML
    recorded = pickle.load(open(path, "rb"))
    controller = locomotion.LocomotionController(RobotModel.from_mjcf(ROBOT_XML), recorded["wbc"])
    for (q, v), reference in list(zip(recorded["states"], recorded["references"]))[:ticks]:
        controller.update_model(q, v)
        controller.step(q, v, reference)
'''
"""Records the controller's inputs (``capture``) or replays them (``replay``), with the code of the tree given."""


def self_instructions(callgrind_out: Path) -> Counter:
    """Instructions each object file spent in its own code (calls to other objects excluded)."""
    names: dict[str, str] = {}
    cost: Counter = Counter()
    current, after_call = "", False
    for line in callgrind_out.read_text(errors="replace").splitlines():
        if line.startswith(("ob=", "cob=")):
            key, _, rest = line.partition("=")
            match = re.match(r"\((\d+)\)\s*(.*)", rest.strip())
            ident = match.group(1) if match else rest.strip()
            if match and match.group(2):
                names[ident] = match.group(2)
            if key == "ob":
                current = ident
        elif line.startswith("calls="):
            after_call = True  # the next cost line is the call's inclusive cost, counted in the callee
        elif line[:1].isdigit() or line[:1] in "+-*":
            if after_call:
                after_call = False
                continue
            fields = line.split()
            if len(fields) >= 2:
                cost[names.get(current, current)] += int(fields[-1])
    return cost


def group_of(object_file: str) -> str:
    """The library group of an object file's path (:data:`GROUPS`)."""
    lowered = object_file.lower()
    return next((group for fragment, group in GROUPS if fragment in lowered), Path(object_file).name or "unknown")


def per_tick(short: Counter, long: Counter, ticks: int) -> dict[str, float]:
    """Instructions per tick of each group: the difference of two replays over the ticks between them."""
    groups: Counter = Counter()
    for name in set(short) | set(long):
        groups[group_of(name)] += long.get(name, 0) - short.get(name, 0)
    return {group: count / ticks for group, count in groups.most_common() if abs(count) / ticks >= 1.0}


def _run(what: str, command: list[str], env: dict[str, str]) -> None:
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
        raise SystemExit(f"controller_instructions: {what} failed: {' | '.join(tail)}")


def count(tree: Path, work: Path, ticks: int, warmup: int) -> dict[str, float]:
    """Per-tick instructions by group of the controller of ``tree`` (recorded and replayed with its own code; the
    two replays run at once: instruction counts do not depend on the machine's load)."""
    script = work / "replay.py"
    script.write_text(REPLAY_SCRIPT)
    recording = work / "inputs.pkl"
    # no BLAS threads spinning; numba compiles for a generic CPU in every run: it keys its cache by the host CPU,
    # which reads as another one under valgrind (benchmarks/nmpc_instructions.py, NUMBA_ENV), so that the counted
    # replays would miss the cache and compile, one of them loading what the other had just compiled
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONHASHSEED": "0", "NUMBA_CPU_NAME": "generic"}
    _run(f"recording the inputs with {tree}", [sys.executable, str(script), str(tree), "capture", str(recording),
                                                str(warmup + ticks), str(CAPTURE_START_TICK)], env)

    def replay(replayed: int) -> Counter:
        out = work / f"callgrind.{replayed}.out"
        _run(f"replaying {replayed} ticks with {tree} under valgrind",
             ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, str(script), str(tree),
              "replay", str(recording), str(replayed)], env)
        return self_instructions(out)

    # a replay outside valgrind first compiles what numba's cache lacks, so that both counted replays load the
    # same kernels
    _run(f"warming the kernels' cache of {tree}", [sys.executable, str(script), str(tree), "replay", str(recording),
                                                   str(warmup + ticks)], env)
    with ThreadPoolExecutor(max_workers=2) as pool:
        short, long = pool.map(replay, (warmup, warmup + ticks))
    return per_tick(short, long, ticks)


def _print(label: str, groups: dict[str, float], unit: str) -> None:
    total = sum(groups.values())
    print(f"{label}: {total / 1e3:.0f} k instructions per {unit}")
    for group, value in groups.items():
        print(f"  {group:26s} {value / 1e3:8.1f} k  {100.0 * value / total:5.1f} %")


def add_revision_options(parser: argparse.ArgumentParser) -> None:
    """The options every instruction count takes: ``--baseline`` and ``--json``."""
    parser.add_argument("--baseline", default=None, help="also count this git revision, at the same time")
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")


def count_trees(benchmark: str, baseline: str | None, count_tree: Callable[[Path, Path], dict[str, float]],
                at_once: bool) -> dict[str, dict[str, float]]:
    """``count_tree(tree, work)`` of this tree and, when given, of the ``baseline`` revision (exported), by label;
    the trees counted at once (``at_once``) or one after the other. Refuses, naming what is missing, before anything
    runs: an unknown revision, no valgrind."""
    if baseline is not None:
        check_revision(baseline)
    if shutil.which("valgrind") is None:
        raise SystemExit(f"{benchmark}: valgrind not found (Debian: apt install valgrind)")
    with tempfile.TemporaryDirectory(prefix=f"{benchmark.replace('_', '-')}-") as scratch:
        scratch_dir = Path(scratch)
        trees = {"this tree": ROOT}
        if baseline is not None:
            trees[baseline] = export(baseline, scratch_dir)
        works = {label: scratch_dir / f"work{index}" for index, label in enumerate(trees)}
        for work in works.values():
            work.mkdir()
        with ThreadPoolExecutor(max_workers=len(trees) if at_once else 1) as pool:
            futures = {label: pool.submit(count_tree, tree, works[label]) for label, tree in trees.items()}
            return {label: future.result() for label, future in futures.items()}


def report(results: dict[str, dict[str, float]], unit: str, key: str, settings: dict, baseline: str | None,
           json_path: Path | None) -> dict:
    """Print each tree's instructions per ``unit`` by group (and this tree's ratio to ``baseline``'s) and return them
    with ``settings`` under ``key``, written to ``json_path`` when given."""
    for label, groups in results.items():
        _print(label, groups, unit)
    result = {**settings, key: {label: {"total": sum(groups.values()), "by_group": groups}
                                for label, groups in results.items()}}
    if baseline is not None:
        ratio = sum(results["this tree"].values()) / sum(results[baseline].values())
        result["ratio_to_baseline"] = ratio
        print(f"this tree / {baseline}: {ratio:.3f}")
    if json_path is not None:
        json_path.write_text(json.dumps(result, indent=2))
    return result


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=400, help="ticks counted (the difference of two replays)")
    parser.add_argument("--warmup", type=int, default=50, help="ticks of the shorter replay")
    add_revision_options(parser)
    args = parser.parse_args(argv)
    if args.ticks < 1 or args.warmup < 1:
        parser.error(f"--ticks and --warmup must be >= 1, got {args.ticks} and {args.warmup}")
    results = count_trees("controller_instructions", args.baseline,
                          lambda tree, work: count(tree, work, args.ticks, args.warmup), at_once=True)
    settings = {"ticks": args.ticks, "warmup": args.warmup, "scenario": "push without a push (stepping in place)"}
    return report(results, "controller tick", "instructions_per_tick", settings, args.baseline, args.json)

if __name__ == "__main__":
    main()
