"""The point feet's initial posture: the CoM moved above the sole midpoint by a damped Gauss-Newton IK that keeps
the soles, the pelvis orientation and the CoM height."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.config import WbcConfig
from controller.initial_posture import PostureIkConfig, com_over_soles_configuration
from controller.robot_model import RobotModel


def _placements(robot: RobotModel, q: np.ndarray) -> tuple[np.ndarray, list[pin.SE3], np.ndarray]:
    """(CoM, sole placements, pelvis rotation) at ``q``."""
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    com = pin.centerOfMass(model, data, q)
    pelvis = robot.frame_id(WbcConfig().pelvis_frame)
    return com, [data.oMf[f].copy() for f in robot.sole_ids], data.oMf[pelvis].rotation.copy()


def test_the_com_ends_above_the_sole_midpoint_with_the_soles_pelvis_and_height_kept(robot) -> None:
    q0 = robot.q_reference.copy()
    q0[7:] += np.random.default_rng(3).normal(0.0, 0.05, robot.na)  # a CoM a few cm off the midpoint
    com0, soles0, pelvis0 = _placements(robot, q0)
    midpoint = 0.5 * (soles0[0].translation[:2] + soles0[1].translation[:2])
    assert np.linalg.norm(com0[:2] - midpoint) > 0.005
    q = com_over_soles_configuration(robot, q0, WbcConfig().pelvis_frame)
    com, soles, pelvis = _placements(robot, q)
    np.testing.assert_allclose(com[:2], midpoint, atol=1e-8)
    assert abs(com[2] - com0[2]) < 1e-8
    for before, after in zip(soles0, soles):
        np.testing.assert_allclose(pin.log6(before.actInv(after)).vector, 0.0, atol=1e-8)
    np.testing.assert_allclose(pin.log3(pelvis0.T @ pelvis), 0.0, atol=1e-8)


def test_the_ik_stops_at_its_iteration_limit(robot) -> None:
    """One iteration moves the CoM most of the way (a Gauss-Newton step on a nearly linear problem), not all."""
    q0 = robot.q_reference.copy()
    q0[7:] += np.random.default_rng(3).normal(0.0, 0.05, robot.na)
    com0, soles0, _ = _placements(robot, q0)
    midpoint = 0.5 * (soles0[0].translation[:2] + soles0[1].translation[:2])
    q = com_over_soles_configuration(robot, q0, WbcConfig().pelvis_frame, PostureIkConfig(iterations=1))
    com, _, _ = _placements(robot, q)
    before, after = np.linalg.norm(com0[:2] - midpoint), np.linalg.norm(com[:2] - midpoint)
    assert 0.0 < after < 0.1 * before
