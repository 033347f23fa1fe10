"""Equalities: footstep heights on the terrain, the strategy switches (footsteps, CoM height or body angles
held) and the hard-CoP mode (slacks zero)."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from ..config import NmpcConfig
from ..prediction import PredictionMatrices
from ..problem import DecisionLayout, UpdateData
from .base import ConstraintFamily, Rows

__all__ = [
    "TerrainHeightEquality",
    "FixedFootstepEquality",
    "FixedHeightEquality",
    "FixedBodyAngleEquality",
    "HardCopEquality",
]


class _SelectionEquality(ConstraintFamily):
    kind = "equality"

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        self._c = self._zeros()
        self._fill(self._c)
        self._c.setflags(write=False)

    def _fill(self, c: np.ndarray) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    @abstractmethod
    def target(self, data: UpdateData) -> np.ndarray:
        """Right-hand side b."""

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        b = self.target(data)
        return self._c, b, b


class TerrainHeightEquality(_SelectionEquality):
    """d_z of every future step equals its terrain height."""

    @property
    def num_rows(self) -> int:
        return self.layout.num_future_steps

    def _fill(self, c: np.ndarray) -> None:
        c[:, self.layout.step(2)] = np.eye(self.layout.num_future_steps)

    def target(self, data: UpdateData) -> np.ndarray:
        return data.schedule.future_terrain


class FixedFootstepEquality(_SelectionEquality):
    """Stepping strategy off: footsteps (x, y) equal the reference."""

    @property
    def num_rows(self) -> int:
        return 2 * self.layout.num_future_steps

    def _fill(self, c: np.ndarray) -> None:
        nf = self.layout.num_future_steps
        c[:nf, self.layout.step(0)] = np.eye(nf)
        c[nf:, self.layout.step(1)] = np.eye(nf)

    def target(self, data: UpdateData) -> np.ndarray:
        return np.concatenate([data.step_ref[:, 0], data.step_ref[:, 1]])


class _HeldChannelEquality(_SelectionEquality):
    """A switched-off channel follows its reference with fixed second-order dynamics instead of being optimised.

    For every interval i the acceleration is set by the state at its start (PD towards the reference):
    x_dd_i = -w^2 (x_{i-1} - x_ref_{i-1}) - 2 w x_dot_{i-1}, with w = ``config.held_channel_frequency``.
    Linear in the decision vector and always feasible, also when the measured state is off the reference
    (holding the channel exactly at its reference from a moving state is not).
    """

    channels: tuple[int, ...] = ()

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        n = layout.horizon_steps
        w = config.held_channel_frequency
        self._kp, self._kd = w * w, 2.0 * w
        # state at the start of each interval: row 0 is the current state, row i the prediction of sample i
        self._prev_pu = np.vstack([np.zeros((1, n)), prediction.ppu[:-1]])
        self._prev_vu = np.vstack([np.zeros((1, n)), prediction.pvu[:-1]])
        self._prev_ps = np.vstack([[1.0, 0.0], prediction.pps[:-1]])
        self._prev_vs = np.vstack([[0.0, 1.0], prediction.pvs[:-1]])
        super().__init__(layout, prediction, config)

    @property
    def num_rows(self) -> int:
        return len(self.channels) * self.layout.horizon_steps

    def _fill(self, c: np.ndarray) -> None:
        n = self.layout.horizon_steps
        block = np.eye(n) + self._kp * self._prev_pu + self._kd * self._prev_vu
        for row, channel in enumerate(self.channels):
            c[row * n : (row + 1) * n, self.layout.acc(channel)] = block

    def _reference(self, data: UpdateData, channel: int) -> np.ndarray:
        return np.zeros(self.layout.horizon_steps)

    def target(self, data: UpdateData) -> np.ndarray:
        parts = []
        for channel in self.channels:
            reference = self._reference(data, channel)
            reference_prev = np.concatenate([[reference[0]], reference[:-1]])
            state = data.x_hat[channel]
            parts.append(-self._kp * (self._prev_ps.dot(state) - reference_prev) - self._kd * self._prev_vs.dot(state))
        return np.concatenate(parts)


class FixedHeightEquality(_HeldChannelEquality):
    """Height strategy off: the CoM height follows its reference (6) with fixed dynamics (no height variation)."""

    channels = (2,)

    def _reference(self, data: UpdateData, channel: int) -> np.ndarray:
        return data.refs[2]


class FixedBodyAngleEquality(_HeldChannelEquality):
    """Hip strategy off: body roll and pitch return to zero with fixed dynamics (no upper-body rotation)."""

    channels = (3, 4)


class FixedBodyRollEquality(_HeldChannelEquality):
    """Hip strategy on without its roll (``NmpcConfig.roll_flywheel`` False): the body roll returns to zero with
    fixed dynamics, the pitch stays a flywheel."""

    channels = (3,)


class HardCopEquality(_SelectionEquality):
    """Hard CoP constraints: the four slacks are zero."""

    @property
    def num_rows(self) -> int:
        return 4

    def _fill(self, c: np.ndarray) -> None:
        c[np.arange(4), np.arange(self.layout.slacks.start, self.layout.slacks.stop)] = 1.0

    def target(self, data: UpdateData) -> np.ndarray:
        return np.zeros(4)
