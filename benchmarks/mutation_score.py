"""Mutation score of the control path (NMPC planner + whole-body QP), measured with cosmic-ray.

The mutants are cosmic-ray's own (its core operators, enumerated and applied through its API:
``cosmic_ray.plugins``, ``cosmic_ray.ast``, ``cosmic_ray.mutating.mutate_code``). The script does not use a
cosmic-ray session database: it enumerates every mutant of the modules below, draws a seeded sample with
``numpy.random.default_rng(seed)`` and runs each sampled mutant against the tests that exercise its module,
one at a time, in a scratch copy of the repository (the working tree is never modified, so other people's test
runs never see a mutant).

Control path (the NMPC's SQP loop, QP assembly, warm start and data update were split out of
``planner/nmpc.py`` and are part of it):

    planner/nmpc.py planner/sqp.py planner/qp_assembly.py planner/warm_start.py planner/update_data.py
    planner/constraints/*.py controller/wbc.py controller/qp_workspace.py controller/tasks/*.py
    controller/constraints/*.py

Test command per module (run from the scratch copy's root; a mutant is *killed* when the command exits non-zero
or runs past its timeout, *survived* when it passes):

    planner/*     python -m pytest -x -q -p no:cacheprovider -m "not slow and not gate" tests/planner
    controller/*  python -m pytest -x -q -p no:cacheprovider -m "not slow and not gate" tests/controller
                  and, if that passes, the fast closed-loop tests:
                  python -m pytest -x -q -p no:cacheprovider -m "not slow and not gate" \
                      tests/scenarios/test_wbc_behaviour.py

Beyond the control path, ``--modules`` may name the NMPC-to-controller bridge (``scenarios/nmpc_reference.py``:
``tests/scenarios/test_nmpc_reference.py``, then the fast ``tests/scenarios``), ``sim/*.py`` (``tests/sim``, then
the fast ``tests/scenarios``), the rest of ``scenarios/`` (the same as the bridge) and ``cli/*.py`` (the fast
``tests/cli``, then the fast ``tests/scenarios``). A ``scenarios/`` mutant that passes those runs the fast
``tests/cli`` too (the command line tests the experiments' refusals). The NMPC's model and step timing
(``planner/ipf_model.py``, ``step_timing.py``, ...) run ``tests/planner``; the controller's reference path
(``controller/lip_reference.py``, ``contact_schedule.py``, ...) the controller's stages; the outputs
(``viz/*.py``) the fast ``tests/viz``, then the fast ``tests/cli``.

Each command's timeout is ``--timeout-factor`` (5) times its clean run, at least 10 s more than the clean run.

Usage (one core, the machine is shared)::

    taskset -c 0 python benchmarks/mutation_score.py --sample 300 --seed 0 --json out.json
    taskset -c 0 python benchmarks/mutation_score.py --list                 # mutant counts, runs nothing
    taskset -c 0 python benchmarks/mutation_score.py --ids ID [ID ...]      # re-run given mutants
    taskset -c 0 python benchmarks/mutation_score.py --rerun-survivors out.json
    python benchmarks/mutation_score.py --report out.json                   # its tables again, runs nothing
    taskset -c 0 python benchmarks/mutation_score.py --rev HEAD --overlay tests/planner/test_new.py ...

``--rev`` mutates the files of a commit instead of the working tree (a stable measurement while others edit), with
``--overlay`` working-tree paths (e.g. new tests) copied over them; ``--workdir`` puts the scratch copy elsewhere
than the system temp directory.

``--sample 0`` runs every mutant (about 5,400: some 4-5 h on one core, hence the sample). Mutant ids are
``module:operator:occurrence`` (cosmic-ray's occurrence index of that operator in that module). Survivors
judged equivalent (no behaviour change possible) are listed in ``mutation_equivalents.toml`` with the reason, and
the score is reported both raw and with them left out. Needs the ``mutation`` extra:
``pip install -e '.[mutation]'``.
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

CONTROL_PATH_GROUPS: dict[str, list[str]] = {
    "planner NMPC (nmpc, sqp, qp_assembly, warm_start, update_data)": [
        "planner/nmpc.py", "planner/sqp.py", "planner/qp_assembly.py", "planner/warm_start.py",
        "planner/update_data.py",
    ],
    "planner/constraints/": ["planner/constraints/*.py"],
    "controller/wbc.py": ["controller/wbc.py"],
    "controller/qp_workspace.py": ["controller/qp_workspace.py"],
    "controller/tasks/": ["controller/tasks/*.py"],
    "controller/constraints/": ["controller/constraints/*.py"],
}
"""The control path: what ``--sample`` draws from by default, and what the score target is about."""
BEYOND_CONTROL_PATH_GROUPS: dict[str, list[str]] = {
    "planner, the rest of the update (costs, plan, prediction, gait, LIP reference, QP back-ends)": [
        "planner/costs.py", "planner/plan_builder.py", "planner/prediction.py", "planner/gait.py",
        "planner/lip_reference.py", "planner/qp_solvers.py", "planner/quadprog_call.py", "planner/least_distance.py",
    ],
    "planner, the model and the step timing (IPF model, step timing, flywheel bound, plan, problem, state)": [
        "planner/ipf_model.py", "planner/step_timing.py", "planner/flywheel_bound.py", "planner/plan.py",
        "planner/problem.py", "planner/state.py", "planner/status.py",
    ],
    "controller, the reference path (contact schedule, swing, LIP baseline, robot model, locomotion)": [
        "controller/contact_schedule.py", "controller/swing_trajectory.py", "controller/lip_reference.py",
        "controller/robot_model.py", "controller/locomotion.py", "controller/standing_reference.py",
        "controller/initial_posture.py", "controller/reference.py",
    ],
    "the bridge (scenarios/nmpc_reference.py)": ["scenarios/nmpc_reference.py"],
    "sim/": ["sim/*.py"],
    "the experiments and the command line (scenarios/ but the bridge, cli/)": ["scenarios/*.py", "cli/*.py"],
    "the outputs (viz/: recordings and plots)": ["viz/*.py"],
}
"""Modules ``--modules`` may name besides the control path's: the rest of the NMPC's update, the NMPC's model and
its step timing, the controller's reference path (what turns a reference into the whole-body QP's command, and the
LIP baseline), the NMPC-to-controller bridge, the simulation, the experiments and command line above them (the
bridge matches its own group first), and the outputs they write (the Rerun recordings and the plots)."""
GROUPS = {**CONTROL_PATH_GROUPS, **BEYOND_CONTROL_PATH_GROUPS}

PYTEST = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m", "not slow and not gate"]
TEST_STAGES: dict[str, list[list[str]]] = {
    "planner": [PYTEST + ["tests/planner"]],
    "controller": [PYTEST + ["tests/controller"], PYTEST + ["tests/scenarios/test_wbc_behaviour.py"]],
    "scenarios": [PYTEST + ["tests/scenarios/test_nmpc_reference.py"], PYTEST + ["tests/scenarios"],
                  PYTEST + ["tests/cli"]],
    "sim": [PYTEST + ["tests/sim", "tests/model"], PYTEST + ["tests/scenarios"]],
    "cli": [PYTEST + ["tests/cli"], PYTEST + ["tests/scenarios"]],
    "viz": [PYTEST + ["tests/viz"], PYTEST + ["tests/cli"]],
}
"""Per top-level package, the test commands a mutant runs against, in order; the next runs only if one passes."""

TARGET_KILLED = 0.85
"""Issue target: share of the control path's mutants killed."""

