"""Warm start of the SQP: the previous update's solution, shifted to the current update.

The accelerations are shifted by the samples elapsed since the previous update (the last one repeated), the
slacks are kept, and the footsteps are kept in world coordinates: at a support switch (m steps later) the
previous footstep m becomes the first one, and the steps beyond the previous plan start at their references.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .jit import kernel
from .problem import DecisionLayout, UpdateData

__all__ = ["PreviousSolution", "WarmStart"]


@kernel
def _iterate(horizon_steps, acc, shift, slacks, warm_steps, future_terrain):  # pragma: no cover - compiled
    """X0 (5): the accelerations (5, N_h) shifted by ``shift`` samples (the last one repeated), the footsteps
    ``warm_steps`` (N_f, 3) with their heights on the terrain, the slacks; zero accelerations and slacks where
    ``acc`` and ``slacks`` are empty (no previous solution)."""
    n, nf = horizon_steps, warm_steps.shape[0]
    x = np.zeros(5 * n + 3 * nf + 4)
    if acc.shape[1]:
        for c in range(5):
            for i in range(n):
                x[c * n + i] = acc[c, min(i + shift, n - 1)]
    for k in range(nf):
        x[5 * n + k] = warm_steps[k, 0]
        x[5 * n + nf + k] = warm_steps[k, 1]
        x[5 * n + 2 * nf + k] = future_terrain[k]
    for j in range(slacks.size):
        x[5 * n + 3 * nf + j] = slacks[j]
    return x


@dataclass
class PreviousSolution:
    """What the warm start keeps of the previous update.

    Attributes:
        time: time of the update [s].
        step_index: its step index.
        acc: (5, N_h) accelerations of the five channels [m/s^2, rad/s^2].
        steps_world: (N_f, 3) planned footsteps in the world frame [m].
        slacks: (4,) CoP slacks [m].
    """

    time: float
    step_index: int
    acc: np.ndarray
    steps_world: np.ndarray
    slacks: np.ndarray


class WarmStart:
    """Remembers the last solution and gives the shifted footsteps and the initial iterate X0 of an update."""

    def __init__(self, layout: DecisionLayout, dt: float) -> None:
        self.layout = layout
        self.dt = dt
        #: the previous update's solution, None before the first update or after :meth:`reset`
        self.previous: PreviousSolution | None = None
        self._no_acc = np.zeros((5, 0))  # the first iterate: zero accelerations and slacks
        self._no_slacks = np.zeros(0)

    def reset(self) -> None:
        """Forget the previous solution."""
        self.previous = None

    def remember(self, time: float, step_index: int, x: np.ndarray, steps_world: np.ndarray) -> None:
        """Keep the solution X (re-based) of the update at ``time`` and its world-frame footsteps (N_f, 3)."""
        lay = self.layout
        self.previous = PreviousSolution(
            time=time,
            step_index=step_index,
            acc=x[lay.all_acc].reshape(5, lay.horizon_steps).copy(),
            steps_world=steps_world.copy(),
            slacks=x[lay.slacks].copy(),
        )

    def shifted_steps(self, step_index: int, origin: np.ndarray, step_ref: np.ndarray) -> np.ndarray:
        """(N_f, 3) previous footsteps re-based on ``origin`` and shifted to ``step_index``; references elsewhere."""
        nf = self.layout.num_future_steps
        prev = self.previous
        if prev is None:
            return step_ref.copy()
        m = step_index - prev.step_index
        if m < 0 or m >= nf:
            return step_ref.copy()
        steps = step_ref.copy()
        steps[: nf - m] = prev.steps_world[m:] - origin
        return steps

    def previous_next_step(self, step_index: int, origin: np.ndarray) -> np.ndarray | None:
        """(2,) next footstep (x, y) of the previous plan re-based on ``origin`` when it was planned for the same
        step, None otherwise (first update or support switch: the footstep-rate rows are then inactive)."""
        prev = self.previous
        if prev is None or prev.step_index != step_index:
            return None
        return prev.steps_world[0, :2] - origin[:2]

    def initial_iterate(self, time: float, data: UpdateData) -> np.ndarray:
        """X0: previous accelerations shifted to ``time``, previous slacks, the footsteps of ``data.warm_steps``
        on the terrain (zeros for the accelerations and slacks without a previous solution)."""
        lay = self.layout
        prev = self.previous
        if prev is None:
            acc, shift, slacks = self._no_acc, 0, self._no_slacks
        else:
            acc, slacks = prev.acc, prev.slacks
            shift = min(max(int(round((time - prev.time) / self.dt)), 0), lay.horizon_steps)
        return _iterate(lay.horizon_steps, acc, shift, slacks, data.warm_steps, data.schedule.future_terrain)
