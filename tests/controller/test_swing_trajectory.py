"""Swing-foot trajectories: boundary conditions, lift height, C2 re-targeting."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controller.config import SwingConfig
from controller.swing_trajectory import QuinticSegment, SwingTrajectory

CONFIG = SwingConfig()


def test_quintic_boundary_conditions() -> None:
    seg = QuinticSegment.from_boundary(1.0, 2.0, [0.0], [1.0], [2.0], [3.0], [-1.0], [0.5])
    p, v, a = seg.evaluate(1.0)
    np.testing.assert_allclose([p[0], v[0], a[0]], [0.0, 1.0, 2.0], atol=1e-12)
    p, v, a = seg.evaluate(2.0 - 1e-12)
    np.testing.assert_allclose([p[0], v[0], a[0]], [3.0, -1.0, 0.5], atol=1e-8)


def test_a_segment_is_frozen() -> None:
    """A swing keeps its segments between ticks and re-plans by making new ones: none is changed in place."""
    seg = QuinticSegment.from_boundary(1.0, 2.0, [0.0], [1.0], [2.0], [3.0], [-1.0], [0.5])
    with pytest.raises(dataclasses.FrozenInstanceError):
        seg.t1 = 3.0  # type: ignore[misc]


def _basis_evaluation(segment: QuinticSegment, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(p, v, a) rows as the powers of tau times the coefficients, the segment clamped as documented, and the sum
    of the terms' magnitudes of each entry (the scale of its round-off)."""
    hold = t >= segment.t1
    tau = (segment.t1 - segment.t0) if hold else max(t - segment.t0, 0.0)
    powers = tau ** np.arange(6)
    basis = np.array([powers,
                      [0.0, 1.0, 2.0 * tau, 3.0 * tau**2, 4.0 * tau**3, 5.0 * tau**4],
                      [0.0, 0.0, 2.0, 6.0 * tau, 12.0 * tau**2, 20.0 * tau**3]])
    out, magnitude = basis @ segment.coefficients, np.abs(basis) @ np.abs(segment.coefficients)
    if hold:
        out[1:] = 0.0
    return out, magnitude


