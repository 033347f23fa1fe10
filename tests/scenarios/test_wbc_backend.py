"""The whole-body QP's back-end (``SolverConfig.backend``) is the one the closed loop runs and the run JSON names."""

from __future__ import annotations

import numpy as np
import pytest

from controller.config import SolverConfig, WbcConfig
from controller.standing_reference import StandingReference
from scenarios import Experiment, run_experiment

from loop_testing import run_source

DURATION_S = 0.3


def _stand(backend: str):
    run, _ = run_source(lambda initial: StandingReference(initial.com, initial.soles), DURATION_S,
                        wbc=WbcConfig(solver=SolverConfig(backend=backend)))
    return run


def test_each_backend_runs_the_loop_and_is_reported() -> None:
    runs = {backend: _stand(backend) for backend in ("daqp", "proxqp")}
    for backend, run in runs.items():
        assert run.wbc_qp_backend == backend and run.solver.qp_failures == 0 and not run.fell
    # the same QPs solved by another solver: the same stance to the solvers' tolerances, not bit for bit
    daqp, proxqp = runs["daqp"].com_final, runs["proxqp"].com_final
    assert not np.array_equal(daqp, proxqp)
    np.testing.assert_allclose(daqp, proxqp, atol=1e-4)


def test_the_run_json_names_the_backend() -> None:
    result = run_experiment(Experiment("push", record_series=False, duration_s=DURATION_S, push=None))
    assert result.to_json(include_series=False)["wbc_qp_backend"] == "daqp"


def test_an_unknown_backend_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="SolverConfig.backend must be one of daqp, proxqp, got 'osqp'"):
        SolverConfig(backend="osqp")
