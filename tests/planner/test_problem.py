"""Decision vector (planner/problem.py): the layout of eq. (5) and the 8 blocks of the termination rule (12)."""

from __future__ import annotations

import numpy as np

from planner.problem import BLOCK_NAMES, DecisionLayout


def test_layout_follows_eq5() -> None:
    lay = DecisionLayout(horizon_steps=10, num_future_steps=2)
    assert lay.size == 5 * 10 + 3 * 2 + 4
    # [cx_dd, cy_dd, cz_dd, roll_dd, pitch_dd (N_h each), dx, dy, dz (N_f each), xi_xl, xi_xu, xi_yl, xi_yu]
    index = np.concatenate([np.arange(lay.size)[lay.acc(c)] for c in range(5)]
                           + [np.arange(lay.size)[lay.step(a)] for a in range(3)]
                           + [np.arange(lay.size)[lay.slacks]])
    np.testing.assert_array_equal(index, np.arange(lay.size))
    assert (lay.all_acc.start, lay.all_acc.stop, lay.all_steps.stop) == (0, 50, 56)
    blocks = lay.blocks()
    assert len(blocks) == len(BLOCK_NAMES) == 8
    assert blocks[3] == lay.acc(3) and blocks[7] == lay.step(2)
