"""Gait schedule, footstep mapping over the horizon (15)-(16) and references (6)-(8).

Step j (j = 0, 1, ...) lasts from ``start_time + j T`` to ``start_time + (j + 1) T``; before ``start_time`` the
robot is in step 0 (which therefore lasts until ``start_time + T``). With step-timing adaptation the end times of
the steps so far are explicit (``GaitSchedule.step_ends``) and the later steps follow with the period T from the
last one. The support foot of step 0 is ``first_support_foot``; sides alternate.
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np

from .jit import kernel

__all__ = [
    "SIDES",
    "GaitSchedule",
    "HorizonSchedule",
    "handover_weights",
    "horizon_schedule",
    "periodic_lip_state",
]

SIDES: tuple[str, str] = ("left", "right")
#: Tolerance [s] used when a time falls on a step boundary (float round-off of k * dt).
_TIME_TOLERANCE = 1e-9
_MAX_CACHED_STEPS = 256
"""(Step, side) entries a gait's reference-footstep caches keep before they start afresh."""
_GRID_CACHE_SIZE = 32
"""Horizon grids (N_h, N_f, dt, first side) kept by :func:`_horizon_grid` (a run uses one or two)."""


@dataclass(frozen=True)
class _HorizonGrid:
    """What :func:`horizon_schedule` computes from the horizon's shape alone (read-only arrays).

    Attributes:
        sample_offsets: (N_h,) i dt, i = 1..N_h: the sample times after the update [s].
        step_sides_left: (N_f + 1,) True where those steps stand on the left foot.
    """

    sample_offsets: np.ndarray
    step_sides_left: np.ndarray


@functools.lru_cache(maxsize=_GRID_CACHE_SIZE)
def _sample_offsets(horizon_steps: int, dt: float) -> np.ndarray:
    """(N_h,) read-only i dt, i = 1..N_h: the sample times after the update [s]."""
    offsets = np.arange(1, horizon_steps + 1) * dt
    offsets.setflags(write=False)
    return offsets


@functools.lru_cache(maxsize=_GRID_CACHE_SIZE)
def _horizon_grid(horizon_steps: int, num_future_steps: int, dt: float, first_left: bool) -> _HorizonGrid:
    """The :class:`_HorizonGrid` of a horizon, built once."""
    offsets = np.arange(num_future_steps + 1)
    grid = _HorizonGrid(
        sample_offsets=_sample_offsets(horizon_steps, dt),
        step_sides_left=(offsets % 2 == 0) == first_left,
    )
    grid.step_sides_left.setflags(write=False)
    return grid


