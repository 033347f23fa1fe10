"""Rerun recordings of runs: the MuJoCo robot's geoms, terrain, CoM / CoP / DCM, footsteps and time series.

Everything is logged on the timeline ``sim_time`` (seconds of simulated time) of one :class:`rerun.RecordingStream`
saved to a ``.rrd`` file; no viewer is spawned. Recordings are written from a run's result dict *after* the run
(:func:`record_ipf_result`, :func:`record_closed_loop_result`), with every time-varying quantity sent as columns
(``send_columns`` of thousands of samples costs about a millisecond, a per-sample ``log`` about 50 us), so that
recording costs a small fraction of the run time.

Sampling periods (documented; the recording has one sample per entry of the result's series):

- plant / closed-loop series (``result["series"]["t"]``, 100 Hz in both runners): CoM, CoP, DCM, height, angles,
  torques, contact forces, robot body poses (from ``qpos``), push arrow;
- NMPC update series (10 Hz: ``series["update_t"]`` of the IPF runs, ``result["nmpc"]["t"]`` of the closed loop):
  slacks, planned / reference footsteps, final-DCM offset and its bounds (eq. 10), solve time, iterations, status;
- per step (IPF ``result["steps"]``, at each step's ``t_end``): landed footsteps, final DCM and its bound region.

Main entity paths (see :data:`SCALAR_ENTITIES` for the time series): ``world/robot/<body>/<geom>``,
``world/terrain/<geom>``, ``world/com``, ``world/cop/measured``, ``world/cop/planned``, ``world/dcm/measured``,
``world/footsteps/{planned,reference,landed}``, ``world/final_dcm/{points,bound_region}``, ``world/push``.
Open a recording with ``rerun PATH.rrd``; read one back without a viewer with :func:`read_scalar_series`.
"""

from __future__ import annotations

import math
import warnings
from collections import defaultdict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

__all__ = [
    "APP_ID",
    "SCALAR_ENTITIES",
    "SLACK_NAMES",
    "as_float_array",
    "TIMELINE",
    "IpfContext",
    "Recorder",
    "RecordingStyle",
    "closed_loop_blueprint",
    "ipf_blueprint",
    "ipf_context",
    "read_points_series",
    "read_scalar_series",
    "record_closed_loop_result",
    "record_ipf_result",
    "recording_entities",
    "sole_rectangle",
    "support_bounds",
    "support_height",
    "terrain_boxes_from_footholds",
]

TIMELINE = "sim_time"
"""Name of the recording's timeline (seconds of simulated time)."""
APP_ID = "versatile_locomotion"
"""Rerun application id of the recordings."""
ROBOT_ROOT = "world/robot"
"""Entity root of the robot's geoms (one child per MuJoCo body)."""
TERRAIN_ROOT = "world/terrain"
"""Entity root of the world-body geoms (floor, stairs, ceiling)."""
FLOOR_HALF_EXTENT = 2.0
"""Half side (m) of the square drawn for an infinite MuJoCo plane."""
FLOOR_HALF_THICKNESS = 1e-3
"""Half thickness (m) of the box drawn for an infinite MuJoCo plane (its top face is the plane)."""
SOLE_HALF_SIZE_M = (0.10, 0.05)
"""Half length and half width (m) of the COMAN sole (0.20 x 0.10 m) drawn for every footstep."""
SLACK_NAMES = ("xi_xl", "xi_xu", "xi_yl", "xi_yu")
"""Names of the four CoP slacks of the NMPC, in the planner's order (x lower, x upper, y lower, y upper) [m]."""
MIN_BODY_POSE_RATE_HZ = 50.0
"""The robot's body poses should be logged at least this often [Hz]; a slower qpos series draws a warning."""
SOLVED_STATUS = "solved"
"""NMPC / QP status string of a successful update."""

# -- entity paths ---------------------------------------------------------------------------------------------
E_COM = "world/com"
E_COM_REF = "world/com_ref"
E_COP = "world/cop/measured"
E_COP_PLANNED = "world/cop/planned"
E_DCM = "world/dcm/measured"
E_PENDULUM = "world/ipf/pendulum"
E_IPF_BODY = "world/ipf/body"
E_SOLES = "world/soles"
E_FOOTSTEPS_PLANNED = "world/footsteps/planned"
E_FOOTSTEPS_REF = "world/footsteps/reference"
E_FOOTSTEPS_LANDED = "world/footsteps/landed"
E_FINAL_DCM = "world/final_dcm/points"
E_DCM_REGION = "world/final_dcm/bound_region"
E_PUSH = "world/push"
E_STATUS_LOG = "logs/status"

SCALAR_ENTITIES: dict[str, str] = {
    "cop_x": "plots/cop/x/measured",
    "cop_y": "plots/cop/y/measured",
    "cop_x_planned": "plots/cop/x/planned",
    "cop_y_planned": "plots/cop/y/planned",
    "cop_x_min": "plots/cop/x/support_min",
    "cop_x_max": "plots/cop/x/support_max",
    "cop_y_min": "plots/cop/y/support_min",
    "cop_y_max": "plots/cop/y/support_max",
    "dcm_x": "plots/dcm/x/measured",
    "dcm_y": "plots/dcm/y/measured",
    "final_dcm_offset_x": "plots/final_dcm_offset/x/planned",
    "final_dcm_offset_y": "plots/final_dcm_offset/y/planned",
    "final_dcm_offset_x_min": "plots/final_dcm_offset/x/bound_min",
    "final_dcm_offset_x_max": "plots/final_dcm_offset/x/bound_max",
    "final_dcm_offset_y_min": "plots/final_dcm_offset/y/bound_min",
    "final_dcm_offset_y_max": "plots/final_dcm_offset/y/bound_max",
    "final_dcm_offset_x_landed": "plots/final_dcm_offset/x/at_landing",
    "final_dcm_offset_y_landed": "plots/final_dcm_offset/y/at_landing",
    "com_height": "plots/com_height/measured",
    "com_height_ref": "plots/com_height/reference",
    "roll": "plots/body_angles/roll",
    "pitch": "plots/body_angles/pitch",
    "roll_ref": "plots/body_angles/roll_ref",
    "pitch_ref": "plots/body_angles/pitch_ref",
    **{f"slack_{name}": f"plots/slacks/{name}" for name in SLACK_NAMES},
    "footstep_adjustment_x": "plots/footstep_adjustment/x",
    "footstep_adjustment_y": "plots/footstep_adjustment/y",
    "solve_ms": "plots/nmpc/solve_time_ms",
    "iterations": "plots/nmpc/iterations",
    "status_ok": "plots/nmpc/status_ok",
    "wbc_qp_failed": "plots/nmpc/wbc_qp_failed",
    "push_force": "plots/push/force_N",
    "torque_ratio_limit_max": "plots/torque_ratio/limit_max",
    "torque_ratio_limit_min": "plots/torque_ratio/limit_min",
}
"""Key -> entity path of the main time series (units: m, rad, ms, N; ``status_ok`` is 1 for a solved update).

Per-joint series are ``plots/torque/<joint>`` [N m] and ``plots/torque_ratio/<joint>`` (tau / limit, within
+-1 when the limit holds); per-foot ``plots/contact/<side>/normal_force_N`` and ``plots/contact/<side>/load``.
"""

_RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class RecordingStyle:
    """Colours (RGBA in [0, 1]), sizes and scales of the drawn items.

    Attributes:
        point_radius_m: radius of the CoM / CoP / DCM points [m].
        reference_point_radius_m: radius of the reference CoM point [m].
        line_radius_m: radius of footstep outlines, bound regions and the pendulum line [m].
        arrow_m_per_N: length of the push arrow per newton [m/N].
        landed_sole_half_thickness_m: half thickness of the solid boxes of landed footsteps [m].
        ipf_body_half_size_m: half extents of the box drawn as the IPF upper body at the CoM [m].
        footstep_lift_m: outlines are drawn this far above the foothold so they do not z-fight the ground [m].
    """

    point_radius_m: float = 0.015
    reference_point_radius_m: float = 0.008
    line_radius_m: float = 0.003
    arrow_m_per_N: float = 0.002
    landed_sole_half_thickness_m: float = 0.002
    ipf_body_half_size_m: tuple[float, float, float] = (0.06, 0.12, 0.15)
    footstep_lift_m: float = 0.003
    com: _RGBA = (0.1, 0.1, 0.1, 1.0)
    com_ref: _RGBA = (0.5, 0.5, 0.5, 1.0)
    cop: _RGBA = (0.85, 0.1, 0.1, 1.0)
    cop_planned: _RGBA = (1.0, 0.6, 0.0, 1.0)
    dcm: _RGBA = (0.1, 0.3, 0.9, 1.0)
    footstep_planned: _RGBA = (0.1, 0.7, 0.2, 1.0)
    footstep_reference: _RGBA = (0.6, 0.6, 0.6, 1.0)
    footstep_landed: _RGBA = (0.3, 0.5, 0.3, 0.6)
    final_dcm: _RGBA = (0.5, 0.1, 0.8, 1.0)
    dcm_region: _RGBA = (0.5, 0.1, 0.8, 1.0)
    push: _RGBA = (1.0, 0.4, 0.0, 1.0)
    terrain: _RGBA = (0.55, 0.5, 0.45, 0.8)
    ipf_body: _RGBA = (0.4, 0.6, 0.9, 0.7)
    bound: _RGBA = (0.4, 0.4, 0.4, 1.0)


DEFAULT_STYLE = RecordingStyle()
"""Style used when none is given."""


def _rgba8(rgba: Sequence[float]) -> np.ndarray:
    return (np.clip(np.asarray(rgba, dtype=float), 0.0, 1.0) * 255).astype(np.uint8)


def _mujoco_quat_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    quat = np.asarray(quat_wxyz, dtype=float)
    return np.concatenate([quat[..., 1:4], quat[..., 0:1]], axis=-1)


