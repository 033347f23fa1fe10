"""LocomotionController: reference -> command, and the QP workspace it passes to the whole-body controller."""

from __future__ import annotations

import numpy as np
import pytest

from controller.config import SolverConfig, WbcConfig
from controller.locomotion import LocomotionController
from controller.qp_workspace import DaqpWorkspace, FaultInjectingQp, ProxQpWorkspace
from controller.reference import ControllerReference, FootReference
from controller.wbc import WbcStatus


def _standing_reference(robot) -> ControllerReference:
    z3 = np.zeros(3)
    feet = tuple(FootReference(True, 1.0, robot.sole_translation(k).copy()) for k in range(2))
    return ControllerReference(0.0, robot.com_pos.copy(), z3, z3, z3, z3, z3, feet)


def test_injected_workspace_reaches_the_whole_body_qp(robot) -> None:
    qp = FaultInjectingQp(ProxQpWorkspace(), failing=True)
    controller = LocomotionController(robot, WbcConfig(), qp=qp)
    assert controller.wbc.qp is qp
    q, v = robot.q_reference.copy(), np.zeros(robot.nv)
    controller.update_model(q, v)
    reference = _standing_reference(robot)
    assert controller.step(q, v, reference).status is WbcStatus.FALLBACK
    qp.failing = False
    out = controller.step(q, v, reference)
    assert out.status is WbcStatus.SOLVED
    # standing still on both feet: they carry the weight (measured 4e-8 off m g, relative)
    assert out.foot_forces[:, 2].sum() == pytest.approx(robot.mass * 9.81, rel=1e-6)


def test_the_workspace_is_the_configured_backend(robot) -> None:
    assert isinstance(LocomotionController(robot, WbcConfig()).wbc.qp, DaqpWorkspace)
    config = WbcConfig(solver=SolverConfig(backend="proxqp"))
    assert isinstance(LocomotionController(robot, config).wbc.qp, ProxQpWorkspace)
