"""Regularisation terms: generalized acceleration, centroidal angular momentum damping,
and contact-force regularisation (the latter acts on the force variables)."""

from __future__ import annotations

import numpy as np

from controller.robot_model import RobotModel
from controller.tasks.base import Task


class AccelerationRegularisation(Task):
    """Small cost weight * ||v_dot||^2 [1/(rad/s^2)^2] that keeps the QP strictly convex."""

    def __init__(self, nv: int, weight: float) -> None:
        super().__init__(weight)
        self._nv = nv
        self._jacobian = np.eye(nv)
        self._zero = np.zeros(nv)

    constant_jacobian = True

    @property
    def dim(self) -> int:
        return self._nv

    def compute_error(self, robot: RobotModel) -> np.ndarray:
        return self._zero

    def compute_jacobian(self, robot: RobotModel) -> np.ndarray:
        return self._jacobian

    def compute_target_acceleration(self, robot: RobotModel) -> np.ndarray:
        return self._zero


class AngularMomentumDamping(Task):
    """Centroidal angular momentum damping: A_g,ang v_dot = L_dot_ref - K L [N m].

    Args:
        weight: [1/(N m)^2]; damping: K [1/s].
    """

    def __init__(self, weight: float, damping: float) -> None:
        super().__init__(weight)
        self.damping = damping
        self.rate_reference = np.zeros(3)

    @property
    def dim(self) -> int:
        return 3

    def set_target(self, rate_reference: np.ndarray) -> None:
        """Feed-forward rate of change of the centroidal angular momentum [N m]."""
        self.rate_reference = np.asarray(rate_reference, float)

    def compute_error(self, robot: RobotModel) -> np.ndarray:
        return -robot.centroidal_momentum[3:]

    def compute_jacobian(self, robot: RobotModel) -> np.ndarray:
        return robot.centroidal_map[3:]

    def compute_target_acceleration(self, robot: RobotModel) -> np.ndarray:
        return self.rate_reference - self.damping * robot.centroidal_momentum[3:]

    def write_weighted_jacobian(self, robot: RobotModel, out: np.ndarray) -> None:
        np.multiply(robot.centroidal_map[3:], self.uniform_scale(), out=out)

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(3), np.full(3, self.damping)  # b = L_dot_ref + K (0 - A_g,ang v)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        feedforward[:] = self.rate_reference

class ForceRegularisation:
    """Diagonal cost on the (normalised) contact-force variables.

    cost = sum_k w_k ||f_hat_k||^2 with w_k = min(base / load_k, base + leaving): the optimal split of
    a shared load is proportional to the feet's loads, so the force hand-over follows the smooth
    load ramp of the contact schedule (together with the normal-force bound ramp).

    Args:
        base_weight: weight at full load [-] on forces normalised by the robot weight.
        leaving_weight: extra weight reached as the load goes to zero [-].
    """

    def __init__(self, base_weight: float, leaving_weight: float) -> None:
        if base_weight <= 0.0 or leaving_weight < 0.0:
            raise ValueError("force regularisation weights must be > 0 (base) and >= 0 (leaving)")
        self.base_weight = base_weight
        self.leaving_weight = leaving_weight
        self._key: tuple[float, float, int] | None = None
        self._diag = np.zeros(0)

    def diagonal(self, loads: np.ndarray, n_forces_per_foot: int) -> np.ndarray:
        """Diagonal of the Hessian block of the normalised forces (2 * n_forces_per_foot,)."""
        key = (float(loads[0]), float(loads[1]), n_forces_per_foot)
        if key != self._key:
            self._key = key
            cap = self.base_weight + self.leaving_weight
            safe = np.maximum(np.clip(loads, 0.0, 1.0), self.base_weight / cap)
            per_foot = np.minimum(self.base_weight / safe, cap)
            self._diag = np.repeat(per_foot, n_forces_per_foot)
        return self._diag
