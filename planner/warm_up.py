"""Loading the planner's compiled kernels ahead of the first update.

A process loads each kernel from numba's cache on its first call (about 0.5 s for an NMPC update's kernels), and
a kernel once more for each new combination of its arrays' flags (a read-only array is another signature), which
some configurations give (the CoP region of a double support, the forward pitch-rate bound). A process that
forks workers, as the fork server of :mod:`scenarios.workers` does, calls :func:`load_kernels` once so that every
worker starts with them loaded; a closed loop run in its own process calls :func:`load_kernels_once` with its
NMPC before the loop starts, so that the loop's wall time is the loop's.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .config import NmpcConfig
    from .gait import GaitSchedule

__all__ = ["kernels_loaded", "load_kernels", "load_kernels_once"]

_LOADED = [False]
"""Whether this process (or the process it was forked from) has loaded the kernels."""
_WARM_UP_SOLVERS = ("daqp", "quadprog")
"""The active-set QP back-ends whose kernels are loaded: the closed loop's (DAQP) and its backup (quadprog)."""
_DOUBLE_SUPPORT_FRACTION = 0.5
"""Where in the first double support of the gait the first warm-up update falls [-]."""
_SINGLE_SUPPORT_FRACTION = 0.5
"""Where in the first step's single support the second (warm-started) update falls [-]."""


def kernels_loaded() -> bool:
    """Whether this process, or the process it was forked from, has run :func:`load_kernels` or
    :func:`load_kernels_once`."""
    return _LOADED[0]


def _warm_up(config: NmpcConfig, gait: GaitSchedule, soles: np.ndarray, solvers: Sequence[str]) -> None:
    """Two updates of ``config`` on ``gait`` per solver, from the robot standing on ``soles`` (2, 3) (left,
    right): one in the first step's double support (the trailing foot down) and one, warm-started, in its single
    support."""
    from .nmpc import Nmpc
    from .state import NmpcState

    side = gait.support_side(0)
    support, trailing = (soles[0], soles[1]) if side == "left" else (soles[1], soles[0])
    com_pos = 0.5 * (soles[0] + soles[1]) + np.array([0.0, 0.0, config.com_height])
    start, liftoff = gait.step_start_time(0), gait.liftoff_time(0)
    double_support = start + _DOUBLE_SUPPORT_FRACTION * (liftoff - start)
    single_support = liftoff + _SINGLE_SUPPORT_FRACTION * (gait.step_end_time(0) - liftoff)
    for solver in solvers:
        nmpc = Nmpc(config, gait, solver=solver, backup_solver=None)
        for time, trailing_foot in ((double_support, trailing), (single_support, None)):
            nmpc.update(NmpcState(time=time, com_pos=com_pos, com_vel=np.zeros(3), support_foot_pos=support,
                                  support_side=side, step_index=0, trailing_foot_pos=trailing_foot))
    _LOADED[0] = True


def load_kernels() -> None:
    """Two NMPC updates of the default configuration (a first one and a warm-started one) with each active-set QP
    back-end (DAQP, the closed loop's, and quadprog, its backup), from a state in the middle of a step: the kernels
    of an update are loaded (compiled if the cache lacks them)."""
    from .config import NmpcConfig
    from .gait import GaitSchedule
    from .nmpc import Nmpc
    from .state import NmpcState

    for solver in _WARM_UP_SOLVERS:
        nmpc = Nmpc(NmpcConfig.finite_feet(), GaitSchedule(), solver=solver)
        for time in (0.3, 0.4):
            nmpc.update(NmpcState(time=time, com_pos=np.array([0.0, 0.02, 0.47]), com_vel=np.array([0.1, -0.05, 0.0]),
                                  support_foot_pos=np.array([0.0, 0.0725, 0.0]), support_side="left",
                                  step_index=0))
    _LOADED[0] = True


def load_kernels_once(config: NmpcConfig, gait: GaitSchedule, soles: np.ndarray,
                      solvers: Sequence[str] = _WARM_UP_SOLVERS) -> None:
    """Load the kernels of ``config``'s updates on ``gait`` (the robot standing on ``soles`` (2, 3), left and
    right) with each of ``solvers``, unless this process has loaded kernels already (a worker of the fork server,
    or a process that ran a loop before): the first closed loop of a process then pays the loading before its
    loop, not in its first update. Throw-away NMPCs: nothing of the caller's changes."""
    if not _LOADED[0]:
        _warm_up(config, gait, np.asarray(soles, dtype=float), solvers)
