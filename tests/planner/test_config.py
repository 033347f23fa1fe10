"""Configuration (planner/config.py): presets follow Table II, bad values give a ValueError naming them, strategies."""

from __future__ import annotations

import numpy as np
import pytest

from planner import (
    DYNAMIC_FINITE_FEET,
    DYNAMIC_POINT_FEET,
    TABLE_II_FINITE_FEET,
    TABLE_II_POINT_FEET,
    GaitSchedule,
    Nmpc,
    NmpcConfig,
    NmpcLimits,
    NmpcWeights,
    STRATEGY_NAMES,
    Strategies,
)


def test_presets_follow_table_ii() -> None:
    ff, pf = NmpcConfig.finite_feet(), NmpcConfig.point_feet()
    assert ff.weights is TABLE_II_FINITE_FEET and pf.weights is TABLE_II_POINT_FEET
    assert ff.weights.alpha == (1e4, 5e3, 2e7, 8e3, 2e4) and ff.weights.slack == 5e8
    assert pf.weights.alpha == (1e7, 5e5, 1e9, 5e8, 5e8) and pf.weights.slack == 1e7
    assert ff.num_variables == 60
    assert pf.effective_cop_bounds == ((0.0, 0.0), (0.0, 0.0))
    assert ff.effective_cop_bounds == ((-0.1, 0.1), (-0.05, 0.05))
    np.testing.assert_allclose(NmpcConfig(cop_margin=0.01).effective_cop_bounds, ((-0.09, 0.09), (-0.04, 0.04)))


@pytest.mark.parametrize("dynamic, table", [(DYNAMIC_FINITE_FEET, TABLE_II_FINITE_FEET),
                                            (DYNAMIC_POINT_FEET, TABLE_II_POINT_FEET)])
def test_dynamic_presets_make_the_slack_dearer_than_a_step(dynamic: NmpcWeights, table: NmpcWeights) -> None:
    """The whole-body presets keep Table II's motion weights and only trade CoP slack against footsteps."""
    assert (dynamic.alpha, dynamic.beta, dynamic.gamma) == (table.alpha, table.beta, table.gamma)
    assert dynamic.slack > table.slack
    assert all(d < t for d, t in zip(dynamic.delta[:2], table.delta[:2]))
    assert all(dynamic.slack > d for d in dynamic.delta[:2])


@pytest.mark.parametrize("period", [-0.8, 0.0, float("nan")])
def test_bad_step_period(period: float) -> None:
    with pytest.raises(ValueError, match="step_period"):
        GaitSchedule(step_period=period)


@pytest.mark.parametrize("nh", [0, -3])
def test_bad_horizon(nh: int) -> None:
    with pytest.raises(ValueError, match=r"horizon_steps \(Nh\).*" + str(nh)):
        NmpcConfig(horizon_steps=nh)


def test_inconsistent_foot_bounds() -> None:
    with pytest.raises(ValueError, match=r"cop_x_bounds: min 0.1 > max -0.1"):
        NmpcConfig(cop_x_bounds=(0.1, -0.1))
    with pytest.raises(ValueError, match="cop_y_bounds"):
        NmpcConfig(cop_y_bounds=(0.05, -0.05))
    with pytest.raises(ValueError, match="cop_margin"):
        NmpcConfig(cop_margin=0.06)
    with pytest.raises(ValueError, match="step_width_range"):
        NmpcLimits(step_width_range=(0.3, 0.1))


def test_other_bad_values() -> None:
    with pytest.raises(ValueError, match="num_future_steps"):
        NmpcConfig(num_future_steps=0)
    with pytest.raises(ValueError, match="dt"):
        NmpcConfig(dt=-0.1)
    with pytest.raises(ValueError, match="mass"):
        NmpcConfig(mass=0.0)
    with pytest.raises(ValueError, match=r"NmpcWeights.gamma\[2\]"):
        NmpcWeights(alpha=(1,) * 5, beta=(1,) * 5, gamma=(1, 1, 0, 1, 1), delta=(1, 1, 1), slack=1)
    base = dict(alpha=(1,) * 5, beta=(1,) * 5, gamma=(1,) * 5, delta=(1, 1, 1), slack=1)
    for consistency, match in (((0, 0, 0, -1, 0), r"NmpcWeights.consistency\[3\] must be >= 0"),
                               ((0, 0, 0, float("nan"), 0), r"NmpcWeights.consistency\[3\]"),
                               ((0, 0, 0, float("inf"), 0), r"NmpcWeights.consistency\[3\]"),
                               ((1, 1), r"NmpcWeights.consistency needs 5 entries, got 2")):
        with pytest.raises(ValueError, match=match):
            NmpcWeights(**base, consistency=consistency)
    with pytest.raises(ValueError, match="first_support_foot"):
        GaitSchedule(first_support_foot="middle")
    with pytest.raises(ValueError, match="step_period 0.05"):
        Nmpc(NmpcConfig(), GaitSchedule(step_period=0.05))


def test_strategies_from_names() -> None:
    assert STRATEGY_NAMES == ("ankle", "hip", "step", "height", "timing")
    s = Strategies.from_names("ankle, step")
    assert s == Strategies(ankle=True, hip=False, step=True, height=False)
    assert s.names() == ("ankle", "step") and s.label == "ankle,step"
    assert Strategies().label == "ankle,hip,step,height"  # the paper's four; step timing is off by default
    assert Strategies.from_names("ankle,hip,step,height,timing").timing
    assert Strategies.from_names(["step"]).names() == ("step",)
    assert Strategies.from_names(Strategies(hip=False).label) == Strategies(hip=False)
    with pytest.raises(ValueError, match="knee"):
        Strategies.from_names("ankle,knee")
    with pytest.raises(ValueError, match="'stepping'"):  # one spelling: "step"
        Strategies.from_names("stepping")


@pytest.mark.parametrize("names", ["", " , ", []])
def test_an_empty_strategy_list_is_refused(names) -> None:
    with pytest.raises(ValueError, match="empty strategy list"):
        Strategies.from_names(names)


def test_every_strategy_off_is_refused() -> None:
    with pytest.raises(ValueError, match="no balance strategy enabled"):
        Strategies(ankle=False, hip=False, step=False, height=False)
