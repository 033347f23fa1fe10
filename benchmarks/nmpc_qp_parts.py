"""Where the time of one NMPC QP goes, per back-end: the QPs of the stepping-in-place benchmark, replayed.

Records every QP of ``benchmarks/nmpc_timing.py``'s stepping-in-place run (N_s = 3 forced, solved by quadprog,
DAQP's backup in the closed loop), then replays them in order, pinned to one core:

- quadprog: the solver's call (its routine on the kept buffers, the Hessian's factor reused);
- DAQP handed the QP as it is, through one ``daqp.Model``: the update that hands it the rows (DAQP then
  transforms every row, M = A R^-1, and rescales it), the solve from the previous active set, and the same update
  without the rows (the gradient and bounds only: what an update costs when no row is transformed again);
- ``planner.qp_solvers.DaqpSolver``, which hands DAQP the least-distance form (``planner.least_distance``: only
  the rows that changed transformed, H = I): its whole solve, and its parts (the form's load, DAQP's update and
  solve, the map back to x);
- the rows: how many, how many quadprog gets (each finite bound a row of its own), their non-zeros, how many bound
  a single variable, and how many change from one SQP iteration of an update to the next.

The speed issue's target is an update of 0.5 ms; its three QPs are the largest part of it. These figures say what
a faster QP must avoid redoing.

    taskset -c 1 python benchmarks/nmpc_qp_parts.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from nmpc_timing import stepping_in_place_scenario  # noqa: E402
from planner.least_distance import LeastDistanceForm  # noqa: E402
from planner.qp_solvers import DaqpSolver, QpProblem, QuadprogSolver  # noqa: E402
from scenarios.ipf import simulate_ipf  # noqa: E402


def record_qps(duration_s: float | None) -> tuple[list[QpProblem], object]:
    """Copies of the QPs quadprog solves in the stepping-in-place run (N_s = 3 forced), in order, and the
    run's QP settings."""
    scenario = stepping_in_place_scenario()
    config = scenario.config.with_(sqp_max_iterations=3, sqp_epsilon=0.0, sqp_termination="fixed_count")
    recorded: list[QpProblem] = []
    original = QuadprogSolver.solve

    def recording(solver, problem, _original=original):
        recorded.append(QpProblem(*(np.array(getattr(problem, name)) for name in ("H", "g", "A", "b", "C", "l", "u")),
                                  hessian_id=problem.hessian_id))
        return _original(solver, problem)

    QuadprogSolver.solve = recording
    try:
        simulate_ipf(replace(scenario, config=config), duration_s, "quadprog")
    finally:
        QuadprogSolver.solve = original
    return recorded, config.qp


def _median_us(seconds: list[float]) -> float:
    return statistics.median(seconds) * 1e6


def time_quadprog(problems: list[QpProblem], settings) -> dict:
    """Median time of quadprog's solve of each recorded QP, replayed in order through one solver."""
    solver = QuadprogSolver(settings)
    seconds, iterations = [], []
    for problem in problems:
        start = time.perf_counter()
        result = solver.solve(problem)
        seconds.append(time.perf_counter() - start)
        iterations.append(result.iterations)
    return {"solve_us": _median_us(seconds[1:]), "iterations_median": statistics.median(iterations)}


def time_daqp(problems: list[QpProblem], settings) -> dict:
    """Median times of DAQP's update with the rows, its solve, and its update without the rows, replayed in order
    through one ``daqp.Model`` (the previous active set as the warm start)."""
    import daqp

    first = problems[0]
    n_eq = first.A.shape[0]
    sense = np.zeros(n_eq + first.C.shape[0], dtype=np.intc)
    sense[:n_eq] = DaqpSolver._EQUALITY_SENSE  # the solver's own senses and exit flags
    model = daqp.Model()
    model.settings = {"primal_tol": settings.daqp_primal_tol, "iter_limit": settings.daqp_iter_limit}
    with_rows, without_rows, solves, iterations = [], [], [], []
    for k, problem in enumerate(problems):
        rows = np.vstack([problem.A, problem.C])
        upper, lower = np.concatenate([problem.b, problem.u]), np.concatenate([problem.b, problem.l])
        gradient = problem.g.copy()
        if k == 0:
            model.setup(problem.H.copy(), gradient, rows, upper, lower, sense.copy())
        else:
            start = time.perf_counter()
            model.update(f=gradient, A=rows, bupper=upper, blower=lower)
            with_rows.append(time.perf_counter() - start)
        start = time.perf_counter()
        _, _, flag, info = model.solve()
        solves.append(time.perf_counter() - start)
        iterations.append(int(info["iterations"]))
        if flag not in DaqpSolver._SOLVED_FLAGS:
            raise RuntimeError(f"DAQP failed on recorded QP {k} (exit flag {flag})")
        start = time.perf_counter()
        model.update(f=gradient, bupper=upper, blower=lower)
        without_rows.append(time.perf_counter() - start)
    return {"update_with_rows_us": _median_us(with_rows), "solve_us": _median_us(solves[1:]),
            "update_without_rows_us": _median_us(without_rows[1:]), "iterations_median": statistics.median(iterations)}


