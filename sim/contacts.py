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


class ContactSensor:
    """Reads contact forces of the soles and reports CoPs and non-foot contacts."""

    def __init__(self, model: mujoco.MjModel, min_normal_force: float = DEFAULT_MIN_NORMAL_FORCE) -> None:
        if not (np.isfinite(min_normal_force) and min_normal_force >= 0.0):
            raise ValueError(f"min_normal_force must be a finite non-negative force, got {min_normal_force!r} N")
        self.model = model
        self.min_normal_force = float(min_normal_force)
        self._sole_geom = {side: model.geom(SOLE_GEOMS[side]).id for side in SIDES}
        self._sole_site = {side: model.site(SOLE_SITES[side]).id for side in SIDES}
        self._geom_side = {geom_id: side for side, geom_id in self._sole_geom.items()}
        # Environment = geoms of the world body (floor, stairs, ceiling).
        self._is_environment = model.geom_bodyid == 0
        self._force6 = np.zeros(6)

    def measure(self, data: mujoco.MjData) -> ContactMeasurement:
        """Measure the contact state of ``data`` (after ``mj_forward`` or ``mj_step``)."""
        forces = {side: np.zeros(3) for side in SIDES}
        moments = {side: np.zeros(3) for side in SIDES}
        counts = {side: 0 for side in SIDES}
        origins = {side: data.site_xpos[self._sole_site[side]].copy() for side in SIDES}
        others: list[str] = []
        for index in range(data.ncon):
            contact = data.contact[index]
            geom1, geom2 = int(contact.geom1), int(contact.geom2)
            env1, env2 = self._is_environment[geom1], self._is_environment[geom2]
            if env1 == env2:
                continue
            robot_geom = geom2 if env1 else geom1
            side = self._geom_side.get(robot_geom)
            if side is None:
                others.append(mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, robot_geom) or str(robot_geom))
                continue
            mujoco.mj_contactForce(self.model, data, index, self._force6)
            frame = contact.frame.reshape(3, 3)
            # Force on geom2 (the normal points from geom1 to geom2); the robot gets the opposite when it is geom1.
            force_world = frame.T @ self._force6[:3]
            if robot_geom == geom1:
                force_world = -force_world
            forces[side] += force_world
            moments[side] += np.cross(contact.pos - origins[side], force_world)
            counts[side] += 1
        feet = {}
        for side in SIDES:
            normal = float(forces[side][2])
            in_contact = normal > self.min_normal_force
            cop = None
            if in_contact:
                cop = origins[side] + np.array([-moments[side][1] / normal, moments[side][0] / normal, 0.0])
            feet[side] = FootContact(side, in_contact, normal, forces[side], cop, counts[side])
        return ContactMeasurement(
            left=feet["left"],
            right=feet["right"],
            global_cop=self._global_cop(feet),
            total_normal_force=feet["left"].normal_force + feet["right"].normal_force,
            non_foot_floor_contacts=tuple(others),
        )

    @staticmethod
    def _global_cop(feet: dict[str, FootContact]) -> np.ndarray | None:
        active = [foot for foot in feet.values() if foot.in_contact and foot.cop is not None]
        if not active:
            return None
        weights = np.array([foot.normal_force for foot in active])
        cops = np.array([foot.cop for foot in active])
        # Moments of each foot vanish about its own CoP, so the combined CoP is the force-weighted mean.
        return weights @ cops / weights.sum()
