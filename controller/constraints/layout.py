"""Layout of the QP decision vector x = [v_dot (nv); f_hat (n_f)] and the contact force map.

Contact force variables are in world axes and normalised by the robot weight m g (f = m g f_hat),
so the QP is well scaled. They are always present for both feet (fixed QP dimension): an unloaded
or swing foot has its normal-force upper bound set to zero.

* Finite feet, per foot (7 variables): the normal forces f_z,i at the 4 sole corners, the foot's
  tangential force (f_x, f_y) and its yaw moment tau_z, all at the sole. Non-negative corner normals
  make the CoP-inside-the-sole condition exact; friction is a linearised pyramid on the resultant
  (|f_t| <= mu_l sum f_z,i) plus a torsion bound. (Full 3-D forces at the corners would need 24
  variables instead of 14 and ~40 friction rows instead of 12; the solve is ~30 % slower.)
* Point feet, per foot (3 variables): the force (f_x, f_y, f_z) at the sole site.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from controller.jit import kernel
from controller.robot_model import RobotModel

FINITE_FOOT_CORNERS = 4
"""Contact corners per finite foot."""


@dataclass(frozen=True)
class ContactLayout:
    """Index bookkeeping of the QP variables.

    Attributes:
        nv: generalized velocity dimension.
        points_per_foot: 4 (finite feet, sole corners) or 1 (point feet).
        force_scale: m g [N], the unit of the normalised force variables.
    """

    nv: int
    points_per_foot: int
    force_scale: float

    def __post_init__(self) -> None:
        if self.points_per_foot not in (FINITE_FOOT_CORNERS, 1):
            raise ValueError(f"points_per_foot must be {FINITE_FOOT_CORNERS} (the sole's corners) or 1 (a point foot), "
                             f"got {self.points_per_foot!r}")

    @property
    def point_feet(self) -> bool:
        return self.points_per_foot == 1

    @property
    def forces_per_foot(self) -> int:
        """3 for a point foot; corner normals + (f_x, f_y, tau_z) for a finite foot."""
        return 3 if self.point_feet else self.points_per_foot + 3

    @property
    def n_forces(self) -> int:
        return 2 * self.forces_per_foot

    @property
    def n(self) -> int:
        return self.nv + self.n_forces

    def force_slice(self, foot: int) -> slice:
        start = self.nv + foot * self.forces_per_foot
        return slice(start, start + self.forces_per_foot)

    def normal_indices(self, foot: int | None = None) -> np.ndarray:
        """Indices in x of the normal force variables (of one foot, or of both)."""
        feet = range(2) if foot is None else (foot,)
        if self.point_feet:
            return np.array([self.nv + 3 * k + 2 for k in feet])
        return np.concatenate([self.nv + k * self.forces_per_foot + np.arange(self.points_per_foot) for k in feet])

    def tangential_indices(self, foot: int) -> tuple[int, int]:
        """Indices in x of the foot's (f_x, f_y)."""
        base = self.nv + foot * self.forces_per_foot + (0 if self.point_feet else self.points_per_foot)
        return base, base + 1

    def torsion_index(self, foot: int) -> int | None:
        """Index in x of the foot's yaw moment (None for point feet)."""
        return None if self.point_feet else self.nv + foot * self.forces_per_foot + self.points_per_foot + 2

    def foot_wrenches(self, f_hat: np.ndarray) -> np.ndarray:
        """(2, 4) per foot [f_x, f_y, f_z, tau_z] [N, N m] from the normalised variables."""
        return self._wrenches.dot(f_hat).reshape(2, 4)  # the @ operator's bits, a quarter of its time here

    def wrench_matrix(self) -> np.ndarray:
        """The (8, n_f) read-only map of :meth:`foot_wrenches`: the two feet's [f_x, f_y, f_z, tau_z] [N, N m] are
        ``(wrench_matrix() @ f_hat).reshape(2, 4)`` (one matrix for equal layouts)."""
        return self._wrenches

    @functools.cached_property
    def _wrenches(self) -> np.ndarray:
        """The layout's wrench matrix, looked up once (the controller reads it every tick)."""
        return _wrench_matrix(self)


_WRENCH_MATRICES: dict[ContactLayout, np.ndarray] = {}


def _wrench_matrix(layout: ContactLayout) -> np.ndarray:
    """(8, n_f) map from f_hat to the two feet's [f_x, f_y, f_z, tau_z] [N, N m] (cached)."""
    matrix = _WRENCH_MATRICES.get(layout)
    if matrix is None:
        matrix = np.zeros((8, layout.n_forces))
        fpf, npf = layout.forces_per_foot, layout.points_per_foot
        for k in range(2):
            rows, col = slice(4 * k, 4 * k + 4), k * fpf
            if layout.point_feet:
                matrix[rows][:3, col : col + 3] = np.eye(3)
            else:
                matrix[rows][0, col + npf] = 1.0
                matrix[rows][1, col + npf + 1] = 1.0
                matrix[rows][2, col : col + npf] = 1.0
                matrix[rows][3, col + npf + 2] = 1.0
        matrix *= layout.force_scale
        matrix.flags.writeable = False  # shared by every user of the layout
        _WRENCH_MATRICES[layout] = matrix
    return matrix


