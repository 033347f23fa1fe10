"""The standing reference: the sway's, crouch's and body pitch's rates and accelerations are the time derivatives
of their positions (central differences), each ramp ends at its full amplitude, and the feet stay in contact."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.reference import MeasuredState
from controller.standing_reference import BodyPitchConfig, CrouchConfig, StandingReference, SwayConfig

COM = np.array([0.01, 0.0, 0.5])
SOLES = np.array([[0.0, 0.0726, 0.0], [0.0, -0.0726, 0.0]])
STEP = 1.0e-5
"""Time step of the central differences [s]."""
SWAY = SwayConfig(amplitude=0.03, frequency=0.7, ramp_duration=1.6)
CROUCH = CrouchConfig(depth=0.05, start_time=0.4, ramp_duration=1.3)
PITCH = BodyPitchConfig(pitch=0.1, start_time=0.3, ramp_duration=0.7)
"""Ramps of durations other than 1 s, so that a duration multiplied instead of divided shows."""


def _derivatives(f, t: float) -> tuple[np.ndarray, np.ndarray]:
    """First and second central differences of ``f`` (t -> its first output) at ``t``."""
    after, here, before = f(t + STEP)[0], f(t)[0], f(t - STEP)[0]
    return (after - before) / (2.0 * STEP), (after - 2.0 * here + before) / STEP**2


@pytest.mark.parametrize("t", [0.2, 0.55, 0.9, 1.25, 1.5])
def test_rates_and_accelerations_are_the_derivatives_of_the_positions(t: float) -> None:
    reference = StandingReference(COM, SOLES, sway=SWAY, body_pitch=PITCH, crouch=CROUCH)
    for f in (reference.com_reference, reference.rpy_reference):
        _, rate, acceleration = f(t)
        numeric_rate, numeric_acceleration = _derivatives(f, t)
        np.testing.assert_allclose(rate, numeric_rate, atol=1e-8)
        np.testing.assert_allclose(acceleration, numeric_acceleration, atol=2e-4)


def test_each_ramp_ends_at_its_full_amplitude_and_starts_at_rest() -> None:
    reference = StandingReference(COM, SOLES, sway=SWAY, body_pitch=PITCH, crouch=CROUCH)
    position, rate, acceleration = reference.com_reference(0.0)
    np.testing.assert_array_equal(position, COM)
    np.testing.assert_array_equal(rate, 0.0)
    np.testing.assert_array_equal(acceleration, 0.0)
    t = 2.5  # after every ramp
    position, _, _ = reference.com_reference(t)
    assert position[1] == pytest.approx(SWAY.amplitude * math.sin(2.0 * math.pi * SWAY.frequency * t), abs=1e-15)
    assert position[2] == pytest.approx(COM[2] - CROUCH.depth, abs=1e-15)
    rpy, rpy_rate, _ = reference.rpy_reference(t)
    np.testing.assert_allclose(rpy, [0.0, PITCH.pitch, 0.0], atol=1e-15)
    np.testing.assert_array_equal(rpy_rate, 0.0)


def test_without_options_the_reference_holds_the_initial_com_upright_on_both_feet() -> None:
    reference = StandingReference(COM, SOLES)
    out = reference.reference(1.0, MeasuredState(1.0, COM, np.zeros(3), SOLES, np.array([150.0, 150.0]),
                                                 np.zeros(3)))
    np.testing.assert_array_equal(out.com_position, COM)
    np.testing.assert_array_equal(out.body_rpy, 0.0)
    assert all(foot.in_contact and foot.load == 1.0 for foot in out.feet)
    np.testing.assert_array_equal(np.stack([foot.target_position for foot in out.feet]), SOLES)
    assert reference.steps_completed(5.0) == 0 and reference.end_time == math.inf
