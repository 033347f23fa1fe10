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


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-6, 1e-5, 1e-3, 0.1, 1.0, 2.5, 3.1])
def test_rotate_by_exp_is_pinocchios_exponential(angle: float) -> None:
    """start exp([s w]_x) against ``start @ pin.exp3(s w)`` around random axes, each side of the series' switch."""
    import pinocchio as pin

    from controller.locomotion import rotate_by_exp

    rng = np.random.default_rng(int(angle * 1e9) % 1000)
    for _ in range(20):
        axis = rng.normal(size=3)
        log = angle * axis / np.linalg.norm(axis)
        start = pin.exp3(rng.normal(size=3))
        scale = rng.uniform(0.0, 1.0)
        out = np.empty((3, 3))
        rotate_by_exp(start, log, scale, out)
        np.testing.assert_allclose(out, start @ pin.exp3(scale * log), rtol=0, atol=4e-16)


def test_the_swing_tasks_weight_blends_geometrically_from_its_lift_off_factor_to_one(robot) -> None:
    """At lift-off the swing foot's tasks weigh ``liftoff_weight_factor`` times more (the hand-over from the stance
    constraint), half-way through the blend its square root, after the blend one; the stance foot's stays one."""
    from controller.config import SwingConfig

    swing = SwingConfig()
    controller = LocomotionController(robot, WbcConfig(), swing)
    q, v = robot.q_reference.copy(), np.zeros(robot.nv)
    controller.update_model(q, v)
    z3 = np.zeros(3)
    target = robot.sole_translation(1).copy() + np.array([0.1, 0.0, 0.0])
    for elapsed, scale in ((0.0, swing.liftoff_weight_factor), (0.5 * swing.liftoff_blend_duration,
                                                                 swing.liftoff_weight_factor**0.5),
                           (swing.liftoff_blend_duration, 1.0)):
        t = 1.0 + elapsed
        feet = (FootReference(True, 1.0, robot.sole_translation(0).copy()),
                FootReference(False, 0.0, target, 0.0, 1.0, 1.64))
        command = controller.command(ControllerReference(t, robot.com_pos.copy(), z3, z3, z3, z3, z3, feet))
        assert command.swing_weight_scale[0] == 1.0
        assert command.swing_weight_scale[1] == pytest.approx(scale, rel=1e-12)
