"""controller.warm_up: the kernels are loaded once per process, by a throw-away controller; the caller's is untouched."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller import warm_up
from controller.config import WbcConfig
from controller.locomotion import LocomotionController
from controller.reference import ControllerReference, FootReference
from controller.robot_model import RobotModel
from controller.wbc import WbcStatus
from sim.scene import ROBOT_XML


def _controller_at(q: np.ndarray, v: np.ndarray) -> LocomotionController:
    controller = LocomotionController(RobotModel.from_mjcf(ROBOT_XML), WbcConfig())
    controller.update_model(q, v)
    return controller


def _left_swing_reference(controller: LocomotionController, time: float) -> ControllerReference:
    robot, z3 = controller.robot, np.zeros(3)
    target = robot.sole_translation(0) + np.array([0.05, 0.0, 0.0])
    feet = (FootReference(False, 0.0, target, liftoff_time=0.0, touchdown_time=0.4),
            FootReference(True, 1.0, robot.sole_translation(1).copy()))
    return ControllerReference(time, robot.com_pos.copy(), z3, z3, z3, z3, z3, feet)


def test_load_kernels_leaves_the_callers_controller_as_it_was(monkeypatch):
    monkeypatch.setattr(warm_up, "_loaded", False)
    robot = RobotModel.from_mjcf(ROBOT_XML)
    rng = np.random.default_rng(3)
    q = robot.q_reference.copy()
    q[3:7] = pin.Quaternion(pin.exp3(rng.normal(0.0, 0.05, 3))).coeffs()
    q[7:] += rng.normal(0.0, 0.05, robot.na)
    v = rng.normal(0.0, 0.1, robot.nv)
    warmed, fresh = _controller_at(q, v), _controller_at(q, v)
    com_before = warmed.robot.com_pos.copy()
    warm_up.load_kernels(warmed)
    assert warm_up.kernels_loaded()
    np.testing.assert_array_equal(warmed.robot.q, q)
    np.testing.assert_array_equal(warmed.robot.com_pos, com_before)
    assert warmed.swing == [None, None]
    for tick in range(3):  # a swing that starts now: the warm-up's swings must not be the caller's
        outputs = []
        for controller in (warmed, fresh):
            controller.update_model(q, v)
            outputs.append(controller.step(q, v, _left_swing_reference(controller, 0.001 * tick)))
        assert outputs[0].status is WbcStatus.SOLVED
        np.testing.assert_array_equal(outputs[0].tau, outputs[1].tau)


def test_load_kernels_once_is_a_no_op_once_kernels_are_loaded(monkeypatch):
    calls = []
    monkeypatch.setattr(warm_up, "load_kernels", lambda controller: calls.append(controller))
    monkeypatch.setattr(warm_up, "_loaded", True)
    warm_up.load_kernels_once("controller")  # type: ignore[arg-type]
    assert calls == []
    monkeypatch.setattr(warm_up, "_loaded", False)
    warm_up.load_kernels_once("controller")  # type: ignore[arg-type]
    assert calls == ["controller"]
