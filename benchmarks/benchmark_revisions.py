"""Revisions of this repository for the benchmarks that compare against one (``--baseline``): checked before
anything runs, then exported with ``git archive`` into a scratch directory; and the paired runs of two trees.

On a shared, noisy machine two runs back to back can differ by 2x. So a paired benchmark runs the two trees *at
the same time*, each pinned to its own core, and swaps the cores in the next round (:func:`round_cores`): both
see the same load, and the ratio of a round holds where absolute times do not (:func:`run_at_once`). The
same pairing compares two Python interpreters on one tree (:func:`check_interpreter`).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def check_revision(revision: str) -> str:
    """The commit ``revision`` names in this repository.

    Raises:
        SystemExit: a one-line error naming ``--baseline`` when git does not know the revision.
    """
    found = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", f"{revision}^{{commit}}"],
                           capture_output=True, text=True)
    if found.returncode != 0:
        raise SystemExit(f"--baseline {revision!r} is not a commit of this repository")
    return found.stdout.strip()


def export(revision: str, into: Path) -> Path:
    """The tree of ``revision`` (a git revision of this repository) written under ``into``."""
    tree = into / revision.replace("/", "_")
    tree.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    return tree


INTERPRETER_CHECK = "import mujoco, numpy, pinocchio, daqp, numba"
"""What another interpreter must import to run this tree's benchmarks (a few of the project's dependencies)."""


def check_interpreter(path: str) -> str:
    """The absolute path of the Python interpreter ``path``, checked to import the project's dependencies.

    Raises:
        SystemExit: a one-line error naming ``--baseline-python`` when it does not exist, does not run, or lacks
            the dependencies.
    """
    executable = shutil.which(path)
    if executable is None:
        raise SystemExit(f"--baseline-python {path!r} is not an executable")
    executable = str(Path(executable).absolute())
    try:
        found = subprocess.run([executable, "-c", INTERPRETER_CHECK], capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as error:
        raise SystemExit(f"--baseline-python {path!r} does not run: {error}") from None
    if found.returncode != 0:
        raise SystemExit(f"--baseline-python {path!r} cannot import the project's dependencies (install them with "
                         f"'{path} -m pip install -e .')")
    return executable


def resolve_baseline(parser: argparse.ArgumentParser, revision: str | None, python: str | None,
                     default_revision: str | None = None) -> tuple[str | None, str | None]:
    """The baseline of a paired comparison, checked before anything runs: (``revision``, None), or (None, the
    interpreter ``python`` as an absolute path); ``default_revision`` where neither is given.

    Raises:
        SystemExit: one line, when both are given (through ``parser.error``), or when the revision or the
            interpreter is not usable (:func:`check_revision`, :func:`check_interpreter`).
    """
    if revision is not None and python is not None:
        parser.error("--baseline and --baseline-python compare against different things: give one")
    if python is not None:
        return None, check_interpreter(python)
    revision = revision if revision is not None else default_revision
    if revision is not None:
        check_revision(revision)
    return revision, None


def paired_sides(revision: str | None, python: str | None, scratch: Path) -> tuple[dict[str, Path], dict[str, str]]:
    """The trees and interpreters of the two sides (``baseline``, ``this``) of a paired comparison: ``revision``
    exported under ``scratch`` against this tree, both run by this interpreter; or, with ``revision`` None, this
    tree twice, the baseline run by the interpreter ``python`` (checked by :func:`check_interpreter`)."""
    if revision is not None:
        return {"baseline": export(revision, scratch), "this": ROOT}, {"baseline": sys.executable,
                                                                      "this": sys.executable}
    if python is None:
        raise ValueError("a paired comparison needs a revision or an interpreter")
    return {"baseline": ROOT, "this": ROOT}, {"baseline": python, "this": sys.executable}


def side_names(revision: str | None, python: str | None) -> tuple[str, str]:
    """How a report names the two sides: (the baseline, the revision or the interpreter; this side, "this tree"
    against a revision, "this interpreter" against another interpreter)."""
    if revision is not None:
        return revision, "this tree"
    return str(python), "this interpreter"


POLL_INTERVAL_S = 0.05
"""How often the paired runs are looked at [s] (the resolution of their wall times)."""


def pinning_cores(parser: argparse.ArgumentParser) -> tuple[int, int]:
    """The two cores the paired runs are pinned to (the first two this process may use).

    Raises:
        SystemExit: through ``parser.error``, without Linux, ``taskset`` or two cores.
    """
    if not sys.platform.startswith("linux") or shutil.which("taskset") is None:
        parser.error("needs Linux and taskset (each tree is pinned to its own core)")
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        parser.error(f"needs two cores, this process may use {len(cores)}")
    return cores[0], cores[1]


def round_cores(index: int, cores: tuple[int, int]) -> dict[str, int]:
    """The core of each tree (``baseline``, ``this``) in round ``index`` (0, 1, ...): swapped every round."""
    first, second = cores
    return {"baseline": first, "this": second} if index % 2 == 0 else {"baseline": second, "this": first}


def run_at_once(argvs: dict[str, list[str]], trees: dict[str, Path], cores: dict[str, int],
                logs: dict[str, Path]) -> tuple[dict[str, float], dict[str, int]]:
    """Start ``argvs[name]`` in ``trees[name]`` for every name at once, pinned to ``cores[name]``, its output into
    ``logs[name]``; wait for all. Returns each run's wall time [s] (to its own end) and exit code."""
    processes, started = {}, {}
    for name, argv in argvs.items():
        log = open(logs[name], "w")  # noqa: SIM115 - closed when the run ends
        started[name] = time.perf_counter()
        processes[name] = (subprocess.Popen(["taskset", "-c", str(cores[name]), *argv], cwd=trees[name], stdout=log,
                                            stderr=subprocess.STDOUT), log)
    wall, codes = {}, {}
    while len(codes) < len(processes):  # each run's own end, whichever ends first
        for name, (process, log) in processes.items():
            if name not in codes and process.poll() is not None:
                wall[name] = time.perf_counter() - started[name]
                codes[name] = process.returncode
                log.close()
        time.sleep(POLL_INTERVAL_S)
    return wall, codes


WARM_UP = ("import importlib.util\n"
           "if importlib.util.find_spec('planner.warm_up'):\n"
           "    import planner.warm_up\n"
           "    planner.warm_up.load_kernels()\n")
"""What each tree runs once before the paired rounds: its compiled kernels loaded (compiled into its cache the
first time: an exported tree has none), so that no round times a compilation (a revision without kernels runs
nothing)."""


def warm_up(trees: dict[str, Path], cores: tuple[int, int], logs: Path, executables: dict[str, str]) -> dict[str, int]:
    """Run :data:`WARM_UP` in every tree at once (untimed), each with its interpreter (``executables``, as
    :func:`paired_sides` gives them); the exit codes (a log per tree in ``logs``)."""
    _, codes = run_at_once({name: [executables[name], "-c", WARM_UP] for name in trees}, trees,
                           round_cores(0, cores), {name: logs / f"{name}-warm-up.log" for name in trees})
    return codes
