"""Contact forces and the measured centre of pressure (CoP) from MuJoCo contacts.

For the contacts between each sole geom and the environment, MuJoCo's contact sensor (reduced to their net
wrench) gives the net force and its torque about the force-weighted contact centroid, in the world frame; the
moment is moved to the sole site. The CoP of a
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

from sim.data_views import DataViews
from sim.scene import ROBOT_CONTACT_SENSOR, SOLE_CONTACT_SENSOR_DIM, SOLE_CONTACT_SENSORS, SOLE_GEOMS, SOLE_SITES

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

    The soles' net wrenches come from MuJoCo's contact sensors (:func:`sim.scene.add_sole_contact_sensors`,
    computed in C with every step): a tick reads 20 numbers and moves each foot's moment to its sole site on
    Python floats (on arrays of two feet, numpy's per-call cost is larger than the arithmetic). The non-foot
    contacts, needed only by the fall checks, are looked for (in a table of geom pairs classified once) only when
    MuJoCo's count of the robot's contacts exceeds the soles'.

    Args:
        model: a scene compiled by :func:`sim.scene.load_model` (it holds the sole contact sensors).
        min_normal_force: vertical force above which a foot counts as in contact [N].
    """

    def __init__(self, model: mujoco.MjModel, min_normal_force: float = DEFAULT_MIN_NORMAL_FORCE) -> None:
        if not (np.isfinite(min_normal_force) and min_normal_force >= 0.0):
            raise ValueError(f"min_normal_force must be a finite non-negative force, got {min_normal_force!r} N")
        self.model = model
        self.min_normal_force = float(min_normal_force)
        self._sole_site = np.array([model.site(SOLE_SITES[side]).id for side in SIDES])
        starts = [self._sensor_start(model, SOLE_CONTACT_SENSORS[side], SOLE_CONTACT_SENSOR_DIM) for side in SIDES]
        rows = np.concatenate([np.arange(start, start + SOLE_CONTACT_SENSOR_DIM) for start in starts])
        # the rows as a slice when they follow each other (a cheaper read of the same values)
        first, last = int(rows[0]), int(rows[-1])
        contiguous = np.array_equal(rows, np.arange(first, last + 1))
        self._sensor_index: slice | np.ndarray = slice(first, last + 1) if contiguous else rows
        self._views = DataViews("sensordata", "site_xpos")
        # the contact counts: left sole, right sole, the whole robot
        self._count_rows = np.array([*starts, self._sensor_start(model, ROBOT_CONTACT_SENSOR, 1)])
        code, sign = _pair_codes(model)
        self._pair_code, self._pair_sign = code.tolist(), sign.tolist()

    @staticmethod
    def _sensor_start(model: mujoco.MjModel, name: str, dim: int) -> int:
        """Index in ``sensordata`` of the first value of the contact sensor ``name`` (of ``dim`` values)."""
        sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sensor < 0 or int(model.sensor_dim[sensor]) != dim:
            raise ValueError(f"the model has no contact sensor {name!r} of {dim} values: compile it with "
                             "sim.scene.load_model (or add_sole_contact_sensors)")
        return int(model.sensor_adr[sensor])

    def _other_geoms(self, data: mujoco.MjData) -> list[int]:
        """The robot geoms other than the soles touching the environment (one per contact)."""
        others: list[int] = []
        codes, signs = self._pair_code, self._pair_sign
        for geom1, geom2 in data.contact.geom[: data.ncon].tolist():
            if codes[geom1][geom2] == _OTHER:
                others.append(geom1 if signs[geom1][geom2] < 0.0 else geom2)
        return others

    def _wrenches(self, data: mujoco.MjData) -> tuple[list[list[float]], list[int], list[list[float]]]:
        """Per foot: force and moment about the sole site (6 floats, world frame), contact count, sole site."""
        sensordata, site_xpos = self._views.of(data)
        values = sensordata[self._sensor_index].tolist()
        sites = site_xpos[self._sole_site].tolist()
        wrench = [[0.0] * 6, [0.0] * 6]  # per foot: force, then moment about the sole site
        counts = [0, 0]
        for side in range(2):
            found, fx, fy, fz, mx, my, mz, cx, cy, cz = values[side * SOLE_CONTACT_SENSOR_DIM:
                                                               (side + 1) * SOLE_CONTACT_SENSOR_DIM]
            if found == 0.0:
                continue
            fx, fy, fz, mx, my, mz = -fx, -fy, -fz, -mx, -my, -mz  # the sensor's wrench acts on the environment
            origin = sites[side]
            lx, ly, lz = cx - origin[0], cy - origin[1], cz - origin[2]
            wrench[side] = [fx, fy, fz, mx + ly * fz - lz * fy, my + lz * fx - lx * fz, mz + lx * fy - ly * fx]
            counts[side] = int(found)
        return wrench, counts, sites

    def sole_wrenches(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-foot contact force (2, 3) on the robot and its moment about the sole site (2, 3) in the world
        frame, and the number of contact points per foot (2,), from the sensors of the last ``mj_step`` or
        ``mj_forward``."""
        wrench, counts, _ = self._wrenches(data)
        out = np.array(wrench)
        return out[:, :3], out[:, 3:], np.array(counts)

    def _names(self, geom_ids: list[int]) -> tuple[str, ...]:
        """Names of the geoms (sorted by id, each once)."""
        return tuple(
            mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, geom) or str(geom) for geom in sorted(set(geom_ids))
        )

    def non_foot_contacts(self, data: mujoco.MjData) -> tuple[str, ...]:
        """Names of robot geoms other than the soles touching the environment (for fall detection); the contacts
        are looked at only when the robot's contact sensor counts more than the soles'."""
        left, right, robot = self._views.of(data)[0][self._count_rows].tolist()
        if robot <= left + right:
            return ()
        return self._names(self._other_geoms(data))

    def _cop(self, force_moment: list[float], origin: list[float]) -> np.ndarray | None:
        """CoP of a foot on its sole plane (see the module docstring), None below the contact threshold."""
        normal = force_moment[2]
        if normal <= self.min_normal_force:
            return None
        return np.array([origin[0] - force_moment[4] / normal, origin[1] + force_moment[3] / normal, origin[2]])

    def sole_cops(self, data: mujoco.MjData) -> tuple[np.ndarray, list[np.ndarray | None]]:
        """Per-foot vertical force (2,) and CoP (world, on the sole plane; None without contact): the cheap
        per-tick subset of :meth:`measure`."""
        wrench, _, sites = self._wrenches(data)
        return np.array([wrench[0][2], wrench[1][2]]), [self._cop(wrench[side], sites[side]) for side in range(2)]

    def measure(self, data: mujoco.MjData) -> ContactMeasurement:
        """Measure the contact state of ``data`` (after ``mj_forward`` or ``mj_step``)."""
        wrench, counts, sites = self._wrenches(data)
        forces = np.array(wrench)[:, :3]
        others = self.non_foot_contacts(data)
        cops = [self._cop(wrench[side], sites[side]) for side in range(2)]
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
