"""Closed-loop behaviours of the whole-body controller in MuJoCo (issue 4).

Each scenario runs once per module (fixtures) and several tests read its summary. Durations are
just long enough to show the behaviour. Controller at 1 kHz, MuJoCo ground-truth state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.loop import PushSpec, run_wbc_scenario

STAND_DURATION = 10.0
PUSH_FORCE, PUSH_TIME, PUSH_DURATION = 40.0, 1.0, 0.1
PUSH_RUN_DURATION = 4.0
PITCH_DEG = 5.0
PITCH_RUN_DURATION = 3.0
MAX_TORQUE_STEP = 2.0
"""Largest accepted change of any joint torque between two 1 kHz ticks while stepping [N m]."""
POINT_FEET_MAX_STEP_PERIOD = 0.4


@pytest.fixture(scope="module")
def stand() -> dict:
    return run_wbc_scenario("stand", duration_s=STAND_DURATION)


@pytest.fixture(scope="module", params=[0.0, 90.0], ids=["forward", "leftward"])
def pushed(request) -> dict:
    push = PushSpec(force=PUSH_FORCE, direction_deg=request.param, time=PUSH_TIME, duration=PUSH_DURATION)
    return run_wbc_scenario("stand", duration_s=PUSH_RUN_DURATION, push=push)


@pytest.fixture(scope="module")
def sway() -> dict:
    return run_wbc_scenario("sway")


@pytest.fixture(scope="module")
def step_in_place() -> dict:
    return run_wbc_scenario("step-in-place", planner="lip")


@pytest.fixture(scope="module")
def walk() -> dict:
    return run_wbc_scenario("walk", planner="lip")


@pytest.fixture(scope="module")
def point_feet() -> dict:
    return run_wbc_scenario("step-in-place", planner="lip", feet="point")


@pytest.fixture(scope="module")
def pitched() -> dict:
    return run_wbc_scenario("stand", duration_s=PITCH_RUN_DURATION, body_pitch_deg=PITCH_DEG)


def test_summary_has_the_interface_keys(stand: dict) -> None:
    for key in ("scenario", "planner", "fell", "fall_time_s", "fall_reason", "sim_time_s", "wall_time_s",
                "real_time_factor", "wbc_step_ms", "max_foot_slip_m", "qp_failures", "max_abs_torque_ratio",
                "com_drift_m"):
        assert key in stand
    assert set(stand["wbc_step_ms"]) >= {"median", "p99"}
    assert stand["controller_rate_hz"] == pytest.approx(1000.0)


def test_stands_ten_seconds(stand: dict) -> None:
    assert not stand["fell"], stand["fall_reason"]
    assert stand["sim_time_s"] == pytest.approx(STAND_DURATION, abs=2e-3)
    assert stand["com_drift_m"] < 0.005
    assert stand["max_abs_torque_ratio"] <= 1.0
    assert stand["non_foot_contact_checks"] == 0
    assert stand["qp_failures"] == 0


def test_survives_pelvis_push_with_ankle_strategy(pushed: dict) -> None:
    assert not pushed["fell"], pushed["fall_reason"]
    com = np.array(pushed["series"]["com"])
    start = np.array(pushed["com_initial"])
    deviation = np.linalg.norm(com[:, :2] - start[:2], axis=1)
    assert deviation.max() > 1e-3, "the push did not move the robot"
    assert np.linalg.norm(np.array(pushed["com_final"])[:2] - start[:2]) < 0.01
    assert pushed["max_abs_torque_ratio"] <= 1.0
    # ankle strategy alone: both feet stay in contact throughout
    assert all(all(c) for c in pushed["series"]["in_contact"])


def test_tracks_lateral_sway(sway: dict) -> None:
    assert not sway["fell"], sway["fall_reason"]
    series = sway["series"]
    com, ref = np.array(series["com"]), np.array(series["com_ref"])
    t = np.array(series["t"])
    steady = t >= 1.0
    assert ref[steady, 1].max() - ref[0, 1] == pytest.approx(0.03, abs=1e-3)
    assert ref[0, 1] - ref[steady, 1].min() == pytest.approx(0.03, abs=1e-3)
    rms = math.sqrt(float(np.mean((com[:, 1] - ref[:, 1]) ** 2)))
    assert rms < 0.005
    tilt = np.array(series["sole_tilt"])
    assert np.degrees(tilt).max() < 1.0
    soles = np.array(series["sole_pos"])
    assert np.abs(soles[:, :, 2] - soles[0, :, 2]).max() < 1e-3


def test_steps_in_place_twenty_steps(step_in_place: dict) -> None:
    r = step_in_place
    assert not r["fell"], r["fall_reason"]
    assert r["n_steps_completed"] == 20
    assert max(r["max_foot_slip_per_step_m"]) < 0.005
    assert r["single_support_ticks"] > 0
    assert r["single_support_cop_outside_ticks"] == 0
    assert r["qp_failures"] == 0
    assert r["max_abs_torque_ratio"] <= 1.0
    # smooth force hand-over: no torque jumps at lift-off or touch-down (largest change per 1 ms tick)
    assert r["max_torque_step_Nm"] < MAX_TORQUE_STEP


def test_walks_forward_ten_steps(walk: dict) -> None:
    assert not walk["fell"], walk["fall_reason"]
    assert walk["n_steps_completed"] == 10
    soles = np.array(walk["series"]["sole_pos"])
    advance = soles[-1, :, 0].mean() - soles[0, :, 0].mean()
    assert advance == pytest.approx(0.95, abs=0.05)
    assert walk["com_final"][0] - walk["com_initial"][0] > 0.85


def test_point_feet_step_in_place(point_feet: dict) -> None:
    assert not point_feet["fell"], point_feet["fall_reason"]
    assert point_feet["n_steps_completed"] >= 20
    assert point_feet["step_period_s"] <= POINT_FEET_MAX_STEP_PERIOD


def test_pelvis_follows_pitch_reference(pitched: dict) -> None:
    assert not pitched["fell"], pitched["fall_reason"]
    series = pitched["series"]
    t = np.array(series["t"])
    pitch = np.degrees(np.array(series["base_rpy"])[:, 1])
    ref = np.degrees(np.array(series["body_rpy_ref"])[:, 1])
    settled = t >= 2.0
    assert ref[settled].min() == pytest.approx(PITCH_DEG)
    assert np.abs(pitch[settled] - PITCH_DEG).max() < 1.0


def test_forced_qp_failure_falls_back_safely() -> None:
    r = run_wbc_scenario("stand", duration_s=0.5, force_qp_failure_at=(0.2, 0.22))
    assert r["qp_failures"] == 20
    assert r["first_failure_status"].startswith("fallback")
    assert r["torques_finite"]
    assert not r["fell"]


class _MovingFootsteps:
    """Wraps the LIP reference and moves each swing's landing point forward by 1 cm every 0.1 s
    (like an NMPC re-planning footsteps at 10 Hz)."""

    RETARGET_PERIOD = 0.1
    RETARGET_STEP = 0.01

    def __init__(self, inner) -> None:
        self.inner = inner
        self.schedule = inner.schedule
        self.end_time = inner.end_time

    def reference(self, t, measured):
        from dataclasses import replace

        ref = self.inner.reference(t, measured)
        feet = []
        for foot in ref.feet:
            if not foot.in_contact and foot.liftoff_time <= t:
                n = math.floor((t - foot.liftoff_time) / self.RETARGET_PERIOD)
                target = foot.target_position + np.array([n * self.RETARGET_STEP, 0.0, 0.0])
                foot = replace(foot, target_position=target)
            feet.append(foot)
        return replace(ref, feet=tuple(feet))


def test_pluggable_reference_source_and_mid_swing_retargeting() -> None:
    from dataclasses import replace as dc_replace

    from controller.config import GaitConfig
    from controller.lip_reference import LipSteppingReference

    gait = dc_replace(GaitConfig(), n_steps=4)
    r = run_wbc_scenario(
        "step-in-place",
        reference_source=lambda com, soles: _MovingFootsteps(LipSteppingReference(gait, com, soles)),
        record_series=True,
    )
    assert not r["fell"], r["fall_reason"]
    assert r["n_steps_completed"] == 4
    assert r["qp_failures"] == 0
    assert r["max_torque_step_Nm"] < MAX_TORQUE_STEP
    soles = np.array(r["series"]["sole_pos"])
    assert soles[-1, :, 0].max() - soles[0, :, 0].max() > 0.02  # the moved landing points were reached


def test_crouch_is_tracked_with_soft_leg_posture() -> None:
    """A 4 cm crouch (the passage's height change) is tracked within 5 mm with the stairs' leg posture weight."""
    from controller.config import TaskWeights, WbcConfig
    from controller.standing_reference import CrouchConfig, StandingReference
    from sim.closed_loop import HEIGHT_TRACKING_LEG_POSTURE

    crouch = CrouchConfig(depth=0.04, start_time=0.2, ramp_duration=1.0)
    result = run_wbc_scenario(
        "stand", duration_s=2.5, config=WbcConfig(weights=TaskWeights(leg_posture=HEIGHT_TRACKING_LEG_POSTURE)),
        reference_source=lambda com, soles: StandingReference(com, soles, crouch=crouch),
    )
    assert not result["fell"]
    com, ref = np.array(result["series"]["com"]), np.array(result["series"]["com_ref"])
    assert ref[-1, 2] == pytest.approx(ref[0, 2] - 0.04, abs=1e-6)
    assert abs(com[-1, 2] - ref[-1, 2]) < 0.005
