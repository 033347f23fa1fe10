"""Built-in DCM/LIP stepping reference (``--planner lip``): the baseline the NMPC is compared with.

Linear inverted pendulum with constant CoM height z_c, omega = sqrt(g / z_c). The VRP (here the
ZMP/CoP reference) r(t) is piecewise linear: at the stance sole during single support, moving linearly
between the soles during double support. The reference DCM is the bounded solution

    xi(t) = omega * int_t^inf exp(-omega (s - t)) r(s) ds,

evaluated in closed form per linear segment; the reference CoM follows c_dot = omega (xi - c)
(integrated exactly each tick), so c_ddot = omega^2 (c - r) is the LIP dynamics.

Footstep adjustment (capture-point feedback): during single support the measured DCM error is
extrapolated to the touch-down time, e_td = (xi_meas - xi_ref) exp(omega (t_td - t)); the landing point
of the swing foot moves by gain * e_td (dead-band and bound from :class:`GaitConfig`), and the VRP
plan from the touch-down on uses the adjusted footstep.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from controller.config import GRAVITY, ContactConfig, GaitConfig
from controller.contact_schedule import ContactSchedule, StepTiming
from controller.reference import (
    LEFT,
    RIGHT,
    ControllerReference,
    FootReference,
    MeasuredState,
    scheduled_touchdowns,
)

_ADJUSTMENT_TOLERANCE = 1.0e-6
"""Footstep adjustment change below which the VRP plan is not rebuilt [m]."""
_DCM_HORIZON = 4.0
"""VRP plan beyond t + this horizon is ignored in the DCM integral (exp(-omega * 4 s) < 1e-7) [s]."""


def dcm_from_vrp(t: float, times: np.ndarray, points: np.ndarray, omega: float) -> np.ndarray:
    """Bounded DCM at t for a piecewise-linear VRP through (times, points), constant after the last.

    Args:
        times: (K,) increasing breakpoint times [s]; points: (K, d) VRP at the breakpoints [m].
    """
    if t >= times[-1]:
        return points[-1].copy()
    start = np.searchsorted(times, t, side="right")
    stop = min(len(times), np.searchsorted(times, t + _DCM_HORIZON, side="right") + 1)
    r_t = np.array([np.interp(t, times, points[:, j]) for j in range(points.shape[1])])
    tau = np.concatenate(([t], times[start:stop]))
    r = np.vstack((r_t, points[start:stop]))
    dt = np.diff(tau)
    safe_dt = np.where(dt > 0.0, dt, 1.0)
    slope = np.where(dt[:, None] > 0.0, np.diff(r, axis=0) / safe_dt[:, None], 0.0)
    decay = np.exp(-omega * (tau - t))
    xi = np.sum(decay[:-1, None] * (r[:-1] + slope / omega) - decay[1:, None] * (r[1:] + slope / omega), axis=0)
    return xi + decay[-1] * r[-1]


class VrpPlan:
    """Piecewise-linear VRP plan with its bounded DCM, O(log K) per evaluation.

    The DCM at the breakpoints follows from the backward recursion (constant VRP after the last):
    xi_K = r_K, xi_j = r_j + s_j / omega + (xi_{j+1} - r_{j+1} - s_j / omega) exp(-omega dt_j), with
    s_j the VRP slope on segment j; inside a segment xi(t) = r(t) + s_j / omega
    + (xi_{j+1} - r_{j+1} - s_j / omega) exp(-omega (t_{j+1} - t)). Equal to :func:`dcm_from_vrp`.

    Args:
        times: (K,) non-decreasing breakpoint times [s]; points: (K, d) VRP [m]; omega: LIP frequency [1/s].
    """

    def __init__(self, times: np.ndarray, points: np.ndarray, omega: float) -> None:
        self.times = np.asarray(times, float)
        self.points = np.asarray(points, float)
        self.omega = omega
        self._times_list = self.times.tolist()
        dt = np.diff(self.times)
        safe = np.where(dt > 0.0, dt, 1.0)
        self.slopes = np.where(dt[:, None] > 0.0, np.diff(self.points, axis=0) / safe[:, None], 0.0)
        # backward recursion on Python floats (the same operations as on the rows, without the
        # per-row numpy overhead: the plan is rebuilt whenever a footstep adjustment moves)
        decays = [math.exp(-omega * d) for d in dt.tolist()]
        xi = np.empty_like(self.points)
        for axis in range(self.points.shape[1]):
            points = self.points[:, axis].tolist()
            leads = (self.slopes[:, axis] / omega).tolist()
            column = [0.0] * len(points)
            nxt = column[-1] = points[-1]
            for j in range(len(decays) - 1, -1, -1):
                lead = leads[j]
                nxt = column[j] = points[j] + lead + (nxt - points[j + 1] - lead) * decays[j]
            xi[:, axis] = column
        self.breakpoint_dcm = xi

    def _segment(self, t: float) -> int:
        return bisect.bisect_right(self._times_list, t) - 1

    def vrp(self, t: float) -> np.ndarray:
        """VRP at t (constant before the first and after the last breakpoint)."""
        j = self._segment(t)
        if j < 0:
            return self.points[0].copy()
        if j >= len(self.times) - 1:
            return self.points[-1].copy()
        return self.points[j] + self.slopes[j] * (t - self.times[j])

    def dcm(self, t: float) -> np.ndarray:
        """Bounded DCM at t."""
        j = self._segment(t)
        if j >= len(self.times) - 1:
            return self.points[-1].copy()
        if j < 0:  # constant VRP before the first breakpoint
            decay = math.exp(-self.omega * (self.times[0] - t))
            return self.points[0] + (self.breakpoint_dcm[0] - self.points[0]) * decay
        lead = self.slopes[j] / self.omega
        r_t = self.points[j] + self.slopes[j] * (t - self.times[j])
        decay = math.exp(-self.omega * (self.times[j + 1] - t))
        return r_t + lead + (self.breakpoint_dcm[j + 1] - self.points[j + 1] - lead) * decay


class LipSteppingReference:
    """DCM/LIP stepping reference with footstep adjustment (a :class:`ReferenceSource`).

    Args:
        gait: timing and geometry.
        initial_com: measured CoM at t = 0 (3,) [m].
        initial_soles: (2, 3) sole positions at t = 0 (left, right) [m].
        contact: touch-down detection thresholds.
        dt: tick period [s].
        first_swing: foot that lifts first.
        point_feet: the VRP stays at the sole points (no lateral VRP offset).
        gravity: gravitational acceleration [m/s^2] (the robot model's).
    """

    def __init__(
        self,
        gait: GaitConfig,
        initial_com: np.ndarray,
        initial_soles: np.ndarray,
        contact: ContactConfig = ContactConfig(),
        dt: float = 0.001,
        first_swing: int = RIGHT,
        point_feet: bool = False,
        gravity: float = GRAVITY,
    ) -> None:
        self.gait = gait
        self.dt = dt
        self.point_feet = point_feet
        soles = np.asarray(initial_soles, float)
        self.ground_height = float(np.mean(soles[:, 2]))
        self.com_height = float(initial_com[2] - self.ground_height)
        self.omega = math.sqrt(gravity / self.com_height)
        t_ds = gait.step_period * gait.double_support_fraction
        self.t_ds = t_ds
        t_ss = gait.step_period - t_ds
        steps: list[StepTiming] = []
        self.nominal_targets: list[np.ndarray] = []
        foot = first_swing
        for i in range(gait.n_steps):
            liftoff = gait.initial_standing + i * gait.step_period
            steps.append(StepTiming(foot, liftoff, liftoff + t_ss))
            target = soles[foot].copy()
            target[0] += (i + 1) * gait.step_length
            self.nominal_targets.append(target.copy())
            foot = 1 - foot
        self.schedule = ContactSchedule(
            steps, t_ds, contact.touchdown_force_threshold, contact.touchdown_min_swing_fraction
        )
        self.initial_soles = soles
        self.vrp_offset = (np.zeros(2) if point_feet
                           else np.asarray(initial_com[:2], float) - soles[:, :2].mean(axis=0))
        self.adjustments = np.zeros((gait.n_steps, 2))  # in the VRP plan (CoM reference)
        self.landing_adjustments = np.zeros((gait.n_steps, 2))  # of the swing-foot landing points
        # the plan's VRP points are affine in the adjustments: points = points_0 + map @ adjustments
        self._nominal_plan = self._vrp_plan_direct(np.zeros((gait.n_steps, 2)))
        self._plan_map = np.zeros((len(self._nominal_plan.times), gait.n_steps))
        for i in range(gait.n_steps):
            unit = np.zeros((gait.n_steps, 2))
            unit[i, 0] = 1.0
            self._plan_map[:, i] = self._vrp_plan_direct(unit).points[:, 0] - self._nominal_plan.points[:, 0]
        self._plan = self._nominal_plan
        # nominal stance sole, landing offset and DCM offset at touch-down, per step (for the feedback)
        stance_soles = []
        feet_xy = [soles[k, :2].copy() for k in range(2)]
        for i, step in enumerate(steps):
            stance_soles.append(feet_xy[1 - step.foot].copy())
            feet_xy[step.foot] = self.nominal_targets[i][:2]
        self._nominal_stance = np.array(stance_soles).reshape(-1, 2)
        self._landing_offset = np.array([self.nominal_targets[i][:2] - self._nominal_stance[i]
                                         for i in range(len(steps))]).reshape(-1, 2)
        self._dcm_offset = np.array([
            self.dcm(step.touchdown_time, self._nominal_plan) - self._vrp_point(self._nominal_stance[i], 1 - step.foot)
            for i, step in enumerate(steps)]).reshape(-1, 2)
        self._liftoff_times = [step.liftoff_time for step in steps]
        self.track_measured_com = point_feet and gait.dcm_feedback_gain > 0.0
        self.com = np.asarray(initial_com, float).copy()
        self.com_vel = np.zeros(3)
        self._last_t: float | None = None
        self.end_time = self.schedule.end_time + gait.final_standing

    def steps_completed(self, t: float) -> int:
        """Steps whose scheduled touch-down is at or before ``t`` [s]."""
        return scheduled_touchdowns([step.touchdown_time for step in self.schedule.steps], t)

    # ------------------------------------------------------------------ plan
    def _footsteps(self, adjustments: np.ndarray) -> list[np.ndarray]:
        return [self.nominal_targets[i][:2] + adjustments[i] for i in range(self.gait.n_steps)]

    def _vrp_point(self, sole_xy: np.ndarray, foot: int) -> np.ndarray:
        offset = 0.0 if self.point_feet else self.gait.lateral_vrp_offset
        toward_mid = -1.0 if foot == LEFT else 1.0
        return sole_xy + self.vrp_offset + np.array([0.0, toward_mid * offset])

    def _vrp_plan(self, adjustments: np.ndarray) -> VrpPlan:
        """The VRP plan for the footstep adjustments (n_steps, 2) [m] (same as :meth:`_vrp_plan_direct`)."""
        nominal = self._nominal_plan
        return VrpPlan(nominal.times, nominal.points + self._plan_map @ adjustments, self.omega)

    def _vrp_plan_direct(self, adjustments: np.ndarray) -> VrpPlan:
        feet = [self.initial_soles[k, :2].copy() for k in range(2)]
        steps = self.schedule.steps
        times = [0.0]
        points = [np.mean(feet, axis=0) + self.vrp_offset]
        if not steps:
            return VrpPlan(np.array(times), np.array(points), self.omega)
        first = steps[0]
        times.append(max(first.liftoff_time - self.t_ds, 0.0))
        points.append(points[-1])
        footsteps = self._footsteps(adjustments)
        for i, s in enumerate(steps):
            stance = 1 - s.foot
            times += [s.liftoff_time, s.touchdown_time]
            points += [self._vrp_point(feet[stance], stance)] * 2
            feet[s.foot] = footsteps[i]
        last = steps[-1]
        times.append(last.touchdown_time + self.t_ds)
        points.append(np.mean(feet, axis=0) + self.vrp_offset)
        return VrpPlan(np.array(times), np.array(points), self.omega)

    def vrp(self, t: float, plan: VrpPlan | None = None) -> np.ndarray:
        """Reference VRP (2,) at t [m]."""
        return (plan or self._plan).vrp(t)

    def dcm(self, t: float, plan: VrpPlan | None = None) -> np.ndarray:
        """Reference DCM (2,) at t [m]."""
        return (plan or self._plan).dcm(t)

    # ------------------------------------------------------------------ per tick
    def _adjust_footstep(self, t: float, measured: MeasuredState) -> None:
        """Capture-point feedback on the landing point of the current swing.

        Absolute mode (finite feet): proportional action on the DCM error to the plan, extrapolated to
        the touch-down, e = (xi_meas - xi_plan(t)) exp(omega (t_td - t)), with a dead-band (the ankle
        strategy handles small errors). The plan used here excludes the current step's own
        adjustment, which enters the plan (hence the CoM reference) only after the touch-down,
        through a first-order filter: no feedback of the adjustment on itself, no reference jumps.
        Relative mode (translation invariant, point feet): with the VRP at the measured stance sole
        r_st the touch-down DCM is predicted as xi_td = r_st + (xi_meas - r_st) exp(omega (t_td - t));
        the nominal plan expects r_st + b (b: nominal DCM offset at touch-down); the landing point is
        the nominal offset from the measured stance sole plus the (filtered) correction, which also
        enters the plan at once. Corrections are gain * e, dead-banded, bounded, and frozen
        ``footstep_lock_time`` before the touch-down.
        """
        g = self.gait
        h = t - self._last_t if self._last_t is not None else self.dt
        alpha = 1.0 - math.exp(-h / g.footstep_adjustment_time_constant)
        i = bisect.bisect_right(self._liftoff_times, t) - 1
        changed = False
        if not g.relative_footstep_adjustment:
            # landed steps: their adjustment enters the plan smoothly
            for j in range(max(i - 1, 0), i + 1):
                if self.schedule.steps[j].touchdown_time <= t:
                    step_plan = self.adjustments[j] + alpha * (self.landing_adjustments[j] - self.adjustments[j])
                    if float(np.abs(step_plan - self.adjustments[j]).max()) > _ADJUSTMENT_TOLERANCE:
                        self.adjustments[j] = step_plan
                        changed = True
        if i >= 0:
            s = self.schedule.steps[i]
            if s.liftoff_time <= t < s.touchdown_time - g.footstep_lock_time:
                xi_meas = measured.com_position[:2] + measured.com_velocity[:2] / self.omega
                growth = math.exp(self.omega * (s.touchdown_time - t))
                if g.relative_footstep_adjustment:
                    stance = 1 - s.foot
                    stance_xy = measured.sole_positions[stance][:2]
                    r_st = self._vrp_point(stance_xy, stance)
                    error = (xi_meas - r_st) * growth - self._dcm_offset[i]
                    base = stance_xy + self._landing_offset[i] - self.nominal_targets[i][:2]
                else:
                    error = (xi_meas - self.dcm(t)) * growth
                    base = np.zeros(2)
                shrink = np.maximum(np.abs(error) - g.footstep_adjustment_deadband, 0.0) * np.sign(error)
                correction = np.clip(g.footstep_adjustment_gain * shrink, -g.max_footstep_adjustment,
                                     g.max_footstep_adjustment)
                target = base + correction
                # no leg crossing: keep at least the minimum step width to the stance foot
                stance = 1 - s.foot
                outward = 1.0 if s.foot == LEFT else -1.0
                stance_y = measured.sole_positions[stance][1]
                landing_y = self.nominal_targets[i][1] + target[1]
                if outward * (landing_y - stance_y) < g.min_step_width:
                    target[1] = stance_y + outward * g.min_step_width - self.nominal_targets[i][1]
                landing = self.landing_adjustments[i] + alpha * (target - self.landing_adjustments[i])
                self.landing_adjustments[i] = landing
                if g.relative_footstep_adjustment and float(np.abs(landing - self.adjustments[i]).max()) > _ADJUSTMENT_TOLERANCE:
                    self.adjustments[i] = landing
                    changed = True
        if changed:
            self._plan = self._vrp_plan(self.adjustments)

    def reference(self, t: float, measured: MeasuredState) -> ControllerReference:
        """Reference at time t (call once per tick, in increasing t)."""
        self.schedule.update(t, measured.normal_forces)
        if self.gait.footstep_adjustment_gain > 0.0:
            self._adjust_footstep(t, measured)
        xi = self.dcm(t)
        if self._last_t is not None:
            h = t - self._last_t
            decay = math.exp(-self.omega * h)
            self.com[:2] = xi + (self.com[:2] - xi) * decay
        self._last_t = t
        r = self.vrp(t)
        com = self.com.copy()
        vel = np.zeros(3)
        acc = np.zeros(3)
        if self.track_measured_com:
            # point feet: the task gets the measured CoM and the LIP acceleration about a VRP chosen by
            # DCM tracking, r = r_ref + k (xi_meas - xi_ref), restricted to what the contacts allow
            # (the stance point in single support, the segment between the feet in double support)
            com[:2] = measured.com_position[:2]
            vel[:2] = measured.com_velocity[:2]
            xi_meas = com[:2] + vel[:2] / self.omega
            r_cmd = r + self.gait.dcm_feedback_gain * (xi_meas - xi)
            states = [self.schedule.foot_state(t, k) for k in range(2)]
            feet_xy = [self._vrp_point(measured.sole_positions[k][:2], k) for k in range(2)]
            if states[0].in_contact and states[1].in_contact:
                seg = feet_xy[1] - feet_xy[0]
                lam = float(np.clip((r_cmd - feet_xy[0]) @ seg / (seg @ seg), 0.0, 1.0))
                r = feet_xy[0] + lam * seg
            else:
                r = feet_xy[0] if states[0].in_contact else feet_xy[1]
            acc[:2] = self.omega**2 * (com[:2] - r)
        else:
            vel[:2] = self.omega * (xi - self.com[:2])
            acc[:2] = self.omega**2 * (self.com[:2] - r)
        feet = []
        for k in range(2):
            state = self.schedule.foot_state(t, k)
            if state.step_index >= 0:
                s = self.schedule.steps[state.step_index]
                i = state.step_index
                target = np.empty(3)
                np.add(self.nominal_targets[i][:2], self.landing_adjustments[i], out=target[:2])
                target[2] = self.ground_height
                feet.append(FootReference(state.in_contact, state.load, target, 0.0, s.liftoff_time, s.touchdown_time))
            else:
                target = np.array([*measured.sole_positions[k][:2], self.ground_height])
                feet.append(FootReference(state.in_contact, state.load, target))
        zero = np.zeros(3)
        return ControllerReference(t, com, vel, acc, zero, zero, zero, (feet[0], feet[1]))
