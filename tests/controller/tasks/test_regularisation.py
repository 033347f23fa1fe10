"""Angular momentum damping (against pinocchio's centroidal momentum) and the diagonal regularisation costs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from controller.tasks import AccelerationRegularisation, AngularMomentumDamping, ForceRegularisation


def test_momentum_damping_target_is_rate_reference_minus_damped_momentum(robot, random_state, target_of,
                                                                          stand_command) -> None:
    """b = L_dot_ref - K L and H = w A^T A with A the angular rows of the centroidal map (no drift term)."""
    q, v = random_state(7)
    robot.update(q, v)
    data = robot.model.createData()
    centroidal_map = pin.computeCentroidalMap(robot.model, data, q)[3:].copy()
    momentum = pin.computeCentroidalMomentum(robot.model, data, q, v).angular.copy()
    weight, damping, rate = 0.5, 5.0, np.array([1.0, -2.0, 0.5])
    task = AngularMomentumDamping(weight, damping)
    task.apply_command(replace(stand_command(), angular_momentum_rate=rate))
    h, g = task.compute_qp_objective(robot)
    np.testing.assert_allclose(h, weight * centroidal_map.T @ centroidal_map, atol=2e-15)  # measured 4e-16
    # measured 6e-15; |L| = 2.2 N m s here, so a missing damping term misses by about 11 N m
    np.testing.assert_allclose(target_of(centroidal_map, weight, g), rate - damping * momentum, atol=3e-14)


def test_acceleration_regularisation_is_a_scaled_identity(robot) -> None:
    h, g = AccelerationRegularisation(robot.nv, 1e-3).compute_qp_objective(robot)
    np.testing.assert_array_equal(h, 1e-3 * np.eye(robot.nv))
    np.testing.assert_array_equal(g, np.zeros(robot.nv))
    with pytest.raises(ValueError):
        AccelerationRegularisation(robot.nv, -1.0)


def test_force_weights_are_base_over_load_capped(robot) -> None:
    """w_k = min(base / load_k, base + leaving) on every variable of foot k (hand-derived for three loads)."""
    base, leaving, per_foot = 1e-3, 1.0, 7
    reg = ForceRegularisation(base, leaving, per_foot)
    for loads, expected in (((1.0, 0.25), (1e-3, 4e-3)), ((0.0, 1.0), (1.001, 1e-3)), ((0.5, 0.5), (2e-3, 2e-3))):
        reg.set_loads(np.array(loads))
        h, g = reg.compute_qp_objective(robot)
        np.testing.assert_allclose(np.diag(h), np.repeat(expected, per_foot), rtol=1e-14)  # measured 0
        assert not (h - np.diag(np.diag(h))).any() and not g.any()
    for bad in ((0.0, 1.0), (-1e-3, 1.0), (float("nan"), 1.0), (1e-3, -0.5), (1e-3, float("nan"))):
        with pytest.raises(ValueError, match="force regularisation weights"):
            ForceRegularisation(*bad, per_foot)
    ForceRegularisation(1e-3, 0.0, per_foot)  # no extra weight on a leaving foot: allowed


def test_force_weights_are_written_into_a_new_buffer_even_for_unchanged_loads(robot) -> None:
    reg = ForceRegularisation(1e-3, 1.0, 3)
    reg.set_loads(np.array([1.0, 0.5]))
    first = np.zeros(6)
    reg.write_hessian_diagonal(first)
    second = np.zeros(6)
    reg.write_hessian_diagonal(second)
    np.testing.assert_array_equal(second, first)
    assert first.any()
