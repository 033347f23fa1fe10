"""The hip strategy's ceiling: the most push the robot's IPF flywheel can add, per axis and lean direction.

For each flywheel (the closed loop's, derived from the robot model by ``scenarios.upper_body_flywheel``, and the
paper's roll flywheel, the ``NmpcConfig`` defaults) and each lean bound, :func:`planner.flywheel_bound.
flywheel_push_bound` gives the largest DCM offset the flywheel cancels with the CoP at the sole's edge and the
push of the benchmark's duration (0.1 s) that offset stands for, with the flywheel starting at the push (latency 0)
and one NMPC update period later (the closed loop sees a push that starts on an update at the next one). Compare
with the measured gain of the hip strategy, ``max-push`` {ankle, hip} minus {ankle} (the hip-strategy issue's
target: +20 N forward, +10 N sideways).

    python benchmarks/hip_bound.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from planner import NmpcConfig  # noqa: E402
from planner.flywheel_bound import Flywheel1D, flywheel_push_bound, lean_flywheel  # noqa: E402
from scenarios.flywheel import upper_body_flywheel  # noqa: E402
from scenarios.nmpc_reference import NmpcLoopConfig  # noqa: E402
from scenarios.registry import DEFAULT_PUSH  # noqa: E402
from scenarios.run import robot_facts  # noqa: E402


def flywheels() -> dict[str, Flywheel1D]:
    """The lean bounds of the closed loop's and the paper's flywheels, by name: the closed loop's (the model's pitch
    and roll) leaning the way of a push (:func:`~planner.flywheel_bound.lean_flywheel`), the paper's roll to each
    of its two bounds apart (they differ)."""
    paper = NmpcConfig()
    derived = upper_body_flywheel().applied_to(paper, roll=True)
    limits = paper.limits
    return {
        "pitch forward (derived; forward push)": lean_flywheel(derived, 0.0),
        "pitch backward (derived; backward push)": lean_flywheel(derived, 180.0),
        "roll (derived, either side)": lean_flywheel(derived, 90.0),
        "roll to the lower bound (paper's, closed loop)": Flywheel1D(paper.inertia_x, -limits.roll_range[0],
                                                                     -limits.roll_torque_range[0]),
        "roll to the upper bound (paper's, closed loop)": Flywheel1D(paper.inertia_x, limits.roll_range[1],
                                                                     limits.roll_torque_range[1]),
        "pitch (paper's, +-10 deg)": lean_flywheel(paper, 0.0),
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    facts, nmpc = robot_facts(), NmpcConfig()
    latencies = {"at the push": 0.0, "one NMPC update later": NmpcLoopConfig().update_period}
    rows = []
    print(f"m {facts.mass_kg:.2f} kg, h {nmpc.com_height:.3f} m, push {DEFAULT_PUSH.duration_s:g} s")
    for name, flywheel in flywheels().items():
        row = {"flywheel": name, "inertia": flywheel.inertia, "angle_max_rad": flywheel.angle_max,
               "torque_Nm": flywheel.torque}
        for label, latency in latencies.items():
            bound = flywheel_push_bound(flywheel, facts.mass_kg, nmpc.com_height, facts.gravity,
                                        DEFAULT_PUSH.duration_s, latency)
            row[label] = {"latency_s": latency, "dcm_gain_m": bound.dcm_gain_m, "push_force_N": bound.push_force_N}
            row["held_dcm_gain_m"], row["reach_time_s"] = bound.held_dcm_gain_m, bound.reach_time_s
        rows.append(row)
        gains = ", ".join(f"{label} {row[label]['push_force_N']:5.1f} N ({row[label]['dcm_gain_m'] * 100:.2f} cm)"
                          for label in latencies)
        print(f"{name:48s} I {flywheel.inertia:.3f} kg m^2, {flywheel.angle_max:.3f} rad, {flywheel.torque:5.1f} N m, "
              f"reach {row['reach_time_s']:.3f} s: {gains}")
    out = {"mass_kg": facts.mass_kg, "com_height_m": nmpc.com_height, "push_duration_s": DEFAULT_PUSH.duration_s,
           "rows": rows}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
