"""What the Rerun recording of a run costs: its write time as a share of the simulated time.

Runs ``python run_sim.py push`` (150 N, 10 s, series recorded) once in this process, writes its recording once to
start Rerun up, then ``--repeat`` times more, and reports the fastest write and its share of the simulated time
(target: at most 10 %; the recording is written after the run, so this is added wall time per run).

    taskset -c 1 python benchmarks/recording_cost.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from scenarios import Experiment, run_experiment  # noqa: E402
from sim.scene import load_model  # noqa: E402
from viz import record_closed_loop  # noqa: E402

TARGET_SHARE = 0.1
"""Largest write time of a recording per simulated second [-]."""


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2, help="timed writes after the first; the fastest is reported")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error(f"--repeat must be >= 1, got {args.repeat}")
    result = run_experiment(Experiment("push"))
    model = load_model()
    simulated = result.loop.outcome.sim_time_s
    writes = []
    with tempfile.TemporaryDirectory() as folder:
        record_closed_loop(result, Path(folder) / "warm.rrd", model)
        for attempt in range(args.repeat):
            start = time.perf_counter()
            path = record_closed_loop(result, Path(folder) / f"run{attempt}.rrd", model)
            writes.append(time.perf_counter() - start)
        size = path.stat().st_size
    best = min(writes)
    out = {"simulated_s": simulated, "write_s": writes, "best_write_s": best, "share": best / simulated,
           "recording_bytes": size, "target_share": TARGET_SHARE}
    print(f"recording of a {simulated:g} s push run: {best:.3f} s ({best / simulated:.1%} of the simulated time, "
          f"target <= {TARGET_SHARE:.0%}), {size / 1e6:.1f} MB")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
