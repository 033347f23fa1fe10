"""Small observers of the closed loop: each watches every tick and reports one group of figures.

:class:`~sim.closed_loop.ClosedLoop` calls ``observer.on_tick(tick)`` once per 1 kHz tick, after the controller has
produced the torques and before MuJoCo steps; ``observer.report()`` gives the observer's figures at the end of the
run. An observer only reads the :class:`TickRecord`; none of them changes the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np

from controller.jit import kernel
from controller.reference import ControllerReference, MeasuredState
from controller.robot_model import RobotModel
from controller.wbc import WbcOutput
from sim.push import PushSchedule

SLIP_CONTACT_SETTLE_S = 0.02
"""Time after a touch-down before the stance sole position is latched for the slip measure [s]."""


@dataclass(slots=True)
class TickRecord:
    """What one tick measured and commanded (one object, updated in place every tick).

    Attributes:
        index: tick number since the start (0, 1, ...).
        time: simulation time at the start of the tick [s].
        measured: the measured state handed to the reference source.
        reference: the reference of this tick.
        output: the whole-body controller's output.
        torque: the torques sent to MuJoCo, Pinocchio joint order [N m].
        normal_forces: (2,) measured vertical contact force per foot [N].
        cops: per-foot measured CoP (world, on the sole plane) or None without contact [m].
        robot: the controller's robot model, updated to this tick's state.
        data: the MuJoCo data of this tick (before the step).
        model_update_s: wall time of the model update (kinematics and dynamics) [s].
        controller_s: wall time of the controller step (QP build and solve) [s].
        reference_s: wall time of the reference source (an NMPC update included when one falls due) [s].
        previous_tick_s: wall time of the whole previous tick, MuJoCo step included (NaN on the first) [s].
    """

    index: int
    time: float
    measured: MeasuredState
    reference: ControllerReference
    output: WbcOutput
    torque: np.ndarray
    normal_forces: np.ndarray
    cops: list[np.ndarray | None]
    robot: RobotModel
    data: mujoco.MjData
    model_update_s: float = 0.0
    controller_s: float = 0.0
    reference_s: float = 0.0
    previous_tick_s: float = math.nan


class Observer(Protocol):
    """A watcher of the closed loop."""

    def on_tick(self, tick: TickRecord) -> None:
        """Look at one tick."""
        ...


# ---------------------------------------------------------------------------------------------------------------
# torques
# ---------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TorqueFigures:
    """Torques sent to the robot.

    Attributes:
        max_abs_torque_ratio: largest |tau| / limit over all joints and ticks [-].
        max_torque_step_Nm: largest change of one joint torque between two ticks [N m].
        max_torque_step_time_s: when it happened [s].
    """

    max_abs_torque_ratio: float
    max_torque_step_Nm: float
    max_torque_step_time_s: float


class TorqueObserver:
    """Largest torque ratio to the limits, and the largest torque step between ticks (one kernel call a tick)."""

    def __init__(self, limits: np.ndarray) -> None:
        self._inverse_limits = 1.0 / np.asarray(limits, dtype=float)
        self._previous = np.zeros(self._inverse_limits.size)
        # the kernel loaded now, not in the loop's first tick
        _torque_maxima(np.zeros_like(self._previous), self._inverse_limits, np.zeros_like(self._previous))
        self._has_previous = False
        self.max_ratio = 0.0
        self.max_step = 0.0
        self.max_step_time = 0.0

    def on_tick(self, tick: TickRecord) -> None:
        ratio, step = _torque_maxima(tick.torque, self._inverse_limits, self._previous)
        self.max_ratio = max(self.max_ratio, ratio)
        if not self._has_previous:
            self._has_previous = True
            return
        if step > self.max_step:
            self.max_step, self.max_step_time = step, tick.time

    def report(self) -> TorqueFigures:
        return TorqueFigures(self.max_ratio, self.max_step, self.max_step_time)


@kernel
def _torque_maxima(torque: np.ndarray, inverse_limits: np.ndarray,
                   previous: np.ndarray) -> tuple[float, float]:  # pragma: no cover - compiled
    """(max |tau| / limit, max |tau - previous tau|) over the joints, a NaN propagated as numpy's maximum does;
    ``previous`` becomes ``torque``."""
    ratio = step = 0.0
    for j in range(torque.shape[0]):
        value = abs(torque[j] * inverse_limits[j])
        if value > ratio or math.isnan(value):  # nothing is above a NaN: it stays
            ratio = value
        change = abs(torque[j] - previous[j])
        if change > step or math.isnan(change):
            step = change
        previous[j] = torque[j]
    return ratio, step


# ---------------------------------------------------------------------------------------------------------------
# foot slip
# ---------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SlipFigures:
    """Horizontal slip of the stance soles.

    Attributes:
        max_foot_slip_m: largest horizontal displacement of a stance sole from where it settled [m].
        max_foot_slip_per_step_m: that displacement for every stance period, in order [m].
    """

    max_foot_slip_m: float
    max_foot_slip_per_step_m: tuple[float, ...]


class SlipObserver:
    """Slip of each stance sole from its position latched shortly after touch-down, per stance period."""

    def __init__(self, settle_s: float = SLIP_CONTACT_SETTLE_S) -> None:
        self.settle_s = settle_s
        self._anchor: list[tuple[float, float] | None] = [None, None]  # (x, y) [m]
        self._current = [0.0, 0.0]
        self._since = [0.0, 0.0]
        self._was_in_contact = [True, True]
        self.per_step: list[float] = []
        self.max_slip = 0.0

    def on_tick(self, tick: TickRecord) -> None:
        soles = tick.measured.sole_positions.tolist()  # Python floats: the same differences as the arrays', cheaper
        for k, foot in enumerate(tick.reference.feet):
            contact = foot.in_contact
            if contact and not self._was_in_contact[k]:
                self._since[k], self._anchor[k] = tick.time, None
            if not contact and self._was_in_contact[k] and self._anchor[k] is not None:
                self.per_step.append(self._current[k])
                self._anchor[k] = None
            if contact and tick.cops[k] is not None and tick.time - self._since[k] >= self.settle_s:
                x, y = soles[k][0], soles[k][1]
                if self._anchor[k] is None:
                    self._anchor[k] = x, y
                    self._current[k] = 0.0
                anchor_x, anchor_y = self._anchor[k]
                self._current[k] = max(self._current[k], math.hypot(x - anchor_x, y - anchor_y))
                self.max_slip = max(self.max_slip, self._current[k])
            self._was_in_contact[k] = contact

    def report(self) -> SlipFigures:
        open_periods = [self._current[k] for k in range(2) if self._anchor[k] is not None]
        return SlipFigures(self.max_slip, tuple(self.per_step + open_periods))


# ---------------------------------------------------------------------------------------------------------------
# CoP inside the stance sole in single support
# ---------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SupportCopFigures:
    """The measured CoP in single support, against the stance sole.

    Attributes:
        single_support_ticks: ticks with exactly one foot in contact (by the reference) [-].
        single_support_cop_outside_ticks: of those, ticks with the CoP outside the sole or missing [-].
        single_support_cop_missing_ticks: of those, ticks without a measured CoP under the stance foot [-].
        single_support_min_cop_margin_m: smallest distance of the CoP inside the sole edges (negative: outside),
            None without single support [m].
    """

    single_support_ticks: int
    single_support_cop_outside_ticks: int
    single_support_cop_missing_ticks: int
    single_support_min_cop_margin_m: float | None


class SupportCopObserver:
    """Margin of the measured CoP inside the stance sole, each single-support tick."""

    def __init__(self, sole_half_sizes: np.ndarray) -> None:
        # (2, 2): half length, half width per foot, as Python floats (read one by one every tick)
        self._half: list[list[float]] = np.asarray(sole_half_sizes, dtype=float).tolist()
        self.ticks = self.outside = self.missing = 0
        self.min_margin = math.inf

    def on_tick(self, tick: TickRecord) -> None:
        feet = tick.reference.feet
        if feet[0].in_contact == feet[1].in_contact:
            return
        k = 0 if feet[0].in_contact else 1
        self.ticks += 1
        cop = tick.cops[k]
        if cop is None:
            self.missing += 1
            self.outside += 1
            return
        # R^T (cop - sole) as ndarray.dot: the same bits as the @ operator, a third of its time on a transposed view
        local_x, local_y, _ = tick.robot.sole_rotation(k).T.dot(cop - tick.measured.sole_positions[k]).tolist()
        half_length, half_width = self._half[k]
        margin = min(half_length - abs(local_x), half_width - abs(local_y))
        self.min_margin = min(self.min_margin, margin)
        if margin < 0.0:
            self.outside += 1

    def report(self) -> SupportCopFigures:
        margin = self.min_margin if math.isfinite(self.min_margin) else None
        return SupportCopFigures(self.ticks, self.outside, self.missing, margin)


# ---------------------------------------------------------------------------------------------------------------
# solver statuses and timing
# ---------------------------------------------------------------------------------------------------------------
MAX_FAILURE_TIMES = 100
"""At most this many failure times are kept [-]."""


@dataclass(frozen=True)
class SolverFigures:
    """Outcome of the whole-body QP over the run.

    Attributes:
        qp_failures: ticks whose QP failed and fell back to damped torques [-].
        first_failure_status: what the first failed tick reported, or None.
        qp_failure_times_s: when the QP failed (the first 100 ticks) [s].
    """

    qp_failures: int
    first_failure_status: str | None
    qp_failure_times_s: tuple[float, ...]


class SolverObserver:
    """Counts the whole-body QP's fallbacks."""

    def __init__(self) -> None:
        self.failures = 0
        self.first_failure: str | None = None
        self.failure_times: list[float] = []

    def on_tick(self, tick: TickRecord) -> None:
        output = tick.output
        if output.ok:
            return
        self.failures += 1
        if self.first_failure is None:
            self.first_failure = output.status_text
        if len(self.failure_times) < MAX_FAILURE_TIMES:
            self.failure_times.append(tick.time)

    def report(self) -> SolverFigures:
        return SolverFigures(self.failures, self.first_failure, tuple(self.failure_times))


