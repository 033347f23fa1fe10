"""Loading the planner's compiled kernels ahead of the first update.

A process loads each kernel from numba's cache on its first call (about 0.5 s for an NMPC update's kernels). A
process that forks workers, as the fork server of :mod:`scenarios.workers` does, calls :func:`load_kernels` once
so that every worker starts with them loaded.
"""

from __future__ import annotations

import numpy as np

__all__ = ["load_kernels"]


def load_kernels() -> None:
    """Two NMPC updates of the default configuration (a first one and a warm-started one) with each active-set QP
    back-end (DAQP, the closed loop's, and quadprog, its backup), from a state in the middle of a step: the kernels
    of an update are loaded (compiled if the cache lacks them)."""
    from .config import NmpcConfig
    from .gait import GaitSchedule
    from .nmpc import Nmpc
    from .state import NmpcState

    for solver in ("daqp", "quadprog"):
        nmpc = Nmpc(NmpcConfig.finite_feet(), GaitSchedule(), solver=solver)
        for time in (0.3, 0.4):
            nmpc.update(NmpcState(time=time, com_pos=np.array([0.0, 0.02, 0.47]), com_vel=np.array([0.1, -0.05, 0.0]),
                                  support_foot_pos=np.array([0.0, 0.0725, 0.0]), support_side="left",
                                  step_index=0))