def time_daqp_solver(problems: list[QpProblem], settings) -> dict:
    """Median time of ``DaqpSolver``'s solve of each recorded QP, replayed in order through one solver, and of its
    parts, timed around the same calls (``LeastDistanceForm.load`` and ``solution``, DAQP's update and solve)."""
    parts: dict[str, list[float]] = {"load": [], "update": [], "daqp_solve": [], "solution": []}
    timed = {"load": (LeastDistanceForm, "load"), "solution": (LeastDistanceForm, "solution")}
    originals = {name: getattr(owner, attr) for name, (owner, attr) in timed.items()}

    def timer(name, call):
        def wrapped(*args, **kwargs):
            start = time.perf_counter()
            out = call(*args, **kwargs)
            parts[name].append(time.perf_counter() - start)
            return out
        return wrapped

    solver = DaqpSolver(settings)
    seconds, iterations, transformed = [], [], []
    for name, (owner, attr) in timed.items():
        setattr(owner, attr, timer(name, originals[name]))
    try:
        for k, problem in enumerate(problems):
            if solver._model is not None and not hasattr(solver._model, "_timed"):
                model = solver._model
                solver._model = _TimedModel(model, timer("update", model.update), timer("daqp_solve", model.solve))
            start = time.perf_counter()
            result = solver.solve(problem)
            seconds.append(time.perf_counter() - start)
            if not result.success:
                raise RuntimeError(f"DaqpSolver failed on recorded QP {k} ({result.status})")
            iterations.append(result.iterations)
            transformed.append(solver._form.rows_transformed)
    finally:
        for name, (owner, attr) in timed.items():
            setattr(owner, attr, originals[name])
    out = {"solve_us": _median_us(seconds[1:]), "iterations_median": statistics.median(iterations),
           "rows_transformed_median": float(statistics.median(transformed[1:]))}
    out.update({f"{name}_us": _median_us(values[1:] if name in ("load", "solution") else values)
                for name, values in parts.items()})
    return out


class _TimedModel:
    """A ``daqp.Model`` whose update and solve are timed (the model's other attributes pass through)."""

    _timed = True

    def __init__(self, model, update, solve) -> None:
        self._model, self.update, self.solve = model, update, solve

    def __getattr__(self, name):
        return getattr(self._model, name)


def row_figures(problems: list[QpProblem], iterations_per_update: int = 3) -> dict:
    """What the rows are: counts, quadprog's rows, non-zeros, single-variable rows, rows changed between the SQP
    iterations of one update."""
    first = problems[0]
    nonzeros = np.count_nonzero(first.C, axis=1)
    finite = [int(np.isfinite(p.l).sum() + np.isfinite(p.u).sum()) + p.A.shape[0] for p in problems]
    changed = [int(np.any(later.C != earlier.C, axis=1).sum())
               for start in range(0, len(problems) - iterations_per_update + 1, iterations_per_update)
               for earlier, later in zip(problems[start:start + iterations_per_update - 1],
                                         problems[start + 1:start + iterations_per_update])]
    return {"variables": int(first.H.shape[0]), "equality_rows": int(first.A.shape[0]),
            "inequality_rows": int(first.C.shape[0]), "quadprog_rows_median": float(statistics.median(finite)),
            "row_nonzeros_median": float(np.median(nonzeros)), "row_nonzeros_max": int(nonzeros.max()),
            "single_variable_rows": int(np.sum(nonzeros == 1)),
            "rows_changed_between_iterations_median": float(statistics.median(changed)) if changed else 0.0}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="simulated time of the run [s] (default: the "
                        "benchmark's)")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.duration is not None and not args.duration > 0.0:
        parser.error(f"--duration must be > 0 s, got {args.duration}")
    problems, settings = record_qps(args.duration)
    if len(problems) < 4:
        parser.error(f"the run solved {len(problems)} QPs; a replay needs at least 4 (a longer --duration)")
    out = {"qps": len(problems), "rows": row_figures(problems), "quadprog": time_quadprog(problems, settings),
           "daqp": time_daqp(problems, settings), "daqp_solver": time_daqp_solver(problems, settings)}
    rows, quadprog, daqp, form = out["rows"], out["quadprog"], out["daqp"], out["daqp_solver"]
    print(f"{out['qps']} QPs: {rows['variables']} variables, {rows['equality_rows']} equality and "
          f"{rows['inequality_rows']} inequality rows ({rows['quadprog_rows_median']:.0f} for quadprog), "
          f"{rows['row_nonzeros_median']:.1f} non-zeros per row (median, at most {rows['row_nonzeros_max']}), "
          f"{rows['single_variable_rows']} rows on one variable, {rows['rows_changed_between_iterations_median']:.0f} "
          f"rows changed between SQP iterations")
    print(f"quadprog: {quadprog['solve_us']:.1f} us per QP ({quadprog['iterations_median']:.0f} iterations)")
    print(f"DAQP: update with the rows {daqp['update_with_rows_us']:.1f} us, solve {daqp['solve_us']:.1f} us "
          f"({daqp['iterations_median']:.0f} iterations), update without the rows {daqp['update_without_rows_us']:.1f} us")
    print(f"DaqpSolver (least-distance form): {form['solve_us']:.1f} us per QP ({form['iterations_median']:.0f} "
          f"iterations, {form['rows_transformed_median']:.0f} rows transformed): the form's load {form['load_us']:.1f}, "
          f"DAQP's update {form['update_us']:.1f} and solve {form['daqp_solve_us']:.1f}, the map back "
          f"{form['solution_us']:.1f} us")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
