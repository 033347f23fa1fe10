"""The hip strategy's targets (the hip-strategy issue): max-push searches of each strategy set with and without the
hip, side by side, and the gain against each target.

Four pairs, each at the paper's push (0.1 s at 2.4 s while stepping in place):

| push | baseline | with the hip | target gain |
|---|---|---|---|
| forward (0 deg) | ankle | ankle, hip | >= +20 N |
| forward (0 deg) | ankle, step | ankle, hip, step | >= 0 N |
| inward (90 deg) | ankle | ankle, hip | >= +10 N |
| outward (270 deg) | ankle | ankle, hip | >= +10 N |

Each figure is the largest force recovered; the true limit lies between it and the force that fell after it, so
the gain is bracketed too (``gain_range_N``): the smallest and largest gain the two brackets allow (None
where a search recovered its range's end: no bound on that side). ``met`` compares
the measured gain with the target, ``certain`` says whether the whole range lies on the same side. Each target
that asks for a gain also gets the ceiling of the flywheel the closed loop runs for it (``ceiling_N``,
:func:`planner.flywheel_bound.flywheel_push_bound`, as ``benchmarks/hip_bound.py``): the most push the flywheel
can add with the CoP at the sole's edge, leaning from the push's first instant and from one NMPC update later;
``above_ceiling`` says that the target asks for more than the first. The searches run on ``--processes``
workers (8 searches of 9-11 trials: about 2.5 min on 2 cores at 1 N):

    python benchmarks/hip_targets.py --resolution 1 --json out.json
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from planner import Strategies  # noqa: E402
from planner.flywheel_bound import flywheel_push_bound, lean_flywheel  # noqa: E402
from scenarios.config import ClosedLoopConfig  # noqa: E402
from scenarios.errors import ConfigError  # noqa: E402
from scenarios.max_push import MaxPushQuery, MaxPushResult, SearchRange, push_trial, sweep_max_push  # noqa: E402
from scenarios.registry import DEFAULT_PUSH  # noqa: E402
from scenarios.run import robot_facts  # noqa: E402
from sim.scene import RobotFacts  # noqa: E402


@dataclass(frozen=True)
class Target:
    """One target of the issue: the hip's gain in one push direction over a baseline strategy set.

    Attributes:
        name: what is compared, in words.
        direction_deg: push direction [deg].
        baseline, with_hip: the strategy sets (the second is the first with the hip).
        min_gain_N: the gain the issue asks for [N].
    """

    name: str
    direction_deg: float
    baseline: Strategies
    with_hip: Strategies
    min_gain_N: float


_ANKLE = Strategies(ankle=True, hip=False, step=False, height=False)
_ANKLE_HIP = Strategies(ankle=True, hip=True, step=False, height=False)
_ANKLE_STEP = Strategies(ankle=True, hip=False, step=True, height=False)
_ANKLE_HIP_STEP = Strategies(ankle=True, hip=True, step=True, height=False)

TARGETS = (
    Target("forward: {ankle, hip} over {ankle}", 0.0, _ANKLE, _ANKLE_HIP, 20.0),
    Target("forward with stepping: {ankle, hip, step} over {ankle, step}", 0.0, _ANKLE_STEP, _ANKLE_HIP_STEP, 0.0),
    Target("inward (90 deg): {ankle, hip} over {ankle}", 90.0, _ANKLE, _ANKLE_HIP, 10.0),
    Target("outward (270 deg): {ankle, hip} over {ankle}", 270.0, _ANKLE, _ANKLE_HIP, 10.0),
)
"""The issue's targets, in its order."""


