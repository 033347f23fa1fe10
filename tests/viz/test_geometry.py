"""Geometry helpers of the recordings and figures, on hand-made inputs with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from viz.geometry import (
    active_interval,
    contact_intervals,
    last_of_each_step,
    mujoco_quat_to_xyzw,
    region_outline,
    roll_pitch_quat_xyzw,
    sole_rectangle,
    support_bounds,
    support_height,
    terrain_boxes_from_footholds,
)

HALF = np.array([[0.10, 0.05], [0.08, 0.04]])
"""Half sizes of two differently sized soles (left, right) [m]."""


def test_sole_rectangle_is_closed_centred_and_sized():
    rect = sole_rectangle([1.0, 2.0, 0.3], (0.10, 0.05), lift=0.01)
    assert rect.shape == (5, 3)
    np.testing.assert_array_equal(rect[0], rect[-1])
    np.testing.assert_allclose(rect[:4, :2].mean(axis=0), [1.0, 2.0])
    np.testing.assert_allclose(np.ptp(rect[:, :2], axis=0), [0.20, 0.10])
    np.testing.assert_allclose(rect[:, 2], 0.31)


def test_region_outline_spans_the_bounds_about_the_centre():
    rect = region_outline([1.0, -1.0], [-0.01, 0.03, -0.02, 0.05], 0.5)
    np.testing.assert_allclose(rect[:, 0].min(), 0.99)
    np.testing.assert_allclose(rect[:, 0].max(), 1.03)
    np.testing.assert_allclose(rect[:, 1].min(), -1.02)
    np.testing.assert_allclose(rect[:, 1].max(), -0.95)


def test_support_bounds_cover_the_soles_in_contact_and_nan_without():
    sole_pos = np.array([[[0.0, 0.1, 0.0], [0.2, -0.1, 0.0]]] * 4)
    contact = np.array([[True, True], [True, False], [False, True], [False, False]])
    bounds = support_bounds(sole_pos, contact, HALF)
    np.testing.assert_allclose(bounds[0], [-0.10, 0.28, -0.14, 0.15])
    np.testing.assert_allclose(bounds[1], [-0.10, 0.10, 0.05, 0.15])
    np.testing.assert_allclose(bounds[2], [0.12, 0.28, -0.14, -0.06])
    assert np.all(np.isnan(bounds[3]))


def test_support_height_is_the_mean_of_the_soles_in_contact_else_the_lower():
    sole_pos = np.array([[[0.0, 0.1, 0.05], [0.2, -0.1, 0.15]]] * 3)
    contact = np.array([[True, True], [False, True], [False, False]])
    np.testing.assert_allclose(support_height(sole_pos, contact), [0.10, 0.15, 0.05])


def test_terrain_boxes_from_footholds():
    footholds = np.array([[0.0, 0.07, 0.0], [0.15, -0.07, 0.05], [0.3, 0.07, 0.1], [0.45, -0.07, 0.1]])
    centers, halves = terrain_boxes_from_footholds(footholds, (0.10, 0.05))
    assert centers.shape == (2, 3)
    np.testing.assert_allclose(centers[:, 2] + halves[:, 2], [0.05, 0.1])  # tops at the foothold heights
    np.testing.assert_allclose(centers[:, 2] - halves[:, 2], 0.0)  # resting on the floor
    np.testing.assert_allclose(centers[0, 0] - halves[0, 0], 0.075)  # tread starts halfway between footholds
    np.testing.assert_allclose(centers[0, 0] + halves[0, 0], 0.225)  # and ends halfway to the next height's
    np.testing.assert_allclose(centers[1, 0] + halves[1, 0], 0.45 + 0.20)  # last tread: one sole length on
    np.testing.assert_allclose(centers[:, 1] + halves[:, 1], 0.07 + 0.05)  # covers every foothold laterally
    empty_centers, _ = terrain_boxes_from_footholds(np.zeros((3, 3)), (0.1, 0.05))
    assert empty_centers.shape == (0, 3)  # flat ground: nothing drawn


def test_contact_intervals_and_last_update_of_each_step():
    contact = np.array([[1, 0], [1, 1], [0, 1], [1, 1], [1, 0]], dtype=bool)
    assert sorted(contact_intervals(contact)) == [(0, 0, 1), (0, 3, 4), (1, 1, 3)]
    np.testing.assert_array_equal(last_of_each_step(("left", "left", "right", "right", "right", "left")), [1, 4, 5])
    assert last_of_each_step(()).size == 0


def test_quaternions_follow_the_conventions():
    np.testing.assert_allclose(mujoco_quat_to_xyzw(np.array([1.0, 2.0, 3.0, 4.0])), [2.0, 3.0, 4.0, 1.0])
    roll, pitch = 0.3, -0.2
    x, y, z, w = roll_pitch_quat_xyzw(np.array(roll), np.array(pitch))
    rotation = np.array([  # quaternion -> rotation matrix
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    rx = np.array([[1, 0, 0], [0, np.cos(roll), -np.sin(roll)], [0, np.sin(roll), np.cos(roll)]])
    ry = np.array([[np.cos(pitch), 0, np.sin(pitch)], [0, 1, 0], [-np.sin(pitch), 0, np.cos(pitch)]])
    np.testing.assert_allclose(rotation, ry @ rx, atol=1e-12)


def test_active_interval_of_a_force_series():
    t = np.arange(10) * 0.01
    force = np.zeros((10, 3))
    assert active_interval(t, force) is None
    force[3:6, 0] = 150.0
    assert active_interval(t, force) == pytest.approx((0.03, 0.05))
