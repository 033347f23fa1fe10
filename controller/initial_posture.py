"""Initial posture for point feet: the CoM placed above the midpoint of the two contact points.

Point feet cannot produce an ankle torque, so a posture whose CoM is behind or ahead of the contact
line falls at once. This small damped Gauss-Newton IK keeps both soles' placements, the pelvis
orientation and the CoM height, and moves the CoM horizontally above the sole midpoint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.robot_model import LWA, RobotModel


@dataclass(frozen=True)
class PostureIkConfig:
    """IK settings.

    Attributes:
        iterations: Gauss-Newton iterations [-].
        damping: Levenberg-Marquardt damping [-].
        tolerance: stop when the error norm is below this [m, rad].
    """

    iterations: int = 50
    damping: float = 1e-6
    tolerance: float = 1e-9


def com_over_soles_configuration(
    robot: RobotModel, q0: np.ndarray, pelvis_frame: str, config: PostureIkConfig = PostureIkConfig()
) -> np.ndarray:
    """Configuration near q0 with the CoM (x, y) above the sole midpoint, soles and pelvis kept."""
    model, data = robot.model, robot.model.createData()
    pelvis = robot.frame_id(pelvis_frame)
    pin.framesForwardKinematics(model, data, q0)
    soles0 = [data.oMf[f].copy() for f in robot.sole_ids]
    pelvis_rot = data.oMf[pelvis].rotation.copy()
    com_z = pin.centerOfMass(model, data, q0)[2]
    target_xy = 0.5 * (soles0[0].translation[:2] + soles0[1].translation[:2])
    q = q0.copy()
    for _ in range(config.iterations):
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        com = pin.centerOfMass(model, data, q)
        jcom = pin.jacobianCenterOfMass(model, data, q)
        rows, errors = [], []
        for fid, placement in zip(robot.sole_ids, soles0):
            errors.append(pin.log6(data.oMf[fid].actInv(placement)).vector)
            rows.append(pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL))
        errors.append(pin.log3(pelvis_rot @ data.oMf[pelvis].rotation.T))
        rows.append(pin.getFrameJacobian(model, data, pelvis, LWA)[3:])
        errors.append(np.array([target_xy[0] - com[0], target_xy[1] - com[1], com_z - com[2]]))
        rows.append(jcom)
        err = np.concatenate(errors)
        if np.linalg.norm(err) < config.tolerance:
            break
        jac = np.vstack(rows)
        dq = jac.T @ np.linalg.solve(jac @ jac.T + config.damping * np.eye(len(err)), err)
        q = pin.integrate(model, q, dq)
    return q
