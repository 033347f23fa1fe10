"""Swing-foot trajectories: quintic segments, smooth re-targeting mid-swing.

Horizontal motion: one quintic from the lift-off state to the landing point with zero velocity and
acceleration at the touch-down time. Vertical motion: a rise quintic to the apex (lift height above
the higher of the lift-off and landing heights) at mid-swing, then a descent quintic to the landing
height with zero velocity and acceleration at touch-down. When a new landing point or touch-down time
arrives (the NMPC moves footsteps at 10 Hz), the active segments are re-planned from the current
desired position, velocity and acceleration, so the reference stays C2 (no jumps in p, v or a). When the
touch-down time itself moves (step-timing adaptation) before the apex, the rise keeps at least half of the time
left, so a swing shortened near its apex does not demand a sudden climb.
Changes arriving within ``SwingConfig.retarget_lock_time`` of the touch-down are ignored (a re-plan
over a few milliseconds would demand huge accelerations).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.config import SwingConfig
from controller.jit import kernel

_MIN_SEGMENT_DURATION = 1.0e-3
"""Shortest segment re-planned [s]; closer to its end a segment is left as it is."""
_RETARGET_TOLERANCE = 5.0e-4
"""Landing-point change below which no re-planning happens [m] (a filtered target moves a little
every tick; re-planning only when it has moved this much keeps the cost down)."""


@dataclass(frozen=True)
class QuinticSegment:
    """Quintic polynomial p(t) on [t0, t1] for each column (axis), with p, v, a given at both ends."""

    t0: float
    t1: float
    coefficients: np.ndarray  # (6, n_axes), in powers of tau = t - t0

    @classmethod
    def from_boundary(
        cls,
        t0: float,
        t1: float,
        p0: np.ndarray,
        v0: np.ndarray,
        a0: np.ndarray,
        p1: np.ndarray,
        v1: np.ndarray,
        a1: np.ndarray,
    ) -> "QuinticSegment":
        """Segment matching (p, v, a) at t0 and t1 [m, m/s, m/s^2]."""
        T = max(t1 - t0, _MIN_SEGMENT_DURATION)
        boundary = np.array((p0, v0, a0, p1, v1, a1), dtype=float).reshape(6, -1)  # rows p0 v0 a0 p1 v1 a1
        # c0 = p0, c1 = v0, c2 = a0 / 2; the end conditions give c3..c5 from the end-state defects
        # dp = p1 - (p0 + v0 T + a0 T^2 / 2), dv = v1 - (v0 + a0 T), da = a1 - a0:
        # c3 = (10 dp - 4 dv T + da T^2 / 2) / T^3, c4 = (-15 dp + 7 dv T - da T^2) / T^4,
        # c5 = (6 dp - 3 dv T + da T^2 / 2) / T^5
        t2, t3 = T * T, T * T * T
        defects = np.array([[-1.0, -T, -0.5 * t2, 1.0, 0.0, 0.0],
                            [0.0, -1.0, -T, 0.0, 1.0, 0.0],
                            [0.0, 0.0, -1.0, 0.0, 0.0, 1.0]]) @ boundary
        mix = np.array([[10.0 / t3, -4.0 / t2, 0.5 / T],
                        [-15.0 / (t3 * T), 7.0 / t3, -1.0 / t2],
                        [6.0 / (t3 * t2), -3.0 / (t3 * T), 0.5 / t3]])
        coefficients = np.empty_like(boundary)
        coefficients[:2] = boundary[:2]
        np.multiply(boundary[2], 0.5, out=coefficients[2])
        np.matmul(mix, defects, out=coefficients[3:])
        return cls(t0, t0 + T, coefficients)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, v, a) at t, clamped to the segment (constant end state after t1)."""
        pva = np.empty((3, self.coefficients.shape[1]))
        self.evaluate_into(t, pva)
        return pva[0], pva[1], pva[2]

    def evaluate_into(self, t: float, out: np.ndarray) -> None:
        """Write the rows (p, v, a) at t into ``out`` (3, n_axes), clamped like :meth:`evaluate`."""
        _evaluate_quintic(self.t0, self.t1, self.coefficients, t, out)


