"""FrictionPyramid: the rows the controller writes, against the pyramid inequalities."""

from __future__ import annotations

import numpy as np
import pytest

from controller.constraints import ConstraintState, ContactLayout, FrictionPyramid

MU, RADIUS = 0.6, 0.05


def _inside_pyramids(layout: ContactLayout, x: np.ndarray) -> bool:
    """|f_x|, |f_y| <= mu_l F_z and |tau_z| <= mu_l r F_z on both feet, mu_l = mu / sqrt(2)."""
    mu_l = MU / np.sqrt(2.0)
    for foot in range(2):
        normal = x[layout.normal_indices(foot)].sum()
        fx, fy = x[list(layout.tangential_indices(foot))]
        if abs(fx) > mu_l * normal or abs(fy) > mu_l * normal:
            return False
        torsion = layout.torsion_index(foot)
        if torsion is not None and abs(x[torsion]) > mu_l * RADIUS * normal:
            return False
    return True


@pytest.mark.parametrize("points_per_foot", [4, 1])
def test_rows_hold_exactly_inside_the_pyramids(points_per_foot: int) -> None:
    """l <= C x <= u agrees with the pyramid inequalities on random forces near the pyramid faces (both sides)."""
    layout = ContactLayout(35, points_per_foot, 300.0)
    c, lower, upper = FrictionPyramid(layout, MU, RADIUS).compute_qp_constraints(ConstraintState(None, None, None,
                                                                                                 None))
    rng = np.random.default_rng(16)
    mu_l = MU / np.sqrt(2.0)
    counts = {True: 0, False: 0}
    for _ in range(2000):
        x = np.zeros(layout.n)
        for foot in range(2):
            normals = layout.normal_indices(foot)
            x[normals] = rng.uniform(-0.05, 0.5, normals.size)
            total = x[normals].sum()
            x[list(layout.tangential_indices(foot))] = rng.uniform(-1.2, 1.2, 2) * mu_l * total
            if layout.torsion_index(foot) is not None:
                x[layout.torsion_index(foot)] = rng.uniform(-1.2, 1.2) * mu_l * RADIUS * total
        inside = _inside_pyramids(layout, x)
        assert bool(np.all((c @ x >= lower) & (c @ x <= upper))) == inside
        counts[inside] += 1
    assert min(counts.values()) > 100  # both outcomes are exercised (measured 673 and 827 inside of 2000)
    assert not c[:, : layout.nv].any()


def test_non_positive_friction_coefficient_raises() -> None:
    with pytest.raises(ValueError):
        FrictionPyramid(ContactLayout(35, 4, 1.0), 0.0)
