"""Loading the COMAN-like MJCF scenes, with the point-foot variant and terrain generated from the one source file.

``models/coman_mjcf/scene.xml`` (floor + light, including ``coman.xml``) is the single source of truth.
The point-foot variant and the terrain scenes are derived from it with :class:`mujoco.MjSpec` edits, so no
MJCF is copied: each sole box (geom class ``sole``) becomes a small sphere whose lowest point is the sole site.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from controller.robot_description import COMAN

MODEL_DIR = Path(__file__).resolve().parent.parent / "models" / "coman_mjcf"
"""Folder of the MJCF model."""
ROBOT_XML = MODEL_DIR / "coman.xml"
"""The robot MJCF, loaded by both MuJoCo and Pinocchio."""
SCENE_XML = MODEL_DIR / "scene.xml"
"""The flat-floor scene including :data:`ROBOT_XML`."""

FEET_TYPES = ("finite", "point")
"""Foot variants: ``finite`` = the real 0.20 x 0.10 m sole box, ``point`` = one small sphere per foot."""
SOLE_GEOMS = dict(zip(("left", "right"), COMAN.sole_geoms))
"""Names of the sole collision geoms in ``coman.xml``."""
SOLE_SITES = dict(zip(("left", "right"), COMAN.sole_sites))
"""Names of the sole-centre sites in ``coman.xml``."""
POINT_FOOT_RADIUS = 0.01
"""Radius (m) of the point-foot contact sphere."""
SOLE_CONTACT_SENSORS = {side: f"{side}_sole_contact" for side in SOLE_GEOMS}
"""Names of the MuJoCo contact sensors of the soles added by :func:`add_sole_contact_sensors`."""
SOLE_CONTACT_SENSOR_DIM = 10
"""Values of one sole contact sensor: the number of contacts, the net force (3) and torque (3) and its point (3)."""
ROBOT_CONTACT_SENSOR = "robot_contact"
"""Name of the MuJoCo contact sensor counting every contact of the robot with the environment (soles included)."""
_CONTACT_SENSOR_DATA = sum(1 << int(part) for part in (
    mujoco.mjtConDataField.mjCONDATA_FOUND, mujoco.mjtConDataField.mjCONDATA_FORCE,
    mujoco.mjtConDataField.mjCONDATA_TORQUE, mujoco.mjtConDataField.mjCONDATA_POS))
"""The fields a sole contact sensor reports (MuJoCo's bit field of ``mjtConDataField``)."""
_CONTACT_COUNT_DATA = 1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND)
"""The field the robot's contact sensor reports: the number of contacts."""
_CONTACT_REDUCE_NETFORCE = 3
"""MuJoCo's contact-sensor reduction ``netforce``: all matching contacts as one wrench (MJCF ``reduce``)."""


_FLOOR_TOLERANCE = 1e-9
"""A box whose bottom is this close (m) to z = 0 rests on the floor."""


@dataclass(frozen=True)
class TerrainBox:
    """A static box added to the world, used for stairs and ceilings.

    Attributes:
        name: geom name (unique in the scene).
        center: box centre (m, world frame).
        half_size: half extents (m) along x, y, z.
        collides: whether the box has contacts (stairs do; a ceiling does too, so a touch is detected).
    """

    name: str
    center: tuple[float, float, float]
    half_size: tuple[float, float, float]
    collides: bool = True


@dataclass(frozen=True)
class Terrain:
    """Terrain added to the flat scene: a list of boxes. The planner receives the matching heights separately."""

    boxes: tuple[TerrainBox, ...] = field(default_factory=tuple)

    def ground_height(self, x: float, y: float = 0.0) -> float:
        """Height (m) of the ground at (x, y): the highest top of the boxes resting on the floor there (a ceiling,
        whose underside is above the floor, is not ground); 0 on the bare floor."""
        height = 0.0
        for box in self.boxes:
            (cx, cy, cz), (hx, hy, hz) = box.center, box.half_size
            resting = cz - hz <= _FLOOR_TOLERANCE
            if resting and abs(x - cx) <= hx and abs(y - cy) <= hy:
                height = max(height, cz + hz)
        return height


