"""Shared fixtures: the robot models are compiled once per test session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session")
def mj_model():
    from sim.scene import load_model

    return load_model("flat", "finite")


@pytest.fixture(scope="session")
def pin_model():
    import pinocchio as pin

    from sim.scene import ROBOT_XML

    return pin.buildModelFromMJCF(str(ROBOT_XML))


@pytest.fixture(scope="module")
def robot():
    """The controller's Pinocchio model of the COMAN-like robot (built from the same MJCF)."""
    from controller.robot_model import RobotModel
    from sim.scene import ROBOT_XML

    return RobotModel.from_mjcf(ROBOT_XML)
