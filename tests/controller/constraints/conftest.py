"""Fixtures of the constraint tests: an independent inverse dynamics with the contact forces of x."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from controller.constraints import ContactLayout
from controller.robot_model import RobotModel


def _foot_wrench_about_origin(robot: RobotModel, layout: ContactLayout, foot: int, f_hat: np.ndarray,
                              margin: float) -> pin.Force:
    """World wrench about the world origin of one foot's force variables (corner normals, f_x, f_y, tau_z)."""
    placement = robot.sole_placement(foot)
    forces = f_hat[layout.force_slice(foot).start - layout.nv :][: layout.forces_per_foot] * layout.force_scale
    if layout.point_feet:
        force = forces[:3]
        return pin.Force(force, np.cross(placement.translation, force))
    corners = robot.soles[foot].corners()
    corners = corners - margin * np.sign(corners)
    total, moment = np.zeros(3), np.zeros(3)
    for corner, normal in zip(corners, forces[: layout.points_per_foot]):
        point = placement.translation + placement.rotation @ corner
        total += [0.0, 0.0, normal]
        moment += np.cross(point, [0.0, 0.0, normal])
    tangential = np.array([forces[4], forces[5], 0.0])
    total += tangential
    moment += np.cross(placement.translation, tangential) + [0.0, 0.0, forces[6]]
    return pin.Force(total, moment)


@pytest.fixture
def inverse_dynamics(robot: RobotModel) -> Callable[..., np.ndarray]:
    """``inverse_dynamics(layout, q, v, x, margin)``: M v_dot + h - J^T f (nv,) by pinocchio's RNEA with the
    contact forces of x = [v_dot; f_hat] applied as external forces on the sole joints."""

    def rnea(layout: ContactLayout, q: np.ndarray, v: np.ndarray, x: np.ndarray, margin: float) -> np.ndarray:
        model, data = robot.model, robot.model.createData()
        pin.forwardKinematics(model, data, q)
        f_hat = x[layout.nv :]
        fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            fext.append(pin.Force.Zero())
        for foot in range(2):
            joint = model.frames[robot.sole_ids[foot]].parentJoint
            world = _foot_wrench_about_origin(robot, layout, foot, f_hat, margin)
            fext[joint] = fext[joint] + data.oMi[joint].actInv(world)
        return pin.rnea(model, data, q, v, x[: layout.nv], fext).copy()

    return rnea