EQUIVALENT_FILE = Path(__file__).with_name("mutation_equivalents.toml")
"""Survivors judged equivalent (no change of behaviour is possible), each with its reason and matching rule."""



@dataclass
class Mutant:
    module: str
    operator: str
    occurrence: int
    line: int
    col: int
    source_line: str
    in_annotation: bool = False
    definition: str = ""
    """Enclosing class and function, e.g. ``QpAssembler.assemble_constant_rows``."""
    outcome: str = "not run"
    """killed | survived | timeout | no mutation (cosmic-ray made no change) | not run"""
    stage: int = -1
    seconds: float = 0.0
    diff: list[str] = field(default_factory=list)
    killed_by: str = ""
    equivalent: str = ""

    @property
    def id(self) -> str:
        return f"{self.module}:{self.operator}:{self.occurrence}"


def _modules(base: Path) -> list[str]:
    modules = []
    for patterns in CONTROL_PATH_GROUPS.values():
        for pattern in patterns:
            modules += sorted(str(p.relative_to(base)) for p in base.glob(pattern))
    return modules


def _survivors(previous: dict) -> list[dict]:
    """The survivors of an earlier ``--json`` run (what ``--rerun-survivors`` re-runs)."""
    return [m for m in previous["mutants"] if m["outcome"] == "survived"]


