"""Hard DCM-offset constraints (10) with the bounds (11)."""

from __future__ import annotations

import math

import numpy as np

from ..config import NmpcConfig, NmpcLimits
from ..jit import kernel
from ..prediction import PredictionMatrices
from ..problem import DecisionLayout, UpdateData
from .base import ConstraintFamily, Rows

__all__ = ["DcmOffsetConstraint", "dcm_offset_bounds"]


def dcm_offset_bounds(limits: NmpcLimits, step_period: float, omega0: float, support_left: bool) -> np.ndarray:
    """Bounds (b_x^min, b_x^max, b_y^min, b_y^max) of the DCM offset (10) [m].

    Sagittal, eq. (11): b_x = s_x / (e^{w T} - 1) with s_x the min / max step length.
    Lateral: the paper writes (11) for the forward motion only; with alternating feet the infinity-step
    viable set of the LIP (Khadiv et al., ref. [21]) is b_y = +-w_y / (1 + e^{w T}) for step widths w_y in
    [w_min, w_max], the sign given by the support side: on the left foot the next (right) foot lies to the
    right of the final DCM (b_y > 0), on the right foot to its left (b_y < 0).
    """
    e = math.exp(omega0 * step_period)
    bx_min = limits.step_x_range[0] / (e - 1.0)
    bx_max = limits.step_x_range[1] / (e - 1.0)
    w_min, w_max = limits.step_width_range
    if support_left:
        by_min, by_max = w_min / (1.0 + e), w_max / (1.0 + e)
    else:
        by_min, by_max = -w_max / (1.0 + e), -w_min / (1.0 + e)
    return np.array([bx_min, bx_max, by_min, by_max])


@kernel
def _dcm_offset_rows(input_row, offsets, dcm_bounds, c, lower, upper):  # pragma: no cover - compiled
    """(10) for x and y into (c, lower, upper): the final DCM's input row on the axis' accelerations (the footstep
    entries of ``c`` hold their -1), the bounds (11) less the free response's final DCM (``offsets``)."""
    n = input_row.size
    for axis in range(2):
        for j in range(n):
            c[axis, axis * n + j] = input_row[j]
        lower[axis] = dcm_bounds[2 * axis] - offsets[axis]
        upper[axis] = dcm_bounds[2 * axis + 1] - offsets[axis]


class DcmOffsetConstraint(ConstraintFamily):
    """b^min <= (c(t_e) + c_dot(t_e) / w0) - d_1 <= b^max, x and y, when the step end t_e is in the horizon.

    The final DCM is taken at the step's end time itself, k_i when the end is on a sample, between two samples
    otherwise (a step period that is not a multiple of dt): rounding the end to a sample would drop the
    constraint whenever the step ends within the first interval."""

    constant_matrix = False

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        super().__init__(layout, prediction, config)
        #: the rows while the step's end lies beyond the horizon: no bound (read-only)
        self._inactive = (self._zeros(), np.full(2, -np.inf), np.full(2, np.inf))
        for array in self._inactive:
            array.setflags(write=False)
        self._offsets = np.zeros(2)
        #: the active rows' buffers, overwritten by each update: -1 on the next footstep (x, y) is constant
        self._c, self._lower, self._upper = self._zeros(), np.zeros(2), np.zeros(2)
        self._c[0, layout.step(0).start] = -1.0
        self._c[1, layout.step(1).start] = -1.0

    @property
    def num_rows(self) -> int:
        return 2

    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        if not data.schedule.step_end_in_horizon:
            return self._inactive
        state_row, input_row = self.prediction.dcm_rows_at(data.schedule.time_remaining, data.omega0)
        self._offsets[0] = state_row.dot(data.x_hat[0])  # the free response's final DCM, x and y
        self._offsets[1] = state_row.dot(data.x_hat[1])
        _dcm_offset_rows(input_row, self._offsets, data.dcm_bounds, self._c, self._lower, self._upper)
        return self._c, self._lower, self._upper