@dataclass(frozen=True)
class GaitSchedule:
    """The gait: step timing, footholds, terrain and CoM height.

    Attributes:
        step_period: nominal step duration T [s] (single support, the double support is inside it).
        double_support_fraction: share of T spent in double support at the start of each step [-]
            (swing timing and force distribution only; the CoP constraint uses the single assigned foot).
        step_length: forward distance between consecutive footsteps [m].
        step_length_pattern: optional forward advances [m] repeated over the steps instead of ``step_length``:
            step j >= 1 lands ``pattern[(j - 1) % len(pattern)]`` ahead of step j - 1 (e.g. (0.3, 0.0) is a
            step-to gait, both feet on each stair tread).
        step_width: lateral distance between the feet [m].
        first_support_foot: 'left' or 'right', the stance foot of step 0.
        terrain_heights: absolute height z of the foothold of step j [m], as a sequence (the last value
            holds for later steps) or a callable step_index -> height.
        com_height_schedule: h_c over time for low passages: None (use NmpcConfig.com_height), a callable
            t -> h_c [m], or a sequence of (t [s], h_c [m]) knots interpolated linearly (constant outside).
        start_time: time at which stepping starts [s].
        step_ends: end times [s] of steps 0, 1, ..., k - 1 where they differ from the periodic timing (step-timing
            adaptation, :meth:`with_step_timing`); step k and later last T each from the last of them. Empty:
            periodic.
    """

    step_period: float = 0.8
    double_support_fraction: float = 0.2
    step_length: float = 0.15
    step_length_pattern: tuple[float, ...] | None = None
    step_width: float = 0.145
    first_support_foot: str = "left"
    terrain_heights: Sequence[float] | Callable[[int], float] = (0.0,)
    com_height_schedule: Callable[[float], float] | Sequence[tuple[float, float]] | None = None
    start_time: float = 0.0
    step_ends: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if not (math.isfinite(self.step_period) and self.step_period > 0.0):
            raise ValueError(f"GaitSchedule.step_period must be > 0, got {self.step_period!r}")
        if not (0.0 <= self.double_support_fraction < 1.0):
            raise ValueError(
                f"GaitSchedule.double_support_fraction must be in [0, 1), got {self.double_support_fraction!r}"
            )
        if not math.isfinite(self.step_length):
            raise ValueError(f"GaitSchedule.step_length must be finite, got {self.step_length!r}")
        if self.step_length_pattern is not None:
            pattern = np.asarray(self.step_length_pattern, dtype=float)
            if pattern.ndim != 1 or pattern.size == 0 or not np.all(np.isfinite(pattern)):
                raise ValueError(
                    f"GaitSchedule.step_length_pattern must be a non-empty finite sequence, got {self.step_length_pattern!r}"
                )
        if not (math.isfinite(self.step_width) and self.step_width >= 0.0):
            raise ValueError(f"GaitSchedule.step_width must be >= 0, got {self.step_width!r}")
        if self.first_support_foot not in SIDES:
            raise ValueError(f"GaitSchedule.first_support_foot must be 'left' or 'right', got {self.first_support_foot!r}")
        if not math.isfinite(self.start_time):
            raise ValueError(f"GaitSchedule.start_time must be finite, got {self.start_time!r}")
        ends = np.asarray(self.step_ends, dtype=float)
        if ends.size and (not np.all(np.isfinite(ends)) or np.any(np.diff(ends) <= 0.0)):
            raise ValueError(f"GaitSchedule.step_ends must be increasing finite times, got {self.step_ends!r}")
        if not callable(self.terrain_heights):
            heights = np.asarray(self.terrain_heights, dtype=float)
            if heights.ndim != 1 or heights.size == 0 or not np.all(np.isfinite(heights)):
                raise ValueError(f"GaitSchedule.terrain_heights must be a non-empty finite sequence, got {self.terrain_heights!r}")
            object.__setattr__(self, "_terrain", heights)
        sched = self.com_height_schedule
        if sched is not None and not callable(sched):
            knots = np.asarray(sched, dtype=float)
            if knots.ndim != 2 or knots.shape[1] != 2 or knots.shape[0] == 0:
                raise ValueError(f"GaitSchedule.com_height_schedule must be (t, h_c) pairs, got {sched!r}")
            if np.any(np.diff(knots[:, 0]) < 0.0):
                raise ValueError(f"GaitSchedule.com_height_schedule times must be sorted, got {knots[:, 0]!r}")
            if np.any(knots[:, 1] <= 0.0) or not np.all(np.isfinite(knots)):
                raise ValueError(f"GaitSchedule.com_height_schedule heights must be > 0, got {knots[:, 1]!r}")
            object.__setattr__(self, "_hc_knots", knots)
        object.__setattr__(self, "_ends_array", ends.reshape(-1))  # the step ends as the compiled mapping reads them
        # caches of the reference footsteps (not fields: a frozen gait never changes them)
        object.__setattr__(self, "_offsets_cache", {})
        object.__setattr__(self, "_heights_cache", {})

    # --- timing -------------------------------------------------------------------------------
    def step_index(self, t: float | np.ndarray) -> int | np.ndarray:
        """Index of the step that is active at time t (vectorised); a time on a boundary is in the later step."""
        ends, period = self.step_ends, self.step_period
        if isinstance(t, float) or np.ndim(t) == 0:  # the isinstance test spares np.ndim on the common float
            if ends:
                done = bisect.bisect_right(ends, float(t) + _TIME_TOLERANCE)
                if done < len(ends):
                    return done
                return len(ends) + max(math.floor((float(t) - ends[-1]) / period + _TIME_TOLERANCE), 0)
            return max(math.floor((float(t) - self.start_time) / period + _TIME_TOLERANCE), 0)
        t_arr = np.asarray(t, dtype=float)
        indices = _step_indices(t_arr.ravel(), self._ends_array, period, self.start_time)
        return indices.reshape(t_arr.shape)

    def step_end_time(self, j: int) -> float:
        """End time of step j [s]."""
        ends = self.step_ends
        if not ends:
            return self.start_time + (j + 1) * self.step_period
        if j < len(ends):
            return ends[j]
        return ends[-1] + (j - len(ends) + 1) * self.step_period

    def step_start_time(self, j: int) -> float:
        """Start time of step j [s] (step 0 is open to the past; its nominal start is ``start_time``)."""
        if not self.step_ends:
            return self.start_time + j * self.step_period
        return self.start_time if j == 0 else self.step_end_time(j - 1)

    def step_duration(self, j: int) -> float:
        """Duration of step j [s]: T unless the timing of that step was adapted."""
        if j >= len(self.step_ends):
            return self.step_period
        return self.step_end_time(j) - self.step_start_time(j)

    @property
    def double_support_duration(self) -> float:
        """Double support at the start of every step [s] (a fixed share of the nominal period)."""
        return self.double_support_fraction * self.step_period

    def liftoff_time(self, j: int) -> float:
        """Start of step j's swing, after its double support [s]."""
        return self.step_start_time(j) + self.double_support_duration

    def time_remaining(self, t: float) -> float:
        """Time left in the step active at t [s]."""
        return self.step_end_time(self.step_index(t)) - t

    def with_step_timing(self, j: int, end_time: float, next_duration: float | None = None) -> "GaitSchedule":
        """A copy in which step j ends at ``end_time`` [s] and step j + 1 lasts ``next_duration`` [s] (default T);
        the steps before j keep their times and the later steps follow with the period T."""
        if not end_time > self.step_start_time(j) + _TIME_TOLERANCE:
            raise ValueError(f"step {j} cannot end at {end_time!r} s, before its start {self.step_start_time(j)!r} s")
        if next_duration is not None and not (math.isfinite(next_duration) and next_duration > 0.0):
            raise ValueError(f"next_duration must be a positive time, got {next_duration!r} s")
        ends = [self.step_end_time(i) for i in range(j)] + [float(end_time)]
        if next_duration is not None:
            ends.append(float(end_time) + float(next_duration))
        return replace(self, step_ends=tuple(ends))

    # --- sides, terrain, heights ----------------------------------------------------------------
    def support_side(self, j: int) -> str:
        """'left' or 'right', the stance foot of step j."""
        first_left = self.first_support_foot == "left"
        return "left" if ((j % 2 == 0) == first_left) else "right"

    def terrain_height(self, j: int | np.ndarray) -> float | np.ndarray:
        """Absolute foothold height of step j [m] (vectorised)."""
        j_arr = np.asarray(j)
        if callable(self.terrain_heights):
            vals = np.array([float(self.terrain_heights(int(k))) for k in j_arr.ravel()]).reshape(j_arr.shape)
        else:
            terrain = self._terrain  # type: ignore[attr-defined]
            vals = terrain[np.minimum(np.maximum(j_arr, 0), terrain.size - 1)]
        return float(vals) if vals.ndim == 0 else vals

    def com_height(self, t: float | np.ndarray, default: float) -> float | np.ndarray:
        """Scheduled h_c at time t [m] (vectorised); ``default`` when no schedule is set."""
        sched = self.com_height_schedule
        if sched is None:
            if isinstance(t, np.ndarray):
                return np.full(t.shape, float(default)) if t.ndim else float(default)
            return float(default) if np.ndim(t) == 0 else np.full(np.shape(t), float(default))
        t_arr = np.asarray(t, dtype=float)
        if callable(sched):
            vals = np.array([float(sched(float(x))) for x in t_arr.ravel()]).reshape(t_arr.shape)
        else:
            knots = self._hc_knots  # type: ignore[attr-defined]
            vals = np.interp(t_arr, knots[:, 0], knots[:, 1])
        return float(vals) if vals.ndim == 0 else vals

    def lateral_step(self, support_side: str) -> float:
        """Lateral displacement from a foot of side ``support_side`` to the next foot [m]."""
        return -self.step_width if support_side == "left" else self.step_width

    def step_advance(self, step_index: int | np.ndarray) -> np.ndarray:
        """Forward advance [m] of step j over step j - 1 (vectorised over j >= 1)."""
        j = np.asarray(step_index)
        if self.step_length_pattern is None:
            return np.full(j.shape, float(self.step_length))
        pattern = np.asarray(self.step_length_pattern, dtype=float)
        return pattern[(j - 1) % pattern.size]

    def reference_step_locations(self, step_index: int, support_side: str, support_pos: np.ndarray, num: int) -> np.ndarray:
        """Reference locations (num, 3) of the next ``num`` footsteps given the ACTUAL current support location.

        x advances by :meth:`step_advance` per step, y alternates by step_width, z is the terrain height of each step.
        """
        support_pos = np.asarray(support_pos, dtype=float)
        offsets = self._reference_step_offsets(step_index, support_side, num)
        out = np.empty((num, 3))
        out[:, :2] = support_pos[:2] + offsets
        out[:, 2] = self.next_terrain_heights(step_index, num)
        return out

    def next_terrain_heights(self, step_index: int, num: int) -> np.ndarray:
        """(num,) absolute terrain heights of steps ``step_index + 1 .. step_index + num`` [m]; read-only (built
        once per step for a tabulated terrain)."""
        if callable(self.terrain_heights):
            return np.asarray(self.terrain_height(step_index + np.arange(1, num + 1)), dtype=float).reshape(num)
        cache = self._heights_cache  # type: ignore[attr-defined]
        key = (step_index, num)
        heights = cache.get(key)
        if heights is None:
            if len(cache) >= _MAX_CACHED_STEPS:
                cache.clear()
            heights = np.asarray(self.terrain_height(step_index + np.arange(1, num + 1)), dtype=float).reshape(num)
            heights.setflags(write=False)
            cache[key] = heights
        return heights

    def _reference_step_offsets(self, step_index: int, support_side: str, num: int) -> np.ndarray:
        """(num, 2) read-only x, y offsets of the next ``num`` reference footsteps from the current support foot
        (built once per step and side)."""
        cache = self._offsets_cache  # type: ignore[attr-defined]
        key = (step_index, support_side, num)
        offsets = cache.get(key)
        if offsets is None:
            if len(cache) >= _MAX_CACHED_STEPS:
                cache.clear()
            m = np.arange(1, num + 1)
            sign0 = -1.0 if support_side == "left" else 1.0
            offsets = np.empty((num, 2))
            offsets[:, 0] = np.cumsum(self.step_advance(step_index + m))
            # y offsets alternate: -w, 0, -w, 0 ... (left start) relative to the current foot
            offsets[:, 1] = np.where(m % 2 == 1, sign0 * self.step_width, 0.0)
            offsets.setflags(write=False)
            cache[key] = offsets
        return offsets


