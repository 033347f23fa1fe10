"""The lateral step limits derived from the model: sole width plus clearance, hip spacing plus the leg's reach."""

from __future__ import annotations

import math

import pinocchio as pin
import pytest

from scenarios.step_geometry import StepGeometryConfig, lateral_step_limits
from sim.scene import ROBOT_XML, RobotFacts, load_model


def test_limits_come_from_the_soles_and_the_legs():
    model = pin.buildModelFromMJCF(str(ROBOT_XML))
    half_width = float(RobotFacts.from_model(load_model()).sole_half_sizes[0, 1])
    limits = lateral_step_limits(model, half_width)
    assert limits.min_width_m == pytest.approx(0.10 + 0.01)  # the 0.10 m sole box plus 1 cm between the soles
    assert limits.hip_spacing_m == pytest.approx(0.1452, abs=1e-4)  # hip roll joints at y = +-0.0726 m
    # a 0.5177 m straight leg (less 1 cm) from a hip 0.4768 m above the sole: sqrt(0.5077^2 - 0.4768^2)
    assert limits.reach_m == pytest.approx(math.sqrt(0.5077**2 - 0.4768**2), abs=1e-3)
    assert limits.max_width_m == pytest.approx(limits.hip_spacing_m + limits.reach_m)
    assert 0.30 < limits.max_width_m < 0.345  # the authors' notes guessed 0.345 m
    wider = lateral_step_limits(model, half_width, StepGeometryConfig(clearance_m=0.03, knee_margin_m=0.0))
    assert wider.min_width_m == pytest.approx(0.13) and wider.reach_m > limits.reach_m
