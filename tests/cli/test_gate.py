"""``run_sim.py gate``: exit 0 when every check passes, 1 when one falls short, 2 with one line for a bad gate
file; the table, the per-check lines, a JUnit report with one test case per check, the JSON; the CI workflow
of docs/ci.md is valid YAML. The closed loop is replaced by a synthetic robot and an in-process executor."""

from __future__ import annotations

import json
import os
import re
import signal
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

import cli.gate
from cli.gate import GateRunners
from scenarios.experiment import Experiment
from scenarios.gate import ScenarioRun
from scenarios.max_push import MaxPushQuery, Trial, _InlineExecutor
from scenarios.result import Verdict

ROOT = Path(__file__).resolve().parents[2]
SEARCH = 'direction_deg = {direction}\npush_time_s = 2.4\npush_duration_s = 0.1\nresolution_N = 5.0\n'
WORKFLOW = ROOT / "docs" / "github-workflow-push-gate.yml"
THRESHOLD_N = {0.0: 201.0, 270.0: 57.0}
"""The synthetic robot's largest recovered push per direction [N]: the bisection finds 200.0 and 56.2 N."""


def fake_trial(query: MaxPushQuery, force_N: float) -> Trial:
    recovered = force_N <= THRESHOLD_N[query.direction_deg]
    return Trial(force_N, Verdict.RECOVERED if recovered else Verdict.FELL, "synthetic")


def fake_scenario(experiment: Experiment) -> ScenarioRun:
    verdict = Verdict.FELL if experiment.scenario == "walk" else Verdict.RECOVERED
    return ScenarioRun(experiment, verdict, "synthetic", 10.0)


@pytest.fixture(autouse=True)
def synthetic_robot(monkeypatch):
    monkeypatch.setattr(cli.gate, "DEFAULT_RUNNERS", GateRunners(fake_trial, fake_scenario, _InlineExecutor))


def max_push(name: str, direction: float, min_force_N: float) -> str:
    return (f'[[check]]\nname = "{name}"\nkind = "max_push"\n{SEARCH.format(direction=direction)}'
            f'min_force_N = {min_force_N!r}\n')


def recovered(scenario: str) -> str:
    return f'[[check]]\nname = "{scenario}"\nkind = "recovered"\nscenario = "{scenario}"\n'


def gate_file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "gate.toml"
    path.write_text(text)
    return path


def run_gate_cli(capsys, *args: str) -> tuple[int, str, str]:
    from cli.main import main

    status = main(["gate", *args])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_a_passing_gate_exits_0_with_the_table_the_junit_report_and_the_json(tmp_path, capsys):
    config = gate_file(tmp_path, max_push("forward", 0.0, 199.9) + max_push("right", 270.0, 56.0)
                       + recovered("stairs"))
    junit, figures = tmp_path / "report.xml", tmp_path / "gate.json"
    status, out, err = run_gate_cli(capsys, "--config", str(config), "--junit", str(junit), "--json", str(figures),
                                    "--no-output")
    assert status == 0, out + err
    rows = [re.split(r"\s{2,}", line.strip()) for line in out.splitlines()[1:5]]
    assert rows == [["check", "threshold", "measured", "margin", "result"],
                    ["forward", ">= 199.9 N", "200.0 N", "+0.1 N", "pass"],
                    ["right", ">= 56 N", "56.2 N", "+0.2 N", "pass"],
                    ["stairs", "recovered", "recovered", "-", "pass"]]
    assert "PASSED: 3 passed, 0 failed; wall time" in out
    assert [line.split(":")[1].strip() for line in err.splitlines()] == ["PASS forward", "PASS right", "PASS stairs"]
    assert junit.read_text(encoding="utf-8").startswith("<?xml version='1.0' encoding='utf-8'?>")  # declared UTF-8
    suite = ET.parse(junit).getroot().find("testsuite")
    cases = suite.findall("testcase")
    assert [case.get("name") for case in cases] == ["forward", "right", "stairs"]
    assert suite.get("tests") == "3" and suite.get("failures") == "0"
    assert not suite.findall(".//failure") and "measured 56.2 N" in cases[1].find("system-out").text
    document = json.loads(figures.read_text())
    assert document["passed"] is True and [c["status"] for c in document["checks"]] == ["pass"] * 3
    assert document["searches"][0]["max_push_N"] == 200.0 and document["searches"][0]["resolution_N"] == 5.0


def test_a_check_just_above_the_measured_value_fails_the_gate_with_exit_1(tmp_path, capsys):
    config = gate_file(tmp_path, max_push("forward", 0.0, 200.1) + recovered("walk") + recovered("stairs"))
    junit = tmp_path / "report.xml"
    status, out, err = run_gate_cli(capsys, "--config", str(config), "--junit", str(junit), "--no-output")
    assert status == 1, out + err
    assert "FAILED: 1 passed, 2 failed" in out
    root = ET.parse(junit).getroot()
    cases = {case.get("name"): case for case in root.iter("testcase")}
    assert len(cases) == 3 and root.get("failures") == "2"
    failure = cases["forward"].find("failure")
    assert failure is not None and "measured 200.0 N, threshold >= 200.1 N, margin -0.1 N" in failure.get("message")
    assert cases["walk"].find("failure").get("message").startswith("measured fell, threshold recovered")
    assert cases["stairs"].find("failure") is None