@dataclass(frozen=True)
class HorizonSchedule:
    """Footstep mapping over the horizon (15)-(16) for one NMPC update.

    Sample i (i = 1..N_h, array index i-1) is the end of the i-th interval; it belongs to the step active
    during that interval.

    Attributes:
        sample_times: (N_h,) absolute times t + i dt [s].
        step_offset: (N_h,) step of each sample relative to the current one (0 = current, unclipped).
        e_c: (N_h,) 1 for samples on the current support foot (15).
        E_c: (N_h, N_f) selects the future footstep of each sample (samples beyond the N_f-th future step
            stay on the last one).
        samples_in_current_step: k_i - k, number of samples in the current step.
        time_remaining: time left in the current step [s].
        step_sides_left: (N_f + 1,) True where the current (0) and future (1..N_f) steps stand on the left foot.
        sample_left: (N_h,) True where the sample's support foot is the left foot.
        future_terrain: (N_f,) absolute terrain height of the future footsteps [m].
        sample_terrain: (N_h,) absolute terrain height of each sample's support foot [m].
        com_height: (N_h,) h_c of each sample [m].
        step_end_in_horizon: the current step ends inside the horizon (0 < time_remaining <= N_h dt), so the
            final DCM of the step (10) is predicted (at time_remaining, on or between samples).
        step_durations: (max(step_offset) + 1,) duration of the current step (its remaining time) and of each
            later step the horizon reaches [s].
    """

    sample_times: np.ndarray
    step_offset: np.ndarray
    e_c: np.ndarray
    E_c: np.ndarray
    samples_in_current_step: int
    time_remaining: float
    step_sides_left: np.ndarray
    sample_left: np.ndarray
    future_terrain: np.ndarray
    sample_terrain: np.ndarray
    com_height: np.ndarray
    step_end_in_horizon: bool
    step_durations: np.ndarray


