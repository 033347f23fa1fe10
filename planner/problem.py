"""Decision-vector layout (5) and the per-update problem data shared by cost and constraint terms."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .gait import HorizonSchedule
from .prediction import PredictionMatrices

__all__ = ["DecisionLayout", "UpdateData", "SLACK_NAMES", "BLOCK_NAMES"]

#: Order of the four slacks in the decision vector (sign convention of (9): xl, yl <= 0 <= xu, yu).
SLACK_NAMES: tuple[str, str, str, str] = ("xl", "xu", "yl", "yu")
#: The 8 channel blocks of the termination rule (12).
BLOCK_NAMES: tuple[str, ...] = ("cx", "cy", "cz", "theta_roll", "theta_pitch", "dx", "dy", "dz")


@dataclass(frozen=True)
class DecisionLayout:
    """Index layout of X = [cx_dd (Nh), cy_dd, cz_dd, theta_roll_dd, theta_pitch_dd, dx (Nf), dy, dz, xi (4)]."""

    horizon_steps: int
    num_future_steps: int

    @property
    def size(self) -> int:
        return 5 * self.horizon_steps + 3 * self.num_future_steps + 4

    def acc(self, channel: int) -> slice:
        """Accelerations of channel 0..4 (cx, cy, cz, theta_roll, theta_pitch)."""
        n = self.horizon_steps
        return slice(channel * n, (channel + 1) * n)

    @property
    def all_acc(self) -> slice:
        return slice(0, 5 * self.horizon_steps)

    def step(self, axis: int) -> slice:
        """Future footsteps along axis 0..2 (x, y, z)."""
        base = 5 * self.horizon_steps
        nf = self.num_future_steps
        return slice(base + axis * nf, base + (axis + 1) * nf)

    @property
    def all_steps(self) -> slice:
        base = 5 * self.horizon_steps
        return slice(base, base + 3 * self.num_future_steps)

    @property
    def slacks(self) -> slice:
        base = 5 * self.horizon_steps + 3 * self.num_future_steps
        return slice(base, base + 4)

    def blocks(self) -> tuple[slice, ...]:
        """The 8 blocks of (12)."""
        return tuple(self.acc(c) for c in range(5)) + tuple(self.step(a) for a in range(3))


@dataclass
class UpdateData:
    """Everything one NMPC update needs, expressed relative to the current support foot (``origin``).

    Attributes:
        origin: (3,) world position of the current support foot [m]; all positions below are relative to it.
        x_hat: (5, 2) current [position, velocity] of each channel (rebased).
        schedule: footstep mapping over the horizon (terrain heights already rebased).
        refs: (5, Nh) position references of each channel (rebased).
        step_ref: (Nf, 3) reference footsteps (rebased).
        omega0: LIP natural frequency of the current h_c [1/s].
        support_left: True when the current stance foot is the left foot.
        prev_next_step: (2,) the next footstep (x, y) planned by the previous update for the same step
            (rebased), or None (first update or support switch): the footstep-rate rows are inactive then.
        dcm_bounds: (4,) b_x^min, b_x^max, b_y^min, b_y^max of (11) for the current step [m].
        prediction: the prediction matrices (3).
        warm_steps: (Nf, 3) footsteps of the previous solution shifted to this update (rebased), used by the
            references (8) and the warm start.
        cop_bounds: (4, Nh) per-sample CoP region (x upper, x lower, y upper, y lower) about each sample's support
            foot [m], or None for the constant region of the configuration (single support, the paper).
        warm_iterate: X0, the previous solution shifted to this update (the SQP's first iterate; zero
            accelerations before the first solution), set by the NMPC before the costs are evaluated; None until then.
    """

    origin: np.ndarray
    x_hat: np.ndarray
    schedule: HorizonSchedule
    refs: np.ndarray
    step_ref: np.ndarray
    omega0: float
    support_left: bool
    prev_next_step: np.ndarray | None
    dcm_bounds: np.ndarray
    prediction: PredictionMatrices
    warm_steps: np.ndarray | None = None
    cop_bounds: np.ndarray | None = None
    warm_iterate: np.ndarray | None = None
