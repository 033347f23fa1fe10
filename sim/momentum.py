"""Measured and planned centroidal angular momentum, and the CoP shift it buys (the hip strategy's chain).

The IPF flywheel of the NMPC stands for the robot's centroidal angular momentum L about the CoM. Its rate moves
the CoP away from the centroidal moment pivot (CMP, where the ground-reaction line through the CoM meets the
ground), eq. (1) of the paper:

    cop - cmp = (-L_dot_y, L_dot_x) / F_z,        F_z = m (g + c_z_ddot) without external forces.

Each sample holds one link of the chain plan -> whole-body QP -> torques -> contact:

* ``planned``: the flywheel momentum (I_x theta_r_dot, I_y theta_p_dot) and its rate of the reference, and the
  CoP offset it asks for, (-L_dot_y, L_dot_x) / (m (g + c_z_ddot_ref));
* ``qp``: the rate of change of L the whole-body QP's solution commands, A_g v_dot + A_g_dot v (Pinocchio);
* ``measured``: L = A_g v of the simulated state (the controller's Pinocchio model, ``ccrba``), the moment of the
  measured contact forces about the CoM (what the ground gives: L_dot without the push), and the CoP offset that
  moment makes, (-M_y, M_x) / F_z.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from controller.jit import kernel
from sim.contacts import ContactSensor
from sim.scene import SOLE_SITES

MIN_NORMAL_FORCE_N = 1.0
"""Total normal force below which no CoP offset is measured (flight, numerical zero) [N]."""
MOMENTUM_FIELDS: tuple[str, ...] = (
    "angular_momentum", "angular_momentum_ref", "angular_momentum_rate_ref", "angular_momentum_rate_qp",
    "angular_momentum_rate_contact", "cmp_offset", "cmp_offset_ref",
)
"""Names of the sampled quantities, as in :class:`MomentumSample` and the run's series."""


@dataclass(frozen=True)
class MomentumSample:
    """The angular-momentum chain at one tick (world axes, about the CoM, SI units).

    Attributes:
        angular_momentum: measured centroidal angular momentum A_g v (3,) [N m s].
        angular_momentum_ref: planned (flywheel) angular momentum (3,) [N m s] (zero when none is planned).
        angular_momentum_rate_ref: planned rate, the flywheel torque (3,) [N m].
        angular_momentum_rate_qp: rate commanded by the whole-body QP's solution (3,) [N m] (NaN on a fallback).
        angular_momentum_rate_contact: moment of the measured contact forces about the CoM (3,) [N m].
        cmp_offset: measured CoP minus CMP, (-M_y, M_x) / F_z of the contact moment (2,) [m] (NaN without contact).
        cmp_offset_ref: the CoP shift the plan's rate buys, (-L_dot_y, L_dot_x) / (m (g + c_z_ddot)) (2,) [m].
    """

    angular_momentum: np.ndarray
    angular_momentum_ref: np.ndarray
    angular_momentum_rate_ref: np.ndarray
    angular_momentum_rate_qp: np.ndarray
    angular_momentum_rate_contact: np.ndarray
    cmp_offset: np.ndarray
    cmp_offset_ref: np.ndarray


def cop_offset_of_rate(rate: np.ndarray, normal_force: float) -> np.ndarray:
    """CoP minus CMP made by an angular-momentum rate ``rate`` (3,) [N m] under a normal force [N], (2,) [m];
    NaN when the normal force is below :data:`MIN_NORMAL_FORCE_N`."""
    if not normal_force > MIN_NORMAL_FORCE_N:
        return np.full(2, np.nan)
    return np.array([-rate[1], rate[0]]) / normal_force


def contact_moment_about(point: np.ndarray, forces: np.ndarray, moments: np.ndarray,
                         origins: np.ndarray) -> np.ndarray:
    """Moment (3,) [N m] about ``point`` of per-foot forces (k, 3) [N] with moments (k, 3) [N m] about their
    ``origins`` (k, 3) [m]: the moments' sum plus the sum of (origin - point) x force (one compiled call, the
    bits of ``moments.sum(axis=0) + np.cross(origins - point, forces).sum(axis=0)``)."""
    out = np.empty(3)
    _contact_moment(np.asarray(point, dtype=float), np.asarray(forces, dtype=float),
                    np.asarray(moments, dtype=float), np.asarray(origins, dtype=float), out)
    return out


