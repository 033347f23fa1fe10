"""Contact forces and the measured centre of pressure (CoP) from MuJoCo contacts.

For every active contact between a sole geom and the environment, :func:`mujoco.mj_contactForce` gives the
force in the contact frame; it is rotated to the world frame and applied at the contact point. The CoP of a
foot is the point of its sole plane (the horizontal plane through the sole site) where the moment of the
contact forces about horizontal axes vanishes:

    p_x = o_x - M_y / F_z,    p_y = o_y + M_x / F_z,

with ``M`` the moment of the foot's contact forces about the sole-plane origin ``o``. The global CoP combines
both feet the same way, about the force-weighted mean height of the two sole planes.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.scene import SOLE_GEOMS, SOLE_SITES

SIDES = ("left", "right")
DEFAULT_MIN_NORMAL_FORCE = 5.0
"""Normal force (N) above which a foot counts as in contact."""


@dataclass(frozen=True)
class FootContact:
    """Measured contact of one foot.

    Attributes:
        side: ``"left"`` or ``"right"``.
        in_contact: normal force above the sensor's threshold.
        normal_force: total vertical force on the foot (N).
        force: total contact force on the foot (N, world frame).
        cop: measured CoP (m, world frame, on the sole plane), or None when not in contact.
        num_points: number of MuJoCo contact points of that sole.
    """

    side: str
    in_contact: bool
    normal_force: float
    force: np.ndarray
    cop: np.ndarray | None
    num_points: int


@dataclass(frozen=True)
class ContactMeasurement:
    """Contact state of the robot at one instant.

    Attributes:
        left, right: per-foot measurements.
        global_cop: CoP of all foot contacts (m, world), or None when neither foot touches.
        total_normal_force: sum of the feet's vertical forces (N).
        non_foot_floor_contacts: names of robot geoms other than the soles touching the environment.
    """

    left: FootContact
    right: FootContact
    global_cop: np.ndarray | None
    total_normal_force: float
    non_foot_floor_contacts: tuple[str, ...]

    def foot(self, side: str) -> FootContact:
        """The measurement of foot ``side`` (``"left"`` or ``"right"``)."""
        if side not in SIDES:
            raise ValueError(f"unknown foot side {side!r}; choose left or right")
        return self.left if side == "left" else self.right


def combine_cops(normal_forces, cops) -> np.ndarray | None:
    """Global CoP of feet on a common plane: the force-weighted mean of the feet's CoPs (each foot's moment
    vanishes about its own CoP); None when no foot has a CoP."""
    active = [(float(force), cop) for force, cop in zip(normal_forces, cops) if cop is not None]
    if not active:
        return None
    weights = np.array([force for force, _ in active])
    return weights @ np.array([cop for _, cop in active]) / weights.sum()


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (numpy's ``np.cross`` costs ~30 us on small arrays)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


class ContactSensor:
    """Reads contact forces of the soles and reports CoPs and non-foot contacts (vectorised over contacts)."""

    def __init__(self, model: mujoco.MjModel, min_normal_force: float = DEFAULT_MIN_NORMAL_FORCE) -> None:
        if not (np.isfinite(min_normal_force) and min_normal_force >= 0.0):
            raise ValueError(f"min_normal_force must be a finite non-negative force, got {min_normal_force!r} N")
        self.model = model
        self.min_normal_force = float(min_normal_force)
        self._sole_site = np.array([model.site(SOLE_SITES[side]).id for side in SIDES])
        # Side index (0 left, 1 right) of every geom, -1 for geoms that are not soles.
        self._geom_side = np.full(model.ngeom, -1, dtype=int)
        for index, side in enumerate(SIDES):
            self._geom_side[model.geom(SOLE_GEOMS[side]).id] = index
        # Environment = geoms of the world body (floor, stairs, ceiling).
        self._is_environment = model.geom_bodyid == 0
        self._force6 = np.zeros(6)

    def sole_wrenches(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:
        """Per-foot contact force (2, 3) and moment about the sole site (2, 3) in the world frame, the number of
        contact points per foot (2,), and the names of non-foot robot geoms touching the environment."""
        forces = np.zeros((2, 3))
        moments = np.zeros((2, 3))
        counts = np.zeros(2, dtype=int)
        ncon = data.ncon
        if ncon == 0:
            return forces, moments, counts, ()
        geoms = data.contact.geom[:ncon]
        env = self._is_environment[geoms]
        mixed = env[:, 0] != env[:, 1]
        robot_is_first = ~env[:, 0]
        robot_geom = np.where(robot_is_first, geoms[:, 0], geoms[:, 1])
        side = np.where(mixed, self._geom_side[robot_geom], -2)
        others = self._names(robot_geom[side == -1])
        feet = np.flatnonzero(side >= 0)
        if feet.size == 0:
            return forces, moments, counts, others
        local = np.empty((feet.size, 3))
        for row, index in enumerate(feet):
            mujoco.mj_contactForce(self.model, data, int(index), self._force6)
            local[row] = self._force6[:3]
        frames = data.contact.frame[feet].reshape(-1, 3, 3)
        # Force on geom2 (the normal points from geom1 to geom2); the robot gets the opposite when it is geom1.
        world = (frames.transpose(0, 2, 1) @ local[:, :, None])[:, :, 0]
        world[robot_is_first[feet]] *= -1.0
        foot_side = side[feet]
        lever = data.contact.pos[feet] - data.site_xpos[self._sole_site[foot_side]]
        torque = _cross(lever, world)
        for index in range(2):
            mask = foot_side == index
            forces[index] = world[mask].sum(axis=0)
            moments[index] = torque[mask].sum(axis=0)
            counts[index] = int(mask.sum())
        return forces, moments, counts, others

    def _names(self, geom_ids: np.ndarray) -> tuple[str, ...]:
        return tuple(
            mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, int(geom)) or str(int(geom))
            for geom in np.unique(geom_ids)
        )

    def non_foot_contacts(self, data: mujoco.MjData) -> tuple[str, ...]:
        """Names of robot geoms other than the soles touching the environment (for fall detection)."""
        ncon = data.ncon
        if ncon == 0:
            return ()
        geoms = data.contact.geom[:ncon]
        env = self._is_environment[geoms]
        robot_geom = np.where(env[:, 0], geoms[:, 1], geoms[:, 0])[env[:, 0] != env[:, 1]]
        return self._names(robot_geom[self._geom_side[robot_geom] < 0])

    def _cops(self, data: mujoco.MjData, forces: np.ndarray, moments: np.ndarray) -> list[np.ndarray | None]:
        """CoP of each foot on its sole plane (see the module docstring), None below the contact threshold."""
        cops: list[np.ndarray | None] = []
        for index in range(2):
            normal = forces[index, 2]
            if normal > self.min_normal_force:
                origin = data.site_xpos[self._sole_site[index]]
                cops.append(origin + np.array([-moments[index, 1] / normal, moments[index, 0] / normal, 0.0]))
            else:
                cops.append(None)
        return cops

    def sole_cops(self, data: mujoco.MjData) -> tuple[np.ndarray, list[np.ndarray | None]]:
        """Per-foot vertical force (2,) and CoP (world, on the sole plane; None without contact): the cheap
        per-tick subset of :meth:`measure`."""
        forces, moments, _, _ = self.sole_wrenches(data)
        return forces[:, 2].copy(), self._cops(data, forces, moments)

    def measure(self, data: mujoco.MjData) -> ContactMeasurement:
        """Measure the contact state of ``data`` (after ``mj_forward`` or ``mj_step``)."""
        forces, moments, counts, others = self.sole_wrenches(data)
        cops = self._cops(data, forces, moments)
        feet = {
            side: FootContact(side, cops[index] is not None, float(forces[index, 2]), forces[index].copy(),
                              cops[index], int(counts[index]))
            for index, side in enumerate(SIDES)
        }
        return ContactMeasurement(
            left=feet["left"],
            right=feet["right"],
            global_cop=combine_cops([f.normal_force for f in feet.values()], [f.cop for f in feet.values()]),
            total_normal_force=feet["left"].normal_force + feet["right"].normal_force,
            non_foot_floor_contacts=others,
        )