class ContactWrenchMap:
    """J_c^T (nv, n_f): generalized force of the normalised contact variables (scaled by m g).

    Per foot J_c^T = J_sole^T G with J_sole the 6-D sole Jacobian (LOCAL_WORLD_ALIGNED) and G the
    (6, n) map from the foot's variables to its wrench at the sole: a corner normal force f_z e_z at
    world offset r gives (0, 0, f_z, r_y f_z, -r_x f_z, 0); (f_x, f_y) act at the sole origin and
    tau_z about the vertical. The corners are moved ``cop_margin`` [m] inwards, which keeps the CoP
    that far from the sole edges. The per-foot maps G and the scaled corners are kept between ticks,
    so a tick rotates the corners and forms both feet's products in one compiled call.

    Args:
        robot: robot model (its sole corners); layout: QP variable layout; cop_margin: [m].
    """

    def __init__(self, robot: RobotModel, layout: ContactLayout, cop_margin: float = 0.0) -> None:
        self.layout = layout
        self._grasp = [_grasp_template(layout).copy() for _ in range(2)]
        # (3, npf) sole-frame corners times m g: rows 3 and 4 of G are m g (R c)_y and -m g (R c)_x
        self._corners_scaled = [
            np.ascontiguousarray((robot.sole_corners_local[k] - cop_margin * np.sign(robot.sole_corners_local[k])).T
                                 * layout.force_scale)
            for k in range(2)
        ]

    def compute(self, robot: RobotModel, out: np.ndarray | None = None) -> np.ndarray:
        """J_c^T at the robot's current state, written into ``out`` (nv, n_f) when given."""
        if out is None:
            out = np.empty((self.layout.nv, self.layout.n_forces))
        corners = self._corners_scaled
        _write_wrench_map(robot.sole_rotation(0), robot.sole_jacobian(0), corners[0], self._grasp[0],
                          robot.sole_rotation(1), robot.sole_jacobian(1), corners[1], self._grasp[1],
                          not self.layout.point_feet, out)
        return out


@kernel
def _write_wrench_map(rotation_left: np.ndarray, jacobian_left: np.ndarray, corners_left: np.ndarray,
                      grasp_left: np.ndarray, rotation_right: np.ndarray, jacobian_right: np.ndarray,
                      corners_right: np.ndarray, grasp_right: np.ndarray, finite_feet: bool,
                      out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Both feet's columns of J_c^T (:func:`_write_foot_columns`)."""
    _write_foot_columns(rotation_left, jacobian_left, corners_left, grasp_left, finite_feet, out, 0)
    _write_foot_columns(rotation_right, jacobian_right, corners_right, grasp_right, finite_feet, out,
                        grasp_left.shape[1])


@kernel
def _write_foot_columns(rotation: np.ndarray, jacobian: np.ndarray, corners: np.ndarray, grasp: np.ndarray,
                        finite_feet: bool, out: np.ndarray, first_column: int) -> None:  # pragma: no cover - compiled
    """A foot's columns J_sole^T G of ``out`` from ``first_column`` on; for a finite foot first the moment rows of
    G, m g (R c)_y and -m g (R c)_x of each corner c (``corners`` (3, n) are m g c in the sole frame)."""
    if finite_feet:
        for c in range(corners.shape[1]):
            x, y, z = corners[0, c], corners[1, c], corners[2, c]
            grasp[3, c] = rotation[1, 0] * x + rotation[1, 1] * y + rotation[1, 2] * z
            grasp[4, c] = -(rotation[0, 0] * x + rotation[0, 1] * y + rotation[0, 2] * z)
    for i in range(jacobian.shape[1]):
        for c in range(grasp.shape[1]):
            total = 0.0
            for r in range(6):
                total += jacobian[r, i] * grasp[r, c]
            out[i, first_column + c] = total


def contact_wrench_jacobian_transpose(robot: RobotModel, layout: ContactLayout, cop_margin: float = 0.0) -> np.ndarray:
    """J_c^T (nv, n_f) of the normalised contact variables (see :class:`ContactWrenchMap`)."""
    return ContactWrenchMap(robot, layout, cop_margin).compute(robot)


_GRASP_TEMPLATES: dict[ContactLayout, np.ndarray] = {}


def _grasp_template(layout: ContactLayout) -> np.ndarray:
    """The constant part of the per-foot wrench map G (6, forces_per_foot), scaled by m g (cached)."""
    grasp = _GRASP_TEMPLATES.get(layout)
    if grasp is None:
        grasp = np.zeros((6, layout.forces_per_foot))
        if layout.point_feet:
            grasp[:3, :3] = np.eye(3)
        else:
            npf = layout.points_per_foot
            grasp[2, :npf] = 1.0
            grasp[0, npf], grasp[1, npf + 1], grasp[5, npf + 2] = 1.0, 1.0, 1.0
        grasp *= layout.force_scale
        _GRASP_TEMPLATES[layout] = grasp
    return grasp
