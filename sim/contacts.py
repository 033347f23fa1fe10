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


_OTHER = 2
"""Pair code of a robot geom other than a sole touching the environment (0 and 1 are the soles' sides)."""
_IGNORED = 3
"""Pair code of any other geom pair (robot-robot, environment-environment)."""


def _pair_codes(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(code, sign) of every geom pair (geom1, geom2): code 0/1 a sole of that side on the environment,
    :data:`_OTHER` another robot geom on it, :data:`_IGNORED` the rest; sign -1 when the robot geom is geom1
    (MuJoCo's contact force acts on geom2, the normal pointing from geom1 to geom2), else +1."""
    side = np.full(model.ngeom, _OTHER, dtype=np.intp)
    for index, name in enumerate(SIDES):
        side[model.geom(SOLE_GEOMS[name]).id] = index
    environment = model.geom_bodyid == 0  # the world body's geoms: floor, stairs, ceiling
    env1, env2 = environment[:, None], environment[None, :]
    code = np.full((model.ngeom, model.ngeom), _IGNORED, dtype=np.intp)
    robot_first = ~env1 & env2
    robot_second = env1 & ~env2
    code[robot_first] = np.broadcast_to(side[:, None], code.shape)[robot_first]
    code[robot_second] = np.broadcast_to(side[None, :], code.shape)[robot_second]
    sign = np.where(robot_first, -1.0, 1.0)
    return code, sign


class ContactSensor:
    """Reads contact forces of the soles and reports CoPs and non-foot contacts.

    The geom pairs are classified once, in a table; a tick then costs one lookup per contact, one
    ``mj_contactForce`` per sole contact and a few floating-point operations per contact, done on Python floats
    (on arrays of a handful of contacts, numpy's per-call cost is larger than the arithmetic).
    """

    def __init__(self, model: mujoco.MjModel, min_normal_force: float = DEFAULT_MIN_NORMAL_FORCE) -> None:
        if not (np.isfinite(min_normal_force) and min_normal_force >= 0.0):
            raise ValueError(f"min_normal_force must be a finite non-negative force, got {min_normal_force!r} N")
        self.model = model
        self.min_normal_force = float(min_normal_force)
        self._sole_site = np.array([model.site(SOLE_SITES[side]).id for side in SIDES])
        code, sign = _pair_codes(model)
        self._pair_code, self._pair_sign = code.tolist(), sign.tolist()
        self._force6 = np.zeros(6)

    def _sole_contacts(self, data: mujoco.MjData) -> tuple[list[tuple[int, int, float]], list[int]]:
        """(contact index, side, sign) of the sole contacts, and the robot geoms other than the soles touching
        the environment."""
        feet: list[tuple[int, int, float]] = []
        others: list[int] = []
        codes, signs = self._pair_code, self._pair_sign
        for index, (geom1, geom2) in enumerate(data.contact.geom[: data.ncon].tolist()):
            code = codes[geom1][geom2]
            if code < _OTHER:
                feet.append((index, code, signs[geom1][geom2]))
            elif code == _OTHER:
                others.append(geom1 if signs[geom1][geom2] < 0.0 else geom2)
        return feet, others

    def sole_wrenches(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:
        """Per-foot contact force (2, 3) and moment about the sole site (2, 3) in the world frame, the number of
        contact points per foot (2,), and the names of non-foot robot geoms touching the environment."""
        wrench = [[0.0] * 6, [0.0] * 6]  # per foot: force, then moment about the sole site
        counts = [0, 0]
        feet, others = self._sole_contacts(data) if data.ncon else ([], [])
        if feet:
            contact, force6 = data.contact, self._force6
            frames, points = contact.frame.tolist(), contact.pos.tolist()
            sites = data.site_xpos[self._sole_site].tolist()
            for index, side, sign in feet:
                mujoco.mj_contactForce(self.model, data, index, force6)
                normal, tangent1, tangent2 = force6[0] * sign, force6[1] * sign, force6[2] * sign
                frame, point, origin = frames[index], points[index], sites[side]
                # world force on the robot = frame^T local (the frame's rows are the contact axes)
                fx = frame[0] * normal + frame[3] * tangent1 + frame[6] * tangent2
                fy = frame[1] * normal + frame[4] * tangent1 + frame[7] * tangent2
                fz = frame[2] * normal + frame[5] * tangent1 + frame[8] * tangent2
                lx, ly, lz = point[0] - origin[0], point[1] - origin[1], point[2] - origin[2]
                total = wrench[side]
                total[0] += fx
                total[1] += fy
                total[2] += fz
                total[3] += ly * fz - lz * fy
                total[4] += lz * fx - lx * fz
                total[5] += lx * fy - ly * fx
                counts[side] += 1
        out = np.array(wrench)
        return out[:, :3], out[:, 3:], np.array(counts), self._names(others)

    def _names(self, geom_ids: list[int]) -> tuple[str, ...]:
        """Names of the geoms (sorted by id, each once)."""
        return tuple(
            mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, geom) or str(geom) for geom in sorted(set(geom_ids))
        )

    def non_foot_contacts(self, data: mujoco.MjData) -> tuple[str, ...]:
        """Names of robot geoms other than the soles touching the environment (for fall detection)."""
        return self._names(self._sole_contacts(data)[1]) if data.ncon else ()

    def _cops(self, data: mujoco.MjData, forces: np.ndarray, moments: np.ndarray) -> list[np.ndarray | None]:
        """CoP of each foot on its sole plane (see the module docstring), None below the contact threshold."""
        cops: list[np.ndarray | None] = [None, None]
        for index in range(2):
            normal = float(forces[index, 2])
            if normal > self.min_normal_force:
                cop = data.site_xpos[self._sole_site[index]].copy()
                cop[0] -= moments[index, 1] / normal
                cop[1] += moments[index, 0] / normal
                cops[index] = cop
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
