"""QP failures give a safe fallback (previous torques, damped) and a status; torques never NaN."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controller.robot_model import RobotModel
from controller.wbc import STATUS_SOLVED, WbcCommand, WholeBodyController
from sim.scene import ROBOT_XML


def _setup(torque_scale: float = 1.0):
    robot = RobotModel.from_mjcf(ROBOT_XML)
    robot.torque_limits = robot.torque_limits * torque_scale
    wbc = WholeBodyController(robot)
    q, v = robot.q_reference.copy(), np.zeros(robot.nv)
    robot.update(q, v)
    soles = np.stack([robot.sole_placement(k).translation for k in range(2)])
    rotations = np.stack([robot.sole_placement(k).rotation for k in range(2)])
    z3, z23 = np.zeros(3), np.zeros((2, 3))
    cmd = WbcCommand(robot.com_pos.copy(), z3, z3, z3, z3, z3, (True, True), np.ones(2), soles, z23, z23,
                     rotations, z3)
    return robot, wbc, q, v, cmd


def test_forced_failure_holds_previous_torques_damped() -> None:
    robot, wbc, q, v, cmd = _setup()
    good = wbc.step(q, v, cmd)
    assert good.status == STATUS_SOLVED
    v_moving = v.copy()
    v_moving[6:] = 0.5
    bad = wbc.step(q, v_moving, cmd, force_failure=True)
    assert bad.status.startswith("fallback")
    s = wbc.config.solver
    np.testing.assert_allclose(bad.tau, s.fallback_torque_decay * good.tau - s.fallback_joint_damping * 0.5)
    assert wbc.failures == 1


def test_infeasible_qp_is_reported_not_raised() -> None:
    # stance feet that may not push (zero load) and almost no joint torque: the stance feet cannot
    # stay still while the robot falls, so the QP is infeasible
    robot, wbc, q, v, cmd = _setup(torque_scale=1e-3)
    cmd = replace(cmd, loads=np.zeros(2))
    out = wbc.step(q, v, cmd)
    assert out.status.startswith("fallback")
    assert np.all(np.isfinite(out.tau))


@pytest.mark.parametrize("where", ["state", "reference"])
def test_nan_inputs_give_finite_torques(where: str) -> None:
    robot, wbc, q, v, cmd = _setup()
    wbc.step(q, v, cmd)
    if where == "state":
        v = v.copy()
        v[10] = np.nan
    else:
        cmd = replace(cmd, com_position=np.full(3, np.nan))
    out = wbc.step(q, v, cmd)
    assert out.status.startswith("fallback")
    assert np.all(np.isfinite(out.tau))
