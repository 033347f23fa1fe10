"""Table I of the paper, measured: termination value epsilon and time per NMPC update for N_s = 1..6.

Runs the ``ipf-stairs-push`` IPF scenario per N_s and QP back-end (ProxQP, quadprog and DAQP in the same run)
and reports, over all updates, the median achieved termination value (12) and the median (and p99) wall
time of one NMPC update (state in, plan out: references, constraint building, all SQP iterations).

As in Table I every update runs exactly N_s SQP iterations (termination rule ``fixed_count``; epsilon = 0
alone would still stop an update whose (12) is exactly 0), and each row reports the iterations actually run.
``eps`` is the value of (12) after the last iteration (min over the channel blocks of max |Delta X|, the
paper's rule); ``delta_max`` is the strict max over the blocks. A second set of columns (``*_eps1e-8``) uses
the real-time setting epsilon = 1e-8, where the loop may stop before N_s.

A last row times stepping in place (the same plant and weights, no step length, flat, no push) at
N_s = 3 forced, the closed loop's setting. ``qp_us`` is the median time of one QP of the SQP (data update
and solve, the back-end's own call). The back-ends' runs are interleaved (each repeat runs every back-end once, in
turn), so that a slow phase of a shared machine weighs on all of them; each row also gives the median of every
run (``t_ms_per_repeat_*``), whose spread shows the machine's.

Targets (the speed issue): median update <= 0.5 ms and p99 <= 1.0 ms at N_s = 3, ProxQP at least as fast
as quadprog.

    python benchmarks/nmpc_timing.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planner.gait import GaitSchedule  # noqa: E402
from planner.qp_solvers import QP_SOLVERS  # noqa: E402
from scenarios.ipf import ipf_scenario, run_ipf_scenario, simulate_ipf  # noqa: E402

SOLVERS = ("proxqp", "quadprog", "daqp")
PAPER_TABLE_I = {  # N_s: (epsilon, t [ms]) on a 3.3 GHz CPU in C++ (QuadProg++)
    1: (1e-2, 1.31), 2: (2e-6, 2.36), 3: (1e-8, 3.39), 4: (4e-9, 4.21), 5: (8e-10, 4.90), 6: (2e-10, 5.52),
}


def machine_info() -> dict:
    from importlib import metadata

    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "proxsuite": metadata.version("proxsuite"),
        "quadprog": metadata.version("quadprog"),
        "platform": platform.platform(),
    }


TARGET_MEDIAN_MS = 0.5
"""Speed-issue target: median NMPC update at N_s = 3 [ms]."""
TARGET_P99_MS = 1.0
"""Speed-issue target: 99th percentile of the NMPC update at N_s = 3 [ms]."""


class _QpTimes:
    """Records the wall time of every QP the back-ends solve (their own ``solve`` call), while active."""

    def __init__(self) -> None:
        self.seconds: list[float] = []
        self._originals = {name: cls.solve for name, cls in QP_SOLVERS.items()}

    def __enter__(self) -> "_QpTimes":
        for cls in QP_SOLVERS.values():
            original = cls.solve

            def timed(solver, problem, _original=original):
                result = _original(solver, problem)
                self.seconds.append(result.solve_time_s)
                return result

            cls.solve = timed
        return self

    def __exit__(self, *exc) -> None:
        for name, cls in QP_SOLVERS.items():
            cls.solve = self._originals[name]


def stepping_in_place_scenario():
    """``ipf-stairs-push`` standing still: the same plant and weights, zero step length, flat, no push."""
    base = ipf_scenario("ipf-stairs-push")
    gait = GaitSchedule(step_period=0.8, step_length=0.0, step_width=0.145, first_support_foot="left")
    return replace(base, name="ipf-step-in-place", description="stepping in place", gait=gait, push=None)


def _run_once(ns: int, solver: str, duration_s: float | None, sqp_epsilon: float, termination: str,
              stepping_in_place: bool):
    """One scenario run with ``solver`` and ``ns`` SQP iterations at most (the Table I scenario, or stepping in
    place)."""
    if stepping_in_place:
        scenario = stepping_in_place_scenario()
        config = scenario.config.with_(sqp_max_iterations=ns, sqp_epsilon=sqp_epsilon, sqp_termination=termination)
        return simulate_ipf(replace(scenario, config=config), duration_s, solver)
    return run_ipf_scenario("ipf-stairs-push", solver=solver, sqp_max_iterations=ns, duration_s=duration_s,
                            sqp_epsilon=sqp_epsilon, sqp_termination=termination)


class _Tally:
    """The figures of one solver's runs, gathered run by run."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.repeat_medians: list[float] = []
        self.qp_seconds: list[float] = []
        self.eps: list[float] = []
        self.dmax: list[float] = []
        self.iters: list[int] = []
        self.failures = 0
        self.diverged = False

    def add(self, result, qp_seconds: list[float]) -> None:
        """One run's updates and QP times; the first update and the first QP of a run include the one-off solver
        set-up and are left out of the times."""
        updates = result.updates
        times = updates.solve_ms[1:].tolist()
        self.times += times
        self.repeat_medians.append(float(np.median(times)))
        self.qp_seconds += qp_seconds[1:]
        self.eps += updates.epsilon[np.isfinite(updates.epsilon)].tolist()
        self.dmax += updates.delta_max[np.isfinite(updates.delta_max)].tolist()
        self.iters += updates.iterations.tolist()
        self.failures += updates.qp_failures
        self.diverged |= result.diverged

    def summary(self) -> dict:
        return {
            "t_ms_median": float(np.median(self.times)),
            "t_ms_p99": float(np.percentile(self.times, 99)),
            "t_ms_median_per_repeat": self.repeat_medians,
            "eps_median": float(np.median(self.eps)) if self.eps else float("nan"),
            "delta_max_median": float(np.median(self.dmax)) if self.dmax else float("nan"),
            "sqp_iterations_median": float(np.median(self.iters)),
            "sqp_iterations_min": int(np.min(self.iters)),
            "qp_us_median": float(np.median(self.qp_seconds) * 1e6),
            "qp_failures": self.failures,
            "diverged": self.diverged,
        }


