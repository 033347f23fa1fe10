"""The push gate's checks judged from what ran: each check passes, fails or did not run, with the threshold, the
measured value, the margin between them (in the check's unit) and a one-line message.

The schema of the checks is in :mod:`scenarios.gate_config`; :mod:`scenarios.gate_run` runs the searches and the
closed-loop runs the checks need, each once, on a process pool.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any

from scenarios.errors import ConfigError
from scenarios.experiment import Experiment, resolve
from scenarios.gate_config import (
    Check,
    GateConfig,
    LadderCheck,
    MaxPushCheck,
    RatioCheck,
    RecoveredCheck,
    SearchSpec,
    check_experiments,
    check_searches,
)
from scenarios.max_push import MaxPushResult
from scenarios.result import Verdict

MARGIN_TOLERANCE = 1e-9
"""Round-off allowed below a threshold (the search rounds forces to 0.1 N) [check's unit]."""


class CheckStatus(str, Enum):
    """How a check ended."""

    PASS = "pass"
    FAIL = "fail"
    NOT_RUN = "not run"
    """What it needs did not finish (the gate was interrupted)."""
    ERROR = "error"
    """A run it needs raised an exception (a bug, not a verdict)."""


@dataclass(frozen=True)
class ScenarioRun:
    """The verdict of a closed-loop run of a ``recovered`` check.

    Attributes:
        experiment: what ran.
        verdict: recovered, fell, diverged or not_recovered.
        reason: the verdict in words.
        sim_time_s: simulated time [s].
    """

    experiment: Experiment
    verdict: Verdict
    reason: str
    sim_time_s: float

    def solver_names(self) -> dict[str, str | None]:
        """The QP back-ends the run ran, as resolved (``nmpc`` None without the NMPC)."""
        from scenarios.run import resolve_for_robot

        return resolve_for_robot(self.experiment).solver_names()

    def to_json(self) -> dict[str, Any]:
        e, push = self.experiment, self.experiment.push
        push_json = push if push is None or isinstance(push, str) else {
            "force_N": push.force_N, "direction_deg": push.direction_deg, "time_s": push.time_s,
            "duration_s": push.duration_s}
        return {"scenario": e.scenario, "planner": e.planner, "feet": e.feet,
                "strategies": None if e.strategies is None else e.strategies.label, "seed": e.seed,
                "duration_s": e.duration_s, "push": push_json,
                "solvers": self.solver_names(),
                "verdict": self.verdict.value, "reason": self.reason, "sim_time_s": self.sim_time_s}


@dataclass(frozen=True)
class CheckOutcome:
    """One check judged.

    Attributes:
        name: the check's name.
        kind: its kind.
        status: pass, fail or not run.
        threshold: the threshold in words (``>= 195 N``).
        measured: the measured value in words (``200.0 N``).
        margin: measured minus threshold, in ``unit`` (None: no number, e.g. a verdict).
        unit: the margin's unit.
        message: one line: what was measured against what, and why it passed or failed.
        wall_time_s: the worker time of the runs it used [s] (a search shared by checks counts for each).
        detail: the traceback of an error ("" otherwise).
    """

    name: str
    kind: str
    status: CheckStatus
    threshold: str
    measured: str
    margin: float | None
    unit: str
    message: str
    wall_time_s: float = 0.0
    detail: str = ""

    @property
    def passed(self) -> bool:
        return self.status is CheckStatus.PASS

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "status": self.status.value, "threshold": self.threshold,
                "measured": self.measured, "margin": self.margin, "unit": self.unit, "message": self.message,
                "wall_time_s": self.wall_time_s, "detail": self.detail}


def _status(ok: bool) -> CheckStatus:
    return CheckStatus.PASS if ok else CheckStatus.FAIL


def _tried(result: MaxPushResult) -> str:
    return ", ".join(f"{t.force_N:g} {'ok' if t.recovered else t.verdict.value}" for t in result.trials)


def _max_push(check: MaxPushCheck, result: MaxPushResult) -> CheckOutcome:
    force = result.max_push_N
    dv = result.max_delta_v_mps
    if check.min_force_N is not None:
        threshold, measured, unit, digits = check.min_force_N, force, "N", 1
    else:
        if dv is None:
            raise ConfigError(f"check {check.name!r}: min_delta_v_mps needs the robot's mass")
        threshold, measured, unit, digits = float(check.min_delta_v_mps), dv, "m/s", 3  # type: ignore[arg-type]
    margin = measured - threshold
    passed = margin >= -MARGIN_TOLERANCE
    dv_text = "" if dv is None else f" (delta-v {dv:.3f} m/s)"
    above = "none up to the range's end" if result.fallen_above_N is None else f"{result.fallen_above_N:g} N"
    message = (f"max push {force:.1f} N{dv_text} toward {check.search.label}, "
               f"{'at least' if passed else 'below'} {threshold:g} {unit} (margin {margin:+.{digits}f} {unit}); "
               f"first failure above it: {above}; tried {_tried(result)}")
    return CheckOutcome(check.name, "max_push", _status(passed), f">= {threshold:g} {unit}",
                        f"{measured:.{digits}f} {unit}", margin, unit, message)


