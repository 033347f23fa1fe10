"""``run_sim.py gate``: run the checks of a gate file, print a table, write a JUnit report, and exit 0 when every
check passes, 1 when one falls short or a run it needs raised (2 for a bad gate file, 130 when interrupted).

The checks and their schema: :mod:`scenarios.gate_config`; how they run: :mod:`scenarios.gate_run`.
"""

from __future__ import annotations

import argparse
import os
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from cli.outputs import OutputPlan, _check_writable, atomic_path, plan_outputs, write_json
from cli.progress import write_line
from scenarios.gate import CheckOutcome, CheckStatus
from scenarios.gate_config import DEFAULT_GATE_CONFIG, GateConfig, load_gate_config
from scenarios.gate_run import GateOutcome, ScenarioRunner, run_gate, scenario_run
from scenarios.max_push import TrialRunner, push_trial

EXIT_PASSED, EXIT_FAILED = 0, 1
"""Exit statuses of a gate that ran to the end."""
JUNIT_SUITE = "push-gate"
"""The JUnit test suite's name (the class name of every test case is ``push-gate.<config file stem>``)."""
_COLUMNS = ("check", "threshold", "measured", "margin", "result")

Files = list[tuple[str, Path]]


def available_cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class GateRunners:
    """What runs a trial, a closed-loop run, and where (replaced in tests by fakes and an inline executor)."""

    trial: TrialRunner = push_trial
    scenario: ScenarioRunner = scenario_run
    executor: Callable[[], Executor] | None = None


DEFAULT_RUNNERS = GateRunners()
"""The real closed loop, on a process pool."""


def shown_path(path: Path | None) -> str:
    """``path`` relative to the working directory when it is below it (as a user would type it)."""
    if path is None:
        return "(built in Python)"
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _margin_text(outcome: CheckOutcome) -> str:
    if outcome.margin is None:
        return "-"
    digits = 3 if outcome.unit in ("m/s", "") else 1
    return f"{outcome.margin:+.{digits}f}" + (f" {outcome.unit}" if outcome.unit else "")


