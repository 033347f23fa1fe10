"""Double-support reference sources: standing still, lateral CoM sway, body-pitch step, crouch.

Used for the standing, push-recovery (ankle strategy), sway and body-orientation behaviours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controller.contact_schedule import smoothstep
from controller.reference import ControllerReference, FootReference, MeasuredState


@dataclass(frozen=True)
class SwayConfig:
    """Lateral CoM sway.

    Attributes:
        amplitude: CoM y amplitude [m].
        frequency: [Hz].
        ramp_duration: amplitude ramp-in time (smoothstep) [s].
    """

    amplitude: float = 0.03
    frequency: float = 0.5
    ramp_duration: float = 1.0


@dataclass(frozen=True)
class BodyPitchConfig:
    """Upper-body pitch reference.

    Attributes:
        pitch: final pitch [rad] (positive = leaning forward about +y).
        start_time: [s]; ramp_duration: quintic-like (smoothstep) ramp time [s].
    """

    pitch: float = math.radians(5.0)
    start_time: float = 0.5
    ramp_duration: float = 1.0


@dataclass(frozen=True)
class CrouchConfig:
    """Lowering of the CoM height (the passage's height variation, tracked in double support).

    Attributes:
        depth: final CoM lowering [m] (positive = down).
        start_time: [s]; ramp_duration: smoothstep ramp time [s].
    """

    depth: float = 0.04
    start_time: float = 0.5
    ramp_duration: float = 1.0


def _smoothstep_derivatives(x: float, duration: float) -> tuple[float, float, float]:
    """smoothstep value and its first and second time derivatives for x = (t - t0) / duration."""
    if x <= 0.0 or x >= 1.0:
        return (1.0 if x >= 1.0 else 0.0), 0.0, 0.0
    return smoothstep(x), (6 * x - 6 * x * x) / duration, (6 - 12 * x) / duration**2


class StandingReference:
    """Both feet in contact; CoM held at its initial position, optional sway and body pitch.

    Args:
        initial_com: CoM at t = 0 (3,) [m]; initial_soles: (2, 3) sole positions [m].
        sway: lateral sway (None: none); body_pitch: pitch reference (None: upright);
        crouch: CoM lowering (None: none).
    """

    def __init__(
        self,
        initial_com: np.ndarray,
        initial_soles: np.ndarray,
        sway: SwayConfig | None = None,
        body_pitch: BodyPitchConfig | None = None,
        crouch: CrouchConfig | None = None,
    ) -> None:
        self.com0 = np.asarray(initial_com, float).copy()
        self.soles = np.asarray(initial_soles, float).copy()
        self.sway = sway
        self.body_pitch = body_pitch
        self.crouch = crouch
        self._feet = tuple(FootReference(True, 1.0, self.soles[k].copy()) for k in range(2))

    end_time = math.inf
    """Standing is open-ended [s]."""

    def steps_completed(self, t: float) -> int:
        """Standing takes no steps."""
        return 0

    def com_reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired CoM (position, velocity, acceleration) at t."""
        p, v, a = self.com0.copy(), np.zeros(3), np.zeros(3)
        if self.sway is not None:
            s = self.sway
            w = 2.0 * math.pi * s.frequency
            e, de, dde = _smoothstep_derivatives(t / s.ramp_duration, s.ramp_duration)
            sn, cs = math.sin(w * t), math.cos(w * t)
            p[1] += s.amplitude * e * sn
            v[1] = s.amplitude * (de * sn + e * w * cs)
            a[1] = s.amplitude * (dde * sn + 2 * de * w * cs - e * w * w * sn)
        if self.crouch is not None:
            c = self.crouch
            e, de, dde = _smoothstep_derivatives((t - c.start_time) / c.ramp_duration, c.ramp_duration)
            p[2] -= c.depth * e
            v[2], a[2] = -c.depth * de, -c.depth * dde
        return p, v, a

    def rpy_reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired body (roll, pitch, yaw), rates and accelerations at t."""
        rpy, rate, acc = np.zeros(3), np.zeros(3), np.zeros(3)
        if self.body_pitch is not None:
            b = self.body_pitch
            e, de, dde = _smoothstep_derivatives((t - b.start_time) / b.ramp_duration, b.ramp_duration)
            rpy[1], rate[1], acc[1] = b.pitch * e, b.pitch * de, b.pitch * dde
        return rpy, rate, acc

    def reference(self, t: float, measured: MeasuredState) -> ControllerReference:
        p, v, a = self.com_reference(t)
        rpy, rate, acc = self.rpy_reference(t)
        return ControllerReference(t, p, v, a, rpy, rate, acc, self._feet)  # type: ignore[arg-type]
