"""The measured state given to the NMPC at each update (world frame, SI units)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .gait import SIDES

__all__ = ["NmpcState"]


def _vector(name: str, value: object, size: int) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1) if np.ndim(value) else np.array([value], dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"NmpcState.{name} must have shape ({size},), got {np.shape(value)!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"NmpcState.{name} must be finite, got {arr!r}")
    return arr


@dataclass
class NmpcState:
    """Measured state given to :meth:`Nmpc.update` (world frame, SI units).

    Attributes:
        time: current time [s].
        com_pos: (3,) CoM position [m].
        com_vel: (3,) CoM velocity [m/s].
        theta: (2,) body (flywheel) roll and pitch [rad].
        theta_rate: (2,) their rates [rad/s].
        support_foot_pos: (3,) actual location of the current stance foot / support centre [m].
        support_side: 'left' or 'right'.
        step_index: index of the current step of the gait schedule.
        trailing_foot_pos: (3,) position of the foot the current step leaves behind while it is still on the
            ground, i.e. during the double support at the start of the step [m]; None (the paper's model) =
            the CoP region is the single support foot's throughout. When given, the samples of the current
            step's double support get the CoP region spanning both feet (see ``UpdateData.cop_bounds``).
    """

    time: float
    com_pos: np.ndarray
    com_vel: np.ndarray
    theta: np.ndarray = field(default_factory=lambda: np.zeros(2))
    theta_rate: np.ndarray = field(default_factory=lambda: np.zeros(2))
    support_foot_pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    support_side: str = "left"
    step_index: int = 0
    trailing_foot_pos: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.time, (int, float, np.floating)) and math.isfinite(float(self.time))):
            raise ValueError(f"NmpcState.time must be a finite number, got {self.time!r}")
        self.time = float(self.time)
        self.com_pos = _vector("com_pos", self.com_pos, 3)
        self.com_vel = _vector("com_vel", self.com_vel, 3)
        self.theta = _vector("theta", self.theta, 2)
        self.theta_rate = _vector("theta_rate", self.theta_rate, 2)
        self.support_foot_pos = _vector("support_foot_pos", self.support_foot_pos, 3)
        if self.support_side not in SIDES:
            raise ValueError(f"NmpcState.support_side must be 'left' or 'right', got {self.support_side!r}")
        if int(self.step_index) != self.step_index or self.step_index < 0:
            raise ValueError(f"NmpcState.step_index must be an integer >= 0, got {self.step_index!r}")
        self.step_index = int(self.step_index)
        if self.trailing_foot_pos is not None:
            self.trailing_foot_pos = _vector("trailing_foot_pos", self.trailing_foot_pos, 3)