@dataclass(frozen=True)
class Percentiles:
    """Median and 99th percentile of a timing series."""

    median: float
    p99: float

    @classmethod
    def of(cls, values: np.ndarray, scale: float) -> "Percentiles":
        """Percentiles of ``values`` times ``scale`` (NaN for an empty series)."""
        if values.size == 0:
            return cls(math.nan, math.nan)
        median, p99 = np.percentile(values, (50, 99)) * scale
        return cls(float(median), float(p99))


@dataclass(frozen=True)
class TimingFigures:
    """Wall time of the whole-body controller per tick.

    Attributes:
        wbc_step_ms: model update + QP build + solve [ms].
        kinematics_dynamics_us, qp_build_us, qp_solve_us: its parts [us].
        tick_us: the whole tick, MuJoCo step included [us].
        reference_us: the reference source (NMPC updates included) [us].
        outside_controller_us: the rest of the tick: state conversion, contact sensing, observers, pushes,
            MuJoCo step and checks [us].
    """

    wbc_step_ms: Percentiles
    kinematics_dynamics_us: Percentiles
    qp_build_us: Percentiles
    qp_solve_us: Percentiles
    tick_us: Percentiles = Percentiles(math.nan, math.nan)
    reference_us: Percentiles = Percentiles(math.nan, math.nan)
    outside_controller_us: Percentiles = Percentiles(math.nan, math.nan)