def measure_solvers(ns: int, solvers: tuple[str, ...], repeats: int, duration_s: float | None, sqp_epsilon: float,
                    termination: str = "fixed_count", stepping_in_place: bool = False) -> dict[str, dict]:
    """The figures of each of ``solvers`` over ``repeats`` runs, interleaved: every repeat runs each solver once, in
    turn, so that a slow phase of a shared machine (it runs 1.6x slower for minutes at a time) weighs on all of
    them, not on the one measured then."""
    tallies = {solver: _Tally() for solver in solvers}
    for _ in range(repeats):
        for solver in solvers:
            qp = _QpTimes()
            with qp:
                result = _run_once(ns, solver, duration_s, sqp_epsilon, termination, stepping_in_place)
            tallies[solver].add(result, qp.seconds)
    return {solver: tally.summary() for solver, tally in tallies.items()}


def measure(ns: int, solver: str, repeats: int, duration_s: float | None, sqp_epsilon: float,
            termination: str = "fixed_count", stepping_in_place: bool = False) -> dict:
    """The figures of one solver (:func:`measure_solvers`)."""
    return measure_solvers(ns, (solver,), repeats, duration_s, sqp_epsilon, termination, stepping_in_place)[solver]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, help="write the results here")
    ap.add_argument("--repeats", type=int, default=3, help="scenario runs per (N_s, solver)")
    ap.add_argument("--duration", type=float, default=None, help="simulated time per run [s]")
    args = ap.parse_args(argv)
    rows = []
    for ns in range(1, 7):
        row: dict = {"Ns": ns}
        forced = measure_solvers(ns, SOLVERS, args.repeats, args.duration, 0.0)
        early = measure_solvers(ns, SOLVERS, args.repeats, args.duration, 1e-8, termination="min_block")
        for solver in SOLVERS:
            m = forced[solver]
            row[f"t_ms_{solver}"] = m["t_ms_median"]
            row[f"t_ms_p99_{solver}"] = m["t_ms_p99"]
            row[f"eps_{solver}"] = m["eps_median"]
            row[f"delta_max_{solver}"] = m["delta_max_median"]
            row[f"sqp_iterations_{solver}"] = m["sqp_iterations_median"]
            row[f"qp_failures_{solver}"] = m["qp_failures"]
            row[f"diverged_{solver}"] = m["diverged"]
            row[f"sqp_iterations_min_{solver}"] = m["sqp_iterations_min"]
            row[f"qp_us_{solver}"] = m["qp_us_median"]
            row[f"t_ms_per_repeat_{solver}"] = m["t_ms_median_per_repeat"]
            rt = early[solver]
            row[f"t_ms_{solver}_eps1e-8"] = rt["t_ms_median"]
            row[f"sqp_iterations_{solver}_eps1e-8"] = rt["sqp_iterations_median"]
        row["eps"] = row["eps_proxqp"]
        row["paper_eps"], row["paper_t_ms"] = PAPER_TABLE_I[ns]
        rows.append(row)
    stepping = measure_solvers(3, SOLVERS, args.repeats, args.duration, 0.0, stepping_in_place=True)
    print("exactly N_s SQP iterations per update (Table I; 'it' = iterations run, median); "
          "last three columns: epsilon = 1e-8 early stop")
    print(f"{'Ns':>3} {'it':>3} {'eps px':>8} {'eps qp':>8} {'dmax px':>8} {'ms px':>7} {'p99 px':>7} {'ms qp':>7} "
          f"{'ms dq':>7} {'QP us px':>8} {'QP us qp':>8} {'QP us dq':>8} {'paper ms':>8} {'ms px e8':>9} "
          f"{'ms qp e8':>9} {'ms dq e8':>9}")
    for r in rows:
        print(f"{r['Ns']:>3} {r['sqp_iterations_proxqp']:>3.0f} {r['eps_proxqp']:>8.1e} {r['eps_quadprog']:>8.1e} "
              f"{r['delta_max_proxqp']:>8.1e} {r['t_ms_proxqp']:>7.3f} {r['t_ms_p99_proxqp']:>7.3f} "
              f"{r['t_ms_quadprog']:>7.3f} {r['t_ms_daqp']:>7.3f} {r['qp_us_proxqp']:>8.1f} "
              f"{r['qp_us_quadprog']:>8.1f} {r['qp_us_daqp']:>8.1f} {r['paper_t_ms']:>8.2f} "
              f"{r['t_ms_proxqp_eps1e-8']:>9.3f} {r['t_ms_quadprog_eps1e-8']:>9.3f} {r['t_ms_daqp_eps1e-8']:>9.3f}")
    for solver, m in stepping.items():
        spread = m["t_ms_median_per_repeat"]
        print(f"stepping in place, N_s = 3 forced, {solver}: median {m['t_ms_median']:.3f} ms (the runs' "
              f"{min(spread):.3f}-{max(spread):.3f}), p99 {m['t_ms_p99']:.3f} ms, {m['sqp_iterations_median']:.0f} "
              f"iterations, one QP {m['qp_us_median']:.1f} us (targets: median <= {TARGET_MEDIAN_MS} ms, p99 <= "
              f"{TARGET_P99_MS} ms)")
    out = {
        "scenario": "ipf-stairs-push",
        "metric": "median over all NMPC updates (first update excluded from times) of the achieved termination "
        "value (12) and of the wall time per update",
        "rows": rows,
        "stepping_in_place_ns3": stepping,
        "targets_ms": {"median": TARGET_MEDIAN_MS, "p99": TARGET_P99_MS},
        "machine": machine_info(),
    }
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
