"""The horizontal CoM reference of the NMPC: the LIP two-point boundary problems (7)-(8) over the horizon."""

from __future__ import annotations

import numpy as np

from .gait import _TIME_TOLERANCE, HorizonSchedule, _sample_offsets
from .jit import kernel

__all__ = ["lip_reference"]


@kernel
def _segments(footholds, com_xy, step_durations, time_remaining, min_duration, omega0, sample_offsets,
              offsets):  # pragma: no cover - compiled
    """Each step's pivot F_o, start offset A = start - F_o and end point (F_o + F_{o+1}) / 2 (n_steps, 2), the
    products w T_o of the steps' durations and w t of each sample's time into its step."""
    n_steps = step_durations.size
    pivots, starts_off, mids = np.empty((n_steps, 2)), np.empty((n_steps, 2)), np.empty((n_steps, 2))
    for o in range(n_steps):
        for k in range(2):
            pivots[o, k] = footholds[o, k]
            mids[o, k] = 0.5 * (footholds[o, k] + footholds[o + 1, k])
    for o in range(n_steps):
        for k in range(2):
            start = com_xy[k] if o == 0 else mids[o - 1, k]
            starts_off[o, k] = start - pivots[o, k]
    durations = step_durations.copy()
    durations[0] = max(time_remaining, min_duration)
    step_start = np.zeros(n_steps + 1)  # the start of each step after the update (one spare entry)
    if n_steps < 3:  # at most two steps: the later one starts when the current one ends
        step_start[1] = time_remaining + 0.0
    else:
        equal = True
        for o in range(2, n_steps - 1):
            equal = equal and durations[o] == durations[1]
        elapsed = 0.0
        for o in range(1, n_steps):
            if equal:  # k T, as the fixed timing always computed it
                step_start[o] = time_remaining + durations[1] * (o - 1)
            else:
                step_start[o] = time_remaining + elapsed
                elapsed += durations[o]
    step_phase = np.empty(n_steps)
    for o in range(n_steps):
        step_phase[o] = omega0 * durations[o]
    sample_phase = np.empty(offsets.size)
    for i in range(offsets.size):
        sample_phase[i] = omega0 * (sample_offsets[i] - step_start[offsets[i]])
    return pivots, starts_off, mids, step_phase, sample_phase


@kernel
def _samples(pivots, starts_off, mids, cosh_step, sinh_step, cosh_sample, sinh_sample, offsets):  # pragma: no cover
    """c(t) = F_o + A cosh(w t) + B sinh(w t) at each sample, B = ((F_o + F_{o+1}) / 2 - F_o - A cosh(w T_o)) /
    sinh(w T_o) from the segment's end point."""
    out = np.empty((offsets.size, 2))
    for i in range(offsets.size):
        o = offsets[i]
        for k in range(2):
            b = (mids[o, k] - pivots[o, k] - starts_off[o, k] * cosh_step[o]) / sinh_step[o]
            out[i, k] = (pivots[o, k] + starts_off[o, k] * cosh_sample[i]) + b * sinh_sample[i]
    return out


def lip_reference(
    schedule: HorizonSchedule,
    dt: float,
    omega0: float,
    com_xy: np.ndarray,
    footholds_xy: np.ndarray,
) -> np.ndarray:
    """Horizontal CoM reference (N_h, 2) from the LIP two-point boundary problems (7)-(8).

    During step o (o = 0 current) the LIP pivots about foothold F_o. The current step starts at the
    actual CoM (8) and ends at the midpoint (F_0 + F_1) / 2; a future step o starts at (F_{o-1} + F_o) / 2
    and ends at (F_o + F_{o+1}) / 2. Each segment is c(t) - F_o = A cosh(w t) + B sinh(w t), solved for
    A, B from its two boundary points. The steps last ``schedule.step_durations``. The hyperbolic functions are
    numpy's; the arithmetic around them is compiled (element by element in the order of the formulas).

    Args:
        footholds_xy: (M, 2) footholds F_0 (current support), F_1, ...; M >= max(step_offset) + 2.
    """
    offsets = schedule.step_offset
    n_steps = schedule.step_durations.size  # max(step_offset) + 1
    if footholds_xy.shape[0] < n_steps + 1:
        raise ValueError(f"lip_reference needs {n_steps + 1} footholds, got {footholds_xy.shape[0]}")
    pivots, starts_off, mids, step_phase, sample_phase = _segments(
        footholds_xy, com_xy, schedule.step_durations, schedule.time_remaining, dt * _TIME_TOLERANCE, omega0,
        _sample_offsets(offsets.size, dt), offsets)
    return _samples(pivots, starts_off, mids, np.cosh(step_phase), np.sinh(step_phase), np.cosh(sample_phase),
                    np.sinh(sample_phase), offsets)