def _modules_of(mutants: list[dict]) -> list[str]:
    """The modules of ``mutants``, each once, in order (a re-run's modules when no ``--modules`` is given)."""
    return sorted({m["module"] for m in mutants})


def _group_of(module: str) -> str:
    for group, patterns in GROUPS.items():
        if any(Path(module).match(pattern) for pattern in patterns):
            return group
    raise KeyError(module)


def _operators():
    import cosmic_ray.plugins

    for name in cosmic_ray.plugins.operator_names():
        cls = cosmic_ray.plugins.get_operator(name)
        if not cls.arguments():  # the parametrised ones (variable replacer/inserter) need a config: as cosmic-ray
            yield name, cls


def _has_future_annotations(source: str) -> bool:
    return re.search(r"^from __future__ import .*\bannotations\b", source, re.MULTILINE) is not None


def _in_annotation(node) -> bool:
    """Whether a parso node sits inside a parameter, return or variable annotation."""
    child, parent = node, node.parent
    while parent is not None:
        if parent.type == "tfpdef" and parent.children.index(child) >= 2:  # name ':' annotation
            return True
        if parent.type == "annassign" and len(parent.children) > 1 and parent.children[1] is child:
            return True
        if parent.type == "funcdef":
            kids = parent.children
            idx = kids.index(child)
            return idx > 0 and getattr(kids[idx - 1], "value", None) == "->"
        child, parent = parent, parent.parent
    return False


def _definition(node) -> str:
    """Dotted name of the functions and classes enclosing a parso node ('' at module level)."""
    names = []
    parent = node.parent
    while parent is not None:
        if parent.type in ("funcdef", "classdef"):
            names.append(parent.name.value)
        parent = parent.parent
    return ".".join(reversed(names))


def enumerate_mutants(modules: list[str], base: Path) -> list[Mutant]:
    """Every mutant cosmic-ray's core operators make in ``modules`` (paths relative to ``base``), in a stable
    order."""
    from cosmic_ray.ast import ast_nodes, get_ast

    mutants = []
    for module in modules:
        source = (base / module).read_text(encoding="utf-8")
        lines = source.splitlines()
        future = _has_future_annotations(source)
        tree = get_ast(source)
        nodes = list(ast_nodes(tree))
        for name, cls in _operators():
            operator = cls()
            occurrence = 0
            for node in nodes:
                for (line, col), _end in operator.mutation_positions(node):
                    mutants.append(Mutant(module, name, occurrence, line, col, lines[line - 1].strip(),
                                          in_annotation=future and _in_annotation(node),
                                          definition=_definition(node)))
                    occurrence += 1
    mutants.sort(key=lambda m: (m.module, m.line, m.col, m.operator, m.occurrence))
    return mutants


def sample_mutants(mutants: list[Mutant], size: int, seed: int) -> list[Mutant]:
    if size <= 0 or size >= len(mutants):
        return list(mutants)
    picks = np.random.default_rng(seed).choice(len(mutants), size=size, replace=False)
    return [mutants[i] for i in sorted(picks)]


def _scratch_copy(dest: Path, rev: str | None, overlay: list[str]) -> Path:
    """The repository to mutate: the working tree, or the files of commit ``rev`` with the working tree's
    ``overlay`` paths (e.g. new test files) copied over them."""
    repo = dest / "repo"
    if rev is not None:
        repo.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(repo)], input=archive, check=True)
        for rel in overlay:
            src = ROOT / rel
            if src.is_dir():
                shutil.copytree(src, repo / rel, dirs_exist_ok=True, ignore=shutil.ignore_patterns("__pycache__"))
            else:
                (repo / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, repo / rel)
        return repo
    skip_dirs = {".git", ".venv", "__pycache__", ".pytest_cache", ".ruff_cache", ".mypy_cache", "runs", "mutants",
                 "build", "dist"}

    def ignore(directory, names):
        rel = Path(directory).relative_to(ROOT)
        out = {n for n in names if n in skip_dirs or n.endswith((".pyc", ".rrd", ".mp4")) or n.endswith(".egg-info")}
        if rel == Path("benchmarks"):
            out.add("results")
        return out

    shutil.copytree(ROOT, repo, ignore=ignore)
    return repo


