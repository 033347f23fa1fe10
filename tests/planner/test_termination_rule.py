"""Names from the configuration are compared by value (planner/sqp.py, planner/nmpc.py): a name read from a
configuration file is a string built at run time, not the interned literal."""

from __future__ import annotations

import tomllib
from dataclasses import replace

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig


@pytest.mark.parametrize("rule, expected", [("max_block", 5.0), ("min_block", 0.2), ("fixed_count", 0.2)])
def test_termination_rule_read_from_a_config_file(rule: str, expected: float) -> None:
    """The value of (12) under each rule; 'fixed_count' reports the paper's (min over the blocks)."""
    read = tomllib.loads(f'sqp_termination = "{rule}"')["sqp_termination"]
    nmpc = Nmpc(NmpcConfig.finite_feet(sqp_termination=read), GaitSchedule())
    lay = nmpc.layout
    dx = np.zeros(lay.size)
    for i, blk in enumerate(lay.blocks()):
        dx[blk] = 0.1 * (i + 1)
    dx[lay.acc(0).start] = -5.0  # block cx: max |dx| 5; block cy: 0.2, the smallest block maximum
    dx[lay.step(2)] = 0.0  # d_z is fixed by the terrain equality: never counted
    assert nmpc.termination_value(dx) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("backup, expected", [("proxqp", None), ("quadprog", "quadprog")])
def test_backup_solver_named_in_a_config_file(backup: str, expected: str | None) -> None:
    """The configured backup solver is dropped when it is the primary one, also when its name was read from a file."""
    read = tomllib.loads(f'backup_solver = "{backup}"')["backup_solver"]
    cfg = NmpcConfig.finite_feet()
    nmpc = Nmpc(cfg.with_(qp=replace(cfg.qp, backup_solver=read)), GaitSchedule(), solver="proxqp")
    assert (None if nmpc.backup_solver is None else nmpc.backup_solver.name) == expected


@pytest.mark.parametrize("rule, iterations", [("fixed_count", 4), ("min_block", 1)])
def test_fixed_count_runs_every_iteration_whatever_the_termination_value(rule: str, iterations: int) -> None:
    """With a huge epsilon (12) holds after the first QP: only 'fixed_count' goes on to N_s (Table I's timing)."""
    from planner_testing import walking_state

    config = NmpcConfig.finite_feet(sqp_termination=rule, sqp_max_iterations=4, sqp_epsilon=1e9)
    gait = GaitSchedule()
    plan = Nmpc(config, gait).update(walking_state(config, gait, time=0.3))
    assert plan.stats.iterations == iterations
    assert plan.stats.epsilon <= 1e9  # the value of (12) is still reported


def test_an_unknown_termination_rule_is_refused_naming_it() -> None:
    with pytest.raises(ValueError, match="sqp_termination"):
        NmpcConfig.finite_feet(sqp_termination="fixed")
