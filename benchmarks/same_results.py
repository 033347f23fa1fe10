"""Do two revisions compute the same numbers? Every tick of short closed-loop runs, compared bit for bit.

A change made for speed must not change what the robot does. This runs each case (a short closed-loop experiment)
in this tree and in a baseline revision (exported with ``git archive``), each in its own process, records every
tick's torques, the whole-body QP's solution (accelerations and contact variables), the reference (CoM, body
angles, feet targets and loads, angular-momentum rate), the measured state and MuJoCo's state after the step, and
compares them: equal (NaN equal to NaN), or the first tick and field that differ and the largest difference.

    python benchmarks/same_results.py --baseline REV [--cases push,stairs] [--json out.json]

The cases cover the NMPC with every strategy (its step-timing search on the push), point feet and stairs; the
NMPC's back-end (quadprog) and the whole-body QP's (DAQP) are deterministic, so equal code gives equal bits. The
recorder reads ``ClosedLoop.record`` after each tick, which revisions from 3366746 on have.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

CASES: dict[str, tuple[str, dict]] = {
    "push": ("push", {"duration_s": 4.0}),
    "point-feet": ("push", {"feet": "point", "duration_s": 4.0}),
    "stairs": ("stairs", {"duration_s": 2.0}),
    "stand": ("stand", {"duration_s": 0.3}),
}
"""Case name: (scenario, Experiment options). ``push`` runs 1.5 s past its 0.1 s push at 2.4 s."""
DEFAULT_CASES = ("push", "point-feet", "stairs")
"""What a comparison runs unless ``--cases`` says otherwise."""


def _zeros_if_none(values: np.ndarray | None, size: int) -> np.ndarray:
    return np.zeros(size) if values is None else values


def _tick_fields(loop) -> dict[str, np.ndarray]:
    """The figures of the tick just run (after ``ClosedLoop.tick``), flattened per name."""
    record, data = loop.record, loop.data
    reference, output, measured = record.reference, record.output, record.measured
    feet = reference.feet
    return {
        "torque": record.torque,
        "v_dot": output.v_dot,
        "contact_variables": output.force_variables,
        "reference_com": np.concatenate((reference.com_position, reference.com_velocity, reference.com_acceleration)),
        "reference_body": np.concatenate((reference.body_rpy, reference.body_rpy_rate, reference.body_rpy_acceleration,
                                          _zeros_if_none(reference.angular_momentum_rate, 3))),
        "reference_feet": np.concatenate((feet[0].target_position, feet[1].target_position,
                                          [feet[0].load, feet[1].load, feet[0].in_contact, feet[1].in_contact])),
        "measured": np.concatenate((measured.com_position, measured.com_velocity, measured.base_rpy,
                                    measured.normal_forces)),
        "mujoco_state": np.concatenate((data.qpos, data.qvel)),
    }


def record(root: Path, case: str, out: Path) -> None:
    """Run ``case`` with the code of the tree ``root`` and save every tick's figures to ``out`` (.npz)."""
    sys.path.insert(0, str(root))
    import sim.closed_loop as closed_loop
    from scenarios import Experiment, run_experiment

    rows: dict[str, list[np.ndarray]] = {}
    tick = closed_loop.ClosedLoop.tick

    def recorded_tick(loop):
        ending = tick(loop)
        if loop.record is not None and ending is None:
            for name, values in _tick_fields(loop).items():
                rows.setdefault(name, []).append(np.array(values, dtype=float))
        return ending

    closed_loop.ClosedLoop.tick = recorded_tick
    scenario, options = CASES[case]
    result = run_experiment(Experiment(scenario, **options))
    arrays = {name: np.array(values) for name, values in rows.items()}
    np.savez(out, verdict=np.array(result.verdict.value), **arrays)


