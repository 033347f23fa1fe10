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

from controller.jit import kernel
from sim.data_views import DataViews
from sim.scene import (
    ROBOT_CONTACT_SENSOR,
    SOLE_CONTACT_SENSOR_DIM,
    SOLE_CONTACT_SENSORS,
    SOLE_GEOMS,
    SOLE_SITES,
)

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
    vanishes about its own CoP); None when no foot has a CoP.

    In Python floats, in the order of the weights' product with the CoPs' rows over their sum (the products
    added in turn to zero, the weights summed from the first): the same numbers as that numpy form, signed zeros
    included, at a fraction of its calls."""
    total: float | None = None
    x_sum = y_sum = z_sum = 0.0
    for force, cop in zip(normal_forces, cops):
        if cop is None:
            continue
        weight = float(force)
        x, y, z = cop.tolist() if isinstance(cop, np.ndarray) else cop
        total = weight if total is None else total + weight
        x_sum, y_sum, z_sum = x_sum + weight * x, y_sum + weight * y, z_sum + weight * z
    if total is None:
        return None
    return np.array([x_sum, y_sum, z_sum]) / total  # numpy's division: a zero total gives NaN, not an exception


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
    computed in C with every step): one compiled kernel reads their 20 numbers, moves each foot's moment to its sole
    site and gives its CoP (on arrays of two feet, numpy's per-call cost is larger than the arithmetic). The non-foot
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
        self._sensor_rows = rows
        self._views = DataViews("sensordata", "site_xpos")
        # the kernel's outputs that do not leave the sensor: a tick's wrenches, contact counts, feet with a CoP
        self._wrench = np.empty((2, 6))
        self._counts = np.zeros(2, dtype=np.int64)
        self._has_cop = np.zeros(2, dtype=np.bool_)
        # the kernel loaded now, not in a loop's first tick (on zeros of the data's shapes: no contact)
        _sole_measurement(np.zeros(model.nsensordata), rows, SOLE_CONTACT_SENSOR_DIM, np.zeros((model.nsite, 3)),
                          self._sole_site, self.min_normal_force, self._wrench, self._counts, np.empty((2, 3)),
                          self._has_cop)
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

    def _measure_soles(self, data: mujoco.MjData, wrench: np.ndarray, cops: np.ndarray) -> None:
        """Per foot, into ``wrench`` (2, 6): force and moment about the sole site (world frame), and into ``cops``
        (2, 3) the CoP (rows of feet without one untouched); the contact counts and which feet have a CoP into
        the sensor's buffers."""
        sensordata, site_xpos = self._views.of(data)
        _sole_measurement(sensordata, self._sensor_rows, SOLE_CONTACT_SENSOR_DIM, site_xpos, self._sole_site,
                          self.min_normal_force, wrench, self._counts, cops, self._has_cop)

    def sole_wrenches(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-foot contact force (2, 3) on the robot and its moment about the sole site (2, 3) in the world
        frame, and the number of contact points per foot (2,), from the sensors of the last ``mj_step`` or
        ``mj_forward``."""
        wrench = np.empty((2, 6))
        self._measure_soles(data, wrench, np.empty((2, 3)))
        return wrench[:, :3], wrench[:, 3:], self._counts.copy()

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

    def sole_cops(self, data: mujoco.MjData) -> tuple[np.ndarray, list[np.ndarray | None]]:
        """Per-foot vertical force (2,) and CoP (world, on the sole plane; None without contact): the cheap
        per-tick subset of :meth:`measure`."""
        wrench, cops = self._wrench, np.empty((2, 3))
        self._measure_soles(data, wrench, cops)
        has_cop = self._has_cop
        return wrench[:, 2].copy(), [cops[0] if has_cop[0] else None, cops[1] if has_cop[1] else None]

    def measure(self, data: mujoco.MjData) -> ContactMeasurement:
        """Measure the contact state of ``data`` (after ``mj_forward`` or ``mj_step``)."""
        wrench, cop_rows = np.empty((2, 6)), np.empty((2, 3))
        self._measure_soles(data, wrench, cop_rows)
        counts, has_cop = self._counts.tolist(), self._has_cop.tolist()
        forces = wrench[:, :3]
        others = self.non_foot_contacts(data)
        feet = {
            side: FootContact(side, has_cop[index], float(forces[index, 2]), forces[index].copy(),
                              cop_rows[index] if has_cop[index] else None, counts[index])
            for index, side in enumerate(SIDES)
        }
        return ContactMeasurement(
            left=feet["left"],
            right=feet["right"],
            global_cop=combine_cops([f.normal_force for f in feet.values()], [f.cop for f in feet.values()]),
            total_normal_force=feet["left"].normal_force + feet["right"].normal_force,
            non_foot_floor_contacts=others,
        )


@kernel
def _sole_measurement(sensordata: np.ndarray, rows: np.ndarray, dim: int, site_xpos: np.ndarray,
                      sole_sites: np.ndarray, min_normal_force: float, wrench: np.ndarray, counts: np.ndarray,
                      cops: np.ndarray, has_cop: np.ndarray) -> None:  # pragma: no cover - compiled
    """Per foot k, from its contact sensor's ``dim`` values ``sensordata[rows[dim k : dim (k + 1)]]`` (found,
    force, torque about the contact centroid, the centroid; the wrench the robot exerts on the environment):
    ``wrench[k]`` the force on the robot and its moment about the sole site ``site_xpos[sole_sites[k]]`` (zeros
    without contact), ``counts[k]`` the contact points, and the CoP of the module docstring in ``cops[k]`` unless
    the normal force is at most ``min_normal_force`` (``has_cop[k]``; a NaN force has a NaN CoP)."""
    for side in range(2):
        base = side * dim
        found = sensordata[rows[base]]
        counts[side] = 0
        has_cop[side] = False
        for i in range(6):
            wrench[side, i] = 0.0
        if found == 0.0:
            continue
        # the sensor's wrench acts on the environment
        fx, fy, fz = -sensordata[rows[base + 1]], -sensordata[rows[base + 2]], -sensordata[rows[base + 3]]
        mx, my, mz = -sensordata[rows[base + 4]], -sensordata[rows[base + 5]], -sensordata[rows[base + 6]]
        site = sole_sites[side]
        ox, oy, oz = site_xpos[site, 0], site_xpos[site, 1], site_xpos[site, 2]
        lx, ly = sensordata[rows[base + 7]] - ox, sensordata[rows[base + 8]] - oy
        lz = sensordata[rows[base + 9]] - oz
        wrench[side, 0], wrench[side, 1], wrench[side, 2] = fx, fy, fz
        wrench[side, 3] = mx + ly * fz - lz * fy
        wrench[side, 4] = my + lz * fx - lx * fz
        wrench[side, 5] = mz + lx * fy - ly * fx
        counts[side] = int(found)
        if not fz <= min_normal_force:
            has_cop[side] = True
            cops[side, 0] = ox - wrench[side, 4] / fz
            cops[side, 1] = oy + wrench[side, 3] / fz
            cops[side, 2] = oz
