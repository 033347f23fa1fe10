"""The command line: help lists every scenario with a unit on every option; bad input exits 2 with a clear message;
a short run writes the JSON fields other scripts rely on."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def run_cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "run_sim.py"), *args], capture_output=True, text=True,
                          cwd=ROOT, env=env, timeout=300)


def test_help_lists_scenarios_and_units():
    out = run_cli("--help")
    assert out.returncode == 0
    for name in ("step-in-place", "push", "walk", "stairs", "passage", "point-feet", "max-push", "stand",
                 "ipf-stairs-push", "ipf-point-feet"):
        assert f"  {name} " in out.stdout
    for unit in ("newtons", "degrees", "seconds"):
        assert unit in out.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (("moonwalk",), "moonwalk"),
        (("push", "--push-force", "nan"), "nan"),
        (("push", "--push-duration", "-0.1"), "-0.1"),
        (("push", "--strategies", "ankle,teleport"), "teleport"),
        (("push", "--push-direction", "0,90"), "max-push"),
        (("stairs", "--planner", "lip"), "LIP baseline"),
    ],
)
def test_bad_input_exits_2_naming_the_value(args, message):
    out = run_cli(*args, "--quiet")
    assert out.returncode == 2
    assert message in out.stderr


def test_viewer_without_display_says_why():
    env = {key: value for key, value in __import__("os").environ.items() if key not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = run_cli("stand", "--viewer", "--quiet", env=env)
    assert out.returncode == 2 and "DISPLAY" in out.stderr


def test_short_stand_run_writes_json(tmp_path):
    path = tmp_path / "stand.json"
    out = run_cli("stand", "--duration", "0.3", "--json", str(path), "--quiet")
    assert out.returncode == 0, out.stderr
    result = json.loads(path.read_text())
    for key in ("scenario", "planner", "fell", "fall_time_s", "fall_reason", "sim_time_s", "wall_time_s",
                "real_time_factor", "wbc_step_ms", "max_foot_slip_m"):
        assert key in result
    assert result["fell"] is False and result["sim_time_s"] == pytest.approx(0.3, abs=2e-3)


def test_config_file_sets_the_run_and_rejects_what_it_cannot_apply(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('scenario = "stand"\nduration_s = 0.2\n[push]\nforce_N = 10.0\ntime_s = 0.05\n')
    path = tmp_path / "out.json"
    out = run_cli("--config", str(config), "--json", str(path), "--quiet")
    assert out.returncode == 0, out.stderr
    result = json.loads(path.read_text())
    assert result["scenario"] == "stand" and result["sim_time_s"] == pytest.approx(0.2, abs=2e-3)
    assert result["push"]["force_N"] == pytest.approx(10.0)
    bad = tmp_path / "bad.toml"
    bad.write_text('[terrain]\nkind = "stairs"\n')
    out = run_cli("--config", str(bad), "--quiet")
    assert out.returncode == 2 and "[terrain]" in out.stderr
    typo = tmp_path / "typo.toml"
    typo.write_text('[push]\nforse_N = 10.0\n')
    out = run_cli("--config", str(typo), "--quiet")
    assert out.returncode == 2 and "forse_N" in out.stderr
