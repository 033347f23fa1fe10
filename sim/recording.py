"""Rerun recordings of runs: the MuJoCo robot's geoms, terrain, points and buffered time series.

Everything is logged on the timeline ``sim_time`` (seconds) of one :class:`rerun.RecordingStream` saved to a file;
no viewer is spawned. Time series and body poses are buffered and sent as columns when the recording is closed
(``send_columns`` of thousands of samples costs about a millisecond, a per-sample ``log`` about 50 us), so that
recording costs a small fraction of the run time.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

TIMELINE = "sim_time"
"""Name of the recording's timeline (seconds of simulated time)."""
APP_ID = "versatile_locomotion"
ROBOT_ROOT = "world/robot"
TERRAIN_ROOT = "world/terrain"
FLOOR_HALF_EXTENT = 2.0
"""Half side (m) of the square drawn for an infinite MuJoCo plane."""


def _mujoco_quat_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    quat = np.asarray(quat_wxyz, dtype=float)
    return np.concatenate([quat[..., 1:4], quat[..., 0:1]], axis=-1)


def _geom_archetype(model: mujoco.MjModel, geom_id: int, rgba: np.ndarray):
    """The rerun shape of a MuJoCo geom, in the geom's own frame, or None for types not drawn."""
    geom_type = model.geom_type[geom_id]
    size = model.geom_size[geom_id]
    color = (np.clip(rgba, 0.0, 1.0) * 255).astype(np.uint8)
    if geom_type == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if geom_type == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode="solid")
    if geom_type == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=[color])
    if geom_type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[color], fill_mode="solid")
    if geom_type == mujoco.mjtGeom.mjGEOM_PLANE:
        return rr.Boxes3D(half_sizes=[[FLOOR_HALF_EXTENT, FLOOR_HALF_EXTENT, 1e-3]], centers=[[0, 0, -1e-3]], colors=[color])
    return None