@kernel
def _step_index(t, ends, period, start_time):  # pragma: no cover - compiled
    """The step active at time ``t`` (a time on a boundary is in the later one): the adapted steps' ends, then the
    period T."""
    if ends.size == 0:
        return int(max(np.floor((t - start_time) / period + _TIME_TOLERANCE), 0.0))
    done = np.searchsorted(ends, t + _TIME_TOLERANCE, side="right")
    if done < ends.size:
        return done
    return ends.size + int(max(np.floor((t - ends[-1]) / period + _TIME_TOLERANCE), 0.0))


@kernel
def _step_indices(times, ends, period, start_time):  # pragma: no cover - compiled
    """:func:`_step_index` of each of ``times`` (1-D)."""
    out = np.empty(times.size, dtype=np.int64)
    for i in range(times.size):
        out[i] = _step_index(times[i], ends, period, start_time)
    return out


@kernel
def _sample_steps(times, ends, period, start_time, current, num_future_steps):  # pragma: no cover - compiled
    """For each time: its step (:func:`_step_index`) relative to the step ``current`` (never before it), the future
    footstep it stands on (0: the current one, at most N_f) and the rows of e_c (15) and E_c (16); with the number
    of times in the current step and the largest offset."""
    n = times.size
    offset, foot = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    e_c, big_e_c = np.empty(n), np.zeros((n, num_future_steps))
    in_current, largest = 0, 0
    for i in range(n):
        offset[i] = max(_step_index(times[i], ends, period, start_time) - current, 0)
        foot[i] = min(offset[i], num_future_steps)
        e_c[i] = 1.0 if foot[i] == 0 else 0.0
        if foot[i] > 0:
            big_e_c[i, foot[i] - 1] = 1.0
        in_current += offset[i] == 0
        largest = max(largest, offset[i])
    return offset, foot, e_c, big_e_c, in_current, largest


