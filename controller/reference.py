"""Per-tick reference fed to the whole-body controller by a reference source (LIP or NMPC).

The closed loop calls ``source.reference(t, measured)`` every controller tick and passes the
result to :class:`controller.locomotion.LocomotionController`. The per-tick records (here and
:class:`~controller.wbc.WbcCommand`, :class:`~controller.wbc.WbcOutput`) are values: each tick makes new ones
and no layer changes one it was handed. They are slotted dataclasses rather than frozen ones, because a frozen
dataclass sets each field through ``object.__setattr__``: 1.2-2.9 us a record against 0.3 us, some 10 us of a
1 kHz tick over its five records (docs/speed.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

LEFT, RIGHT = 0, 1
"""Foot indices used throughout the controller."""
ALL_AXES: tuple[bool, bool, bool] = (True, True, True)
"""Every axis (x, y, z) of a planned angular momentum handed to the whole-body QP."""


@dataclass(slots=True)
class FootReference:
    """Contact state and swing target of one foot.

    Attributes:
        in_contact: the sole is a stance contact (no-acceleration constraint active).
        load: allowed share of the normal force in [0, 1] (ramps during double support) [-].
        target_position: landing position of the sole site (world) for the current/next swing [m].
        target_yaw: landing yaw of the sole [rad].
        liftoff_time: start of the current/next swing [s].
        touchdown_time: scheduled end of the current/next swing [s].
    """

    in_contact: bool
    load: float
    target_position: np.ndarray
    target_yaw: float = 0.0
    liftoff_time: float = float("inf")
    touchdown_time: float = float("inf")


@dataclass(slots=True)
class ControllerReference:
    """Everything the whole-body controller tracks at one tick (world frame, SI units).

    Attributes:
        time: reference time [s].
        com_position, com_velocity, com_acceleration: desired CoM [m, m/s, m/s^2].
        body_rpy: desired upper-body roll, pitch, yaw [rad] (yaw is held).
        body_rpy_rate: their rates [rad/s]; body_rpy_acceleration: [rad/s^2].
        feet: (left, right) foot references.
        angular_momentum_rate: feed-forward centroidal angular momentum rate [N m] (from the planner).
        angular_momentum: planned centroidal angular momentum about the CoM, world axes [N m s]: the IPF
            flywheel's (I_x theta_r_dot, I_y theta_p_dot, 0) of the NMPC with the hip strategy; None when the
            source plans none (the whole-body QP then has no angular-momentum task).
        angular_momentum_axes: the axes (x, y, z) of ``angular_momentum`` handed to the whole-body QP's
            angular-momentum task; an axis not handed over reads zero and has no row this tick.
    """

    time: float
    com_position: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    body_rpy: np.ndarray
    body_rpy_rate: np.ndarray
    body_rpy_acceleration: np.ndarray
    feet: tuple[FootReference, FootReference]
    angular_momentum_rate: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_momentum: np.ndarray | None = None
    angular_momentum_axes: tuple[bool, bool, bool] = ALL_AXES


@dataclass(slots=True)
class MeasuredState:
    """What a reference source may read from the robot each tick (ground truth for now).

    Attributes:
        time: simulation time [s].
        com_position, com_velocity: measured CoM [m, m/s].
        sole_positions: (2, 3) sole site positions [m].
        normal_forces: (2,) measured normal contact force per foot [N].
        base_rpy: measured pelvis roll, pitch, yaw [rad].
        base_angular_velocity: pelvis angular velocity, world axes [rad/s].
        angular_momentum: centroidal angular momentum, world axes [N m s].
        body_rpy: roll, pitch, yaw of the body that realises the body-angle reference (the torso when the
            controller rotates the upper body through the waist) [rad]; None = the pelvis (``base_rpy``).
    """

    time: float
    com_position: np.ndarray
    com_velocity: np.ndarray
    sole_positions: np.ndarray
    normal_forces: np.ndarray
    base_rpy: np.ndarray
    base_angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_momentum: np.ndarray = field(default_factory=lambda: np.zeros(3))
    body_rpy: np.ndarray | None = None

    @property
    def realising_body_rpy(self) -> np.ndarray:
        """Roll, pitch, yaw of the body that realises the body-angle reference: ``body_rpy``, or the pelvis's
        ``base_rpy`` when that is None [rad]."""
        return self.body_rpy if self.body_rpy is not None else self.base_rpy


class ReferenceSource(Protocol):
    """Anything that produces a :class:`ControllerReference` per tick (LIP stepping, NMPC, standing...).

    Attributes:
        end_time: scheduled end of the reference [s] (the last step's double support done; ``inf`` when the
            reference is open-ended, like standing).
    """

    end_time: float

    def reference(self, t: float, measured: MeasuredState) -> ControllerReference:
        """Reference at time t [s] (called once per tick, in increasing time)."""
        ...

    def steps_completed(self, t: float) -> int:
        """Number of steps whose scheduled touch-down is at or before ``t`` [s]."""
        ...


def scheduled_touchdowns(touchdown_times: "list[float] | tuple[float, ...]", t: float) -> int:
    """Steps of a schedule whose scheduled touch-down time is at or before ``t`` [s]."""
    return sum(1 for touchdown in touchdown_times if touchdown <= t)
