"""Whole-body tick on the Unitree G1 (nv 35): model update + QP build + solve, double and single support.

The speed issue compares the tick with placo's DynamicsSolver (C++, qpmad) on the same machine: 113 us in double
support, 88 us in single support. The G1 (``controller.g1``, Pinocchio only) stands in its bent-knee stance while
its joints sway (0.05 rad at 1 Hz, so every tick's QP differs from the last); the CoM target is 1 cm ahead and
5 mm to the left. In single support the right foot is lifted (its task holds the sole where it is). Each back-end
of ``SolverConfig.backend`` runs ``--ticks`` ticks per support after ``--warmup`` ticks; the medians are reported.
Pin it to one core:

    taskset -c 1 python benchmarks/g1_tick.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from controller.config import WBC_QP_BACKENDS, SolverConfig  # noqa: E402
from controller.g1 import G1_WBC_CONFIG, g1_robot  # noqa: E402
from controller.wbc import WbcCommand, WholeBodyController  # noqa: E402

PLACO_US = {"double": 113.0, "single": 88.0}
"""placo's DynamicsSolver on the G1, the speed issue's target per support [us]."""
SWAY_AMPLITUDE_RAD = 0.05
"""Joint sway of the benchmark [rad]."""
SWAY_FREQUENCY_HZ = 1.0
"""Its frequency [Hz]."""
TICK_S = 0.001
"""Controller period [s]."""
COM_OFFSET_M = np.array([0.01, 0.005, 0.0])
"""CoM target minus the stance CoM [m]."""


def _command(robot, support: str) -> WbcCommand:
    soles = np.stack([robot.sole_placement(k).translation for k in range(2)])
    rotations = np.stack([robot.sole_placement(k).rotation for k in range(2)])
    z3, z23 = np.zeros(3), np.zeros((2, 3))
    contact = (True, True) if support == "double" else (True, False)
    loads = np.ones(2) if support == "double" else np.array([1.0, 0.0])
    return WbcCommand(robot.com_pos + COM_OFFSET_M, z3, z3, z3, z3, z3, contact, loads, soles, z23, z23, rotations, z3)


def time_ticks(backend: str, support: str, ticks: int, warmup: int) -> dict:
    """Median times [us] of ``ticks`` G1 ticks with ``backend`` in ``support`` (``double`` or ``single``)."""
    robot = g1_robot()
    config = replace(G1_WBC_CONFIG, solver=SolverConfig(backend=backend))
    wbc = WholeBodyController(robot, config)
    q_stance = robot.q_reference.copy()
    robot.update(q_stance, np.zeros(robot.nv), wbc.extra_frames)
    command = _command(robot, support)
    update_us, step_us, solve_us, failures = [], [], [], 0
    omega = 2.0 * math.pi * SWAY_FREQUENCY_HZ
    for k in range(warmup + ticks):
        t = k * TICK_S
        q, v = q_stance.copy(), np.zeros(robot.nv)
        q[7:] += SWAY_AMPLITUDE_RAD * math.sin(omega * t)
        v[6:] = SWAY_AMPLITUDE_RAD * omega * math.cos(omega * t)
        start = time.perf_counter()
        robot.update(q, v, wbc.extra_frames)
        middle = time.perf_counter()
        out = wbc.step(q, v, command, update_model=False)
        end = time.perf_counter()
        if k >= warmup:
            update_us.append((middle - start) * 1e6)
            step_us.append((end - middle) * 1e6)
            solve_us.append(out.solve_time_s * 1e6)
            failures += not out.ok
    total = [a + b for a, b in zip(update_us, step_us)]
    return {"backend": backend, "support": support, "ticks": ticks, "failures": failures,
            "tick_us": statistics.median(total), "model_update_us": statistics.median(update_us),
            "qp_build_us": statistics.median(s - q for s, q in zip(step_us, solve_us)),
            "qp_solve_us": statistics.median(solve_us), "placo_us": PLACO_US[support]}


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000, help="timed ticks per back-end and support")
    parser.add_argument("--warmup", type=int, default=200, help="untimed ticks first")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.ticks < 1 or args.warmup < 0:
        parser.error(f"--ticks must be >= 1 and --warmup >= 0, got {args.ticks} and {args.warmup}")
    rows = [time_ticks(backend, support, args.ticks, args.warmup)
            for support in PLACO_US for backend in WBC_QP_BACKENDS]
    for row in rows:
        print(f"G1 {row['support']:6s} support, {row['backend']:6s}: tick {row['tick_us']:6.1f} us (model update "
              f"{row['model_update_us']:.1f}, build {row['qp_build_us']:.1f}, solve {row['qp_solve_us']:.1f}); "
              f"placo {row['placo_us']:g} us; {row['failures']} failed of {row['ticks']}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return rows


if __name__ == "__main__":
    main()