def horizon_schedule(
    gait: GaitSchedule,
    time: float,
    step_index: int,
    support_side: str,
    support_z: float,
    dt: float,
    horizon_steps: int,
    num_future_steps: int,
    default_com_height: float,
    z_origin: float = 0.0,
    handover_s: float = 0.0,
) -> HorizonSchedule:
    """Build the sample-to-footstep mapping for an update at ``time`` in step ``step_index``.

    The step timing comes from the gait; the step index and side come from the state (so a caller whose
    contact switch lags the clock still gets a consistent current step). ``support_z`` is the actual
    height of the current stance foot (used for the current-step samples). Terrain heights in the result
    are relative to ``z_origin``. With ``handover_s`` > 0 the support of a sample in the first ``handover_s``
    of a future step is the previous foot and the new one blended by the smoothstep load ramp of the
    whole-body controller's double support (:func:`handover_weights`); 0 is the paper's instant hand-over.
    """
    first_left = support_side == "left"
    grid = _horizon_grid(horizon_steps, num_future_steps, dt, first_left)
    sample_times = time + grid.sample_offsets
    current = gait.step_index(time)
    # step of each interval (its midpoint), relative to the current step
    step_offset, foot, e_c, E_c, k_i, last_offset = _sample_steps(
        sample_times - 0.5 * dt, gait._ends_array, gait.step_period, gait.start_time, current, num_future_steps)
    if handover_s > 0.0:
        _blend_handover(E_c, gait, current, sample_times, step_offset, foot, handover_s)
    step_sides_left = grid.step_sides_left.copy()
    future_terrain = gait.next_terrain_heights(step_index, num_future_steps) - z_origin
    step_terrain = np.empty(num_future_steps + 1)  # the current step's, then the future ones
    step_terrain[0] = support_z - z_origin
    step_terrain[1:] = future_terrain
    time_remaining = float(gait.step_end_time(current) - time)
    durations = [time_remaining] + [gait.step_duration(current + o) for o in range(1, last_offset + 1)]
    return HorizonSchedule(
        sample_times=sample_times,
        step_offset=step_offset,
        e_c=e_c,
        E_c=E_c,
        samples_in_current_step=k_i,
        time_remaining=time_remaining,
        step_sides_left=step_sides_left,
        sample_left=step_sides_left[foot],
        future_terrain=future_terrain,
        sample_terrain=step_terrain[foot],
        com_height=gait.com_height(sample_times, default_com_height),  # (N_h,) for the (N_h,) times
        step_end_in_horizon=bool(_TIME_TOLERANCE < time_remaining <= horizon_steps * dt + _TIME_TOLERANCE),
        step_durations=np.array(durations),
    )


