"""The MuJoCo scene in a recording: every drawn geom as a static shape under its body, and the bodies' poses.

MJCF is not a rerun asset type, so each geom becomes a rerun shape in its body's frame
(``world/robot/<body>/<geom>``; world-body geoms under ``world/terrain/<geom>``), and each body's world pose is
sent as a column of transforms computed from a ``qpos`` series.
"""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr

from viz.entities import ROBOT_ROOT, TERRAIN_ROOT
from viz.geometry import mujoco_quat_to_xyzw
from viz.recorder import Recorder
from viz.style import rgba8

VISUAL_GEOM_GROUP_MAX = 2
"""Robot geoms of group <= this are drawn (MuJoCo Menagerie puts visuals in group 2, collision in 3)."""


def _shape(model: mujoco.MjModel, geom_id: int, floor_half_extent: float, floor_half_thickness: float):
    """The rerun shape of a MuJoCo geom in the geom's own frame, or None for types not drawn."""
    geom_type = model.geom_type[geom_id]
    size = model.geom_size[geom_id]
    color = [rgba8(model.geom_rgba[geom_id])]
    if geom_type == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=color, fill_mode="solid")
    if geom_type == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=color, fill_mode="solid")
    if geom_type == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=color, fill_mode="solid")
    if geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=color)
    if geom_type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=color, fill_mode="solid")
    if geom_type == mujoco.mjtGeom.mjGEOM_PLANE:
        return rr.Boxes3D(half_sizes=[[floor_half_extent, floor_half_extent, floor_half_thickness]],
                          centers=[[0, 0, -floor_half_thickness]], colors=color, fill_mode="solid")
    return None


def body_name(model: mujoco.MjModel, body_id: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body_id) or f"body_{body_id}"


def log_model(rec: Recorder, model: mujoco.MjModel, geom_group_max: int = VISUAL_GEOM_GROUP_MAX) -> list[int]:
    """Log the drawn geoms of ``model`` as static shapes; returns the ids of the robot bodies that carry one.

    World-body geoms (floor, terrain, ceiling) are always drawn; robot geoms above ``geom_group_max`` or fully
    transparent are not.
    """
    bodies: set[int] = set()
    for geom_id in range(model.ngeom):
        body_id = int(model.geom_bodyid[geom_id])
        if body_id != 0 and (model.geom_group[geom_id] > geom_group_max or model.geom_rgba[geom_id][3] == 0.0):
            continue
        shape = _shape(model, geom_id, rec.style.floor_half_extent_m, rec.style.floor_half_thickness_m)
        if shape is None:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom_id) or f"geom_{geom_id}"
        if body_id == 0:
            entity = f"{TERRAIN_ROOT}/{name}"
        else:
            entity = f"{ROBOT_ROOT}/{body_name(model, body_id)}/{name}"
            bodies.add(body_id)
        local = rr.Transform3D(translation=model.geom_pos[geom_id],
                               quaternion=mujoco_quat_to_xyzw(model.geom_quat[geom_id]))
        rec.static(entity, local)
        rec.static(entity, shape)
    return sorted(bodies)


def log_body_poses(rec: Recorder, model: mujoco.MjModel, bodies: list[int], times: np.ndarray,
                   qpos: np.ndarray) -> None:
    """Send the world poses of ``bodies`` for a ``qpos`` series (one row per time) as columns.

    Runs ``mujoco.mj_kinematics`` on a private ``MjData``.

    Raises:
        ValueError: ``qpos`` is not (len(times), nq).
    """
    qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
    if qpos.shape != (np.size(times), model.nq):
        raise ValueError(f"qpos series has shape {qpos.shape}, expected ({np.size(times)}, nq={model.nq})")
    if not bodies or qpos.shape[0] == 0:
        return
    data = mujoco.MjData(model)
    positions = np.empty((qpos.shape[0], len(bodies), 3))
    quats = np.empty((qpos.shape[0], len(bodies), 4))
    for i, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        positions[i] = data.xpos[bodies]
        quats[i] = data.xquat[bodies]
    xyzw = mujoco_quat_to_xyzw(quats)
    for j, body in enumerate(bodies):
        rec.transform_series(f"{ROBOT_ROOT}/{body_name(model, body)}", times, positions[:, j], xyzw[:, j])
