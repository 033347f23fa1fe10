"""Constant row matrices (planner/constraints/): the QP assembler copies a family's matrix once for good when it
is constant, so that matrix must be the same read-only array at every call (a caller writing into it would
change the rows of every later QP without the assembler noticing)."""

from __future__ import annotations

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, Strategies
from planner.constraints import build_constraint_families

from planner_testing import walking_state


def test_constant_row_matrices_are_shared_and_read_only() -> None:
    # every family: the strategy switches and the hard-CoP mode add the equalities
    cfg = NmpcConfig.finite_feet(strategies=Strategies(step=False, height=False, hip=False), hard_cop=True)
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)
    data = nmpc.build_data(walking_state(cfg, gait, time=0.2))
    families = build_constraint_families(nmpc.layout, nmpc.prediction, cfg)
    x0 = np.zeros(nmpc.layout.size)
    constant = [fam for fam in families if fam.constant_matrix]
    assert len(constant) == 12  # all but the CoP and DCM-offset rows
    for fam in constant:
        matrix = fam.rows(data, x0)[0]
        assert matrix is fam.rows(data, x0)[0] is fam.rows_matrix(), type(fam).__name__
        assert matrix.any(), type(fam).__name__
        with pytest.raises(ValueError, match="read-only"):
            matrix[0, 0] = 1.0
    for fam in families:
        if not fam.constant_matrix:
            with pytest.raises(ValueError, match="no constant row matrix"):
                fam.rows_matrix()