def _roll_pitch_quat_xyzw(roll: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """Quaternions (xyzw) of R = Ry(pitch) Rx(roll), vectorised."""
    cr, sr = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    # q_y(pitch) * q_x(roll) (Hamilton product, scalar last)
    return np.stack([cp * sr, sp * cr, -sp * sr, cp * cr], axis=-1)


def _geom_archetype(model: mujoco.MjModel, geom_id: int, rgba: np.ndarray):
    """The rerun shape of a MuJoCo geom, in the geom's own frame, or None for types not drawn."""
    geom_type = model.geom_type[geom_id]
    size = model.geom_size[geom_id]
    color = _rgba8(rgba)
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
        return rr.Boxes3D(
            half_sizes=[[FLOOR_HALF_EXTENT, FLOOR_HALF_EXTENT, FLOOR_HALF_THICKNESS]],
            centers=[[0, 0, -FLOOR_HALF_THICKNESS]],
            colors=[color],
            fill_mode="solid",
        )
    return None


def sole_rectangle(center: Sequence[float], half_size: Sequence[float] = SOLE_HALF_SIZE_M, lift: float = 0.0) -> np.ndarray:
    """Closed outline (5, 3) of an axis-aligned sole rectangle centred at ``center`` (m), ``lift`` m above it."""
    cx, cy, cz = (float(v) for v in center)
    hx, hy = (float(v) for v in half_size)
    z = cz + lift
    return np.array([[cx - hx, cy - hy, z], [cx + hx, cy - hy, z], [cx + hx, cy + hy, z], [cx - hx, cy + hy, z],
                     [cx - hx, cy - hy, z]])


def _bound_rectangle(center_xy: Sequence[float], bounds: Sequence[float], z: float) -> np.ndarray:
    """Closed outline of the region center + [b0, b1] x [b2, b3] at height z."""
    x0, y0 = float(center_xy[0]), float(center_xy[1])
    b = [float(v) for v in bounds]
    return np.array([[x0 + b[0], y0 + b[2], z], [x0 + b[1], y0 + b[2], z], [x0 + b[1], y0 + b[3], z],
                     [x0 + b[0], y0 + b[3], z], [x0 + b[0], y0 + b[2], z]])


class Recorder:
    """Writes one run to a ``.rrd`` file; time-varying content is buffered or sent as columns.

    Args:
        path: output file (its folder is created).
        model: MuJoCo model whose geoms are drawn (optional: the IPF runs have none).
        geom_group_max: only robot geoms of group <= this are drawn (MuJoCo Menagerie puts visuals in group 2,
            collision in 3); world-body geoms (floor, terrain, ceiling) are always drawn.
        style: colours and sizes.
        blueprint: default viewer layout stored in the file.
    """

    def __init__(
        self,
        path: Path | str,
        model: mujoco.MjModel | None = None,
        geom_group_max: int = 2,
        style: RecordingStyle = DEFAULT_STYLE,
        blueprint: rrb.Blueprint | None = None,
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.style = style
        self.stream = rr.RecordingStream(APP_ID)
        self.stream.save(str(self.path), default_blueprint=blueprint)
        self._scalars: dict[str, tuple[list[float], list[float]]] = defaultdict(lambda: ([], []))
        self._poses: dict[int, tuple[list[float], list[np.ndarray], list[np.ndarray]]] = {}
        self.model = model
        self._bodies: list[int] = []
        self._closed = False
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
                entity = f"{ROBOT_ROOT}/{self._body_name(body_id)}/{name}"
                bodies.add(body_id)
            local = rr.Transform3D(
                translation=model.geom_pos[geom_id], quaternion=_mujoco_quat_to_xyzw(model.geom_quat[geom_id])
            )
            self.stream.log(entity, local, static=True)
            self.stream.log(entity, shape, static=True)
        self._bodies = sorted(bodies)
        self._poses = {body: ([], [], []) for body in self._bodies}

    def _body_name(self, body_id: int) -> str:
        assert self.model is not None
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, body_id) or f"body_{body_id}"

    def log_static_boxes(self, entity: str, centers: np.ndarray, half_sizes: np.ndarray, rgba: Sequence[float] | None = None) -> None:
        """Static solid boxes (terrain of an IPF run, for instance); centres and half sizes in m."""
        color = _rgba8(self.style.terrain if rgba is None else rgba)
        self.stream.log(
            entity,
            rr.Boxes3D(centers=np.atleast_2d(centers), half_sizes=np.atleast_2d(half_sizes), colors=[color],
                       fill_mode="solid"),
            static=True,
        )

    def series_style(self, entity: str, name: str, rgba: Sequence[float] | None = None) -> None:
        """Static legend name (and colour) of a time series."""
        if rgba is None:
            self.stream.log(entity, rr.SeriesLines(names=[name]), static=True)
        else:
            self.stream.log(entity, rr.SeriesLines(names=[name], colors=[_rgba8(rgba)]), static=True)

    # -- buffered time-varying content ------------------------------------------------------------------------
    def set_time(self, time: float) -> None:
        self.stream.set_time(TIMELINE, duration=float(time))

    def body_poses(self, time: float, data: mujoco.MjData) -> None:
        """Buffer the world poses of the drawn bodies at ``time`` (from a simulation loop)."""
        for body in self._bodies:
            times, positions, quats = self._poses[body]
            times.append(float(time))
            positions.append(data.xpos[body].copy())
            quats.append(data.xquat[body].copy())

    def body_pose_series(self, times: np.ndarray, qpos: np.ndarray) -> None:
        """Send the drawn bodies' poses for a whole ``qpos`` series (one row per time) as columns.

        Runs ``mujoco.mj_kinematics`` on a private ``MjData`` (the caller's simulation data is untouched).
        """
        if self.model is None:
            raise ValueError("body_pose_series needs the Recorder to have a MuJoCo model")
        times = np.asarray(times, dtype=float)
        qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
        if qpos.shape != (times.size, self.model.nq):
            raise ValueError(
                f"qpos series has shape {qpos.shape}, expected ({times.size}, nq={self.model.nq}) to match the times"
            )
        if not self._bodies or times.size == 0:
            return
        data = mujoco.MjData(self.model)
        positions = np.empty((times.size, len(self._bodies), 3))
        quats = np.empty((times.size, len(self._bodies), 4))
        for i, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_kinematics(self.model, data)
            positions[i] = data.xpos[self._bodies]
            quats[i] = data.xquat[self._bodies]
        index = [rr.TimeColumn(TIMELINE, duration=times)]
        for j, body in enumerate(self._bodies):
            self.stream.send_columns(
                f"{ROBOT_ROOT}/{self._body_name(body)}",
                indexes=index,
                columns=rr.Transform3D.columns(translation=positions[:, j], quaternion=_mujoco_quat_to_xyzw(quats[:, j])),
            )

    def scalar(self, entity: str, time: float, value: float) -> None:
        """Buffer one sample of a time series (sent as a column by :meth:`close`)."""
        times, values = self._scalars[entity]
        times.append(float(time))
        values.append(float(value))

    def scalars(self, time: float, values: Mapping[str, float]) -> None:
        """Buffer one sample of several time series (entity -> value)."""
        for entity, value in values.items():
            self.scalar(entity, time, value)

    def series(self, entity: str, times: np.ndarray, values: np.ndarray, name: str | None = None,
               rgba: Sequence[float] | None = None) -> None:
        """Send a whole time series at once (non-finite samples are dropped); optional legend name and colour."""
        times = np.asarray(times, dtype=float).ravel()
        values = np.asarray(values, dtype=float).ravel()
        if times.shape != values.shape:
            raise ValueError(f"series {entity!r}: {times.size} times but {values.size} values")
        keep = np.isfinite(values) & np.isfinite(times)
        if not np.any(keep):
            return
        if name is not None:
            self.series_style(entity, name, rgba)
        self.stream.send_columns(
            entity, indexes=[rr.TimeColumn(TIMELINE, duration=times[keep])],
            columns=rr.Scalars.columns(scalars=values[keep]),
        )

    def points_series(self, entity: str, times: np.ndarray, positions: np.ndarray, rgba: Sequence[float],
                      radius: float | None = None) -> None:
        """One 3-D point per time (rows of ``positions``, m) sent as columns; rows with NaN draw nothing."""
        times = np.asarray(times, dtype=float)
        positions = np.asarray(positions, dtype=float).reshape(-1, 3)
        if positions.shape[0] != times.size:
            raise ValueError(f"{entity!r}: {times.size} times but {positions.shape[0]} positions")
        if times.size == 0:
            return
        finite = np.all(np.isfinite(positions), axis=1)
        r = self.style.point_radius_m if radius is None else radius
        self.stream.log(entity, rr.Points3D.from_fields(colors=[_rgba8(rgba)], radii=[r]), static=True)
        self.stream.send_columns(
            entity, indexes=[rr.TimeColumn(TIMELINE, duration=times)],
            columns=rr.Points3D.columns(positions=positions[finite]).partition(finite.astype(int)),
        )

    def strips_series(self, entity: str, times: np.ndarray, strips: Sequence[Sequence[np.ndarray]],
                      rgba: Sequence[float], radius: float | None = None) -> None:
        """A list of line strips per time (``strips[i]`` = the strips shown from ``times[i]`` on) as columns."""
        times = np.asarray(times, dtype=float)
        if len(strips) != times.size:
            raise ValueError(f"{entity!r}: {times.size} times but {len(strips)} lists of strips")
        if times.size == 0:
            return
        lengths = [len(s) for s in strips]
        flat: Any = [np.asarray(strip, dtype=float) for group in strips for strip in group]
        if flat and all(strip.shape == flat[0].shape for strip in flat):
            flat = np.stack(flat)  # one (k, points, 3) array takes rerun's fast conversion path
        r = self.style.line_radius_m if radius is None else radius
        self.stream.log(entity, rr.LineStrips3D.from_fields(colors=[_rgba8(rgba)], radii=[r]), static=True)
        self.stream.send_columns(
            entity, indexes=[rr.TimeColumn(TIMELINE, duration=times)],
            columns=rr.LineStrips3D.columns(strips=flat).partition(lengths),
        )

    def boxes_series(self, entity: str, times: np.ndarray, centers: Sequence[np.ndarray], half_sizes: Sequence[float],
                     rgba: Sequence[float]) -> None:
        """Solid boxes of one size per time (``centers[i]``: (k_i, 3) array shown from ``times[i]`` on)."""
        times = np.asarray(times, dtype=float)
        if len(centers) != times.size:
            raise ValueError(f"{entity!r}: {times.size} times but {len(centers)} lists of box centres")
        if times.size == 0:
            return
        lengths = [len(c) for c in centers]
        flat = np.concatenate([np.asarray(c, dtype=float).reshape(-1, 3) for c in centers])
        self.stream.log(
            entity, rr.Boxes3D.from_fields(half_sizes=[half_sizes], colors=[_rgba8(rgba)], fill_mode="solid"),
            static=True,
        )
        self.stream.send_columns(
            entity, indexes=[rr.TimeColumn(TIMELINE, duration=times)],
            columns=rr.Boxes3D.columns(centers=flat).partition(lengths),
        )

    def arrows_series(self, entity: str, times: np.ndarray, origins: np.ndarray, vectors: np.ndarray,
                      active: np.ndarray, rgba: Sequence[float]) -> None:
        """An arrow per time while ``active`` (origins and vectors in m), nothing otherwise, as columns."""
        times = np.asarray(times, dtype=float)
        active = np.asarray(active, dtype=bool)
        if not np.any(active):
            return
        origins = np.asarray(origins, dtype=float).reshape(-1, 3)
        vectors = np.asarray(vectors, dtype=float).reshape(-1, 3)
        self.stream.log(entity, rr.Arrows3D.from_fields(colors=[_rgba8(rgba)]), static=True)
        self.stream.send_columns(
            entity, indexes=[rr.TimeColumn(TIMELINE, duration=times)],
            columns=rr.Arrows3D.columns(origins=origins[active], vectors=vectors[active]).partition(active.astype(int)),
        )

    def transform_series(self, entity: str, times: np.ndarray, translations: np.ndarray, quats_xyzw: np.ndarray) -> None:
        """Poses of an entity (translation m, quaternion xyzw) as columns."""
        self.stream.send_columns(
            entity, indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(times, dtype=float))],
            columns=rr.Transform3D.columns(translation=np.asarray(translations, dtype=float),
                                           quaternion=np.asarray(quats_xyzw, dtype=float)),
        )

    def text_series(self, entity: str, times: Sequence[float], texts: Sequence[str], levels: Sequence[str]) -> None:
        """Text log entries (e.g. status changes) as columns."""
        if len(times) == 0:
            return
        self.stream.send_columns(
            entity, indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(times, dtype=float))],
            columns=rr.TextLog.columns(text=list(texts), level=list(levels)),
        )

    # -- immediate logging (use sparingly: each call costs tens of microseconds) ------------------------------
    def points(self, entity: str, time: float, positions, rgba=(1.0, 0.2, 0.2, 1.0), radius: float | None = None) -> None:
        """Log 3-D points at ``time``."""
        self.set_time(time)
        r = self.style.point_radius_m if radius is None else radius
        self.stream.log(entity, rr.Points3D(np.atleast_2d(positions), colors=[_rgba8(rgba)], radii=[r]))

    def arrow(self, entity: str, time: float, origin, vector, rgba=None) -> None:
        self.set_time(time)
        self.stream.log(entity, rr.Arrows3D(origins=[origin], vectors=[vector],
                                            colors=[_rgba8(self.style.push if rgba is None else rgba)]))

    def clear(self, entity: str, time: float) -> None:
        self.set_time(time)
        self.stream.log(entity, rr.Clear(recursive=True))

    def boxes(self, entity: str, time: float, centers, half_sizes, rgba=(0.9, 0.5, 0.7, 0.6)) -> None:
        self.set_time(time)
        self.stream.log(entity, rr.Boxes3D(centers=np.atleast_2d(centers), half_sizes=np.atleast_2d(half_sizes),
                                           colors=[_rgba8(rgba)]))

    def line_strips(self, entity: str, time: float, strips, rgba=(0.2, 0.6, 1.0, 1.0)) -> None:
        self.set_time(time)
        self.stream.log(entity, rr.LineStrips3D(strips, colors=[_rgba8(rgba)]))

    # -- finish -----------------------------------------------------------------------------------------------
    def close(self, blueprint: rrb.Blueprint | None = None) -> Path:
        """Send the buffered columns (and a blueprint), flush and close the file; returns its path."""
        if self._closed:
            return self.path
        for entity, (times, values) in self._scalars.items():
            self.series(entity, np.array(times), np.array(values))
        for body, (times, positions, quats) in self._poses.items():
            if not times:
                continue
            self.transform_series(f"{ROBOT_ROOT}/{self._body_name(body)}", np.array(times), np.array(positions),
                                  _mujoco_quat_to_xyzw(np.array(quats)))
        if blueprint is not None:
            self.stream.send_blueprint(blueprint)
        self.stream.flush()
        self.stream.disconnect()
        self._closed = True
        return self.path