def test_a_run_that_raises_is_a_junit_error_and_exit_1(tmp_path, capsys, monkeypatch):
    def broken_scenario(experiment: Experiment) -> ScenarioRun:
        raise RuntimeError("planted bug")

    monkeypatch.setattr(cli.gate, "DEFAULT_RUNNERS", GateRunners(fake_trial, broken_scenario, _InlineExecutor))
    config = gate_file(tmp_path, recovered("stairs") + max_push("forward", 0.0, 195.0))
    junit = tmp_path / "report.xml"
    status, out, err = run_gate_cli(capsys, "--config", str(config), "--junit", str(junit), "--no-output")
    assert status == 1 and "FAILED: 1 passed, 0 failed, 1 error" in out
    assert "gate: ERROR stairs: error: RuntimeError in the stairs run: planted bug" in err
    root = ET.parse(junit).getroot()
    error = root.find("./testsuite/testcase[@name='stairs']/error")
    assert root.get("errors") == "1" and error is not None and "Traceback" in error.text


def test_ctrl_c_ends_the_gate_with_130_and_the_unfinished_checks_skipped(tmp_path, capsys, monkeypatch):
    def interrupting_trial(query: MaxPushQuery, force_N: float) -> Trial:
        if force_N == 200.0:
            os.kill(os.getpid(), signal.SIGINT)  # the first Ctrl-C: a stop request, checked between trials
        return fake_trial(query, force_N)

    monkeypatch.setattr(cli.gate, "DEFAULT_RUNNERS", GateRunners(interrupting_trial, fake_scenario, _InlineExecutor))
    config = gate_file(tmp_path, recovered("stairs") + max_push("forward", 0.0, 195.0))
    junit = tmp_path / "report.xml"
    status, out, err = run_gate_cli(capsys, "--config", str(config), "--junit", str(junit), "--no-output")
    assert status == 130 and "INTERRUPTED" in out and "interrupted; kept" in err
    cases = {case.get("name"): case for case in ET.parse(junit).getroot().iter("testcase")}
    assert len(cases) == 2 and cases["forward"].find("skipped") is not None


def test_quiet_prints_nothing_and_keeps_the_exit_status(tmp_path, capsys):
    config = gate_file(tmp_path, recovered("walk"))
    status, out, err = run_gate_cli(capsys, "--config", str(config), "--no-output", "--quiet")
    assert status == 1 and out == "" and err == ""


@pytest.mark.parametrize(
    "text, message",
    [
        (None, "no such gate file"),
        ("[[check]\n", "not valid TOML"),
        (max_push("forward", 0.0, 195.0).replace("min_force_N", "min_force"), "unknown key 'min_force'"),
        (max_push("forward", 0.0, 195.0).replace("195.0", '"195"'), "key 'min_force_N' must be a number [N]"),
        (recovered("stairs") + 'planner = "lip"\n', "check 'stairs': the LIP baseline has no terrain model"),
        (recovered("push") + "push_time_s = 9.0\nduration_s = 5.0\n", "does not fall inside the 5 s run"),
    ],
)
def test_a_bad_gate_file_exits_2_with_one_line(tmp_path, capsys, text, message):
    path = tmp_path / "missing.toml" if text is None else gate_file(tmp_path, text)
    status, out, err = run_gate_cli(capsys, "--config", str(path), "--no-output")
    assert status == 2, out + err
    assert message in err and err.startswith("run_sim.py: error: ")
    assert len(err.strip().splitlines()) == 1, err


def test_bad_options_exit_2_with_one_line(tmp_path, capsys):
    config = gate_file(tmp_path, recovered("stairs"))
    status, _, err = run_gate_cli(capsys, "--config", str(config), "--junit", str(tmp_path), "--no-output")
    assert status == 2 and "--junit" in err and "is a directory" in err
    status, _, err = run_gate_cli(capsys, "--processes", "0")
    assert status == 2 and "--processes" in err and len(err.strip().splitlines()) == 1


def test_the_github_workflow_is_valid_yaml_and_runs_the_gate_with_its_report():
    workflow = yaml.safe_load(WORKFLOW.read_text())
    steps = [step for job in workflow["jobs"].values() for step in job["steps"]]
    commands = "\n".join(step.get("run", "") for step in steps)
    assert "python run_sim.py gate" in commands and "--junit" in commands
    uploads = [step for step in steps if str(step.get("uses", "")).startswith("actions/upload-artifact")]
    assert uploads and all(step.get("if") == "always()" for step in uploads)
    assert WORKFLOW.read_text().strip() in (ROOT / "docs" / "ci.md").read_text()  # the doc quotes the file


def test_the_gate_file_example_of_docs_ci_md_is_a_valid_gate():
    from scenarios.gate_config import parse_gate_config

    text = (ROOT / "docs" / "ci.md").read_text()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    config = parse_gate_config(tomllib.loads(example))
    assert [check.name for check in config.checks] == ["forward", "ladder", "nmpc-over-lip-forward", "stairs"]