class Recorder:
    """Writes one run to a ``.rrd`` file.

    Args:
        path: output file.
        model: MuJoCo model whose geoms are drawn (optional: the IPF runs have none).
        geom_group_max: only geoms of group <= this are drawn (MuJoCo Menagerie puts visuals in group 2, collision in 3).
    """

    def __init__(self, path: Path | str, model: mujoco.MjModel | None = None, geom_group_max: int = 2) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.stream = rr.RecordingStream(APP_ID)
        self.stream.save(str(self.path))
        self._scalars: dict[str, tuple[list[float], list[float]]] = defaultdict(lambda: ([], []))
        self._poses: dict[int, tuple[list[float], list[np.ndarray], list[np.ndarray]]] = {}
        self.model = model
        self._bodies: list[int] = []
        if model is not None:
            self._log_model(model, geom_group_max)

    # -- static content ---------------------------------------------------------------------------------------
    def _log_model(self, model: mujoco.MjModel, geom_group_max: int) -> None:
        bodies = set()
        for geom_id in range(model.ngeom):
            body_id = int(model.geom_bodyid[geom_id])
            if model.geom_group[geom_id] > geom_group_max and body_id != 0:
                continue
            rgba = model.geom_rgba[geom_id]
            if body_id != 0 and rgba[3] == 0.0:
                continue
            shape = _geom_archetype(model, geom_id, rgba)
            if shape is None:
                continue
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom_id) or f"geom_{geom_id}"
            if body_id == 0:
                entity = f"{TERRAIN_ROOT}/{name}"
            else:
                body_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body_id)
                entity = f"{ROBOT_ROOT}/{body_name}/{name}"
                bodies.add(body_id)
            local = rr.Transform3D(
                translation=model.geom_pos[geom_id], quaternion=_mujoco_quat_to_xyzw(model.geom_quat[geom_id])
            )
            self.stream.log(entity, local, static=True)
            self.stream.log(entity, shape, static=True)
        self._bodies = sorted(bodies)
        self._poses = {body: ([], [], []) for body in self._bodies}

    def log_static_boxes(self, entity: str, centers: np.ndarray, half_sizes: np.ndarray, rgba=(0.6, 0.6, 0.6, 0.5)) -> None:
        """Static boxes (terrain of an IPF run, for instance)."""
        color = (np.asarray(rgba) * 255).astype(np.uint8)
        self.stream.log(entity, rr.Boxes3D(centers=centers, half_sizes=half_sizes, colors=[color]), static=True)

    # -- time-varying content ---------------------------------------------------------------------------------
    def set_time(self, time: float) -> None:
        self.stream.set_time(TIMELINE, duration=float(time))

    def body_poses(self, time: float, data: mujoco.MjData) -> None:
        """Buffer the world poses of the drawn bodies at ``time``."""
        for body in self._bodies:
            times, positions, quats = self._poses[body]
            times.append(float(time))
            positions.append(data.xpos[body].copy())
            quats.append(data.xquat[body].copy())

    def scalar(self, entity: str, time: float, value: float) -> None:
        """Buffer one sample of a time series."""
        times, values = self._scalars[entity]
        times.append(float(time))
        values.append(float(value))

    def scalars(self, time: float, values: dict[str, float]) -> None:
        """Buffer one sample of several time series (entity -> value)."""
        for entity, value in values.items():
            self.scalar(entity, time, value)

    def series(self, entity: str, times: np.ndarray, values: np.ndarray) -> None:
        """Send a whole time series at once."""
        times = np.asarray(times, dtype=float)
        values = np.asarray(values, dtype=float)
        if times.size:
            self.stream.send_columns(
                entity, indexes=[rr.TimeColumn(TIMELINE, duration=times)], columns=rr.Scalars.columns(scalars=values)
            )

    def points(self, entity: str, time: float, positions, rgba=(1.0, 0.2, 0.2, 1.0), radius: float = 0.01) -> None:
        """Log 3-D points at ``time`` (immediate; use at a display rate such as 50 Hz)."""
        self.set_time(time)
        color = (np.asarray(rgba) * 255).astype(np.uint8)
        self.stream.log(entity, rr.Points3D(np.atleast_2d(positions), colors=[color], radii=[radius]))

    def arrow(self, entity: str, time: float, origin, vector, rgba=(1.0, 0.5, 0.0, 1.0)) -> None:
        self.set_time(time)
        color = (np.asarray(rgba) * 255).astype(np.uint8)
        self.stream.log(entity, rr.Arrows3D(origins=[origin], vectors=[vector], colors=[color]))

    def clear(self, entity: str, time: float) -> None:
        self.set_time(time)
        self.stream.log(entity, rr.Clear(recursive=True))

    def boxes(self, entity: str, time: float, centers, half_sizes, rgba=(0.9, 0.5, 0.7, 0.6)) -> None:
        self.set_time(time)
        color = (np.asarray(rgba) * 255).astype(np.uint8)
        self.stream.log(entity, rr.Boxes3D(centers=np.atleast_2d(centers), half_sizes=np.atleast_2d(half_sizes), colors=[color]))

    def line_strips(self, entity: str, time: float, strips, rgba=(0.2, 0.6, 1.0, 1.0)) -> None:
        self.set_time(time)
        color = (np.asarray(rgba) * 255).astype(np.uint8)
        self.stream.log(entity, rr.LineStrips3D(strips, colors=[color]))

    # -- finish -----------------------------------------------------------------------------------------------
    def close(self, blueprint=None) -> Path:
        """Send the buffered columns (and a blueprint), flush and close the file; returns its path."""
        for entity, (times, values) in self._scalars.items():
            self.series(entity, np.array(times), np.array(values))
        for body, (times, positions, quats) in self._poses.items():
            if not times:
                continue
            body_name = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
            self.stream.send_columns(
                f"{ROBOT_ROOT}/{body_name}",
                indexes=[rr.TimeColumn(TIMELINE, duration=np.array(times))],
                columns=rr.Transform3D.columns(
                    translation=np.array(positions), quaternion=_mujoco_quat_to_xyzw(np.array(quats))
                ),
            )
        if blueprint is not None:
            self.stream.send_blueprint(blueprint)
        self.stream.flush()
        self.stream.disconnect()
        return self.path


def read_scalar_series(path: Path | str, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """Read a time series back from a recording (no viewer): returns (times s, values)."""
    from rerun.chunk import RrdReader

    wanted = entity if entity.startswith("/") else f"/{entity}"
    times: list[np.ndarray] = []
    values: list[np.ndarray] = []
    for chunk in RrdReader(str(path)).stream().to_chunks():
        if chunk.entity_path != wanted:
            continue
        batch = chunk.to_record_batch()
        if TIMELINE not in batch.schema.names or "Scalars:scalars" not in batch.schema.names:
            continue
        time_column = batch.column(TIMELINE)
        times.append(np.asarray(time_column.cast("int64").to_numpy(zero_copy_only=False), dtype=float) * 1e-9)
        scalar_column = batch.column("Scalars:scalars").to_pylist()
        values.append(np.array([row[0] if row else np.nan for row in scalar_column], dtype=float))
    if not times:
        raise KeyError(f"no scalar series {entity!r} in {path}")
    all_times = np.concatenate(times)
    order = np.argsort(all_times, kind="stable")
    return all_times[order], np.concatenate(values)[order]
