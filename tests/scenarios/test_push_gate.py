"""CI gate on push recovery: the project's own gate, ``python run_sim.py gate`` with ``gates/default.toml`` (the
thresholds, and why each check is there, are in that file), must pass.

The test runs the command itself, as a user's CI would: the max-push searches (every force a closed-loop run:
NMPC at 10 Hz + whole-body QP at 1 kHz in MuJoCo) and the terrain runs on the available cores, about 4 min on 2.
pytest's capture is suspended while it runs, so the command's line per finished check and its table reach the
terminal (a CI log shows the progress).
"""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from scenarios.gate_config import DEFAULT_GATE_CONFIG, load_gate_config

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 1800.0
"""Longest the gate may take before the test gives up [s] (measured about 4 min on 2 cores)."""

pytestmark = pytest.mark.gate


def test_the_default_gate_passes(tmp_path, capsys):
    junit, figures = tmp_path / "push-gate.xml", tmp_path / "push-gate.json"
    command = [sys.executable, str(ROOT / "run_sim.py"), "gate", "--config", str(DEFAULT_GATE_CONFIG),
               "--junit", str(junit), "--json", str(figures), "--no-output"]
    with capsys.disabled():
        print(f"\n{' '.join(command[1:])}", file=sys.stderr, flush=True)
        completed = subprocess.run(command, cwd=ROOT, stdout=subprocess.PIPE, text=True, timeout=TIMEOUT_S)
        print(completed.stdout, file=sys.stderr, flush=True)  # stderr (the check lines) went to the terminal
    assert completed.returncode == 0, f"the push gate failed (exit {completed.returncode}):\n{completed.stdout}"
    cases = ET.parse(junit).getroot().findall("./testsuite/testcase")
    names = [check.name for check in load_gate_config(DEFAULT_GATE_CONFIG).checks]
    assert [case.get("name") for case in cases] == names
    assert all(case.find("failure") is None and case.find("skipped") is None for case in cases)