def _env(repo: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONDONTWRITEBYTECODE"] = "1"  # a mutant and its restore can share an mtime: never trust a .pyc
    env["PYTHONPATH"] = str(repo) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _run(cmd: list[str], repo: Path, timeout: float | None) -> tuple[str, float, str]:
    """Run one test command: ('pass' | 'fail' | 'timeout', seconds, output)."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=repo, env=_env(repo), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, 9)
        proc.communicate()
        return "timeout", time.perf_counter() - start, ""
    text = out.decode("utf-8", "replace")
    return ("pass" if proc.returncode == 0 else "fail"), time.perf_counter() - start, text


def _first_failure(output: str) -> str:
    for line in output.splitlines():
        if line.startswith(("FAILED ", "ERROR ")):
            return line[:200]
    tail = [line for line in output.splitlines() if line.strip()]
    return tail[-1][:200] if tail else ""


def _check_copy(repo: Path) -> None:
    code = "import planner, controller; print(planner.__file__); print(controller.__file__)"
    out = subprocess.run([sys.executable, "-c", code], cwd=repo, env=_env(repo), capture_output=True, text=True,
                         check=True).stdout.split()
    if not all(Path(p).resolve().is_relative_to(repo.resolve()) for p in out):
        raise SystemExit(f"the scratch copy's packages do not shadow the installed ones: {out}")


def _baseline(repo: Path, packages: set[str], factor: float) -> tuple[dict[str, list[float]], dict[str, list[float]]]:
    seconds, timeouts = {}, {}
    for package in sorted(packages):
        seconds[package], timeouts[package] = [], []
        for cmd in TEST_STAGES[package]:
            status, dt, out = _run(cmd, repo, None)
            if status != "pass":
                raise SystemExit(f"clean run fails, fix it first: {shlex.join(cmd[1:])}\n{out[-3000:]}")
            seconds[package].append(round(dt, 2))
            timeouts[package].append(round(max(factor * dt, dt + 10.0), 1))
            print(f"clean run {dt:6.1f} s  timeout {timeouts[package][-1]:6.1f} s  {shlex.join(cmd[3:])}",
                  file=sys.stderr, flush=True)
    return seconds, timeouts


def _diff(original: str, mutated: str) -> list[str]:
    return [line for line in difflib.unified_diff(original.splitlines(), mutated.splitlines(), lineterm="", n=0)
            if line[:1] in "+-" and not line.startswith(("+++", "---"))]


def _equivalents() -> list[dict[str, str]]:
    with EQUIVALENT_FILE.open("rb") as f:
        return tomllib.load(f)["equivalent"]


def _equivalent_reason(m: Mutant, equivalents: list[dict[str, str]]) -> str:
    if m.in_annotation:
        return "inside a type annotation, never evaluated (from __future__ import annotations)"
    old = [line[1:].strip() for line in m.diff if line.startswith("-")]
    new = [line[1:].strip() for line in m.diff if line.startswith("+")]
    for entry in equivalents:
        if (entry["module"] == m.module and entry.get("operator") in (None, m.operator) and entry["old"] in old
                and entry.get("new") in (None, *new) and entry.get("in") in (None, m.definition)):
            return str(entry["reason"])
    return ""


def run_mutants(mutants: list[Mutant], repo: Path, timeouts: dict[str, list[float]]) -> None:
    import cosmic_ray.plugins
    from cosmic_ray.mutating import mutate_code

    equivalents = _equivalents()
    for n, m in enumerate(mutants, 1):
        path = repo / m.module
        original = path.read_text(encoding="utf-8")
        mutated = mutate_code(original, cosmic_ray.plugins.get_operator(m.operator)(), m.occurrence)
        start = time.perf_counter()
        if mutated is None:
            m.outcome = "no mutation"
        else:
            m.diff = _diff(original, mutated)
            path.write_text(mutated, encoding="utf-8")
            try:
                package = m.module.split("/")[0]
                m.outcome = "survived"
                for stage, (cmd, timeout) in enumerate(zip(TEST_STAGES[package], timeouts[package])):
                    status, _dt, out = _run(cmd, repo, timeout)
                    if status != "pass":
                        m.outcome = "killed" if status == "fail" else "timeout"
                        m.stage = stage
                        m.killed_by = _first_failure(out) if status == "fail" else f"timeout ({timeout} s)"
                        break
            finally:
                path.write_text(original, encoding="utf-8")
        m.seconds = round(time.perf_counter() - start, 2)
        if m.outcome == "survived":
            m.equivalent = _equivalent_reason(m, equivalents)
        print(f"[{n:4d}/{len(mutants)}] {m.outcome:9s} {m.seconds:5.1f} s  {m.module}:{m.line}  {m.operator}  "
              f"{' | '.join(m.diff)[:140]}", file=sys.stderr, flush=True)


def _tally(mutants: list[Mutant]) -> dict:
    ran = [m for m in mutants if m.outcome in ("killed", "survived", "timeout")]
    killed = sum(m.outcome == "killed" for m in ran)
    timeout = sum(m.outcome == "timeout" for m in ran)
    survived = sum(m.outcome == "survived" for m in ran)
    equivalent = sum(m.outcome == "survived" and bool(m.equivalent) for m in ran)
    n = len(ran)
    non_equiv = n - equivalent
    return {
        "run": n, "killed": killed, "timeout": timeout, "survived": survived, "equivalent": equivalent,
        "survival_rate": round(survived / n, 4) if n else None,
        "score": round((killed + timeout) / n, 4) if n else None,
        "score_without_equivalent": round((killed + timeout) / non_equiv, 4) if non_equiv else None,
    }


def report(mutants: list[Mutant]) -> dict:
    modules = sorted({m.module for m in mutants})
    per_module = {mod: _tally([m for m in mutants if m.module == mod]) for mod in modules}
    per_group = {g: _tally([m for m in mutants if _group_of(m.module) == g]) for g in GROUPS}
    overall = _tally(mutants)

    def row(name, t):
        if not t["run"]:
            return f"| {name} | 0 | | | | | | | |"
        without = t["score_without_equivalent"]
        return (f"| {name} | {t['run']} | {t['killed']} | {t['timeout']} | {t['survived']} | {t['equivalent']} | "
                f"{100 * t['survival_rate']:.1f} % | {100 * t['score']:.1f} % | "
                + (f"{100 * without:.1f} % |" if without is not None else "- |"))

    head = ("| module | run | killed | timed out | survived | of which equivalent | survival rate | killed (score) | "
            "killed of the non-equivalent |")
    rule = "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    print("\n" + head + "\n" + rule)
    for mod in modules:
        print(row(mod, per_module[mod]))
    print("\n" + head.replace("module", "group", 1) + "\n" + rule)
    for g in GROUPS:
        if g in CONTROL_PATH_GROUPS or per_group[g]["run"]:
            print(row(g, per_group[g]))
    control_path_only = all(_group_of(m.module) in CONTROL_PATH_GROUPS for m in mutants)
    print(row("**control path**" if control_path_only else "**all sampled**", overall))
    if overall["run"]:
        without = overall["score_without_equivalent"]
        left_out = "no mutant but equivalent ones" if without is None else f"{100 * without:.1f} %"
        print(f"\nmutation score: {100 * overall['score']:.1f} % killed "
              f"({left_out} with the {overall['equivalent']} equivalent "
              f"mutants left out); target {100 * TARGET_KILLED:.0f} %")
    survivors = [m for m in mutants if m.outcome == "survived"]
    if survivors:
        print("\nsurvivors:")
        for m in survivors:
            tag = f"  [equivalent: {m.equivalent}]" if m.equivalent else ""
            print(f"  {m.module}:{m.line}  {m.operator}  {' | '.join(m.diff)}  ({m.id}){tag}")
    return {"per_module": per_module, "per_group": per_group, "overall": overall}


def _re_report(path: Path, by_id: dict[str, Mutant]) -> int:
    """Print the tables of an earlier ``--json`` run again, with the current equivalence judgements (run it on
    the same code: ``--rev`` the commit the run mutated)."""
    fields = set(Mutant.__dataclass_fields__)
    equivalents = _equivalents()
    mutants = []
    for stored in json.loads(path.read_text())["mutants"]:
        m = Mutant(**{k: v for k, v in stored.items() if k in fields})
        if m.id not in by_id or by_id[m.id].source_line != m.source_line:
            raise SystemExit(f"{m.id} is not the mutant of this code: give the --rev the run mutated")
        m.in_annotation, m.definition = by_id[m.id].in_annotation, by_id[m.id].definition
        m.equivalent = _equivalent_reason(m, equivalents) if m.outcome == "survived" else ""
        mutants.append(m)
    report(mutants)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sample", type=int, default=300, help="mutants to draw (0: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="write the results here")
    parser.add_argument("--modules", nargs="*", help="restrict to these modules (paths from the repo root)")
    parser.add_argument("--ids", nargs="*", help="run exactly these mutant ids (module:operator:occurrence)")
    parser.add_argument("--rerun-survivors", type=Path, help="re-run the survivors of an earlier --json file (in "
                        "their own modules unless --modules is given)")
    parser.add_argument("--report", type=Path, help="print an earlier --json run again (current equivalents)")
    parser.add_argument("--timeout-factor", type=float, default=5.0)
    parser.add_argument("--list", action="store_true", help="print the mutant counts per module and exit")
    parser.add_argument("--workdir", type=Path, help="where the scratch copy goes (default: the system temp dir)")
    parser.add_argument("--rev", help="mutate the files of this commit instead of the working tree")
    parser.add_argument("--overlay", nargs="*", default=[],
                        help="with --rev: working-tree paths copied over the commit's files (e.g. new tests)")
    args = parser.parse_args(argv)
    survivors = _survivors(json.loads(args.rerun_survivors.read_text())) if args.rerun_survivors else None
    if survivors == []:  # nothing to re-run: not a sample of the default modules instead
        parser.error(f"--rerun-survivors {args.rerun_survivors}: the run has no survivors to re-run")

    import cosmic_ray  # noqa: F401  (fail early without the extra)
    from importlib.metadata import version

    wall = time.perf_counter()
    if args.rev is not None:
        args.rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", f"{args.rev}^{{commit}}"],
                                  capture_output=True, text=True, check=True).stdout.strip()
    if args.workdir is not None:
        args.workdir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="mutation-score-", dir=args.workdir) as tmp:
        repo = _scratch_copy(Path(tmp), args.rev, args.overlay)
        modules = args.modules or (_modules_of(survivors) if survivors else _modules(repo))
        for module in modules:
            try:
                _group_of(module)
            except KeyError:
                raise SystemExit(f"--modules {module}: not a module of the groups ({', '.join(GROUPS)})") from None
        everything = enumerate_mutants(modules, repo)
        if args.list:
            for mod in modules:
                print(f"{sum(m.module == mod for m in everything):5d}  {mod}")
            print(f"{len(everything):5d}  total")
            return 0

        by_id = {m.id: m for m in everything}
        if args.report:
            return _re_report(args.report, by_id)
        if survivors:
            args.ids = [m["id"] for m in survivors]
        if args.ids:
            missing = [i for i in args.ids if i not in by_id]
            if missing:
                raise SystemExit(f"unknown mutant ids (the code changed?): {missing}")
            chosen = [by_id[i] for i in args.ids]
        else:
            chosen = sample_mutants(everything, args.sample, args.seed)
        source = f"commit {args.rev}" + (f" + {' '.join(args.overlay)}" if args.overlay else "") if args.rev \
            else "the working tree"
        print(f"cosmic-ray {version('cosmic-ray')} on {source}: {len(everything)} mutants in {len(modules)} "
              f"modules, running {len(chosen)}", file=sys.stderr, flush=True)

        _check_copy(repo)
        baseline, timeouts = _baseline(repo, {m.module.split("/")[0] for m in chosen}, args.timeout_factor)
        run_mutants(chosen, repo, timeouts)
    wall = time.perf_counter() - wall

    summary = report(chosen)
    print(f"\nwall time {wall / 60:.1f} min", flush=True)
    if args.json:
        payload = {
            "tool": f"cosmic-ray {version('cosmic-ray')}",
            "source": source, "seed": args.seed, "sample": args.sample, "ids": args.ids,
            "total_mutants": len(everything),
            "mutants_per_module": {mod: sum(m.module == mod for m in everything) for mod in modules},
            "commands": {k: [shlex.join(["python"] + c[1:]) for c in v] for k, v in TEST_STAGES.items()},
            "baseline_seconds": baseline, "timeouts_seconds": timeouts,
            "wall_seconds": round(wall, 1), **summary,
            "mutants": [{"id": m.id, **asdict(m)} for m in chosen],
            "survivors": [{"id": m.id, "where": f"{m.module}:{m.line}", "operator": m.operator, "diff": m.diff,
                           "equivalent": m.equivalent} for m in chosen if m.outcome == "survived"],
        }
        args.json.write_text(json.dumps(payload, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