def stairs_terrain(
    first_edge_x: float = 0.375,
    step_depth: float = 0.30,
    step_height: float = 0.05,
    num_steps: int = 3,
    width: float = 1.0,
    top_length: float = 2.0,
) -> Terrain:
    """Stairs going up along +x: ``num_steps`` steps of ``step_height`` (m), each ``step_depth`` (m) deep.

    The last step continues as a landing of ``top_length`` (m).
    """
    boxes = []
    for index in range(num_steps):
        height = step_height * (index + 1)
        x_start = first_edge_x + index * step_depth
        depth = step_depth if index < num_steps - 1 else top_length
        boxes.append(
            TerrainBox(
                name=f"stair_{index}",
                center=(x_start + depth / 2.0, 0.0, height / 2.0),
                half_size=(depth / 2.0, width / 2.0, height / 2.0),
            )
        )
    return Terrain(boxes=tuple(boxes))


def ceiling_terrain(
    x_start: float, x_end: float, clearance: float = 0.91, thickness: float = 0.05, width: float = 1.0
) -> Terrain:
    """A ceiling slab whose underside is ``clearance`` (m) above the floor between ``x_start`` and ``x_end`` (m)."""
    return Terrain(
        boxes=(
            TerrainBox(
                name="ceiling",
                center=((x_start + x_end) / 2.0, 0.0, clearance + thickness / 2.0),
                half_size=((x_end - x_start) / 2.0, width / 2.0, thickness / 2.0),
            ),
        )
    )


SCENES: dict[str, Callable[[], Terrain]] = {
    "flat": Terrain,
    "stairs": stairs_terrain,
}
"""Named scenes; each maps to a function returning the terrain added to the flat floor."""


def _check_choice(kind: str, value: str, choices: Sequence[str]) -> None:
    if value not in choices:
        raise ValueError(f"unknown {kind} {value!r}; choose one of {', '.join(sorted(choices))}")


def make_point_feet(spec: mujoco.MjSpec, radius: float = POINT_FOOT_RADIUS) -> None:
    """Replace each sole box of ``spec`` by a sphere of ``radius`` (m) touching the ground at the sole site."""
    if not radius > 0.0:
        raise ValueError(f"point-foot radius must be positive, got {radius!r} m")
    for side, geom_name in SOLE_GEOMS.items():
        geom = spec.geom(geom_name)
        site = spec.site(SOLE_SITES[side])
        if geom is None or site is None:
            raise ValueError(f"model has no sole geom {geom_name!r} or site {SOLE_SITES[side]!r}")
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [radius, 0.0, 0.0]
        geom.pos = np.asarray(site.pos) + np.array([0.0, 0.0, radius])


def add_sole_contact_sensors(spec: mujoco.MjSpec) -> None:
    """Add MuJoCo's contact sensor of each sole against the environment (the world body's geoms: floor, terrain)
    to ``spec``, reduced to the net wrench: the number of contacts, their net force and torque on the environment
    (world frame) about their force-weighted centroid, and that point (``sim.contacts.ContactSensor`` reads
    them; MuJoCo computes them in C with every step); and one counting every contact of the robot (the pelvis's
    subtree) with the environment, so that a contact of another robot geom is seen without a loop."""
    for side, geom_name in SOLE_GEOMS.items():
        _add_contact_sensor(spec, SOLE_CONTACT_SENSORS[side], mujoco.mjtObj.mjOBJ_GEOM, geom_name, _CONTACT_SENSOR_DATA)
    _add_contact_sensor(spec, ROBOT_CONTACT_SENSOR, mujoco.mjtObj.mjOBJ_XBODY, COMAN.pelvis, _CONTACT_COUNT_DATA)


def _add_contact_sensor(spec: mujoco.MjSpec, name: str, kind: mujoco.mjtObj, obj: str, data: int) -> None:
    """A MuJoCo contact sensor of ``obj`` (a geom, or with ``mjOBJ_XBODY`` the whole subtree of a body) against
    the world body's geoms, reduced to one net result."""
    sensor = spec.add_sensor()
    sensor.name = name
    sensor.type = mujoco.mjtSensor.mjSENS_CONTACT
    sensor.objtype, sensor.objname = kind, obj
    sensor.reftype, sensor.refname = mujoco.mjtObj.mjOBJ_BODY, "world"
    sensor.intprm = [data, _CONTACT_REDUCE_NETFORCE, 1]


