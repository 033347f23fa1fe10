"""The tracking tasks' compiled PD terms (``write_tracking_terms``): the rotation error is the rotation vector of
R_target R^T (Pinocchio's log3) at every angle, small, general and near pi; the position error, the feed-forward, the velocity
reference and the drift are written into the leading entries and nothing else is touched."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from controller.tasks.base import NEAR_PI_ANGLE, NO_POSITION, NO_ROTATION, SMALL_ROTATION_ANGLE
from controller.tasks.base import write_tracking_terms


def _rotation_error(target: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    terms = [np.full(3, np.nan) for _ in range(4)]
    write_tracking_terms(NO_POSITION, NO_POSITION, NO_POSITION, target, rotation, NO_POSITION, NO_POSITION, *terms)
    return terms[1]


ANGLES = (0.0, 1e-9, 1e-6, 0.5 * SMALL_ROTATION_ANGLE, 2.0 * SMALL_ROTATION_ANGLE, 1e-3, 0.3, 1.0, 2.0, 3.0,
          math.pi - 2.0 * NEAR_PI_ANGLE, math.pi - 0.5 * NEAR_PI_ANGLE, math.pi - 1e-4, math.pi - 1e-7)


@pytest.mark.parametrize("angle", ANGLES)
def test_rotation_error_is_pinocchios_log3(angle: float) -> None:
    """Random axes and reference rotations at each angle of the difference, across both switch-overs."""
    rng = np.random.default_rng(int(1e6 * angle) % 1000)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        rotation = pin.exp3(rng.normal(size=3))
        target = pin.exp3(angle * axis) @ rotation
        error = _rotation_error(target, rotation)
        np.testing.assert_allclose(error, angle * axis, rtol=0, atol=2e-13)  # measured 6e-14 at pi - 0.02
        if angle <= 3.0:  # nearer pi log3 itself is off by up to 3e-11 (acos), this error by under 1e-13
            np.testing.assert_allclose(error, pin.log3(target @ rotation.T), rtol=0, atol=1e-13)


def test_terms_fill_their_leading_entries_only() -> None:
    """A sole task's terms: 3 feed-forward and velocity entries, a 3 + 3 error, a 6-entry drift; the entries past
    each source keep their values."""
    rng = np.random.default_rng(3)
    acceleration, target, position, velocity, drift_source = (rng.normal(size=n) for n in (3, 3, 3, 3, 6))
    rotation = pin.exp3(rng.normal(size=3))
    target_rotation = pin.exp3(np.array([0.1, -0.2, 0.3])) @ rotation
    feedforward, error, velocity_reference, drift = (np.full(6, 7.0) for _ in range(4))
    write_tracking_terms(acceleration, target, position, target_rotation, rotation, velocity, drift_source,
                         feedforward, error, velocity_reference, drift)
    np.testing.assert_array_equal(feedforward, np.r_[acceleration, 7.0, 7.0, 7.0])
    np.testing.assert_array_equal(error[:3], target - position)
    np.testing.assert_allclose(error[3:], [0.1, -0.2, 0.3], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(velocity_reference, np.r_[velocity, 7.0, 7.0, 7.0])
    np.testing.assert_array_equal(drift, drift_source)
    com_error = np.full(3, 7.0)
    write_tracking_terms(acceleration, target, position, NO_ROTATION, NO_ROTATION, velocity, drift_source[:3],
                         feedforward, com_error, velocity_reference, drift)
    np.testing.assert_array_equal(com_error, target - position)


def test_a_non_finite_rotation_gives_a_non_finite_error() -> None:
    rotation = np.eye(3)
    rotation[0, 1] = np.nan
    assert not np.isfinite(_rotation_error(np.eye(3), rotation)).any()
