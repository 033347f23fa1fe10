"""Regularisation terms: centroidal angular momentum damping (a task on v_dot), and the diagonal
costs on the generalized acceleration and on the contact-force variables."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from controller.jit import kernel
from controller.robot_model import RobotModel
from controller.tasks.base import Task

if TYPE_CHECKING:
    from controller.wbc import WbcCommand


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

    def apply_command(self, cmd: WbcCommand) -> None:
        self.set_target(cmd.angular_momentum_rate)

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        return robot.centroidal_map[3:]

    def row_gains(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(3), np.full(3, self.damping)  # b = L_dot_ref + K (0 - A_g,ang v)

    def write_pd_terms(self, robot: RobotModel, feedforward: np.ndarray, error: np.ndarray,
                       velocity_reference: np.ndarray, drift: np.ndarray) -> None:
        feedforward[:] = self.rate_reference


class AccelerationRegularisation:
    """Small cost weight * ||v_dot||^2 [1/(rad/s^2)^2] that keeps the QP strictly convex.

    Args:
        nv: generalized velocity dimension; weight: >= 0.
    """

    def __init__(self, nv: int, weight: float) -> None:
        if weight < 0.0:
            raise ValueError(f"weight must be >= 0, got {weight}")
        self.weight = float(weight)
        self._diagonal = np.full(nv, self.weight)

    def add_to_hessian_diagonal(self, diagonal: np.ndarray) -> None:
        """Add the weight to the (nv,) v_dot part of diag(H) (after the tasks' H_vv is written)."""
        diagonal += self._diagonal

    def compute_qp_objective(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """(H, g) on v_dot through :meth:`add_to_hessian_diagonal` (allocates: not for the tick)."""
        h = np.zeros((robot.nv, robot.nv))
        self.add_to_hessian_diagonal(h.reshape(-1)[:: robot.nv + 1])
        return h, np.zeros(robot.nv)


class ForceRegularisation:
    """Diagonal cost on the (normalised) contact-force variables.

    cost = sum_k w_k ||f_hat_k||^2 with w_k = min(base / load_k, base + leaving): the optimal split of
    a shared load is proportional to the feet's loads, so the force hand-over follows the smooth
    load ramp of the contact schedule (together with the normal-force bound ramp).

    Args:
        base_weight: weight at full load [-] on forces normalised by the robot weight.
        leaving_weight: extra weight reached as the load goes to zero [-].
        forces_per_foot: force variables per foot (:attr:`ContactLayout.forces_per_foot`).
    """

    def __init__(self, base_weight: float, leaving_weight: float, forces_per_foot: int) -> None:
        if not (base_weight > 0.0 and leaving_weight >= 0.0):  # NaN refused too
            raise ValueError(f"force regularisation weights must be > 0 (base) and >= 0 (leaving), got base "
                             f"{base_weight!r} and leaving {leaving_weight!r}")
        self.base_weight = base_weight
        self.leaving_weight = leaving_weight
        self.forces_per_foot = forces_per_foot
        self._loads = np.ones(2)
        self._key: tuple[float, float] | None = None
        self._written: np.ndarray | None = None  # the ``diagonal`` buffer the key refers to

    def set_loads(self, loads: np.ndarray) -> None:
        """Per-foot load shares in [0, 1] of this tick (from the contact schedule)."""
        self._loads = loads

    def write_hessian_diagonal(self, diagonal: np.ndarray) -> None:
        """Write the (2 * forces_per_foot,) force part of diag(H); nothing is done when the loads are those
        of the previous call into the same buffer."""
        loads = self._loads
        key = (float(loads[0]), float(loads[1]))
        if key == self._key and diagonal is self._written:
            return
        self._key, self._written = key, diagonal
        _write_force_weights(loads, self.base_weight, self.leaving_weight, self.forces_per_foot, diagonal)

    def compute_qp_objective(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """(H, g) on the force variables f_hat through :meth:`write_hessian_diagonal` (allocates)."""
        n = 2 * self.forces_per_foot
        h = np.zeros((n, n))
        self.write_hessian_diagonal(h.reshape(-1)[:: n + 1])
        return h, np.zeros(n)


@kernel
def _write_force_weights(loads: np.ndarray, base_weight: float, leaving_weight: float, forces_per_foot: int,
                         diagonal: np.ndarray) -> None:  # pragma: no cover - compiled
    """Per foot min(base / load, base + leaving) on its force variables, the load clipped to [0, 1] and kept at
    least base / (base + leaving) (a NaN load gives NaN weights, as numpy's clip, maximum and minimum do)."""
    cap = base_weight + leaving_weight
    floor = base_weight / cap
    for k in range(2):
        load = loads[k]
        if load < 0.0:
            load = 0.0
        elif load > 1.0:
            load = 1.0
        if load < floor:  # noqa: PLR1730 - a NaN load passes, as through numpy's maximum
            load = floor
        weight = base_weight / load
        if weight > cap:  # noqa: PLR1730 - a NaN weight passes, as through numpy's minimum
            weight = cap
        for i in range(k * forces_per_foot, (k + 1) * forces_per_foot):
            diagonal[i] = weight
