"""Physical limits ("other physical limitations", Section III-D-3): footstep range and rate, CoM height band,
vertical acceleration, body angles (and, where bounded, the forward pitch rate), flywheel torques, and the slack signs
of (9)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..config import NmpcConfig
from ..jit import kernel
from ..prediction import PredictionMatrices
from ..problem import DecisionLayout, UpdateData
from .base import ConstraintFamily, Rows

__all__ = [
    "FootstepRangeConstraint",
    "FootstepRateConstraint",
    "ComHeightBandConstraint",
    "VerticalAccelerationConstraint",
    "BodyAngleConstraint",
    "ForwardPitchRateConstraint",
    "FlywheelTorqueConstraint",
    "SlackSignConstraint",
    "side_bounds",
]


@kernel
def _shifted_bounds(lower, upper, free, out_lower, out_upper):  # pragma: no cover - compiled
    """lower - free and upper - free into the outputs: bounds on P_u x_dd from bounds on P_s x_hat + P_u x_dd."""
    for i in range(free.size):
        out_lower[i] = lower[i] - free[i]
        out_upper[i] = upper[i] - free[i]


@kernel
def _height_band(sample_terrain, com_height, free_height, band, out_lower, out_upper):  # pragma: no cover - compiled
    """The band's bounds on P_pu c_z_dd: (terrain + h_c - P_ps x_hat) -+ band."""
    for i in range(free_height.size):
        centre = sample_terrain[i] + com_height[i] - free_height[i]
        out_lower[i] = centre - band
        out_upper[i] = centre + band


class FootstepRangeConstraint(ConstraintFamily):
    """Each future footstep relative to the previous foot: x in step_x_range, y in the side-dependent width range."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        nf = layout.num_future_steps
        diff = np.eye(nf) - np.eye(nf, k=-1)
        self._c = self._zeros()
        self._c[:nf, layout.step(0)] = diff
        self._c[nf:, layout.step(1)] = diff
        self._c.setflags(write=False)
        self._bounds_cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    @property
    def num_rows(self) -> int:
        return 2 * self.layout.num_future_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        prev_left = data.schedule.step_sides_left[: self.layout.num_future_steps]
        return (self._c,) + _cached_bounds(self._bounds_cache, prev_left, self._bounds)

    def _bounds(self, prev_left: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nf = self.layout.num_future_steps
        lim = self.config.limits
        w_min, w_max = lim.step_width_range
        lower = np.concatenate([np.full(nf, lim.step_x_range[0]), np.where(prev_left, -w_max, w_min)])
        upper = np.concatenate([np.full(nf, lim.step_x_range[1]), np.where(prev_left, -w_min, w_max)])
        return lower, upper


class FootstepRateConstraint(ConstraintFamily):
    """Change of the next footstep between consecutive updates, rate x dt (inactive at a support switch)."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        self._c = self._zeros()
        self._c[0, layout.step(0).start] = 1.0
        self._c[1, layout.step(1).start] = 1.0
        self._c.setflags(write=False)
        lim = config.limits
        dt = prediction.dt
        #: (2,) lower and upper change of the next footstep (x, y) over one update [m]
        self._min_change = dt * np.array([lim.step_rate_x[0], lim.step_rate_y[0]])
        self._max_change = dt * np.array([lim.step_rate_x[1], lim.step_rate_y[1]])
        self._inactive = (np.full(2, -np.inf), np.full(2, np.inf))
        for bound in self._inactive:
            bound.setflags(write=False)

    @property
    def num_rows(self) -> int:
        return 2

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        if data.prev_next_step is None or not self.config.strategies.step:
            return (self._c,) + self._inactive
        return self._c, data.prev_next_step + self._min_change, data.prev_next_step + self._max_change


class ComHeightBandConstraint(ConstraintFamily):
    """c_z within terrain + h_c +- band at every sample."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        self._c = self._zeros()
        self._c[:, layout.acc(2)] = prediction.ppu
        self._c.setflags(write=False)
        self._lower, self._upper = np.zeros(layout.horizon_steps), np.zeros(layout.horizon_steps)  # per update

    @property
    def num_rows(self) -> int:
        return self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        sch = data.schedule
        _height_band(sch.sample_terrain, sch.com_height, self.prediction.pps.dot(data.x_hat[2]),
                     self.config.limits.com_height_band, self._lower, self._upper)
        return self._c, self._lower, self._upper


class VerticalAccelerationConstraint(ConstraintFamily):
    """c_z_dd >= -g (+ margin): the pendulum never loses contact, g + c_z_dd > 0 in (1)."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        self._c = self._zeros()
        self._c[:, layout.acc(2)] = np.eye(n)
        self._c.setflags(write=False)
        self._lower = np.full(n, -config.gravity + config.limits.min_vertical_acc_margin)
        self._upper = np.full(n, np.inf)

    @property
    def num_rows(self) -> int:
        return self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        return self._c, self._lower, self._upper


_MAX_CACHED_PATTERNS = 256
"""Side patterns a bounds cache keeps before it starts afresh (a run sees a few dozen)."""