def add_terrain(spec: mujoco.MjSpec, terrain: Terrain) -> None:
    """Add the static boxes of ``terrain`` to the world body of ``spec``."""
    for box in terrain.boxes:
        geom = spec.worldbody.add_geom()
        geom.name = box.name
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.pos = list(box.center)
        geom.size = list(box.half_size)
        geom.rgba = [0.55, 0.5, 0.45, 1.0] if box.name != "ceiling" else [0.4, 0.5, 0.7, 0.5]
        geom.contype = 1 if box.collides else 0
        geom.conaffinity = 1 if box.collides else 0


def load_spec(
    scene: str = "flat",
    feet: str = "finite",
    terrain: Terrain | None = None,
    scene_path: Path | str | None = None,
) -> mujoco.MjSpec:
    """Return the editable spec of a named scene.

    Args:
        scene: one of :data:`SCENES`; ignored when ``terrain`` is given.
        feet: ``"finite"`` or ``"point"``.
        terrain: explicit terrain (overrides the scene's default terrain).
        scene_path: MJCF scene file; default :data:`SCENE_XML`.
    """
    _check_choice("scene", scene, list(SCENES))
    _check_choice("feet type", feet, FEET_TYPES)
    path = Path(scene_path) if scene_path is not None else SCENE_XML
    if not path.is_file():
        raise FileNotFoundError(f"model file not found: {path}")
    spec = mujoco.MjSpec.from_file(str(path))
    if feet == "point":
        make_point_feet(spec)
    add_sole_contact_sensors(spec)
    add_terrain(spec, terrain if terrain is not None else SCENES[scene]())
    return spec


@dataclass(frozen=True)
class RobotFacts:
    """What the simulation layers need to know of the robot, read from a compiled model.

    Attributes:
        mass_kg: total mass of the robot [kg].
        gravity: magnitude of the model's gravity [m/s^2].
        sole_half_sizes: (2, 2) half length and half width of the left and right sole contact [m] (the sphere
            radius for point feet).
        point_feet: the soles are small spheres.
    """

    mass_kg: float
    gravity: float
    sole_half_sizes: np.ndarray
    point_feet: bool

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "RobotFacts":
        """The facts of ``model`` (a scene compiled by :func:`load_model`)."""
        pelvis = model.body(COMAN.pelvis).id
        halves, point = [], False
        for name in COMAN.sole_geoms:
            geom = model.geom(name)
            if int(geom.type[0]) == int(mujoco.mjtGeom.mjGEOM_SPHERE):
                point = True
                halves.append([float(geom.size[0])] * 2)
            else:
                halves.append([float(geom.size[0]), float(geom.size[1])])
        return cls(float(model.body_subtreemass[pelvis]), float(-model.opt.gravity[2]), np.array(halves), point)


def load_model(
    scene: str = "flat",
    feet: str = "finite",
    terrain: Terrain | None = None,
    scene_path: Path | str | None = None,
) -> mujoco.MjModel:
    """Compile a named scene into a :class:`mujoco.MjModel` (see :func:`load_spec` for the arguments)."""
    return load_spec(scene, feet, terrain, scene_path).compile()


SEED_JOINT_VELOCITY_STD = 1e-3
"""Standard deviation of the initial joint-velocity perturbation drawn for a non-zero seed [rad/s]."""


def reset_to_keyframe(model: mujoco.MjModel, data: mujoco.MjData, seed: int = 0,
                      keyframe: str = COMAN.keyframe) -> None:
    """Put ``data`` at the keyframe, at rest, with a small random joint velocity when ``seed`` is not 0 (the
    same seed gives the same perturbation)."""
    mujoco.mj_resetDataKeyframe(model, data, model.key(keyframe).id)
    if seed:
        rng = np.random.default_rng(seed)
        data.qvel[6:] += rng.normal(0.0, SEED_JOINT_VELOCITY_STD, model.nv - 6)
    mujoco.mj_forward(model, data)
