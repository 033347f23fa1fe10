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

_loaded = False
"""Whether this process (or the process it was forked from) has loaded the kernels."""
_WARM_UP_SOLVERS = ("daqp", "quadprog")
"""The active-set QP back-ends whose kernels are loaded by default: the closed loop's (DAQP) and its backup
(quadprog)."""
_DEFAULT_SOLES = ((0.0, 0.0725, 0.0), (0.0, -0.0725, 0.0))
"""Left and right soles of the default warm-up [m]: the default gait's 0.145 m step width."""
_DOUBLE_SUPPORT_FRACTION = 0.5
"""Where in the first double support of the gait the first warm-up update falls [-]."""
_SINGLE_SUPPORT_FRACTION = 0.5
"""Where in the first step's single support the second (warm-started) update falls [-]."""


def kernels_loaded() -> bool:
    """Whether this process, or the process it was forked from, has run :func:`load_kernels`."""
    return _loaded


def load_kernels(config: NmpcConfig | None = None, gait: GaitSchedule | None = None,
                 soles: np.ndarray | Sequence[Sequence[float]] = _DEFAULT_SOLES,
                 solvers: Sequence[str] = _WARM_UP_SOLVERS) -> None:
    """Two updates of ``config`` (default: the finite-feet NMPC) on ``gait`` (default: the default gait) with each
    of ``solvers``, from the robot standing on ``soles`` (2, 3) (left, right): one in the first step's double
    support (the trailing foot down) and one, warm-started, in its single support. The kernels of those updates
    are loaded (compiled if the cache lacks them); throw-away NMPCs, so nothing of the caller's changes."""
    global _loaded
    from .config import NmpcConfig
    from .gait import GaitSchedule
    from .nmpc import Nmpc
    from .state import NmpcState

    config = NmpcConfig.finite_feet() if config is None else config
    gait = GaitSchedule() if gait is None else gait
    soles = np.asarray(soles, dtype=float)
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
    _loaded = True


def load_kernels_once(config: NmpcConfig, gait: GaitSchedule, soles: np.ndarray,
                      solvers: Sequence[str] = _WARM_UP_SOLVERS) -> None:
    """:func:`load_kernels` of ``config`` on ``gait``, unless this process has loaded kernels already (a worker of
    the fork server, or a process that ran a loop before): the first closed loop of a process then pays the
    loading before its loop, not in its first update."""
    if not _loaded:
        load_kernels(config, gait, soles, solvers)