# ---------------------------------------------------------------------------------------------------------------
# result helpers
# ---------------------------------------------------------------------------------------------------------------
def _none_to_nan(value: Any, shape: tuple[int, ...] = ()) -> Any:
    """Nested lists with JSON nulls replaced by NaN (a null row by a row of NaN of ``shape``)."""
    if value is None:
        return np.full(shape, math.nan).tolist() if shape else math.nan
    if isinstance(value, (list, tuple)):
        rows = [v for v in value if v is not None]
        inner = np.shape(_none_to_nan(rows[0])) if rows else ()
        return [_none_to_nan(v, inner) for v in value]
    return value


def as_float_array(raw: Any) -> np.ndarray:
    """A JSON series as a float array; nulls (``None``: e.g. no CoP without contact) become NaN, null rows NaN rows."""
    try:
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        return np.asarray(_none_to_nan(raw), dtype=float)


def _array(container: Mapping[str, Any] | None, key: str, ndim: int | None = None) -> np.ndarray | None:
    """``container[key]`` as a float array (None values -> NaN), or None when absent / empty."""
    if not container or key not in container or container[key] is None:
        return None
    arr = as_float_array(container[key])
    if arr.size == 0:
        return None
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"series {key!r} has {arr.ndim} dimensions (shape {arr.shape}), expected {ndim}")
    return arr


def _require_series(result: Mapping[str, Any], what: str) -> Mapping[str, Any]:
    if not isinstance(result, Mapping):
        raise ValueError(f"{what}: result must be a dict, got {type(result).__name__}")
    series = result.get("series")
    if not isinstance(series, Mapping) or not series.get("t"):
        raise ValueError(f"{what}: result has no time series (result['series']['t'] is missing or empty); "
                         "run the scenario with its series recorded")
    return series


def _check_length(name: str, arr: np.ndarray | None, n: int) -> np.ndarray | None:
    if arr is not None and arr.shape[0] != n:
        raise ValueError(f"series {name!r} has {arr.shape[0]} samples but 't' has {n}")
    return arr


@dataclass(frozen=True)
class IpfContext:
    """What an IPF result does not carry but its figures need (looked up from the scenario when possible).

    Attributes:
        push_start_s: push start [s], or None without a push.
        push_duration_s: push length [s].
        push_force_N: push force (world frame) [N].
        cop_x_bounds: CoP region about the support centre along x [m].
        cop_y_bounds: CoP region about the support centre along y [m].
        com_height: function t [s] -> scheduled CoM height above the support [m], or None when unknown.
    """

    push_start_s: float | None = None
    push_duration_s: float = 0.0
    push_force_N: tuple[float, float, float] = (0.0, 0.0, 0.0)
    cop_x_bounds: tuple[float, float] = (-SOLE_HALF_SIZE_M[0], SOLE_HALF_SIZE_M[0])
    cop_y_bounds: tuple[float, float] = (-SOLE_HALF_SIZE_M[1], SOLE_HALF_SIZE_M[1])
    com_height: Callable[[np.ndarray], np.ndarray] | None = field(default=None, compare=False)

    @property
    def point_feet(self) -> bool:
        """Whether the CoP region is a point (point feet, or the ankle strategy off)."""
        return self.cop_x_bounds[0] == self.cop_x_bounds[1] and self.cop_y_bounds[0] == self.cop_y_bounds[1]

    def push_active(self, t: np.ndarray) -> np.ndarray:
        """Mask of the times at which the push acts."""
        t = np.asarray(t, dtype=float)
        if self.push_start_s is None:
            return np.zeros(t.shape, dtype=bool)
        return (t >= self.push_start_s) & (t < self.push_start_s + self.push_duration_s)


def ipf_context(result: Mapping[str, Any]) -> IpfContext:
    """Push, CoP region and CoM height schedule of an IPF result.

    Uses ``result["push"]`` ({"start_s" or "time_s", "duration_s", "force_N": [fx, fy, fz]}), ``result["cop_bounds"]``
    ([[x_min, x_max], [y_min, y_max]]) and the series ``com_height_ref``, which ``run_ipf_scenario`` writes; a result
    without them gets no push, the COMAN sole and no height reference.
    """
    push_start, push_duration, force = None, 0.0, (0.0, 0.0, 0.0)
    cop_x, cop_y = IpfContext.cop_x_bounds, IpfContext.cop_y_bounds
    com_height: Callable[[np.ndarray], np.ndarray] | None = None
    series = result.get("series") or {}
    if series.get("com_height_ref") and series.get("t"):
        t_ref = np.asarray(series["t"], dtype=float)
        h_ref = np.asarray(series["com_height_ref"], dtype=float)
        com_height = lambda t: np.interp(np.asarray(t, dtype=float), t_ref, h_ref)  # noqa: E731

    push = result.get("push")
    start = push.get("start_s", push.get("time_s")) if isinstance(push, Mapping) else None
    if start is not None:
        push_start = float(start)
        push_duration = float(push.get("duration_s", 0.0))
        f = push.get("force_N", force)
        force = tuple(float(v) for v in (f if isinstance(f, Sequence) else (f, 0.0, 0.0)))  # type: ignore[assignment]
    bounds = result.get("cop_bounds")
    if bounds is not None:
        cop_x, cop_y = (tuple(float(v) for v in bounds[0]), tuple(float(v) for v in bounds[1]))
    return IpfContext(push_start, push_duration, force, tuple(cop_x), tuple(cop_y), com_height)  # type: ignore[arg-type]


