"""CopSupportConstraint: the normal-force rows and bounds the controller writes, against hand-derived values."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ConstraintState, ContactLayout, CopSupportConstraint

MG = 300.0  # force scale m g [N]
MAX_FACTOR, MIN_FORCE = 2.0, 6.0  # F_max in robot weights, per-point lower bound at full load [N]


def _rows(points_per_foot: int, loads: tuple[float, float]) -> tuple[ContactLayout, np.ndarray, ...]:
    layout = ContactLayout(35, points_per_foot, MG)
    state = ConstraintState(None, None, None, None, loads=np.array(loads))  # the CoP rows read only the loads
    return (layout, *CopSupportConstraint(layout, MAX_FACTOR, MIN_FORCE).compute_qp_constraints(state))


@pytest.mark.parametrize("loads", [(1.0, 0.0), (0.3, 0.7), (1.5, -0.2)])
def test_finite_foot_bounds_scale_with_the_loads(loads: tuple[float, float]) -> None:
    """Per corner normal: load f_min / m g <= f_z,i <= load F_max; per foot: 0 <= sum f_z,i <= load F_max
    (loads clipped to [0, 1])."""
    layout, c, lower, upper = _rows(4, loads)
    clipped = np.clip(loads, 0.0, 1.0)
    np.testing.assert_array_equal(upper, [*np.repeat(clipped * MAX_FACTOR, 4), *(clipped * MAX_FACTOR)])
    np.testing.assert_allclose(lower, [*np.repeat(clipped * MIN_FORCE / MG, 4), 0.0, 0.0], rtol=1e-15)  # 1 ulp
    normals = layout.normal_indices()
    expected = np.zeros((10, layout.n))
    expected[np.arange(8), normals] = 1.0
    expected[8, normals[:4]] = expected[9, normals[4:]] = 1.0
    np.testing.assert_array_equal(c, expected)


def test_point_foot_bounds_the_normal_force() -> None:
    layout, c, lower, upper = _rows(1, (0.25, 1.0))
    np.testing.assert_array_equal(upper, [0.5, 2.0, 0.5, 2.0])
    np.testing.assert_allclose(lower, [0.25 * MIN_FORCE / MG, MIN_FORCE / MG, 0.0, 0.0], rtol=1e-15)  # 1 ulp
    assert [np.flatnonzero(row).tolist() for row in c] == [[37], [40], [37], [40]]  # f_z of each foot


def test_bounds_follow_the_loads_tick_after_tick() -> None:
    """The bounds are rewritten only when the loads change: into the same buffers they follow every change."""
    layout = ContactLayout(35, 4, MG)
    cop = CopSupportConstraint(layout, MAX_FACTOR, MIN_FORCE)
    c, lower, upper = np.zeros((cop.n_rows, layout.n)), np.zeros(cop.n_rows), np.zeros(cop.n_rows)
    state = ConstraintState(None, None, None, None)
    for loads in ((1.0, 1.0), (1.0, 0.0), (1.0, 0.0), (0.5, 0.5)):
        state.loads = np.array(loads)
        cop.write(state, c, lower, upper)
        np.testing.assert_array_equal(upper[8:], np.array(loads) * MAX_FACTOR)


def test_a_state_without_loads_loads_both_feet_fully() -> None:
    """A ConstraintState built without loads has both feet at full load: the CoP rows of (1, 1)."""
    layout = ContactLayout(35, 4, MG)
    constraint = CopSupportConstraint(layout, MAX_FACTOR, MIN_FORCE)
    default = constraint.compute_qp_constraints(ConstraintState(None, None, None, None))
    explicit = constraint.compute_qp_constraints(ConstraintState(None, None, None, None, loads=np.ones(2)))
    for got, expected in zip(default, explicit):
        np.testing.assert_array_equal(got, expected)