def handover_weights(elapsed_s: np.ndarray, handover_s: float) -> np.ndarray:
    """Share of the support on the new foot ``elapsed_s`` [s] into a double support of ``handover_s`` [s]: the
    smoothstep 3x^2 - 2x^3 of the controller's load ramp."""
    x = np.minimum(np.maximum(np.asarray(elapsed_s, dtype=float) / handover_s, 0.0), 1.0)  # np.clip, faster
    return x * x * (3.0 - 2.0 * x)


def _blend_handover(E_c: np.ndarray, gait: GaitSchedule, current: int, sample_times: np.ndarray,
                    step_offset: np.ndarray, foot: np.ndarray, handover_s: float) -> None:
    """Blend the rows of E_c in each future step's double support between the previous foot and the new one
    (in place; the current foot is the origin, so its share needs no column)."""
    rows = np.flatnonzero((foot > 0) & (step_offset == foot))
    if rows.size == 0:
        return
    k = foot[rows]  # future step of each sample, 1..N_f
    starts = np.array([gait.step_start_time(current + j) for j in range(1, int(k.max()) + 1)])  # per step
    share = handover_weights(sample_times[rows] - starts[k - 1], handover_s)
    # a share of 1 (past the hand-over) writes the 1 and 0 the rows already hold
    E_c[rows, k - 1] = share
    previous = k >= 2
    E_c[rows[previous], k[previous] - 2] = 1.0 - share[previous]


def periodic_lip_state(
    gait: GaitSchedule, omega0: float, support_side: str
) -> tuple[np.ndarray, np.ndarray]:
    """CoM position and velocity (2,) relative to the support foot at the START of a step on the periodic LIP gait.

    Sagittal: the DCM starts s / (e^{wT} - 1) ahead of the foot (11); the CoM starts at the midpoint
    behind the foot. Lateral: the DCM starts w / (1 + e^{wT}) from the support foot towards the other foot
    (the periodic solution of the lateral LIP with alternating feet), the CoM at the midpoint between the feet.
    """
    e = math.exp(omega0 * gait.step_period)
    length = gait.step_length
    width = gait.step_width
    inward = -1.0 if support_side == "left" else 1.0  # direction from the support foot to the other foot
    pos = np.array([-0.5 * length, 0.5 * inward * width])
    dcm = np.array([length / (e - 1.0), inward * width / (1.0 + e)])
    return pos, omega0 * (dcm - pos)