def _footholds(series: Mapping[str, Any], steps: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """Initial support location followed by each step's landing (k, 3) [m]."""
    support = _array(series, "support_location", 2)
    rows = [support[0]] if support is not None else []
    rows += [np.asarray(s["landing"], dtype=float) for s in steps if s.get("landing") is not None]
    return np.array(rows).reshape(-1, 3)


def terrain_boxes_from_footholds(footholds: np.ndarray, half_size: Sequence[float] = SOLE_HALF_SIZE_M
                                 ) -> tuple[np.ndarray, np.ndarray]:
    """Stair boxes (centres, half sizes; m) under the raised footholds of an IPF run.

    Consecutive footholds at the same height form one tread; a tread spans from halfway to the previous
    foothold at another height to halfway to the next one (the last one to its foothold plus a sole length),
    and covers every foothold laterally. Footholds at height <= 0 stand on the floor and draw nothing.
    """
    footholds = np.asarray(footholds, dtype=float).reshape(-1, 3)
    if footholds.shape[0] == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    y_lo = footholds[:, 1].min() - half_size[1]
    y_hi = footholds[:, 1].max() + half_size[1]
    centers, halves = [], []
    start = 0
    n = footholds.shape[0]
    while start < n:
        end = start
        while end + 1 < n and math.isclose(footholds[end + 1, 2], footholds[start, 2], abs_tol=1e-6):
            end += 1
        z = footholds[start, 2]
        if z > 0.0:
            x_lo = 0.5 * (footholds[start - 1, 0] + footholds[start, 0]) if start > 0 else footholds[start, 0] - half_size[0]
            x_hi = 0.5 * (footholds[end, 0] + footholds[end + 1, 0]) if end + 1 < n else footholds[end, 0] + 2 * half_size[0]
            centers.append([0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi), 0.5 * z])
            halves.append([0.5 * abs(x_hi - x_lo), 0.5 * (y_hi - y_lo), 0.5 * z])
        start = end + 1
    return np.array(centers).reshape(-1, 3), np.array(halves).reshape(-1, 3)


def _status_texts(times: np.ndarray, statuses: Sequence[str]) -> tuple[list[float], list[str], list[str]]:
    """Text log entries at the first update and at every status change."""
    out_t, out_text, out_level = [], [], []
    previous = None
    for t, status in zip(times, statuses):
        if status != previous:
            out_t.append(float(t))
            out_text.append(f"status: {status}")
            out_level.append("INFO" if status == SOLVED_STATUS else "WARN")
            previous = status
    return out_t, out_text, out_level


def _log_nmpc_updates(rec: Recorder, ut: np.ndarray, slacks: np.ndarray | None, solve_ms: np.ndarray | None,
                      iterations: np.ndarray | None, statuses: Sequence[str] | None,
                      step_now: np.ndarray | None, step_ref_now: np.ndarray | None,
                      final_offset: np.ndarray | None, dcm_bounds: np.ndarray | None) -> None:
    """Time series shared by the IPF and closed-loop NMPC updates."""
    if slacks is not None:
        for i, name in enumerate(SLACK_NAMES):
            rec.series(SCALAR_ENTITIES[f"slack_{name}"], ut, slacks[:, i], name=name)
    if solve_ms is not None:
        rec.series(SCALAR_ENTITIES["solve_ms"], ut, solve_ms, name="NMPC solve [ms]")
    if iterations is not None:
        rec.series(SCALAR_ENTITIES["iterations"], ut, iterations, name="SQP iterations")
    if statuses is not None and len(statuses):
        ok = np.array([1.0 if s == SOLVED_STATUS else 0.0 for s in statuses])
        rec.series(SCALAR_ENTITIES["status_ok"], ut, ok, name="solved (1) / not (0)")
        rec.text_series(E_STATUS_LOG, *_status_texts(ut, statuses))
    if step_now is not None and step_ref_now is not None:
        adjust = step_now[:, :2] - step_ref_now[:, :2]
        rec.series(SCALAR_ENTITIES["footstep_adjustment_x"], ut, adjust[:, 0], name="next footstep - reference x [m]")
        rec.series(SCALAR_ENTITIES["footstep_adjustment_y"], ut, adjust[:, 1], name="next footstep - reference y [m]")
    if final_offset is not None:
        rec.series(SCALAR_ENTITIES["final_dcm_offset_x"], ut, final_offset[:, 0], name="planned final DCM offset x",
                   rgba=rec.style.final_dcm)
        rec.series(SCALAR_ENTITIES["final_dcm_offset_y"], ut, final_offset[:, 1], name="planned final DCM offset y",
                   rgba=rec.style.final_dcm)
    if dcm_bounds is not None:
        for i, key in enumerate(("x_min", "x_max", "y_min", "y_max")):
            rec.series(SCALAR_ENTITIES[f"final_dcm_offset_{key}"], ut, dcm_bounds[:, i], name=f"bound {key} (10)",
                       rgba=rec.style.bound)


def _time_series_view(name: str, origin: str) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(name=name, origin=origin)


def _balance_views() -> list[rrb.View]:
    return [
        _time_series_view("CoP x [m]", "plots/cop/x"),
        _time_series_view("CoP y [m]", "plots/cop/y"),
        rrb.TimeSeriesView(name="DCM [m]", origin="plots/dcm"),
        _time_series_view("CoM height [m]", "plots/com_height"),
        _time_series_view("body angles [rad]", "plots/body_angles"),
        _time_series_view("CoP slacks [m]", "plots/slacks"),
    ]


def _nmpc_tab() -> rrb.Grid:
    """The NMPC tab of both blueprints: final DCM offset vs (10), footstep adjustment, solver figures, status."""
    return rrb.Grid(
        _time_series_view("final DCM offset [m] vs bounds (10)", "plots/final_dcm_offset"),
        _time_series_view("footstep adjustment [m]", "plots/footstep_adjustment"),
        _time_series_view("NMPC", "plots/nmpc"),
        rrb.TextLogView(name="status", origin="logs"),
        name="NMPC",
    )


def ipf_blueprint() -> rrb.Blueprint:
    """Default layout of an IPF recording: 3-D view, the Fig. 3 plots, and a tab of NMPC figures."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="3-D", origin="world"),
            rrb.Tabs(
                rrb.Grid(*_balance_views(), name="balance"),
                _nmpc_tab(),
            ),
            column_shares=[2, 3],
        ),
        collapse_panels=True,
    )


def closed_loop_blueprint() -> rrb.Blueprint:
    """Default layout of a closed-loop recording: robot in 3-D, balance plots, NMPC and torque tabs."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="robot", origin="world"),
            rrb.Tabs(
                rrb.Grid(*_balance_views(), name="balance"),
                _nmpc_tab(),
                rrb.Grid(
                    _time_series_view("torque / limit", "plots/torque_ratio"),
                    _time_series_view("joint torques [N m]", "plots/torque"),
                    _time_series_view("contacts", "plots/contact"),
                    _time_series_view("push [N]", "plots/push"),
                    name="torques & contacts",
                ),
            ),
            column_shares=[2, 3],
        ),
        collapse_panels=True,
    )


