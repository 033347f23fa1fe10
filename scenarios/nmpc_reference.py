"""The NMPC as a reference source of the whole-body controller (the closed loop of the paper, Section IV-B).

Every ``update_period`` (0.1 s, 10 Hz) the NMPC is re-solved from the measured state: CoM position and velocity
(Pinocchio on the MuJoCo state), pelvis roll/pitch and their rates, the measured position of the current stance
sole and the step index of the fixed-timing gait. Between updates its plan is sampled at the controller rate:
piecewise-constant accelerations integrated from the plan's initial state. At each update the difference between
the previous reference and the new plan (position, velocity and acceleration of the CoM and body angles) is
faded out with a quintic over ``blend_time``, so the reference is continuous in position, velocity and
acceleration across updates. The adjusted next footstep becomes the swing-foot landing target; the swing foot
lifts after the double support at the start of each step and lands at the step's end (or earlier on contact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controller.config import ContactConfig
from controller.contact_schedule import ContactSchedule, StepTiming
from controller.reference import (
    ALL_AXES,
    LEFT,
    RIGHT,
    ControllerReference,
    FootReference,
    MeasuredState,
    scheduled_touchdowns,
)
from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcState, Plan
from planner.ipf_model import natural_frequency
from planner.jit import kernel
from planner.qp_solvers import QP_SOLVERS
from planner.step_timing import StepTimingSearch
from planner.warm_up import load_kernels_once
from scenarios.nmpc_report import NmpcReport, NmpcUpdateRecord

SIDE_INDEX = {"left": LEFT, "right": RIGHT}
PITCH_CHANNEL = 4
"""The body pitch among the reference channels (c_x, c_y, c_z, theta_r, theta_p)."""
_TIME_TOLERANCE = 1e-9
"""Tolerance (s) when comparing a tick time with an update time."""


@dataclass(frozen=True)
class NmpcLoopConfig:
    """How the NMPC drives the controller.

    Attributes:
        update_period: time between NMPC updates (s); the paper's 10 Hz. Must be a multiple of the tick.
        blend_time: duration (s) over which the jump between the previous reference and a new plan is faded out.
        rate_filter_time_constant: first-order filter (s) on the finite-difference rates of the measured body angles.
        solver: QP solver of the SQP (``quadprog``, ``proxqp`` or ``daqp``; docs/tuning.md).
        body_angle_feedback: feed the measured roll/pitch of the body that realises the body angles (and their
            rates) to the NMPC (True: what the closed loop runs where the hip holds a push alone,
            ``scenarios.config.HipAlone``), or the body angles of the current reference (False, what it runs
            elsewhere: the flywheel state is the planner's own and the controller tracks it; docs/tuning.md).
        blend_body_pitch: fade the body pitch of a new plan in over ``blend_time`` like the CoM and the roll
            (True), or take it as planned (False, what the closed loop runs). Without body-angle feedback a plan
            starts from the reference's own flywheel angle and rate, so only the flywheel's acceleration steps;
            fading it delays the hip strategy by the blend. The roll is always faded (taken as planned, with the
            model's roll flywheel, it measured the same, docs/tuning.md).
        momentum_only_with_slack: the reference hands each axis of the plan's flywheel momentum
            (``ControllerReference.angular_momentum``, which the whole-body QP's angular-momentum task tracks) over
            only while the plan puts its CoP beyond the sole across it: the pitch while the CoP needs slack on x,
            the roll while it needs slack on y (the ankle alone cannot hold the plan, the flywheel must help)
            (True: set by ``ClosedLoopConfig.for_strategies`` where it builds the task), or both whenever the hip
            strategy is on (False).
    """

    update_period: float = 0.1
    blend_time: float = 0.3
    rate_filter_time_constant: float = 0.01
    solver: str = "daqp"
    body_angle_feedback: bool = False
    blend_body_pitch: bool = False
    momentum_only_with_slack: bool = False

    def __post_init__(self) -> None:
        for name in ("update_period", "blend_time", "rate_filter_time_constant"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"NmpcLoopConfig.{name} must be a positive time, got {value!r} s")
        if self.solver not in QP_SOLVERS:
            raise ValueError(f"NmpcLoopConfig.solver must be one of {', '.join(QP_SOLVERS)}, got {self.solver!r}")
        for name in ("body_angle_feedback", "blend_body_pitch", "momentum_only_with_slack"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"NmpcLoopConfig.{name} must be a bool, got {getattr(self, name)!r}")


FADE_ENTRIES = 9
"""Entries of the (3, 3) fade map of :func:`quintic_fade_matrix`."""


_REFERENCE_VALUES = 24
"""Entries of :func:`_write_reference_values`' array: the CoM's position, velocity and acceleration, the body
angles, their rates and accelerations, the flywheel's momentum rate and its momentum (3 each)."""


@kernel
def _write_reference_values(channels: np.ndarray, inertia_x: float, inertia_y: float, yaw: float, roll_axis: bool,
                            pitch_axis: bool, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Write the reference's vectors at one tick into ``out`` (24,) from the (3, 5) ``channels`` (rows value,
    rate, acceleration; columns CoM x, y, z, body roll, pitch): the CoM's rows, the body angles with the held
    ``yaw`` (its rate and acceleration zero), the flywheel's momentum rate (I_x, I_y) * the angles' accelerations,
    and its momentum (I_x, I_y) * their rates on the axes handed over (zero on the others and on z)."""
    for row in range(3):
        for k in range(3):
            out[3 * row + k] = channels[row, k]
        out[9 + 3 * row] = channels[row, 3]
        out[10 + 3 * row] = channels[row, 4]
        out[11 + 3 * row] = 0.0
    out[11] = yaw
    out[18] = inertia_x * channels[2, 3]
    out[19] = inertia_y * channels[2, 4]
    out[20] = 0.0
    out[21] = inertia_x * channels[1, 3] if roll_axis else 0.0
    out[22] = inertia_y * channels[1, 4] if pitch_axis else 0.0
    out[23] = 0.0


@kernel
def write_quintic_fade(tau: float, duration: float, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Write the entries of :func:`quintic_fade_matrix` row by row into ``out`` (9,) (the 1 kHz path fills its
    buffer with them instead of building an array).

    With s = tau / d, delta(tau) = e0 (1 - 10 s^3 + 15 s^4 - 6 s^5) + e1 d (s - 6 s^3 + 8 s^4 - 3 s^5)
    + e2 d^2 (s^2 - 3 s^3 + 3 s^4 - s^5) / 2; the rows are it and its first two derivatives.
    Zero after ``duration``. The powers are ``math.pow``'s (libm's, as Python's ``**`` of floats), so the
    entries are those of the same formula in Python, bit for bit.
    """
    if tau >= duration:
        for k in range(FADE_ENTRIES):
            out[k] = 0.0
        return
    d = duration
    s = tau / d
    s2 = s * s
    s3, s4, s5 = math.pow(s, 3.0), math.pow(s, 4.0), math.pow(s, 5.0)
    out[0] = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5
    out[1] = d * (s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5)
    out[2] = 0.5 * d * d * (s2 - 3.0 * s3 + 3.0 * s4 - s5)
    out[3] = (-30.0 * s2 + 60.0 * s3 - 30.0 * s4) / d
    out[4] = 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4
    out[5] = d * (s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4)
    out[6] = (-60.0 * s + 180.0 * s2 - 120.0 * s3) / (d * d)
    out[7] = (-36.0 * s + 96.0 * s2 - 60.0 * s3) / d
    out[8] = 1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3


def quintic_fade_matrix(tau: float, duration: float) -> np.ndarray:
    """(3, 3) map from an offset's (value, rate, acceleration) at the start of a fade to the (value, rate,
    acceleration) at ``tau`` [s] of the quintic that reaches zero with zero rate and acceleration at ``duration``
    (:func:`write_quintic_fade`). Zero after ``duration``.
    """
    entries = np.empty(FADE_ENTRIES)
    write_quintic_fade(float(tau), float(duration), entries)
    return entries.reshape(3, 3)


def quintic_fade(
    offset: np.ndarray, offset_rate: np.ndarray, offset_acc: np.ndarray, tau: float, duration: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic that starts at (offset, rate, acceleration) and reaches zero with zero rate and acceleration.

    Returns value, first and second derivative at ``tau`` (s) in [0, duration]; zero after ``duration``
    (:func:`quintic_fade_matrix`).
    """
    value, rate, acc = quintic_fade_matrix(tau, duration) @ np.array([offset, offset_rate, offset_acc], dtype=float)
    return value, rate, acc


@dataclass
class _Blend:
    """The jump faded out after an update: (3, 5) rows value, rate, acceleration of the CoM and body angles."""

    start: float
    offsets: np.ndarray = field(default_factory=lambda: np.zeros((3, 5)))


class NmpcReference:
    """A :class:`controller.reference.ReferenceSource` backed by the NMPC.

    Args:
        nmpc_config: NMPC configuration (weights preset, strategies, limits, robot mass and inertia).
        gait: the planner's gait schedule; its timing also drives the controller's contact schedule.
        initial_soles: (2, 3) sole positions at t = 0 (left, right), m.
        num_steps: number of steps scheduled.
        contact: touch-down detection thresholds of the controller.
        loop: update rate, blending and solver.
        initial_yaw: yaw held by the body-orientation task (rad).
    """

    def __init__(
        self,
        nmpc_config: NmpcConfig,
        gait: GaitSchedule,
        initial_soles: np.ndarray,
        num_steps: int,
        contact: ContactConfig = ContactConfig(),
        loop: NmpcLoopConfig = NmpcLoopConfig(),
        initial_yaw: float = 0.0,
    ) -> None:
        if abs(nmpc_config.dt - loop.update_period) > _TIME_TOLERANCE:
            raise ValueError(
                f"NMPC sampling time {nmpc_config.dt!r} s must equal the update period {loop.update_period!r} s"
            )
        if num_steps < 1:
            raise ValueError(f"num_steps must be >= 1, got {num_steps!r}")
        self.config = nmpc_config
        self.gait = gait
        self.loop = loop
        self.nmpc = Nmpc(nmpc_config, gait, solver=loop.solver)
        backup = self.nmpc.backup_solver
        load_kernels_once(nmpc_config, gait, initial_soles,
                          (self.nmpc.solver.name,) + (() if backup is None else (backup.name,)))
        self.timing = StepTimingSearch(nmpc_config.step_timing) if nmpc_config.strategies.timing else None
        self.initial_yaw = float(initial_yaw)
        self.initial_soles = np.asarray(initial_soles, dtype=float).copy()
        self.num_steps = num_steps
        steps = []
        for index in range(num_steps):
            swing = RIGHT if gait.support_side(index) == "left" else LEFT
            steps.append(StepTiming(swing, gait.liftoff_time(index), gait.step_end_time(index)))
        self.schedule = ContactSchedule(
            steps, gait.double_support_duration, contact.touchdown_force_threshold, contact.touchdown_min_swing_fraction
        )
        self.end_time = gait.step_end_time(num_steps - 1)
        self.plan: Plan | None = None
        self._momentum_axes: tuple[bool, bool, bool] | None = None
        self.updates: list[NmpcUpdateRecord] = []
        self._next_update = 0.0
        self._blend = _Blend(start=-math.inf)
        self._landing = [self.initial_soles[LEFT].copy(), self.initial_soles[RIGHT].copy()]
        self._last_rpy: tuple[float, float] | None = None
        self._rpy_rate = (0.0, 0.0)
        self._last_time: float | None = None
        self._fade = np.zeros((3, 3))
        self._fade_entries = self._fade.reshape(FADE_ENTRIES)  # a view: filling it fills the fade map
        # the per-tick kernels loaded now, not in the loop
        write_quintic_fade(0.0, loop.blend_time, self._fade_entries)
        _write_reference_values(np.zeros((3, 5)), 0.0, 0.0, 0.0, False, False, np.empty(_REFERENCE_VALUES))

    # -- measured state -----------------------------------------------------------------------------------------
    @staticmethod
    def _body_angles(measured: MeasuredState) -> np.ndarray:
        """Measured roll/pitch of the body that realises the planner's body angles (torso or pelvis)."""
        return np.asarray(measured.realising_body_rpy[:2], dtype=float)

    def _filter_body_rates(self, t: float, measured: MeasuredState) -> None:
        """Advance the first-order filter of the finite-difference roll/pitch rates to ``t`` [s].

        In Python floats, per angle: the same operations as the (2,) arrays they stand for, element by element."""
        rpy = measured.realising_body_rpy
        roll, pitch = float(rpy[0]), float(rpy[1])
        if self._last_rpy is not None and self._last_time is not None and t > self._last_time:
            step = t - self._last_time
            alpha = step / (self.loop.rate_filter_time_constant + step)
            (last_roll, last_pitch), (roll_rate, pitch_rate) = self._last_rpy, self._rpy_rate
            raw_roll, raw_pitch = (roll - last_roll) / step, (pitch - last_pitch) / step
            self._rpy_rate = (roll_rate + alpha * (raw_roll - roll_rate), pitch_rate + alpha * (raw_pitch - pitch_rate))
        self._last_rpy, self._last_time = (roll, pitch), t

    def nmpc_state(self, t: float, measured: MeasuredState, theta_rate: np.ndarray) -> NmpcState:
        """The NMPC's view of the measured state at ``t``."""
        step_index = int(self.gait.step_index(t))
        side = self.gait.support_side(step_index)
        trailing = 1 - SIDE_INDEX[side]
        # While the trailing foot is still down (double support), the CoP may be anywhere between both feet.
        trailing_down = self.schedule.foot_state(t, trailing).in_contact
        return NmpcState(
            time=t,
            com_pos=measured.com_position,
            com_vel=measured.com_velocity,
            theta=self._body_angles(measured),
            theta_rate=theta_rate,
            support_foot_pos=measured.sole_positions[SIDE_INDEX[side]],
            support_side=side,
            step_index=step_index,
            trailing_foot_pos=measured.sole_positions[trailing] if trailing_down else None,
        )

    # -- plan sampling ------------------------------------------------------------------------------------------
    def _plan_channels(self, t: float) -> np.ndarray:
        """(3, 5) plan at ``t``: rows value, rate, acceleration; columns CoM (x, y, z), body roll and pitch."""
        assert self.plan is not None
        return self.plan.channels_at(min(max(t, self.plan.time), self.plan.horizon_end))

    def _channels(self, t: float) -> np.ndarray:
        """(3, 5) reference at ``t``: the plan plus what is left of the last update's jump."""
        channels = self._plan_channels(t)
        tau = t - self._blend.start
        if tau < self.loop.blend_time:
            write_quintic_fade(tau, self.loop.blend_time, self._fade_entries)
            channels += self._fade.dot(self._blend.offsets)  # the @ operator's bits, faster at (3, 3) @ (3, 5)
        return channels

    def _dcm_error(self, t: float, measured: MeasuredState, previous: np.ndarray | None) -> np.ndarray | None:
        """(2,) measured DCM minus the reference's at ``t`` (the plan being tracked), x and y [m]; None before a
        plan."""
        if previous is None:
            return None
        omega = float(natural_frequency(self.config.gravity, float(self.gait.com_height(t, self.config.com_height))))
        measured_dcm = measured.com_position[:2] + measured.com_velocity[:2] / omega
        reference_dcm = previous[0][:2] + previous[1][:2] / omega
        return measured_dcm - reference_dcm

    def _retime(self, step: int) -> None:
        """Move the contact schedule of ``step`` and the later steps to the NMPC's (adapted) gait."""
        gait = self.nmpc.gait
        for index in range(step, self.num_steps):
            liftoff = self.schedule.steps[index].liftoff_time if index == step else gait.liftoff_time(index)
            self.schedule.retime(index, liftoff, gait.step_end_time(index))
        self.gait = gait
        self.end_time = gait.step_end_time(self.num_steps - 1)

    def _plan(self, state: NmpcState, dcm_error: np.ndarray | None) -> tuple[Plan, float, float, bool, float]:
        """(plan, touch-down of the current step, next step's duration, timing searched, update time [s]); the
        step-timing search is triggered by the distance ``dcm_error`` (None, before a plan: 0)."""
        step = state.step_index
        if self.timing is None:
            plan = self.nmpc.update(state)
            return plan, self.gait.step_end_time(step), self.gait.step_duration(step + 1), False, \
                plan.stats.solve_time_s
        before = self.gait.step_end_time(step), self.gait.step_duration(step + 1)
        distance = 0.0 if dcm_error is None else float(np.linalg.norm(dcm_error))
        decision = self.timing.update(self.nmpc, state, distance)
        if (decision.touchdown_s, decision.next_duration_s) != before:
            self._retime(step)
        return decision.plan, decision.touchdown_s, decision.next_duration_s, decision.searched, \
            decision.solve_time_s

    def _update(self, t: float, measured: MeasuredState, theta_rate: np.ndarray) -> None:
        previous = self._channels(t) if self.plan is not None else None
        state = self.nmpc_state(t, measured, theta_rate)
        if not self.loop.body_angle_feedback:
            # The flywheel state is the reference's own (upright and at rest before the first plan).
            state.theta = previous[0][3:5].copy() if previous is not None else np.zeros(2)
            state.theta_rate = previous[1][3:5].copy() if previous is not None else np.zeros(2)
        dcm_error = self._dcm_error(t, measured, previous)
        plan, touchdown, next_duration, searched, solve_time = self._plan(state, dcm_error)
        self.plan = plan
        self._momentum_axes = self._handed_axes(plan)
        if previous is not None:
            self._blend = _Blend(t, previous - self._plan_channels(t))
            if not (self.loop.blend_body_pitch or self.loop.body_angle_feedback):
                self._blend.offsets[:, PITCH_CHANNEL] = 0.0
        self.updates.append(
            NmpcUpdateRecord(
                time=t,
                solve_time_s=solve_time,
                iterations=plan.stats.iterations,
                status=plan.stats.label,
                epsilon=plan.stats.epsilon,
                slacks=plan.slacks.copy(),
                step_location=plan.step_locations[0].copy(),
                step_location_ref=plan.step_locations_ref[0].copy(),
                final_dcm_offset=plan.final_dcm_offset.copy(),
                dcm_bounds=plan.dcm_bounds.copy(),
                final_dcm_in_horizon=bool(plan.final_dcm_in_horizon),
                planned_cop=plan.cop[0].copy(),
                support_location=plan.support_location[0].copy(),
                support_side=plan.support_side,
                step_index=plan.step_index,
                touchdown_time=touchdown,
                next_step_duration=next_duration,
                timing_searched=searched,
                dcm_error=np.full(2, np.nan) if dcm_error is None else dcm_error,
            )
        )

    # -- the reference ------------------------------------------------------------------------------------------
    def reference(self, t: float, measured: MeasuredState) -> ControllerReference:
        """Reference at time ``t`` (call once per tick, in increasing time)."""
        self.schedule.update(t, measured.normal_forces)
        self._filter_body_rates(t, measured)
        if t >= self._next_update - _TIME_TOLERANCE:
            self._update(t, measured, np.array(self._rpy_rate))
            self._next_update += self.loop.update_period
            while self._next_update <= t + _TIME_TOLERANCE:
                self._next_update += self.loop.update_period
        channels = self._channels(t)
        assert self.plan is not None
        # the reference's vectors: views of one new array, written by one kernel
        config, axes = self.config, self._momentum_axes
        values = np.empty(_REFERENCE_VALUES)
        _write_reference_values(channels, config.inertia_x, config.inertia_y, self.initial_yaw,
                                axes is not None and axes[0], axes is not None and axes[1], values)
        return ControllerReference(
            t, values[0:3], values[3:6], values[6:9], values[9:12], values[12:15], values[15:18],
            (self._foot_reference(t, LEFT, measured), self._foot_reference(t, RIGHT, measured)),
            values[18:21], None if axes is None else values[21:24], axes or ALL_AXES,
        )

    def _foot_reference(self, t: float, foot: int, measured: MeasuredState) -> FootReference:
        """Contact state and target of ``foot`` at ``t``: a swinging foot lands on the NMPC's adjusted next
        footstep, a stance foot holds its measured position."""
        assert self.plan is not None
        state = self.schedule.foot_state(t, foot)
        if state.step_index < 0:
            return FootReference(state.in_contact, state.load, measured.sole_positions[foot].copy(), self.initial_yaw)
        step = self.schedule.steps[state.step_index]
        if state.in_contact:
            target = measured.sole_positions[foot].copy()
        else:
            target = self._landing[foot] = self.plan.step_locations[0].copy()
        return FootReference(state.in_contact, state.load, target, self.initial_yaw, step.liftoff_time,
                             step.touchdown_time)

    def _handed_axes(self, plan: Plan) -> tuple[bool, bool, bool] | None:
        """The axes of ``plan``'s flywheel momentum its references hand over (None: none), decided at each update:
        none with the hip strategy off; with ``loop.momentum_only_with_slack`` the roll while the plan's CoP has
        a non-zero slack on y, the pitch while it has one on x (and the yaw, planned zero, with either); else all."""
        if not self.config.strategies.hip:
            return None
        if not self.loop.momentum_only_with_slack:
            return ALL_AXES
        slack = np.abs(plan.slacks)
        roll, pitch = bool(slack[2:].max() > 0.0), bool(slack[:2].max() > 0.0)
        return (roll, pitch, True) if roll or pitch else None

    def steps_completed(self, t: float) -> int:
        """Steps whose scheduled touch-down is at or before ``t`` [s]."""
        return scheduled_touchdowns([step.touchdown_time for step in self.schedule.steps], t)

    def report(self) -> NmpcReport:
        """The updates so far, as figures and a 10 Hz series."""
        backup = self.nmpc.backup_solver
        return NmpcReport.of(self.updates, self.nmpc.solver.name, None if backup is None else backup.name,
                             self.nmpc.backup_solves)