def gate_table(outcome: GateOutcome) -> str:
    """The checks as a table: check, threshold, measured, margin, pass/fail."""
    rows = [_COLUMNS] + [(c.name, c.threshold, c.measured, _margin_text(c), c.status.value) for c in outcome.checks]
    widths = [max(len(row[i]) for row in rows) for i in range(len(_COLUMNS))]
    return "\n".join("  " + "  ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip() for row in rows)


def check_line(outcome: CheckOutcome) -> str:
    """One line per finished check (the progress of a CI log)."""
    return f"gate: {outcome.status.value.upper()} {outcome.name}: {outcome.message}"


def _count(n: int, what: str) -> str:
    return f"{n} {what}" + ("" if n == 1 else "es" if what.endswith("search") else "s")


def gate_summary(outcome: GateOutcome, config: GateConfig, files: Files) -> str:
    passed, failed, missing, errors = (outcome.count(status) for status in (
        CheckStatus.PASS, CheckStatus.FAIL, CheckStatus.NOT_RUN, CheckStatus.ERROR))
    verdict = "PASSED" if outcome.passed else "FAILED" if failed or errors else "INTERRUPTED"
    counts = ", ".join(_count(n, what) for n, what in ((len(outcome.checks), "check"),
                                                      (len(outcome.searches), "max-push search"),
                                                      (len(outcome.runs), "closed-loop run")))
    lines = [f"gate {shown_path(config.path)}: {counts}", gate_table(outcome),
             f"{verdict}: {passed} passed, {failed} failed" + (f", {_count(errors, 'error')}" if errors else "")
             + (f", {missing} not run" if missing else "")
             + f"; wall time {outcome.wall_time_s:.1f} s"]
    lines += [f"  {label}: {path}" for label, path in files]
    return "\n".join(lines)


def junit_document(outcome: GateOutcome, config: GateConfig) -> ET.ElementTree:
    """JUnit XML: one test case per check, the measured value in its message (failures) and in its output."""
    counts = {status: str(outcome.count(status)) for status in CheckStatus}
    attributes = {"name": JUNIT_SUITE, "tests": str(len(outcome.checks)), "failures": counts[CheckStatus.FAIL],
                  "errors": counts[CheckStatus.ERROR], "skipped": counts[CheckStatus.NOT_RUN],
                  "time": f"{outcome.wall_time_s:.3f}"}
    suites = ET.Element("testsuites", attributes)
    suite = ET.SubElement(suites, "testsuite", {**attributes, "timestamp": time.strftime("%Y-%m-%dT%H:%M:%S")})
    properties = ET.SubElement(suite, "properties")
    ET.SubElement(properties, "property", {"name": "config", "value": shown_path(config.path)})
    classname = f"{JUNIT_SUITE}.{config.path.stem if config.path else 'gate'}"
    for check in outcome.checks:
        case = ET.SubElement(suite, "testcase", {"classname": classname, "name": check.name,
                                                 "time": f"{check.wall_time_s:.3f}"})
        own = ET.SubElement(case, "properties")
        for name, value in (("kind", check.kind), ("threshold", check.threshold), ("measured", check.measured),
                            ("margin", _margin_text(check))):
            ET.SubElement(own, "property", {"name": name, "value": value})
        summary = f"measured {check.measured}, threshold {check.threshold}, margin {_margin_text(check)}"
        if check.status is CheckStatus.FAIL:
            ET.SubElement(case, "failure", {"message": f"{summary}: {check.message}", "type": "GateCheckFailed"})
        elif check.status is CheckStatus.ERROR:
            ET.SubElement(case, "error", {"message": check.message, "type": "GateCheckError"}).text = check.detail
        elif check.status is CheckStatus.NOT_RUN:
            ET.SubElement(case, "skipped", {"message": check.message})
        ET.SubElement(case, "system-out").text = f"{check.status.value}: {summary}\n{check.message}\n"
    ET.indent(suites)
    return ET.ElementTree(suites)


def gate_json(outcome: GateOutcome, config: GateConfig) -> dict:
    """The gate's figures: every check, every search (with every force tried) and every run."""
    searches = [{**result.to_json(), "resolution_N": spec.resolution_N, "max_force_N": spec.max_force_N}
                for spec, result in zip(config.searches(), outcome.searches)]
    return {"scenario": "gate", "config": shown_path(config.path), "passed": outcome.passed,
            "interrupted": outcome.interrupted, "wall_time_s": outcome.wall_time_s,
            "checks": [check.to_json() for check in outcome.checks], "searches": searches,
            "runs": [run.to_json() for run in outcome.runs]}


@dataclass
class GateJob:
    """The gate of one file."""

    config: GateConfig
    processes: int
    plan: OutputPlan
    junit: Path | None
    quiet: bool = False
    runners: GateRunners = DEFAULT_RUNNERS
    log: TextIO | None = None
    label: str = "gate"
    mass_kg: float | None = None

    def _tell(self, outcome: CheckOutcome) -> None:
        if self.quiet:
            return
        write_line(self.log, check_line(outcome))

    def run(self, progress: Callable[[float], None], stop: Callable[[], bool]) -> GateOutcome:
        executor = self.runners.executor() if self.runners.executor is not None else None
        return run_gate(self.config, trial=self.runners.trial, scenario=self.runners.scenario,
                        processes=self.processes, mass_kg=self.mass_kg, executor=executor, progress=progress,
                        stop_requested=stop, on_check=self._tell)

    def write(self, outcome: GateOutcome) -> Files:
        files: Files = []
        if self.plan.json is not None:
            files.append(("figures", write_json(self.plan.json, gate_json(outcome, self.config))))
        if self.junit is not None:
            with atomic_path(self.junit) as temporary:
                junit_document(outcome, self.config).write(temporary, encoding="utf-8", xml_declaration=True)
            files.append(("junit", self.junit))
        if self.plan.plot is not None and outcome.searches:
            from viz import plot_max_push

            with atomic_path(self.plan.plot) as temporary:
                plot_max_push(outcome.searches, temporary)
            files.append(("plot", self.plan.plot))
        return files

    def summary(self, outcome: GateOutcome, files: Files) -> str:
        return gate_summary(outcome, self.config, files)

    def interrupted(self, outcome: GateOutcome) -> bool:
        return outcome.interrupted

    def exit_status(self, outcome: GateOutcome) -> int:
        return EXIT_PASSED if outcome.passed else EXIT_FAILED


def gate_job(args: argparse.Namespace) -> GateJob:
    """The gate job of the parsed options: the file read and every check refused now that would be refused at
    its first run (ConfigError naming the check otherwise)."""
    from scenarios.gate import check_runnable
    from scenarios.run import robot_facts

    config = load_gate_config(args.config if args.config is not None else DEFAULT_GATE_CONFIG)
    facts = robot_facts()
    check_runnable(config, facts.mass_kg * facts.gravity)
    if args.junit is not None:
        _check_writable("--junit", args.junit)
    plan = plan_outputs(args, "gate", recording=False)
    return GateJob(config, args.processes or available_cores(), plan, args.junit, quiet=bool(args.quiet),
                   runners=DEFAULT_RUNNERS, mass_kg=facts.mass_kg)
