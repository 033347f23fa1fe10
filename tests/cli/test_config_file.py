"""The --config TOML file: what it accepts, what it refuses by name, and the example files."""

from __future__ import annotations

from pathlib import Path

import pytest

from cli.config_file import load_scenario_config, parse_scenario_config
from planner import Strategies
from scenarios.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
VALID = """
scenario = "step-in-place"
duration_s = 6
seed = 3
feet = "finite"
planner = "lip"

[gait]
step_period_s = 0.8
step_length_m = 0.1

[push]
force_N = 150.0
direction_deg = 90.0
time_s = 2.4
duration_s = 0.1

[strategies]
hip = false

[weights]
preset = "finite-feet"

[solvers]
whole_body = "proxqp"
"""


def _write(tmp_path, text: str):
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


def test_valid_config_is_loaded(tmp_path):
    config = load_scenario_config(_write(tmp_path, VALID))
    assert config.scenario == "step-in-place" and config.planner == "lip"
    assert config.duration_s == 6.0 and isinstance(config.duration_s, float)
    assert (config.gait.step_period_s, config.gait.step_length_m) == (0.8, 0.1)
    assert config.push.direction_deg == 90.0
    assert config.strategies.hip is False and config.strategies.names(Strategies()) == "ankle,step,height"
    assert config.strategies.names(Strategies(timing=True)) == "ankle,step,height,timing"
    assert config.weights.preset == "finite-feet"
    assert (config.solvers.nmpc, config.solvers.whole_body) == (None, "proxqp")
    assert config.to_dict()["solvers"] == {"whole_body": "proxqp"}
    assert parse_scenario_config({"strategies": {"hip": False}}).strategies.names(Strategies()) == "ankle,step,height"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[gait]\nstep_perod_s = 0.8\n", r"unknown config key 'gait\.step_perod_s'.*step_period_s"),
        ("[gait]\nn_steps = 6\n", r"unknown config key 'gait\.n_steps'"),
        ("[gait]\nstep_width_m = 0.2\n", r"unknown config key 'gait\.step_width_m'"),
        ("[terrain]\nkind = 'stairs'\n", r"unknown config key 'terrain'"),
        ("[wind]\nspeed = 3.0\n", r"unknown config key 'wind'.*\[gait\]"),
        ("colour = 'red'\n", r"unknown config key 'colour'"),
        ("[push]\nforce_N = 'strong'\n", r"'push\.force_N' must be a number \(float\) \[N\], got str"),
        ("[strategies]\nhip = 1\n", r"'strategies\.hip' must be a boolean"),
        ("[strategies]\nstepping = true\n", r"unknown config key 'strategies\.stepping'"),
        ("seed = true\n", r"'seed' must be an integer, got bool"),
        ("gait = 3\n", r"'gait' must be a table"),
        ("[push]\nforce_N = -1.0\n", r"'push\.force_N' must be >= 0"),
        ("planner = 'rrt'\n", r"'planner' must be one of"),
        ("scenario = 'moonwalk'\n", r"'scenario' must be one of"),
        ("this is not toml", r"not valid TOML"),
        ("[solvers]\nnmpc = 'osqp'\n", r"'solvers\.nmpc' must be one of 'proxqp', 'quadprog', 'daqp', got 'osqp'"),
        ("[solvers]\nwhole_body = 'quadprog'\n", r"'solvers\.whole_body' must be one of 'daqp', 'proxqp'"),
        ("[solvers]\nwbc = 'daqp'\n", r"unknown config key 'solvers\.wbc'.*nmpc, whole_body"),
    ],
)
def test_bad_config_is_rejected_by_name(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario_config(_write(tmp_path, text))


def test_missing_config_file(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_scenario_config(tmp_path / "nope.toml")


@pytest.mark.parametrize("path", sorted((ROOT / "configs").glob("*.toml")), ids=lambda p: p.name)
def test_example_config_files_load(path):
    config = load_scenario_config(path)
    assert config.scenario is not None