TIMING_COLUMNS = 5
"""Columns of the timing rows: model update, QP build, QP solve, reference source, whole tick [s]."""


class TimingObserver:
    """Per-tick wall times: the controller's model update, QP build and QP solve, the reference source, and the
    whole tick (read one tick later, when it is complete)."""

    def __init__(self) -> None:
        # per tick: model update, QP build, QP solve, reference source, the whole *previous* tick [s]
        self._rows: list[tuple[float, float, float, float, float]] = []

    def on_tick(self, tick: TickRecord) -> None:
        solve = tick.output.solve_time_s
        self._rows.append((tick.model_update_s, tick.controller_s - solve, solve, tick.reference_s,
                           tick.previous_tick_s))

    def _times(self) -> np.ndarray:
        """(ticks, 5) rows of :data:`TIMING_COLUMNS`, each tick's total on its own row (NaN on the last) [s]."""
        times = np.array(self._rows, dtype=float).reshape(-1, TIMING_COLUMNS)
        if len(times):
            times[:-1, 4] = times[1:, 4]  # a tick's total is read at the next tick
            times[-1, 4] = math.nan
        return times

    def report(self) -> TimingFigures:
        times = self._times()
        complete = times[np.isfinite(times[:, 4])]
        outside = complete[:, 4] - complete[:, :4].sum(axis=1)
        return TimingFigures(
            Percentiles.of(times[:, :3].sum(axis=1), 1e3),
            Percentiles.of(times[:, 0], 1e6), Percentiles.of(times[:, 1], 1e6), Percentiles.of(times[:, 2], 1e6),
            Percentiles.of(complete[:, 4], 1e6), Percentiles.of(times[:, 3], 1e6), Percentiles.of(outside, 1e6),
        )


# ---------------------------------------------------------------------------------------------------------------
# the stance foot at each push
# ---------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PushContact:
    """The support of the robot when a push started.

    Attributes:
        stance_foot: 0 (left) or 1 (right): the foot in contact that stays down longest.
        lateral_sign: +1 when that foot is left of the CoM, -1 when right (world y) [-].
    """

    stance_foot: int
    lateral_sign: float


def stance_foot(reference: ControllerReference) -> int:
    """The foot that carries the robot: the only one in contact, or of two, the one that lifts off later."""
    left, right = reference.feet
    if left.in_contact != right.in_contact:
        return 0 if left.in_contact else 1
    return 0 if left.liftoff_time >= right.liftoff_time else 1


class PushObserver:
    """Notes the stance foot at the first tick of every push."""

    def __init__(self, pushes: PushSchedule) -> None:
        self.pushes = pushes
        self.contacts: list[PushContact | None] = [None] * len(pushes.pushes)
        self._timestep = float(pushes.model.opt.timestep)

    def on_tick(self, tick: TickRecord) -> None:
        for index, push in enumerate(self.pushes.pushes):
            if self.contacts[index] is None and push.is_active(tick.time, self._timestep):
                foot = stance_foot(tick.reference)
                offset = tick.measured.sole_positions[foot][1] - tick.measured.com_position[1]
                self.contacts[index] = PushContact(foot, 1.0 if offset >= 0.0 else -1.0)

    def report(self) -> tuple[PushContact | None, ...]:
        return tuple(self.contacts)
