"""How much push a flywheel can buy: the hip strategy's ceiling in the IPF model.

With the CoP held at the sole's edge p (the ankle strategy saturated), the flywheel's torque I theta_ddot moves the
CMP by r = I theta_ddot / (m g) (eq. 1, flat CoM), and the DCM xi = c + c_dot / omega obeys

    xi_dot = omega (xi - p) - omega r + F / (m omega)            (F: the push, omega^2 = g / h)

The robot stays capturable while xi(0) - p + int_0^inf e^{-omega t} (F / (m omega) - omega r) dt <= 0. A push of
force F over T adds F (1 - e^{-omega T}) / (m omega^2) to that integral; the flywheel, starting upright at rest
``latency`` after the push starts, removes at most

    B = (tau / (m g)) e^{-omega latency} (1 - e^{-omega t_1})^2,   t_1 = sqrt(I theta_max / tau),

reached by leaning at full torque tau for t_1, braking for t_1 and holding theta_max (the reach-and-hold path
bounds every path with |theta_ddot| <= tau / I and theta <= theta_max pointwise, and the weights e^{-omega t} are
positive). So the flywheel adds at most Delta F = B m omega^2 / (1 - e^{-omega T}) to the largest push. With
unlimited torque B tends to I theta_max / (m h), the flywheel held at its bound from the push on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.config import NmpcConfig


@dataclass(frozen=True)
class Flywheel1D:
    """One axis of an IPF flywheel as far as a push is concerned.

    Attributes:
        inertia: rotational inertia I [kg m^2].
        angle_max: the bound the push makes it lean to, from upright [rad] (> 0).
        torque: largest torque |I theta_ddot| [N m] (> 0).
    """

    inertia: float
    angle_max: float
    torque: float

    def __post_init__(self) -> None:
        for name in ("inertia", "angle_max", "torque"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"Flywheel1D.{name} must be finite and > 0, got {value!r}")

    @property
    def reach_half_time_s(self) -> float:
        """t_1: the time at full torque, then as long braking, to reach the bound at rest [s]."""
        return math.sqrt(self.inertia * self.angle_max / self.torque)


@dataclass(frozen=True)
class FlywheelPushBound:
    """The most a flywheel adds to a push recovery with the CoP at the sole's edge (module docstring).

    Attributes:
        dcm_gain_m: B, the largest DCM offset the flywheel cancels [m].
        held_dcm_gain_m: I theta_max / (m h), the same with unlimited torque and no latency [m].
        push_force_N: Delta F, the push of the given duration it cancels [N].
        reach_time_s: 2 t_1, the time from upright to the bound [s].
    """

    dcm_gain_m: float
    held_dcm_gain_m: float
    push_force_N: float
    reach_time_s: float


def reach_and_hold_angle(t: np.ndarray, flywheel: Flywheel1D) -> np.ndarray:
    """theta*(t) of the fastest lean to the bound (full torque for t_1, braking for t_1, held), t >= 0 [rad]."""
    t = np.asarray(t, dtype=float)
    t_1 = flywheel.reach_half_time_s
    acceleration = flywheel.torque / flywheel.inertia
    rising = 0.5 * acceleration * t**2
    braking = flywheel.angle_max - 0.5 * acceleration * (2.0 * t_1 - t) ** 2
    return np.where(t <= t_1, rising, np.where(t <= 2.0 * t_1, braking, flywheel.angle_max))


def flywheel_push_bound(flywheel: Flywheel1D, mass: float, com_height: float, gravity: float,
                        push_duration_s: float, latency_s: float = 0.0) -> FlywheelPushBound:
    """The ceiling of the hip strategy for one axis and push direction (module docstring).

    Args:
        flywheel: the axis's inertia, bound in the push's favour and torque.
        mass: robot mass m [kg].
        com_height: pendulum height h [m].
        gravity: g [m/s^2].
        push_duration_s: push length T [s].
        latency_s: time from the push's start to the flywheel's first torque [s] (>= 0).
    """
    for name, value in (("mass", mass), ("com_height", com_height), ("gravity", gravity),
                        ("push_duration_s", push_duration_s)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    if not (math.isfinite(latency_s) and latency_s >= 0.0):
        raise ValueError(f"latency_s must be finite and >= 0, got {latency_s!r} s")
    omega = math.sqrt(gravity / com_height)
    t_1 = flywheel.reach_half_time_s
    gain = flywheel.torque / (mass * gravity) * math.exp(-omega * latency_s) * (1.0 - math.exp(-omega * t_1)) ** 2
    push_force = gain * mass * omega**2 / (1.0 - math.exp(-omega * push_duration_s))
    held = flywheel.inertia * flywheel.angle_max / (mass * com_height)
    return FlywheelPushBound(gain, held, push_force, 2.0 * t_1)


def lean_flywheel(nmpc: NmpcConfig, direction_deg: float) -> Flywheel1D:
    """The axis of ``nmpc``'s flywheel that a push towards ``direction_deg`` (0, 90, 180 or 270 deg) makes it
    lean, with its bounds in the push's favour: the upper body leans the way it is pushed (pitch forward for
    0 deg, roll towards +y, a negative roll, for 90 deg). The roll's bounds are given on the left foot and
    mirrored on the right one, so a lateral lean takes the larger of the two sides' (either stance foot)."""
    limits = nmpc.limits
    if direction_deg in (0.0, 180.0):
        forward = direction_deg == 0.0
        angle = limits.pitch_range[1] if forward else -limits.pitch_range[0]
        torque = limits.pitch_torque_range[1] if forward else -limits.pitch_torque_range[0]
        return Flywheel1D(nmpc.inertia_y, angle, torque)
    if direction_deg in (90.0, 270.0):
        (low, high), (torque_low, torque_high) = limits.roll_range, limits.roll_torque_range
        return Flywheel1D(nmpc.inertia_x, max(-low, high), max(-torque_low, torque_high))
    raise ValueError(f"a flywheel ceiling is defined for pushes at 0, 90, 180 or 270 deg, got {direction_deg!r}")


__all__ = ["Flywheel1D", "FlywheelPushBound", "flywheel_push_bound", "lean_flywheel", "reach_and_hold_angle"]
