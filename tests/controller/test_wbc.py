"""QP failures give a safe fallback (previous torques, damped) and a status; torques never NaN."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controller.robot_model import RobotModel
from controller.config import ContactConfig, SolverConfig, WbcConfig
from controller.wbc import STATUS_SOLVED, STATUS_SOLVED_WITHOUT_FRICTION, WbcCommand, WholeBodyController
from sim.scene import ROBOT_XML


def _setup(torque_scale: float = 1.0, config: WbcConfig = WbcConfig()):
    robot = RobotModel.from_mjcf(ROBOT_XML)
    robot.torque_limits = robot.torque_limits * torque_scale
    wbc = WholeBodyController(robot, config)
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


@pytest.mark.parametrize("relax", [False, True])
def test_friction_infeasible_tick_is_solved_without_friction_when_allowed(relax: bool) -> None:
    """Almost no joint torque and almost no friction: the collapsing legs need tangential forces the pyramids
    forbid. The retry without friction rows solves it; the rows are back for the next tick."""
    config = WbcConfig(contact=ContactConfig(friction_coefficient=1e-3),
                       solver=SolverConfig(relax_friction_on_infeasibility=relax))
    robot, wbc, q, v, cmd = _setup(torque_scale=1e-3, config=config)
    rows = wbc._rows_fric
    lower, upper = wbc._l[rows].copy(), wbc._u[rows].copy()
    out = wbc.step(q, v, cmd)
    if relax:
        assert out.status == STATUS_SOLVED_WITHOUT_FRICTION and out.ok
    else:
        assert out.status.startswith("fallback") and not out.ok
    np.testing.assert_array_equal(wbc._l[rows], lower)
    np.testing.assert_array_equal(wbc._u[rows], upper)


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