def flywheel_ceiling(target: Target, facts: RobotFacts) -> dict | None:
    """The most push [N] the closed loop's flywheel for ``target.with_hip`` can add in the target's direction, at
    the push's start and one NMPC update later, for the robot of ``facts``; None for a target that asks for no
    gain (with stepping the question is whether the hip costs, not how much it can buy)."""
    if target.min_gain_N <= 0.0:
        return None
    config = ClosedLoopConfig().for_strategies(target.with_hip)
    nmpc = config.nmpc
    flywheel = lean_flywheel(nmpc, target.direction_deg)
    at_push, one_update_later = (
        flywheel_push_bound(flywheel, facts.mass_kg, nmpc.com_height, facts.gravity, DEFAULT_PUSH.duration_s,
                            latency).push_force_N
        for latency in (0.0, config.bridge.update_period))
    return {"at_push_N": at_push, "one_update_later_N": one_update_later}


def target_row(target: Target, baseline: MaxPushResult, with_hip: MaxPushResult) -> dict:
    """The figures of one target from its two searches. A search whose range's end recovered has no upper bound on
    its limit, so the gain's range is open on that side (None)."""
    gain = with_hip.max_push_N - baseline.max_push_N
    lowest = None if baseline.fallen_above_N is None else with_hip.max_push_N - baseline.fallen_above_N
    highest = None if with_hip.fallen_above_N is None else with_hip.fallen_above_N - baseline.max_push_N
    met = gain >= target.min_gain_N
    certain = (lowest is not None and lowest >= target.min_gain_N) if met else \
        (highest is not None and highest < target.min_gain_N)
    return {
        "target": target.name, "direction_deg": target.direction_deg, "min_gain_N": target.min_gain_N,
        "baseline": target.baseline.label, "baseline_N": baseline.max_push_N,
        "baseline_fell_N": baseline.fallen_above_N, "with_hip": target.with_hip.label,
        "with_hip_N": with_hip.max_push_N, "with_hip_fell_N": with_hip.fallen_above_N, "gain_N": gain,
        "gain_range_N": [lowest, highest], "met": met, "certain": certain,
    }


def with_ceiling(row: dict, ceiling: dict | None) -> dict:
    """``row`` with the flywheel's ceiling and whether the target lies above it (None without a ceiling)."""
    above = None if ceiling is None else row["min_gain_N"] > ceiling["at_push_N"]
    return {**row, "ceiling_N": ceiling, "above_ceiling": above}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=float, default=1.0, help="final bracket width of each search [N]")
    parser.add_argument("--processes", type=int, default=2, help="worker processes (default 2, the cores)")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.processes < 1:
        parser.error(f"--processes must be >= 1, got {args.processes}")
    try:
        search = SearchRange(resolution_N=args.resolution)
    except ConfigError as error:
        parser.error(str(error))
    facts = robot_facts()
    queries = [MaxPushQuery(direction_deg=target.direction_deg, strategies=strategies)
               for target in TARGETS for strategies in (target.baseline, target.with_hip)]
    results = sweep_max_push(queries, push_trial, processes=args.processes, max_force=search.max_force_N,
                             resolution=search.resolution_N)
    rows = [with_ceiling(target_row(target, results[2 * k], results[2 * k + 1]), flywheel_ceiling(target, facts))
            for k, target in enumerate(TARGETS)]
    print(f"max-push searches to {search.resolution_N:g} N, {args.processes} process(es)")
    for row in rows:
        low, high = ("?" if value is None else f"{value:+.1f}" for value in row["gain_range_N"])
        verdict = ("met" if row["met"] else "missed") + ("" if row["certain"] else " (within the brackets)")
        ceiling = row["ceiling_N"]
        limit = "" if ceiling is None else (
            f"; flywheel ceiling +{ceiling['at_push_N']:.1f} N (+{ceiling['one_update_later_N']:.1f} N one update "
            f"later){', below the target' if row['above_ceiling'] else ''}")
        print(f"{row['target']:62s} {row['baseline_N']:6.1f} -> {row['with_hip_N']:6.1f} N: gain {row['gain_N']:+6.1f} N "
              f"({low} .. {high}), target {row['min_gain_N']:+.0f} N: {verdict}{limit}")
    out = {"resolution_N": search.resolution_N, "max_force_N": search.max_force_N, "processes": args.processes,
           "targets": rows, "searches": [result.to_json() for result in results]}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
