"""Slack signs of (9) (planner/constraints/limits.py): a slack may only enlarge the CoP region, xi_xl, xi_yl <= 0
<= xi_xu, xi_yu."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig
from planner.constraints import SlackSignConstraint

from planner_testing import walking_state


@pytest.mark.parametrize("slack, enlarging", [(0, -1.0), (1, 1.0), (2, -1.0), (3, 1.0)],
                         ids=["xi_xl", "xi_xu", "xi_yl", "xi_yu"])
def test_a_slack_may_only_enlarge_the_cop_region(slack: int, enlarging: float) -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)
    data = nmpc.build_data(walking_state(cfg, gait))
    fam = next(f for f in nmpc.inequalities if isinstance(f, SlackSignConstraint))
    c, lower, upper = fam.rows(data, np.zeros(nmpc.layout.size))
    for size in (1e-3, 0.5):
        x = np.zeros(nmpc.layout.size)
        x[nmpc.layout.slacks.start + slack] = enlarging * size
        assert np.all((lower <= c @ x) & (c @ x <= upper))
        x[nmpc.layout.slacks.start + slack] = -enlarging * size
        assert not np.all((lower <= c @ x) & (c @ x <= upper))