def _ladder(check: LadderCheck, results: list[MaxPushResult]) -> CheckOutcome:
    figures = [result.max_push_N for result in results]
    names = [spec.strategies.label if spec.strategies else spec.label for spec in check.rungs]
    slacks = [upper - (lower - check.margin_N) for lower, upper in zip(figures, figures[1:])]
    broken = [f"{names[i + 1]} {figures[i + 1]:.1f} N < {names[i]} {figures[i]:.1f} N - {check.margin_N:g} N"
              for i, slack in enumerate(slacks) if slack < -MARGIN_TOLERANCE]
    threshold = f"each >= below - {check.margin_N:g} N"
    if check.min_gain_N is not None:
        gain = figures[-1] - figures[0] - check.min_gain_N
        slacks.append(gain)
        threshold += f", top > bottom + {check.min_gain_N:g} N"
        if not gain > 0.0:
            broken.append(f"{names[-1]} {figures[-1]:.1f} N does not beat {names[0]} {figures[0]:.1f} N by more "
                          f"than {check.min_gain_N:g} N")
    margin = min(slacks)
    rungs = ", ".join(f"{name} {figure:.1f} N" for name, figure in zip(names, figures))
    why = "; ".join(broken) if broken else "ordered"
    message = f"ladder toward {check.rungs[0].direction_deg:g} deg: {rungs}: {why} (margin {margin:+.1f} N)"
    return CheckOutcome(check.name, "ladder", _status(not broken), threshold,
                        " / ".join(f"{figure:.1f}" for figure in figures) + " N", margin, "N", message)


def _recovered(check: RecoveredCheck, run: ScenarioRun) -> CheckOutcome:
    passed = run.verdict is Verdict.RECOVERED
    message = (f"{run.experiment.scenario}: {run.verdict.value} after {run.sim_time_s:.1f} s simulated: "
               f"{run.reason}")
    return CheckOutcome(check.name, "recovered", _status(passed), "recovered", run.verdict.value, None, "", message)


def _ratio(check: RatioCheck, numerator: MaxPushResult, denominator: MaxPushResult) -> CheckOutcome:
    top, bottom = numerator.max_push_N, denominator.max_push_N
    ratio = top / bottom if bottom > 0.0 else (math.inf if top > 0.0 else math.nan)
    margin = ratio - check.min_ratio
    passed = margin >= -MARGIN_TOLERANCE  # NaN (nothing recovered by either) fails
    message = (f"{check.numerator.label} {top:.1f} N / {check.denominator.label} {bottom:.1f} N = {ratio:.3f}, "
               f"{'at least' if passed else 'below'} {check.min_ratio:g} (margin {margin:+.3f})")
    return CheckOutcome(check.name, "ratio", _status(passed), f">= {check.min_ratio:g}", f"{ratio:.3f}",
                        margin if math.isfinite(margin) else None, "", message)


def evaluate_check(check: Check, searches: Mapping[SearchSpec, MaxPushResult],
                   runs: Mapping[Experiment, ScenarioRun], wall_time_s: float = 0.0,
                   errors: Mapping[SearchSpec | Experiment, tuple[str, str]] | None = None) -> CheckOutcome:
    """Judge ``check`` from the finished searches and runs it needs: ``error`` when one of them raised
    (``errors``: its one-line message and traceback), ``not run`` when one is missing."""
    needed = check_searches(check)
    experiments = check_experiments(check)
    failed = [errors[key] for key in (*needed, *experiments) if errors and key in errors]
    if failed:
        message, detail = failed[0]
        return CheckOutcome(check.name, _kind(check), CheckStatus.ERROR, "-", "-", None, "", f"error: {message}",
                            wall_time_s, detail)
    if any(spec not in searches for spec in needed) or any(e not in runs for e in experiments):
        return CheckOutcome(check.name, _kind(check), CheckStatus.NOT_RUN, "-", "-", None, "",
                            "not run: the gate was interrupted before the runs it needs finished", wall_time_s)
    if isinstance(check, MaxPushCheck):
        outcome = _max_push(check, searches[check.search])
    elif isinstance(check, LadderCheck):
        outcome = _ladder(check, [searches[spec] for spec in check.rungs])
    elif isinstance(check, RatioCheck):
        outcome = _ratio(check, searches[check.numerator], searches[check.denominator])
    else:
        outcome = _recovered(check, runs[check.experiment])
    return CheckOutcome(**{**outcome.__dict__, "wall_time_s": wall_time_s})


def _kind(check: Check) -> str:
    return {MaxPushCheck: "max_push", LadderCheck: "ladder", RatioCheck: "ratio",
            RecoveredCheck: "recovered"}[type(check)]


def check_runnable(config: GateConfig, weight_N: float) -> None:
    """Refuse, before anything runs, what a search or run would refuse at its first run (a push outside the run,
    the LIP baseline on a terrain, ...), naming the check.

    Raises:
        ConfigError: one line naming the check.
    """
    for check in config.checks:
        try:
            for spec in check_searches(check):
                resolve(spec.query().experiment(spec.max_force_N), weight_N)
            for experiment in check_experiments(check):
                resolve(experiment, weight_N)
        except ConfigError as error:
            where = f"{config.path}: " if config.path is not None else ""
            raise ConfigError(f"{where}check {check.name!r}: {error}") from None