def compare(base: dict[str, np.ndarray], new: dict[str, np.ndarray]) -> dict:
    """Equal figures, or the first tick and field that differ, with the largest difference over the common ticks."""
    out = {"base_verdict": str(base["verdict"]), "new_verdict": str(new["verdict"]), "identical": True}
    fields = sorted((set(base) | set(new)) - {"verdict"})
    first: tuple[int, str] | None = None
    largest = 0.0
    for name in fields:
        if name not in base or name not in new:
            out["identical"] = False
            out.setdefault("missing_fields", []).append(name)
            continue
        a, b = base[name], new[name]
        ticks = min(a.shape[0], b.shape[0])
        if a.shape != b.shape:
            out["identical"] = False
            out.setdefault("shape_differs", []).append(name)
        if a.shape[1:] != b.shape[1:]:
            continue
        same = (a[:ticks] == b[:ticks]) | (np.isnan(a[:ticks]) & np.isnan(b[:ticks]))
        if not same.all():
            out["identical"] = False
            tick = int(np.flatnonzero(~same.all(axis=tuple(range(1, same.ndim))))[0])
            if first is None or tick < first[0]:
                first = (tick, name)
            differences = np.abs(a[:ticks] - b[:ticks])[~same]  # NaN where only one side is NaN: infinitely far
            largest = max(largest, float(np.nan_to_num(differences, nan=np.inf).max()))
    out["ticks"] = [int(base["torque"].shape[0]) if "torque" in base else 0,
                    int(new["torque"].shape[0]) if "torque" in new else 0]
    if first is not None:
        out["first_difference"] = {"tick": first[0], "field": first[1]}
        out["max_abs_difference"] = largest
    return out


def _recorded(tree: Path, case: str, out: Path) -> dict[str, np.ndarray]:
    """The figures of ``case`` run with the code of ``tree``, in a process of its own."""
    argv = [sys.executable, str(Path(__file__).resolve()), "--record", str(out), "--root", str(tree), "--case", case]
    subprocess.run(argv, check=True, cwd=tempfile.gettempdir(), stdout=subprocess.DEVNULL)
    with np.load(out) as loaded:
        return {name: loaded[name] for name in loaded.files}


def _cases(text: str) -> tuple[str, ...]:
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    unknown = [name for name in names if name not in CASES]
    if unknown or not names:
        raise SystemExit(f"--cases {text!r}: unknown case(s) {', '.join(unknown) or '(none given)'}; "
                         f"known: {', '.join(CASES)}")
    return names


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="HEAD", help="the revision to compare this tree with (default HEAD)")
    parser.add_argument("--cases", default=",".join(DEFAULT_CASES), help=f"comma-separated, of {', '.join(CASES)}")
    parser.add_argument("--json", type=Path, help="write the comparison here")
    parser.add_argument("--record", type=Path, help=argparse.SUPPRESS)  # internal: one recording process
    parser.add_argument("--root", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--case", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.record is not None:
        record(args.root, args.case, args.record)
        return {}
    cases = _cases(args.cases)
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from benchmark_revisions import check_revision, export

    commit = check_revision(args.baseline)
    results = {}
    with tempfile.TemporaryDirectory() as scratch:
        base_tree = export(commit, Path(scratch))
        for case in cases:
            base = _recorded(base_tree, case, Path(scratch) / f"{case}-base.npz")
            new = _recorded(ROOT, case, Path(scratch) / f"{case}-new.npz")
            results[case] = verdict = compare(base, new)
            where = verdict.get("first_difference")
            text = "identical" if verdict["identical"] else (
                f"differs from tick {where['tick']} ({where['field']}), max |difference| "
                f"{verdict['max_abs_difference']:.3g}" if where else "differs (fields or tick counts)")
            print(f"{case:12s} {verdict['ticks'][0]} / {verdict['ticks'][1]} ticks, verdict {verdict['base_verdict']} / "
                  f"{verdict['new_verdict']}: {text}")
    out = {"baseline": args.baseline, "baseline_commit": commit, "cases": results}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
