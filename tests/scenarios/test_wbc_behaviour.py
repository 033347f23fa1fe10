"""Closed-loop behaviours of the whole-body controller in MuJoCo with its own references (standing, sway, the
LIP/DCM stepping baseline). Each run is shared by the tests that read it; durations are just long enough to show
the behaviour. Controller at 1 kHz, MuJoCo ground-truth state."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from controller.config import GaitConfig, TaskWeights, WbcConfig
from controller.lip_reference import LipSteppingReference
from controller.standing_reference import BodyPitchConfig, CrouchConfig, StandingReference, SwayConfig
from scenarios.config import STAIRS_LEG_POSTURE_WEIGHT
from scenarios.sources import LIP_POINT_FEET_GAIT
from sim.push import Push

from loop_testing import run_source

STAND_DURATION = 10.0
PUSH_FORCE, PUSH_TIME, PUSH_DURATION = 40.0, 1.0, 0.1
PITCH_DEG = 5.0
MAX_TORQUE_STEP = 2.0
"""Largest accepted change of any joint torque between two 1 kHz ticks while stepping [N m]."""
TORQUE_LIMIT_MARGIN = WbcConfig().torque_limit_margin
"""The QP keeps every torque within this share of its limit (the clip at the full limit never acts)."""


def standing(**options):
    return lambda initial: StandingReference(initial.com, initial.soles, **options)


def lip(gait: GaitConfig, point_feet: bool = False):
    return lambda initial: LipSteppingReference(gait, initial.com, initial.soles, WbcConfig().contact, initial.dt,
                                                point_feet=point_feet, gravity=initial.gravity)


@pytest.fixture(scope="module")
def stand():
    return run_source(standing(), STAND_DURATION)[0]


@pytest.fixture(scope="module", params=[0.0, 90.0], ids=["forward", "leftward"])
def pushed(request):
    return run_source(standing(), 4.0, pushes=[Push(PUSH_FORCE, request.param, PUSH_TIME, PUSH_DURATION)])[0]


@pytest.fixture(scope="module")
def step_in_place():
    return run_source(lip(GaitConfig()))


@pytest.mark.slow
def test_stands_ten_seconds(stand):
    assert not stand.fell
    assert stand.outcome.sim_time_s == pytest.approx(STAND_DURATION, abs=2e-3)
    assert np.linalg.norm(stand.com_final - stand.com_initial) < 5e-4  # measured 0.16 mm
    assert stand.torque.max_abs_torque_ratio <= TORQUE_LIMIT_MARGIN + 1e-9
    assert stand.solver.qp_failures == 0
    assert stand.controller_rate_hz == pytest.approx(1000.0)


def test_survives_pelvis_push_with_ankle_strategy(pushed):
    assert not pushed.fell
    com = pushed.series.com
    deviation = np.linalg.norm(com[:, :2] - pushed.com_initial[:2], axis=1)
    assert deviation.max() > 2.5e-3, "the push did not move the robot"  # measured 5.2 mm (forward), 5.9 mm (left)
    assert np.linalg.norm(pushed.com_final[:2] - pushed.com_initial[:2]) < 1e-4  # measured 5 and 26 um
    assert pushed.torque.max_abs_torque_ratio <= TORQUE_LIMIT_MARGIN + 1e-9
    assert pushed.series.in_contact.all()  # the ankle strategy alone: both feet stay down


def test_tracks_lateral_sway():
    sway = run_source(standing(sway=SwayConfig()), 6.0)[0]
    assert not sway.fell
    series = sway.series
    steady = series.t >= 1.0
    ref = series.com_ref
    assert ref[steady, 1].max() - ref[0, 1] == pytest.approx(0.03, abs=1e-3)
    assert ref[0, 1] - ref[steady, 1].min() == pytest.approx(0.03, abs=1e-3)
    rms = math.sqrt(float(np.mean((series.com[:, 1] - ref[:, 1]) ** 2)))
    assert rms < 0.004  # measured 2.5 mm
    assert np.degrees(series.sole_tilt).max() < 1.0
    assert np.abs(series.sole_pos[:, :, 2] - series.sole_pos[0, :, 2]).max() < 1e-3


@pytest.mark.slow
def test_steps_in_place_twenty_steps(step_in_place):
    run, source = step_in_place
    assert not run.fell
    assert run.steps_completed == 20
    assert max(run.slip.max_foot_slip_per_step_m) < 2e-3  # measured 0.66 mm
    assert run.support_cop.single_support_ticks > 10_000  # 20 single supports of 0.64 s
    assert run.support_cop.single_support_cop_outside_ticks == 0
    assert run.solver.qp_failures == 0
    assert run.torque.max_abs_torque_ratio <= TORQUE_LIMIT_MARGIN + 1e-9
    assert run.torque.max_torque_step_Nm < MAX_TORQUE_STEP  # smooth force hand-over at lift-off and touch-down


@pytest.mark.slow
def test_walks_forward_ten_steps():
    run, _ = run_source(lip(replace(GaitConfig(), step_length=0.10, n_steps=10)))
    assert not run.fell
    assert run.steps_completed == 10
    soles = run.series.sole_pos
    assert soles[-1, :, 0].mean() - soles[0, :, 0].mean() == pytest.approx(0.95, abs=0.05)
    assert run.com_final[0] - run.com_initial[0] > 0.85


@pytest.mark.slow
def test_point_feet_step_in_place():
    run, _ = run_source(lip(LIP_POINT_FEET_GAIT, point_feet=True), feet="point")
    assert not run.fell
    assert run.steps_completed >= 20


def test_pelvis_follows_pitch_reference():
    pitch = BodyPitchConfig(pitch=math.radians(PITCH_DEG))
    run, _ = run_source(standing(body_pitch=pitch), 3.0, wbc=WbcConfig(body_rotation="pelvis"))
    assert not run.fell
    settled = run.series.t >= 2.0
    measured = np.degrees(run.series.base_rpy[settled, 1])
    assert np.degrees(run.series.body_rpy_ref[settled, 1]).min() == pytest.approx(PITCH_DEG)
    assert np.abs(measured - PITCH_DEG).max() < 0.2  # measured 0.06 deg


class _MovingFootsteps:
    """Wraps the LIP reference and moves each swing's landing point forward by 1 cm every 0.1 s (like an NMPC
    re-planning footsteps at 10 Hz)."""

    RETARGET_PERIOD = 0.1
    RETARGET_STEP = 0.01

    def __init__(self, inner) -> None:
        self.inner = inner
        self.end_time = inner.end_time

    def steps_completed(self, t):
        return self.inner.steps_completed(t)

    def reference(self, t, measured):
        ref = self.inner.reference(t, measured)
        feet = []
        for foot in ref.feet:
            if not foot.in_contact and foot.liftoff_time <= t:
                n = math.floor((t - foot.liftoff_time) / self.RETARGET_PERIOD)
                foot = replace(foot, target_position=foot.target_position + np.array([n * self.RETARGET_STEP, 0, 0]))
            feet.append(foot)
        return replace(ref, feet=tuple(feet))


def test_pluggable_reference_source_and_mid_swing_retargeting():
    gait = replace(GaitConfig(), n_steps=4)
    run, _ = run_source(lambda initial: _MovingFootsteps(lip(gait)(initial)))
    assert not run.fell
    assert run.steps_completed == 4
    assert run.solver.qp_failures == 0
    assert run.torque.max_torque_step_Nm < MAX_TORQUE_STEP
    soles = run.series.sole_pos
    assert soles[-1, :, 0].max() - soles[0, :, 0].max() > 0.02  # the moved landing points were reached


def test_crouch_is_tracked_with_soft_leg_posture():
    """A 4 cm crouch (the passage's height change) is tracked within 5 mm with the stairs' leg posture weight."""
    crouch = CrouchConfig(depth=0.04, start_time=0.2, ramp_duration=1.0)
    wbc = WbcConfig(weights=TaskWeights(leg_posture=STAIRS_LEG_POSTURE_WEIGHT))
    run, _ = run_source(standing(crouch=crouch), 2.5, wbc=wbc)
    assert not run.fell
    com, ref = run.series.com, run.series.com_ref
    assert ref[-1, 2] == pytest.approx(ref[0, 2] - 0.04, abs=1e-6)
    assert abs(com[-1, 2] - ref[-1, 2]) < 0.005  # measured 3 mm


class _RetimedFirstStep:
    """The LIP stepping reference whose first swing (the right foot, 0.6-1.24 s) is retimed at 0.8 s: it lands at
    1.05 s instead, 4 cm further out (what the step-timing strategy does to a swing in flight)."""

    RETIME_AT, TOUCHDOWN, OUTWARD = 0.8, 1.05, 0.04

    def __init__(self, inner) -> None:
        self.inner = inner
        self.end_time = inner.end_time
        self.target = None

    def steps_completed(self, t):
        return self.inner.steps_completed(t)

    def reference(self, t, measured):
        if self.target is None and t >= self.RETIME_AT:
            step = self.inner.schedule.steps[0]
            self.inner.schedule.retime(0, step.liftoff_time, self.TOUCHDOWN)
            self.target = self.inner.initial_soles[1] + np.array([0.0, -self.OUTWARD, 0.0])
        ref = self.inner.reference(t, measured)
        if self.target is None:
            return ref
        right = ref.feet[1]
        if not right.in_contact:
            right = replace(right, target_position=self.target, touchdown_time=self.TOUCHDOWN)
        return replace(ref, feet=(ref.feet[0], right))


class _TorqueStepAround:
    """Largest change of a joint torque between two ticks within [start, end] s."""

    def __init__(self, start: float, end: float) -> None:
        self.start, self.end, self.previous, self.largest = start, end, None, 0.0

    def on_tick(self, tick) -> None:
        if self.start <= tick.time <= self.end:
            if self.previous is not None:
                self.largest = max(self.largest, float(np.abs(tick.torque - self.previous).max()))
            self.previous = tick.torque.copy()


def test_a_swing_retimed_mid_flight_lands_on_time_on_the_new_target():
    """The whole-body QP follows a swing shortened from 0.64 to 0.45 s and moved 4 cm outward, mid-flight: the
    sole lands at the new time on the new target (within 1 cm) and the torques do not jump at the re-timing."""
    gait = replace(GaitConfig(), n_steps=2)
    around = _TorqueStepAround(_RetimedFirstStep.RETIME_AT - 0.01, _RetimedFirstStep.RETIME_AT + 0.05)
    run, source = run_source(lambda initial: _RetimedFirstStep(lip(gait)(initial)), 1.5, observers=[around])
    assert not run.fell
    series = run.series
    landing = np.searchsorted(series.t, _RetimedFirstStep.TOUCHDOWN + 0.02)
    error = np.linalg.norm(series.sole_pos[landing, 1, :2] - source.target[:2])
    assert error < 0.01  # measured 1.8 mm
    assert series.in_contact[landing, 1]
    assert around.largest < 0.5  # measured 0.07 N m (21 N m when the rise was squeezed into 25 ms)