@kernel
def _contact_moment(point: np.ndarray, forces: np.ndarray, moments: np.ndarray, origins: np.ndarray,
                    out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``out`` = sum_k moments[k] + sum_k (origins[k] - point) x forces[k], each sum over k in order (as numpy
    reduces the rows), each cross product's component as ``np.cross`` forms it (a_1 b_2 - a_2 b_1, ...)."""
    moment_x = moment_y = moment_z = 0.0
    cross_x = cross_y = cross_z = 0.0
    for k in range(forces.shape[0]):
        rx, ry, rz = origins[k, 0] - point[0], origins[k, 1] - point[1], origins[k, 2] - point[2]
        fx, fy, fz = forces[k, 0], forces[k, 1], forces[k, 2]
        if k == 0:
            moment_x, moment_y, moment_z = moments[0, 0], moments[0, 1], moments[0, 2]
            cross_x, cross_y, cross_z = ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx
        else:
            moment_x, moment_y, moment_z = moment_x + moments[k, 0], moment_y + moments[k, 1], moment_z + moments[k, 2]
            cross_x += ry * fz - rz * fy
            cross_y += rz * fx - rx * fz
            cross_z += rx * fy - ry * fx
    out[0], out[1], out[2] = moment_x + cross_x, moment_y + cross_y, moment_z + cross_z


class MomentumSampler:
    """Computes a :class:`MomentumSample` from a tick of the closed loop (see the module docstring).

    Args:
        model: the simulated MuJoCo model (its sole sites and contacts).
        robot_model: the controller's Pinocchio model (a data of its own is used for A_g_dot v).
    """

    def __init__(self, model: mujoco.MjModel, robot_model: pin.Model) -> None:
        self.sensor = ContactSensor(model)
        self._sites = np.array([model.site(SOLE_SITES[side]).id for side in ("left", "right")])
        self._model = robot_model
        self._data = robot_model.createData()

    def qp_rate(self, q: np.ndarray, v: np.ndarray, v_dot: np.ndarray) -> np.ndarray:
        """Rate of the centroidal angular momentum A_g v_dot + A_g_dot v (3,) [N m] at (q, v) [Pinocchio]."""
        rate = pin.computeCentroidalMomentumTimeVariation(self._model, self._data, q, v, v_dot)
        return np.array(rate.angular)

    def sample(self, tick: "TickRecord") -> MomentumSample:  # noqa: F821 (sim.observers imports this module)
        """The chain at ``tick`` (its MuJoCo data holds the contact forces of the last step)."""
        robot, reference, measured = tick.robot, tick.reference, tick.measured
        com = measured.com_position
        forces, moments, _ = self.sensor.sole_wrenches(tick.data)
        contact_rate = contact_moment_about(com, forces, moments, tick.data.site_xpos[self._sites])
        rate_ref = np.asarray(reference.angular_momentum_rate, dtype=float)
        planned = np.zeros(3) if reference.angular_momentum is None else np.asarray(reference.angular_momentum, float)
        planned_normal = robot.mass * (robot.gravity + float(reference.com_acceleration[2]))
        qp_rate = self.qp_rate(robot.q, robot.v, tick.output.v_dot) if tick.output.ok else np.full(3, np.nan)
        return MomentumSample(
            angular_momentum=np.array(robot.centroidal_momentum[3:]),
            angular_momentum_ref=planned.copy(),
            angular_momentum_rate_ref=rate_ref.copy(),
            angular_momentum_rate_qp=qp_rate,
            angular_momentum_rate_contact=contact_rate,
            cmp_offset=cop_offset_of_rate(contact_rate, float(forces[:, 2].sum())),
            cmp_offset_ref=cop_offset_of_rate(rate_ref, planned_normal),
        )