# ---------------------------------------------------------------------------------------------------------------
# IPF runs
# ---------------------------------------------------------------------------------------------------------------
def record_ipf_result(result: Mapping[str, Any], path: Path | str, *, style: RecordingStyle = DEFAULT_STYLE) -> Path:
    """Write the recording of an IPF scenario result (``planner.ipf_scenarios.run_ipf_scenario``) to ``path``.

    3-D: CoM (with the pendulum line to the CoP and a box tilted by the body angles), CoP, DCM, planned vs
    reference footsteps (sole rectangles, 10 Hz), landed footsteps, the final DCM of each step with its bound
    region (10) drawn around the next footstep, stairs derived from the footholds, the push arrow. Time series:
    see :data:`SCALAR_ENTITIES`. Returns the path written.

    Raises:
        ValueError: the result has no series, or series of inconsistent lengths (named in the message).
    """
    series = _require_series(result, "record_ipf_result")
    steps = list(result.get("steps") or [])
    ctx = ipf_context(result)
    t = np.asarray(series["t"], dtype=float)
    n = t.size
    com = _check_length("com_pos", _array(series, "com_pos", 2), n)
    cop = _check_length("cop", _array(series, "cop", 2), n)
    dcm = _check_length("dcm", _array(series, "dcm", 2), n)
    theta = _check_length("theta", _array(series, "theta", 2), n)
    support = _check_length("support_location", _array(series, "support_location", 2), n)
    ground = support[:, 2] if support is not None else np.zeros(n)

    rec = Recorder(path, style=style, blueprint=ipf_blueprint())
    footholds = _footholds(series, steps)
    centers, halves = terrain_boxes_from_footholds(footholds)
    if centers.shape[0]:
        rec.log_static_boxes(f"{TERRAIN_ROOT}/stairs", centers, halves)
    floor_half = np.array([[FLOOR_HALF_EXTENT, FLOOR_HALF_EXTENT, FLOOR_HALF_THICKNESS]])
    floor_center = np.array([[footholds[:, 0].mean() if footholds.size else 0.0, 0.0, -FLOOR_HALF_THICKNESS]])
    rec.log_static_boxes(f"{TERRAIN_ROOT}/floor", floor_center, floor_half, rgba=style.footstep_reference)

    if com is not None:
        rec.points_series(E_COM, t, com, style.com)
        rec.series(SCALAR_ENTITIES["com_height"], t, com[:, 2] - ground, name="CoM height above support", rgba=style.com)
        if ctx.com_height is not None:
            rec.series(SCALAR_ENTITIES["com_height_ref"], t, ctx.com_height(t), name="reference h_c", rgba=style.com_ref)
        if theta is not None:
            rec.stream.log(E_IPF_BODY, rr.Boxes3D(half_sizes=[style.ipf_body_half_size_m], colors=[_rgba8(style.ipf_body)],
                                                 fill_mode="solid"), static=True)
            rec.transform_series(E_IPF_BODY, t, com, _roll_pitch_quat_xyzw(theta[:, 0], theta[:, 1]))
    if cop is not None:
        cop3 = np.column_stack([cop, ground])
        rec.points_series(E_COP, t, cop3, style.cop)
        rec.series(SCALAR_ENTITIES["cop_x"], t, cop[:, 0], name="CoP x", rgba=style.cop)
        rec.series(SCALAR_ENTITIES["cop_y"], t, cop[:, 1], name="CoP y", rgba=style.cop)
        if com is not None:
            rec.strips_series(E_PENDULUM, t, [[np.stack([c, p])] for c, p in zip(com, cop3)], style.ipf_body)
    if support is not None:
        for axis, bounds in (("x", ctx.cop_x_bounds), ("y", ctx.cop_y_bounds)):
            k = 0 if axis == "x" else 1
            rec.series(SCALAR_ENTITIES[f"cop_{axis}_min"], t, support[:, k] + bounds[0], name=f"support {axis} min",
                       rgba=style.bound)
            rec.series(SCALAR_ENTITIES[f"cop_{axis}_max"], t, support[:, k] + bounds[1], name=f"support {axis} max",
                       rgba=style.bound)
    if dcm is not None:
        rec.points_series(E_DCM, t, np.column_stack([dcm, ground]), style.dcm)
        rec.series(SCALAR_ENTITIES["dcm_x"], t, dcm[:, 0], name="DCM x", rgba=style.dcm)
        rec.series(SCALAR_ENTITIES["dcm_y"], t, dcm[:, 1], name="DCM y", rgba=style.dcm)
    if theta is not None:
        rec.series(SCALAR_ENTITIES["roll"], t, theta[:, 0], name="roll")
        rec.series(SCALAR_ENTITIES["pitch"], t, theta[:, 1], name="pitch")

    # push
    active = ctx.push_active(t)
    if com is not None and np.any(active):
        vec = np.tile(np.asarray(ctx.push_force_N) * style.arrow_m_per_N, (n, 1))
        rec.arrows_series(E_PUSH, t, com - vec, vec, active, style.push)
    rec.series(SCALAR_ENTITIES["push_force"], t, np.where(active, float(np.linalg.norm(ctx.push_force_N)), 0.0),
               name="push |F|", rgba=style.push)

    # NMPC updates (10 Hz)
    ut = _array(series, "update_t", 1)
    if ut is not None:
        m = ut.size
        planned = _check_length("step_locations", _array(series, "step_locations", 3), m)
        reference = _check_length("step_locations_ref", _array(series, "step_locations_ref", 3), m)
        lift = style.footstep_lift_m
        if planned is not None:
            rec.strips_series(E_FOOTSTEPS_PLANNED, ut, [[sole_rectangle(p, lift=lift) for p in row] for row in planned],
                              style.footstep_planned)
        if reference is not None:
            rec.strips_series(E_FOOTSTEPS_REF, ut, [[sole_rectangle(p, lift=lift) for p in row] for row in reference],
                              style.footstep_reference)
        _log_nmpc_updates(
            rec, ut,
            _check_length("slacks", _array(series, "slacks", 2), m),
            _check_length("solve_ms", _array(series, "solve_ms", 1), m),
            _check_length("sqp_iterations", _array(series, "sqp_iterations", 1), m),
            series.get("status"),
            planned[:, 0] if planned is not None else None,
            reference[:, 0] if reference is not None else None,
            _check_length("planned_final_dcm_offset", _array(series, "planned_final_dcm_offset", 2), m),
            _check_length("planned_dcm_bounds", _array(series, "planned_dcm_bounds", 2), m),
        )

    # per step: landed footsteps, final DCM and its bound region about the new support (10)
    if footholds.shape[0]:
        step_times = np.array([0.0] + [float(s["t_end"]) for s in steps if s.get("landing") is not None])
        foot_half = (style.point_radius_m, style.point_radius_m) if ctx.point_feet else SOLE_HALF_SIZE_M
        rec.boxes_series(E_FOOTSTEPS_LANDED, step_times, [footholds[: i + 1] for i in range(step_times.size)],
                         (foot_half[0], foot_half[1], style.landed_sole_half_thickness_m), style.footstep_landed)
    done = [s for s in steps if s.get("landing") is not None and s.get("final_dcm_offset") is not None]
    if done:
        st = np.array([float(s["t_end"]) for s in done])
        landing = np.array([s["landing"] for s in done], dtype=float)
        offset = np.array([s["final_dcm_offset"] for s in done], dtype=float)
        points = np.column_stack([landing[:, :2] + offset, landing[:, 2] + style.footstep_lift_m])
        # the final DCM of every finished step stays visible; the region shows the latest step's bounds
        rec.stream.log(E_FINAL_DCM, rr.Points3D.from_fields(colors=[_rgba8(style.final_dcm)],
                                                            radii=[style.point_radius_m]), static=True)
        rec.stream.send_columns(E_FINAL_DCM, indexes=[rr.TimeColumn(TIMELINE, duration=st)],
                                columns=rr.Points3D.columns(positions=np.concatenate([points[: i + 1] for i in range(st.size)]))
                                .partition(np.arange(1, st.size + 1)))
        regions = [[_bound_rectangle(lnd[:2], s["bounds"], lnd[2] + style.footstep_lift_m)] if s.get("bounds") else []
                   for lnd, s in zip(landing, done)]
        rec.strips_series(E_DCM_REGION, st, regions, style.dcm_region)
        rec.series(SCALAR_ENTITIES["final_dcm_offset_x_landed"], st, offset[:, 0], name="final DCM offset x at landing")
        rec.series(SCALAR_ENTITIES["final_dcm_offset_y_landed"], st, offset[:, 1], name="final DCM offset y at landing")
    return rec.close()


