"""Built-in DCM/LIP stepping reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.config import GaitConfig
from controller.lip_reference import LipSteppingReference, VrpPlan, dcm_from_vrp
from controller.reference import LEFT, RIGHT, MeasuredState

SOLES = np.array([[0.0, 0.0726, 0.0], [0.0, -0.0726, 0.0]])
COM = np.array([0.0, 0.0, 0.5])


def test_dcm_closed_form_matches_numerical_integral() -> None:
    omega = 4.0
    times = np.array([0.0, 0.5, 1.0, 1.3, 2.0])
    points = np.array([[0.0, 0.0], [0.0, 0.1], [0.05, 0.1], [0.05, -0.1], [0.1, 0.0]])
    for t in (0.0, 0.7, 1.2, 1.9, 2.5):
        s = np.linspace(t, t + 10.0, 200001)
        r = np.stack([np.interp(s, times, points[:, j]) for j in range(2)], axis=1)
        w = omega * np.exp(-omega * (s - t))
        numeric = np.trapezoid(w[:, None] * r, s, axis=0)
        np.testing.assert_allclose(dcm_from_vrp(t, times, points, omega), numeric, atol=1e-6)
    plan = VrpPlan(times, points, omega)
    for t in np.linspace(0.0, 3.0, 61):
        np.testing.assert_allclose(plan.dcm(t), dcm_from_vrp(t, times, points, omega), atol=1e-12)
        np.testing.assert_allclose(plan.vrp(t), [np.interp(t, times, points[:, j]) for j in range(2)], atol=1e-12)


def _measured(ref: LipSteppingReference, t: float) -> MeasuredState:
    return MeasuredState(t, ref.com.copy(), np.zeros(3), SOLES.copy(), np.array([150.0, 150.0]), np.zeros(3))


def test_reference_follows_lip_dynamics_and_schedule() -> None:
    gait = GaitConfig(n_steps=4, footstep_adjustment_gain=0.0)
    ref = LipSteppingReference(gait, COM, SOLES)
    dt = 1e-3
    refs = [ref.reference(k * dt, _measured(ref, k * dt)) for k in range(int(ref.end_time / dt))]
    com = np.array([r.com_position for r in refs])
    vel = np.array([r.com_velocity for r in refs])
    acc = np.array([r.com_acceleration for r in refs])
    np.testing.assert_allclose(np.diff(com[:, :2], axis=0) / dt, vel[1:, :2], atol=2e-3)
    np.testing.assert_allclose(np.diff(vel[:, :2], axis=0) / dt, acc[1:, :2], atol=0.05)
    # the CoM sways towards the stance foot: left during the first (right) swing
    first_swing = [r for r in refs if not r.feet[RIGHT].in_contact]
    assert first_swing and max(r.com_position[1] for r in first_swing) > 0.01
    assert refs[-1].feet[LEFT].in_contact and refs[-1].feet[RIGHT].in_contact
    assert ref.omega == pytest.approx(math.sqrt(9.81 / 0.5))


def test_footstep_adjustment_steps_towards_the_dcm_error() -> None:
    gait = GaitConfig(n_steps=2)
    ref = LipSteppingReference(gait, COM, SOLES)
    t0 = gait.initial_standing + 0.05
    out = None
    for k in range(150):  # a forward DCM error held for 0.15 s of the swing (the adjustment is filtered)
        t = t0 + k * 1e-3
        pushed = MeasuredState(t, COM.copy(), np.array([0.3, 0.0, 0.0]), SOLES.copy(), np.array([300.0, 0.0]),
                               np.zeros(3))
        out = ref.reference(t, pushed)
    assert out is not None and not out.feet[RIGHT].in_contact
    assert out.feet[RIGHT].target_position[0] > 0.02
    assert out.feet[RIGHT].target_position[0] <= gait.max_footstep_adjustment + 1e-12