def test_the_compiled_evaluation_is_the_polynomial_in_every_layout() -> None:
    """Before, inside and after the segment, into a contiguous buffer and into strided views of a larger one (the
    swing's (3, 3) rows of the command's (3, 2, 3) array), to a few ulps of the terms' magnitudes."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        boundary = [rng.normal(0.0, scale, 2) for scale in (0.2, 0.5, 3.0, 0.2, 0.5, 3.0)]
        segment = QuinticSegment.from_boundary(0.3, 0.3 + rng.uniform(0.05, 0.6), *boundary)
        for t in (0.0, 0.3, *rng.uniform(0.3, segment.t1, 5), segment.t1, segment.t1 + 0.2):
            expected, magnitude = _basis_evaluation(segment, t)
            command = np.full((3, 2, 3), np.nan)
            segment.evaluate_into(t, command[:, 1, 1:])
            assert np.all(np.abs(command[:, 1, 1:] - expected) <= 4e-16 * magnitude)
            assert np.isnan(command[:, 0]).all() and np.isnan(command[:, 1, 0]).all()  # nothing else written
            assert np.all(np.abs(np.vstack(segment.evaluate(t)) - expected) <= 4e-16 * magnitude)


def test_swing_lifts_and_lands_with_zero_velocity() -> None:
    start, target = np.array([0.0, -0.07, 0.0]), np.array([0.2, -0.07, 0.0])
    traj = SwingTrajectory(start, 1.0, target, 1.64, CONFIG)
    p, v, a = traj.evaluate(1.0)
    np.testing.assert_allclose(p, start, atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    p_mid, _, _ = traj.evaluate(1.32)
    assert p_mid[2] == pytest.approx(CONFIG.lift_height)
    p, v, a = traj.evaluate(1.64)
    np.testing.assert_allclose(p[:2], target[:2], atol=1e-12)
    assert p[2] == pytest.approx(-CONFIG.landing_penetration)
    np.testing.assert_allclose(v, 0.0, atol=1e-9)
    np.testing.assert_allclose(a, 0.0, atol=1e-9)
    heights = [traj.evaluate(t)[0][2] for t in np.linspace(1.0, 1.64, 65)]
    assert max(heights) <= CONFIG.lift_height + 1e-9


@pytest.mark.parametrize("t_retarget", [1.1, 1.4, 1.55])
def test_retargeting_is_continuous(t_retarget: float) -> None:
    traj = SwingTrajectory(np.zeros(3), 1.0, np.array([0.1, 0.0, 0.0]), 1.64, CONFIG)
    before = traj.evaluate(t_retarget)
    new_target = np.array([0.15, 0.03, 0.02])
    traj.retarget(t_retarget, new_target, 1.7)
    after = traj.evaluate(t_retarget)
    for x, y in zip(before, after):
        np.testing.assert_allclose(x, y, atol=1e-9)
    p, v, _ = traj.evaluate(1.7)
    np.testing.assert_allclose(p[:2], new_target[:2], atol=1e-9)
    assert p[2] == pytest.approx(new_target[2] - CONFIG.landing_penetration)
    np.testing.assert_allclose(v, 0.0, atol=1e-9)
    # no jumps afterwards: velocity changes per ms stay bounded
    ts = np.arange(t_retarget, 1.7, 1e-3)
    vel = np.array([traj.evaluate(t)[1] for t in ts])
    assert np.abs(np.diff(vel, axis=0)).max() < 0.05


def test_a_swing_retimed_earlier_lands_at_the_new_time_on_the_new_target() -> None:
    """Step timing: 0.2 s into a 0.64 s swing the touch-down moves from 1.64 s to 1.45 s and the target 5 cm
    outward. The reference stays continuous in position and velocity and lands at rest, on time."""
    traj = SwingTrajectory(np.array([0.0, -0.07, 0.0]), 1.0, np.array([0.0, -0.07, 0.0]), 1.64, CONFIG)
    before = traj.evaluate(1.2)
    target = np.array([0.0, -0.12, 0.0])
    traj.retarget(1.2, target, 1.45)
    after = traj.evaluate(1.2)
    for x, y in zip(before[:2], after[:2]):
        np.testing.assert_allclose(x, y, atol=1e-9)
    p, v, a = traj.evaluate(1.45)
    np.testing.assert_allclose(p[:2], target[:2], atol=1e-9)
    np.testing.assert_allclose(v, 0.0, atol=1e-9)
    assert traj.evaluate(1.44)[0][2] > p[2]  # still descending just before the new touch-down
    ts = np.arange(1.2, 1.45, 1e-3)
    positions = np.array([traj.evaluate(t)[0] for t in ts])
    assert np.abs(np.diff(positions, axis=0)).max() < 2e-3  # no jump: under 2 mm per ms (measured 0.9 mm)


def test_a_lateral_move_alone_re_plans_from_its_tolerance_on() -> None:
    """A landing point moved sideways only is re-planned once it moved by the re-targeting tolerance, and not
    for a smaller move (which the filtered targets make every tick)."""
    from controller.swing_trajectory import _RETARGET_TOLERANCE

    start = np.array([0.0, -0.07, 0.0])
    for move, replanned in ((2.0 * _RETARGET_TOLERANCE, True), (0.5 * _RETARGET_TOLERANCE, False)):
        traj = SwingTrajectory(start, 1.0, start.copy(), 1.64, CONFIG)
        target = start + np.array([0.0, move, 0.0])
        traj.retarget(1.2, target, 1.64)
        landing, _, _ = traj.evaluate(1.64 - 1e-12)
        assert bool(traj.target[1] == target[1]) is replanned
        assert landing[1] == pytest.approx(target[1] if replanned else start[1], abs=1e-9)
