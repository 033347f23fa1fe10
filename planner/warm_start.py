"""Warm start of the SQP: the previous update's solution, shifted to the current update.

The accelerations are shifted by the samples elapsed since the previous update (the last one repeated), the
slacks are kept, and the footsteps are kept in world coordinates: at a support switch (m steps later) the
previous footstep m becomes the first one, and the steps beyond the previous plan start at their references.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .problem import DecisionLayout, UpdateData

__all__ = ["PreviousSolution", "WarmStart"]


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
        n = lay.horizon_steps
        x = np.zeros(lay.size)
        prev = self.previous
        if prev is not None:
            shift = int(round((time - prev.time) / self.dt))
            shift = min(max(shift, 0), n)
            acc = prev.acc
            if shift:
                acc = np.concatenate([acc[:, shift:], np.repeat(acc[:, -1:], shift, axis=1)], axis=1)
            x[lay.all_acc] = acc.ravel()
            x[lay.slacks] = prev.slacks
        steps = data.warm_steps.copy()
        steps[:, 2] = data.schedule.future_terrain
        x[lay.all_steps] = steps.T.ravel()
        return x