# ---------------------------------------------------------------------------------------------------------------
# closed-loop MuJoCo runs
# ---------------------------------------------------------------------------------------------------------------
def _sole_half_extents(model: mujoco.MjModel) -> np.ndarray:
    """(2, 2) half length / width of the left and right sole [m]: the sole boxes, zero for point feet."""
    from sim.scene import SOLE_GEOMS

    out = np.zeros((2, 2))
    for k, side in enumerate(("left", "right")):
        try:
            geom = model.geom(SOLE_GEOMS[side])
        except KeyError:
            out[k] = SOLE_HALF_SIZE_M
            continue
        if int(geom.type[0]) == mujoco.mjtGeom.mjGEOM_BOX:
            out[k] = geom.size[:2]
    return out


def support_bounds(sole_pos: np.ndarray, in_contact: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Axis-aligned bounds (N, 4: x_min, x_max, y_min, y_max) of the soles in contact (sole yaw ignored) [m].

    NaN when no foot is in contact.
    """
    sole_pos = np.asarray(sole_pos, dtype=float)
    contact = np.asarray(in_contact, dtype=bool)
    half = np.asarray(half, dtype=float)
    lo = sole_pos[:, :, :2] - half[None]
    hi = sole_pos[:, :, :2] + half[None]
    mask = contact[:, :, None]
    x_lo = np.where(mask, lo, np.inf).min(axis=1)
    x_hi = np.where(mask, hi, -np.inf).max(axis=1)
    out = np.column_stack([x_lo[:, 0], x_hi[:, 0], x_lo[:, 1], x_hi[:, 1]])
    out[~np.any(contact, axis=1)] = np.nan
    return out


def support_height(sole_pos: np.ndarray | None, in_contact: np.ndarray | None, n: int) -> np.ndarray:
    """Height of the supporting soles (mean over the feet in contact; the lower sole when none is) [m]."""
    if sole_pos is None:
        return np.zeros(n)
    z = sole_pos[:, :, 2]
    if in_contact is None:
        return z.min(axis=1)
    contact = np.asarray(in_contact, dtype=bool)
    count = contact.sum(axis=1)
    mean = np.where(count > 0, (z * contact).sum(axis=1) / np.maximum(count, 1), z.min(axis=1))
    return mean


def record_closed_loop_result(result: Mapping[str, Any], path: Path | str, model: mujoco.MjModel, *,
                              style: RecordingStyle = DEFAULT_STYLE) -> Path:
    """Write the recording of a closed-loop MuJoCo result (``sim.loop.run_wbc_scenario``) to ``path``.

    Uses ``result["series"]`` (100 Hz) and, when present, ``result["nmpc"]`` (10 Hz NMPC updates). Every
    optional key (``qpos``, ``cop``, ``cop_planned``, ``dcm``, ``tau``, ``push_force``, ``nmpc``) may be absent.
    ``tau`` is in actuator order (``data.ctrl``) with the limits ``model.actuator_ctrlrange``. Without ``qpos``
    the robot is drawn in the model's ``stand`` keyframe (or ``qpos0``). Returns the path written.

    Raises:
        ValueError: no series, series of inconsistent lengths, or a qpos / tau width not matching the model.
    """
    series = _require_series(result, "record_closed_loop_result")
    t = np.asarray(series["t"], dtype=float)
    n = t.size
    com = _check_length("com", _array(series, "com", 2), n)
    com_ref = _check_length("com_ref", _array(series, "com_ref", 2), n)
    rpy_key = "body_rpy" if series.get("body_rpy") else "base_rpy"
    rpy = _check_length(rpy_key, _array(series, rpy_key, 2), n)
    rpy_ref = _check_length("body_rpy_ref", _array(series, "body_rpy_ref", 2), n)
    sole_pos = _check_length("sole_pos", _array(series, "sole_pos", 3), n)
    in_contact = _check_length("in_contact", _array(series, "in_contact", 2), n)
    qpos = _check_length("qpos", _array(series, "qpos", 2), n)
    cop = _check_length("cop", _array(series, "cop", 2), n)
    cop_planned = _check_length("cop_planned", _array(series, "cop_planned", 2), n)
    dcm = _check_length("dcm", _array(series, "dcm", 2), n)
    tau = _check_length("tau", _array(series, "tau", 2), n)
    push = _check_length("push_force", _array(series, "push_force", 2), n)
    normal = _check_length("measured_normal_force", _array(series, "measured_normal_force", 2), n)
    load = _check_length("load", _array(series, "load", 2), n)
    if tau is not None and tau.shape[1] != model.nu:
        raise ValueError(f"series 'tau' has {tau.shape[1]} joints per sample, the model has nu={model.nu} actuators")

    rec = Recorder(path, model, style=style, blueprint=closed_loop_blueprint())
    if qpos is not None:
        if n > 1 and 1.0 / float(np.median(np.diff(t))) < MIN_BODY_POSE_RATE_HZ:
            warnings.warn(f"qpos series is sampled below {MIN_BODY_POSE_RATE_HZ} Hz (median period "
                          f"{float(np.median(np.diff(t))):.3g} s): the robot will move in jumps", stacklevel=2)
        rec.body_pose_series(t, qpos)
    else:
        key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "stand")
        q0 = model.key_qpos[key] if key >= 0 else model.qpos0
        rec.body_pose_series(t[:1], np.asarray(q0)[None, :])

    contact = in_contact.astype(bool) if in_contact is not None else None
    ground = support_height(sole_pos, contact, n)
    lift = style.footstep_lift_m
    if com is not None:
        rec.points_series(E_COM, t, com, style.com)
        rec.series(SCALAR_ENTITIES["com_height"], t, com[:, 2] - ground, name="CoM height above support", rgba=style.com)
    if com_ref is not None:
        rec.points_series(E_COM_REF, t, com_ref, style.com_ref, radius=style.reference_point_radius_m)
        rec.series(SCALAR_ENTITIES["com_height_ref"], t, com_ref[:, 2] - ground, name="reference", rgba=style.com_ref)
    for arr, entity, color, label in ((cop, E_COP, style.cop, "measured"),
                                      (cop_planned, E_COP_PLANNED, style.cop_planned, "planned")):
        if arr is None:
            continue
        rec.points_series(entity, t, np.column_stack([arr[:, :2], ground + lift]), color)
        key = "cop_x" if label == "measured" else "cop_x_planned"
        rec.series(SCALAR_ENTITIES[key], t, arr[:, 0], name=f"CoP x {label}", rgba=color)
        rec.series(SCALAR_ENTITIES[key.replace("_x", "_y")], t, arr[:, 1], name=f"CoP y {label}", rgba=color)
    if sole_pos is not None and contact is not None:
        half = _sole_half_extents(model)
        bounds = support_bounds(sole_pos, contact, half)
        for i, key in enumerate(("x_min", "x_max", "y_min", "y_max")):
            axis, side = key.split("_")
            rec.series(SCALAR_ENTITIES[f"cop_{axis}_{side}"], t, bounds[:, i], name=f"support {key}", rgba=style.bound)
        rects = [[sole_rectangle(sole_pos[i, k], half[k], lift) for k in range(2) if contact[i, k]] for i in range(n)]
        rec.strips_series(E_SOLES, t, rects, style.footstep_landed)
    if dcm is not None:
        rec.points_series(E_DCM, t, np.column_stack([dcm[:, :2], ground + lift]), style.dcm)
        rec.series(SCALAR_ENTITIES["dcm_x"], t, dcm[:, 0], name="DCM x", rgba=style.dcm)
        rec.series(SCALAR_ENTITIES["dcm_y"], t, dcm[:, 1], name="DCM y", rgba=style.dcm)
    if rpy is not None:
        rec.series(SCALAR_ENTITIES["roll"], t, rpy[:, 0], name="roll")
        rec.series(SCALAR_ENTITIES["pitch"], t, rpy[:, 1], name="pitch")
    if rpy_ref is not None:
        rec.series(SCALAR_ENTITIES["roll_ref"], t, rpy_ref[:, 0], name="roll reference")
        rec.series(SCALAR_ENTITIES["pitch_ref"], t, rpy_ref[:, 1], name="pitch reference")
    if tau is not None:
        limits = np.asarray(model.actuator_ctrlrange, dtype=float)
        scale = np.where(limits[:, 1] > 0.0, limits[:, 1], np.inf)
        for a in range(model.nu):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"actuator_{a}"
            rec.series(f"plots/torque/{name}", t, tau[:, a], name=name)
            rec.series(f"plots/torque_ratio/{name}", t, tau[:, a] / scale[a], name=name)
        rec.series(SCALAR_ENTITIES["torque_ratio_limit_max"], t[[0, -1]], np.ones(2), name="limit", rgba=style.bound)
        rec.series(SCALAR_ENTITIES["torque_ratio_limit_min"], t[[0, -1]], -np.ones(2), name="limit", rgba=style.bound)
    if normal is not None:
        for k, side in enumerate(("left", "right")):
            rec.series(f"plots/contact/{side}/normal_force_N", t, normal[:, k], name=f"{side} normal force [N]")
    if load is not None:
        for k, side in enumerate(("left", "right")):
            rec.series(f"plots/contact/{side}/load", t, load[:, k], name=f"{side} load share")
    if push is not None:
        magnitude = np.linalg.norm(push, axis=1)
        rec.series(SCALAR_ENTITIES["push_force"], t, magnitude, name="push |F|", rgba=style.push)
        if com is not None:
            vec = push * style.arrow_m_per_N
            rec.arrows_series(E_PUSH, t, com - vec, vec, magnitude > 0.0, style.push)

    failures = [float(v) for v in (result.get("qp_failure_times_s") or [])]
    if failures:
        rec.series(SCALAR_ENTITIES["wbc_qp_failed"], np.array(failures), np.ones(len(failures)),
                   name="whole-body QP failed", rgba=style.cop)
        rec.text_series(f"{E_STATUS_LOG}/wbc", failures, ["whole-body QP failed"] * len(failures),
                        ["WARN"] * len(failures))

    nmpc = result.get("nmpc")
    if isinstance(nmpc, Mapping) and nmpc.get("t"):
        ut = np.asarray(nmpc["t"], dtype=float)
        m = ut.size
        step = _check_length("nmpc.step_location", _array(nmpc, "step_location", 2), m)
        step_ref = _check_length("nmpc.step_location_ref", _array(nmpc, "step_location_ref", 2), m)
        offset = _check_length("nmpc.final_dcm_offset", _array(nmpc, "final_dcm_offset", 2), m)
        bounds = _check_length("nmpc.dcm_bounds", _array(nmpc, "dcm_bounds", 2), m)
        if step is not None:
            rec.strips_series(E_FOOTSTEPS_PLANNED, ut, [[sole_rectangle(p, lift=lift)] for p in step], style.footstep_planned)
            if offset is not None:
                rec.points_series(E_FINAL_DCM, ut, np.column_stack([step[:, :2] + offset, step[:, 2] + lift]),
                                  style.final_dcm)
            if bounds is not None:
                rec.strips_series(E_DCM_REGION, ut, [[_bound_rectangle(p[:2], b, p[2] + lift)] for p, b in zip(step, bounds)],
                                  style.dcm_region)
        if step_ref is not None:
            rec.strips_series(E_FOOTSTEPS_REF, ut, [[sole_rectangle(p, lift=lift)] for p in step_ref],
                              style.footstep_reference)
        planned_cop = _check_length("nmpc.planned_cop", _array(nmpc, "planned_cop", 2), m)
        if planned_cop is not None and cop_planned is None:
            rec.series(SCALAR_ENTITIES["cop_x_planned"], ut, planned_cop[:, 0], name="CoP x planned (NMPC)",
                       rgba=style.cop_planned)
            rec.series(SCALAR_ENTITIES["cop_y_planned"], ut, planned_cop[:, 1], name="CoP y planned (NMPC)",
                       rgba=style.cop_planned)
            support_loc = _check_length("nmpc.support_location", _array(nmpc, "support_location", 2), m)
            z = support_loc[:, 2] if support_loc is not None else np.interp(ut, t, ground)
            rec.points_series(E_COP_PLANNED, ut, np.column_stack([planned_cop[:, :2], z + lift]), style.cop_planned)
        _log_nmpc_updates(
            rec, ut,
            _check_length("nmpc.slacks", _array(nmpc, "slacks", 2), m),
            _check_length("nmpc.solve_ms", _array(nmpc, "solve_ms", 1), m),
            _check_length("nmpc.iterations", _array(nmpc, "iterations", 1), m),
            nmpc.get("status"), step, step_ref, offset, bounds,
        )
    return rec.close()


# ---------------------------------------------------------------------------------------------------------------
# reading back (no viewer)
# ---------------------------------------------------------------------------------------------------------------
def _chunks(path: Path | str):
    from rerun.chunk import RrdReader

    return RrdReader(str(path)).stream().to_chunks()


def _times_of(batch) -> np.ndarray:
    return np.asarray(batch.column(TIMELINE).cast("int64").to_numpy(zero_copy_only=False), dtype=float) * 1e-9


def recording_entities(path: Path | str) -> set[str]:
    """Entity paths (without the leading '/') present in a recording."""
    return {chunk.entity_path.lstrip("/") for chunk in _chunks(path)}


def read_scalar_series(path: Path | str, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """Read a time series back from a recording (no viewer): returns (times s, values)."""
    wanted = entity if entity.startswith("/") else f"/{entity}"
    times: list[np.ndarray] = []
    values: list[np.ndarray] = []
    for chunk in _chunks(path):
        if chunk.entity_path != wanted:
            continue
        batch = chunk.to_record_batch()
        if TIMELINE not in batch.schema.names or "Scalars:scalars" not in batch.schema.names:
            continue
        times.append(_times_of(batch))
        scalar_column = batch.column("Scalars:scalars").to_pylist()
        values.append(np.array([row[0] if row else np.nan for row in scalar_column], dtype=float))
    if not times:
        raise KeyError(f"no scalar series {entity!r} in {path}")
    all_times = np.concatenate(times)
    order = np.argsort(all_times, kind="stable")
    return all_times[order], np.concatenate(values)[order]


def read_points_series(path: Path | str, entity: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """Read a Points3D entity back: (times s, list of (k, 3) position arrays, one per time)."""
    wanted = entity if entity.startswith("/") else f"/{entity}"
    rows: list[tuple[float, np.ndarray]] = []
    for chunk in _chunks(path):
        if chunk.entity_path != wanted:
            continue
        batch = chunk.to_record_batch()
        if TIMELINE not in batch.schema.names or "Points3D:positions" not in batch.schema.names:
            continue
        for time, pos in zip(_times_of(batch), batch.column("Points3D:positions").to_pylist()):
            rows.append((float(time), np.asarray(pos or [], dtype=float).reshape(-1, 3)))
    if not rows:
        raise KeyError(f"no points {entity!r} in {path}")
    rows.sort(key=lambda row: row[0])
    return np.array([r[0] for r in rows]), [r[1] for r in rows]