def _cached_bounds(cache: dict[bytes, tuple[np.ndarray, np.ndarray]], pattern: np.ndarray,
                   build: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Read-only (lower, upper) of a family whose bounds depend only on a side pattern (the support feet), built
    once per pattern: a horizon sees a handful of them."""
    key = pattern.tobytes()
    bounds = cache.get(key)
    if bounds is None:
        if len(cache) >= _MAX_CACHED_PATTERNS:
            cache.clear()
        bounds = build(pattern)
        for b in bounds:
            b.setflags(write=False)
        cache[key] = bounds
    return bounds


def side_bounds(bounds: tuple[float, float], left: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds given for the left support foot, mirrored (-max, -min) on the right foot."""
    lo, hi = bounds
    return np.where(left, lo, -hi), np.where(left, hi, -lo)


class BodyAngleConstraint(ConstraintFamily):
    """Body roll (side dependent) and pitch bounds at every sample and at every interval midpoint.

    With piecewise-constant angular accelerations of up to torque / I (hundreds of rad/s^2) the angle can
    peak between two samples; the midpoint rows (state of the previous sample advanced by dt / 2) bound it
    there too. Row order: roll at samples, roll at midpoints, pitch at samples, pitch at midpoints.
    """

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        p = prediction
        half = 0.5 * p.dt
        ppu_prev = np.vstack([np.zeros((1, n)), p.ppu[:-1]])
        pvu_prev = np.vstack([np.zeros((1, n)), p.pvu[:-1]])
        ppu_mid = ppu_prev + half * pvu_prev + 0.5 * half * half * np.eye(n)
        pps_prev = np.vstack([[1.0, 0.0], p.pps[:-1]])
        pvs_prev = np.vstack([[0.0, 1.0], p.pvs[:-1]])
        self._pps_all = np.vstack([p.pps, pps_prev + half * pvs_prev])  # (2N, 2)
        rows = np.vstack([p.ppu, ppu_mid])
        self._c = self._zeros()
        self._c[: 2 * n, layout.acc(3)] = rows
        self._c[2 * n :, layout.acc(4)] = rows
        self._c.setflags(write=False)
        self._bounds_cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self._free, self._lower, self._upper = np.zeros(4 * n), np.zeros(4 * n), np.zeros(4 * n)  # per update

    @property
    def num_rows(self) -> int:
        return 4 * self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        lower, upper = _cached_bounds(self._bounds_cache, data.schedule.sample_left, self._bounds)
        n2 = self._pps_all.shape[0]
        self._free[:n2] = self._pps_all.dot(data.x_hat[3])  # roll, pitch
        self._free[n2:] = self._pps_all.dot(data.x_hat[4])
        _shifted_bounds(lower, upper, self._free, self._lower, self._upper)
        return self._c, self._lower, self._upper

    def _bounds(self, sample_left: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Angle bounds of the rows before the free response is subtracted."""
        lim = self.config.limits
        n2 = 2 * self.layout.horizon_steps
        roll_lo, roll_hi = side_bounds(lim.roll_range, np.concatenate([sample_left, sample_left]))  # a midpoint
        # belongs to the interval of its sample
        lower = np.concatenate([roll_lo, np.full(n2, float(lim.pitch_range[0]))])
        upper = np.concatenate([roll_hi, np.full(n2, float(lim.pitch_range[1]))])
        return lower, upper


class ForwardPitchRateConstraint(ConstraintFamily):
    """Body pitch rate <= ``NmpcLimits.forward_pitch_rate_max`` at every sample: the upper body leans forward no
    faster (backward it is free). With piecewise-constant accelerations the rate is piecewise linear, so the samples
    bound it everywhere in the horizon."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        self._c = self._zeros()
        self._c[:, layout.acc(4)] = prediction.pvu
        self._c.setflags(write=False)
        self._lower = np.full(n, -np.inf)
        self._lower.setflags(write=False)
        self._upper = np.full(n, float(config.limits.forward_pitch_rate_max))

    @property
    def num_rows(self) -> int:
        return self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        free = self.prediction.pvs.dot(data.x_hat[4])
        return self._c, self._lower, self._upper - free


class FlywheelTorqueConstraint(ConstraintFamily):
    """Flywheel torque limits as angular-acceleration bounds torque / I (roll side dependent)."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        n = layout.horizon_steps
        self._c = self._zeros()
        self._c[:n, layout.acc(3)] = np.eye(n)
        self._c[n:, layout.acc(4)] = np.eye(n)
        self._c.setflags(write=False)
        self._bounds_cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    @property
    def num_rows(self) -> int:
        return 2 * self.layout.horizon_steps

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        return (self._c,) + _cached_bounds(self._bounds_cache, data.schedule.sample_left, self._bounds)

    def _bounds(self, sample_left: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lim = self.config.limits
        n = self.layout.horizon_steps
        roll_lo, roll_hi = side_bounds(lim.roll_torque_range, sample_left)
        ix, iy = self.config.inertia_x, self.config.inertia_y
        lower = np.concatenate([roll_lo / ix, np.full(n, lim.pitch_torque_range[0] / iy)])
        upper = np.concatenate([roll_hi / ix, np.full(n, lim.pitch_torque_range[1] / iy)])
        return lower, upper


class SlackSignConstraint(ConstraintFamily):
    """Slacks only enlarge the CoP region (9): xi_xl, xi_yl <= 0 <= xi_xu, xi_yu."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        self._c = self._zeros()
        self._c[np.arange(4), np.arange(layout.slacks.start, layout.slacks.stop)] = 1.0
        self._c.setflags(write=False)
        self._lower = np.array([-np.inf, 0.0, -np.inf, 0.0])
        self._upper = np.array([0.0, np.inf, 0.0, np.inf])

    @property
    def num_rows(self) -> int:
        return 4

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        return self._c, self._lower, self._upper