class SwingTrajectory:
    """Swing-sole position reference from lift-off to touch-down.

    Args:
        start_position: sole position at lift-off (3,) [m].
        liftoff_time: [s]; target: landing position (3,) [m]; touchdown_time: [s].
        config: lift height and landing penetration.
    """

    def __init__(
        self,
        start_position: np.ndarray,
        liftoff_time: float,
        target: np.ndarray,
        touchdown_time: float,
        config: SwingConfig = SwingConfig(),
    ) -> None:
        self.config = config
        self.liftoff_time = liftoff_time
        self.start_position = np.asarray(start_position, float).copy()
        self.target = np.asarray(target, float).copy()
        self.touchdown_time = touchdown_time
        zero2, zero1 = np.zeros(2), np.zeros(1)
        self._xy = QuinticSegment.from_boundary(
            liftoff_time, touchdown_time, self.start_position[:2], zero2, zero2, self.target[:2], zero2, zero2
        )
        self._apex_time = 0.5 * (liftoff_time + touchdown_time)
        apex = self._apex_height()
        self._rise = QuinticSegment.from_boundary(
            liftoff_time, self._apex_time, self.start_position[2:], zero1, zero1, [apex], zero1, zero1
        )
        self._descent = QuinticSegment.from_boundary(
            self._apex_time, touchdown_time, [apex], zero1, zero1, [self._landing_height()], zero1, zero1
        )

    def _apex_height(self) -> float:
        return max(self.start_position[2], self.target[2]) + self.config.lift_height

    def _landing_height(self) -> float:
        return self.target[2] - self.config.landing_penetration

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired sole (position, velocity, acceleration) (3,) each at time t."""
        pva = np.empty((3, 3))
        self.evaluate_into(t, pva)
        return pva[0], pva[1], pva[2]

    def evaluate_into(self, t: float, out: np.ndarray) -> None:
        """Write the rows (position, velocity, acceleration) at time t into ``out`` (3, 3)."""
        self._xy.evaluate_into(t, out[:, :2])
        segment = self._rise if t < self._apex_time else self._descent
        segment.evaluate_into(t, out[:, 2:])

    def retarget(self, t: float, target: np.ndarray, touchdown_time: float) -> None:
        """Move the landing point / time at time t without discontinuity in p, v, a."""
        target = np.asarray(target, float)
        moved = (abs(target[0] - self.target[0]) >= _RETARGET_TOLERANCE
                 or abs(target[1] - self.target[1]) >= _RETARGET_TOLERANCE
                 or abs(target[2] - self.target[2]) >= _RETARGET_TOLERANCE)
        if not moved and abs(touchdown_time - self.touchdown_time) < _MIN_SEGMENT_DURATION * 1e-3:
            return
        if min(touchdown_time, self.touchdown_time) - t < max(self.config.retarget_lock_time, _MIN_SEGMENT_DURATION):
            return
        p, v, a = self.evaluate(t)
        retimed = abs(touchdown_time - self.touchdown_time) >= _MIN_SEGMENT_DURATION * 1e-3
        self.target = target.copy()
        self.touchdown_time = touchdown_time
        zero2, zero1 = np.zeros(2), np.zeros(1)
        self._xy = QuinticSegment.from_boundary(t, touchdown_time, p[:2], v[:2], a[:2], target[:2], zero2, zero2)
        landing = [self._landing_height()]
        if t < self._apex_time:
            apex_time = 0.5 * (self.liftoff_time + touchdown_time)
            if retimed:  # a new touch-down time: the rise gets at least half of what is left of the swing
                apex_time = max(apex_time, t + 0.5 * (touchdown_time - t))
            self._apex_time = max(apex_time, t + _MIN_SEGMENT_DURATION)
            apex = [self._apex_height()]
            self._rise = QuinticSegment.from_boundary(t, self._apex_time, p[2:], v[2:], a[2:], apex, zero1, zero1)
            self._descent = QuinticSegment.from_boundary(
                self._apex_time, touchdown_time, apex, zero1, zero1, landing, zero1, zero1
            )
        else:
            self._descent = QuinticSegment.from_boundary(t, touchdown_time, p[2:], v[2:], a[2:], landing, zero1, zero1)


@kernel
def _evaluate_quintic(t0: float, t1: float, coefficients: np.ndarray, t: float,
                      out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Rows p, v, a at ``t`` of the quintic with ``coefficients`` (6, n_axes) in powers of tau = t - t0, on
    [t0, t1]: before t0 its start, after t1 its end position at rest."""
    hold = t >= t1
    tau = t1 - t0 if hold else t - t0
    if tau < 0.0:  # noqa: PLR1730 - a NaN time stays NaN (numba's max need not keep it)
        tau = 0.0
    t2 = tau * tau
    t3 = t2 * tau
    t4 = t2 * t2
    t5 = t3 * t2
    for j in range(coefficients.shape[1]):
        c0, c1, c2 = coefficients[0, j], coefficients[1, j], coefficients[2, j]
        c3, c4, c5 = coefficients[3, j], coefficients[4, j], coefficients[5, j]
        out[0, j] = c0 + c1 * tau + c2 * t2 + c3 * t3 + c4 * t4 + c5 * t5
        if hold:
            out[1, j] = 0.0
            out[2, j] = 0.0
        else:
            out[1, j] = c1 + 2.0 * c2 * tau + 3.0 * c3 * t2 + 4.0 * c4 * t3 + 5.0 * c5 * t4
            out[2, j] = 2.0 * c2 + 6.0 * c3 * tau + 12.0 * c4 * t2 + 20.0 * c5 * t3
