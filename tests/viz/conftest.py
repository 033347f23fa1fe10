"""Real results for the viz tests: a short closed-loop push run and short IPF runs, computed once per session.

The tests import their constants from ``viz_testing`` in this folder.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)

from viz_testing import CLOSED_LOOP_DURATION_S, CLOSED_LOOP_PUSH, IPF_DURATION_S  # noqa: E402


@pytest.fixture(scope="session")
def closed_loop_result():
    from scenarios.experiment import Experiment
    from scenarios.run import run_experiment
    from sim.push import Push

    return run_experiment(Experiment("push", duration_s=CLOSED_LOOP_DURATION_S, push=Push(*CLOSED_LOOP_PUSH)))


@pytest.fixture(scope="session")
def ipf_result():
    from scenarios.ipf import run_ipf_scenario

    return run_ipf_scenario("ipf-stairs-push", duration_s=IPF_DURATION_S)


@pytest.fixture(scope="session")
def point_feet_ipf_result():
    from scenarios.ipf import run_ipf_scenario

    return run_ipf_scenario("ipf-point-feet", duration_s=1.0, hard_cop=False)
