"""The Rerun recording of an IPF simulation (:class:`~scenarios.ipf_result.IpfResult`).

3-D: CoM (with the pendulum line to the CoP and a box tilted by the body angles), CoP and DCM on the support
height, planned and reference footsteps (10 Hz), landed footsteps, the final DCM of each step with its bound
region (10) around the next footstep, stairs derived from the footholds, the push arrow. Time series:
:data:`viz.entities.SCALAR_ENTITIES`. Open it with ``rerun PATH.rrd``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from scenarios.ipf_result import IpfResult
from viz.entities import (
    E_COM,
    E_COP,
    E_DCM,
    E_DCM_REGION,
    E_FINAL_DCM,
    E_FOOTSTEPS_LANDED,
    E_FOOTSTEPS_PLANNED,
    E_FOOTSTEPS_REF,
    E_IPF_BODY,
    E_PENDULUM,
    E_PUSH,
    SCALAR_ENTITIES,
    TERRAIN_ROOT,
)
from viz.geometry import region_outline, roll_pitch_quat_xyzw, sole_rectangle, terrain_boxes_from_footholds
from viz.layouts import ipf_blueprint
from viz.nmpc_recording import log_solver, log_step_plan
from viz.recorder import Recorder
from viz.style import DEFAULT_RECORDING_STYLE, RecordingStyle, rgba8


def drawn_foot_half_size(result: IpfResult, point_half_size: float) -> tuple[float, float]:
    """Half length and width of a drawn foot: the IPF's sole, or a small square of ``point_half_size`` for point
    feet [m]."""
    half = result.sole_half_size
    return half if min(half) > 0.0 else (point_half_size, point_half_size)


def _log_terrain(rec: Recorder, result: IpfResult) -> None:
    """Stairs under the raised footholds and a floor under the walk."""
    style, footholds = rec.style, result.footholds
    centers, halves = terrain_boxes_from_footholds(footholds, result.sole_half_size)
    if centers.shape[0]:
        rec.static_boxes(f"{TERRAIN_ROOT}/stairs", centers, halves, style.terrain)
    floor_half = [[style.floor_half_extent_m, style.floor_half_extent_m, style.floor_half_thickness_m]]
    floor_center = [[footholds[:, 0].mean(), 0.0, -style.floor_half_thickness_m]]
    rec.static_boxes(f"{TERRAIN_ROOT}/floor", np.array(floor_center), np.array(floor_half), style.footstep_reference)


def _log_plant(rec: Recorder, result: IpfResult) -> None:
    """The 100 Hz plant: CoM, body box, CoP, pendulum, support region, DCM, height and body angles."""
    p, style = result.plant, rec.style
    t, ground = p.t, p.support_location[:, 2]
    rec.points_series(E_COM, t, p.com_pos, style.com)
    rec.series(SCALAR_ENTITIES["com_height"], t, p.com_pos[:, 2] - ground, name="CoM height above support",
               rgba=style.com)
    rec.series(SCALAR_ENTITIES["com_height_ref"], t, p.com_height_ref, name="reference h_c", rgba=style.com_ref)
    rec.static(E_IPF_BODY, rr.Boxes3D(half_sizes=[style.ipf_body_half_size_m], colors=[rgba8(style.ipf_body)],
                                      fill_mode="solid"))
    rec.transform_series(E_IPF_BODY, t, p.com_pos, roll_pitch_quat_xyzw(p.theta[:, 0], p.theta[:, 1]))
    cop3 = np.column_stack([p.cop, ground])
    rec.points_series(E_COP, t, cop3, style.cop)
    rec.strips_series(E_PENDULUM, t, [[np.stack([c, q])] for c, q in zip(p.com_pos, cop3)], style.ipf_body)
    rec.points_series(E_DCM, t, np.column_stack([p.dcm, ground]), style.dcm)
    for k, (axis, bounds) in enumerate(zip("xy", result.cop_bounds)):
        rec.series(SCALAR_ENTITIES[f"cop_{axis}"], t, p.cop[:, k], name=f"CoP {axis}", rgba=style.cop)
        rec.series(SCALAR_ENTITIES[f"cop_{axis}_min"], t, p.support_location[:, k] + bounds[0],
                   name=f"support {axis} min", rgba=style.bound)
        rec.series(SCALAR_ENTITIES[f"cop_{axis}_max"], t, p.support_location[:, k] + bounds[1],
                   name=f"support {axis} max", rgba=style.bound)
        rec.series(SCALAR_ENTITIES[f"dcm_{axis}"], t, p.dcm[:, k], name=f"DCM {axis}", rgba=style.dcm)
    rec.series(SCALAR_ENTITIES["roll"], t, p.theta[:, 0], name="roll")
    rec.series(SCALAR_ENTITIES["pitch"], t, p.theta[:, 1], name="pitch")


def _log_push(rec: Recorder, result: IpfResult) -> None:
    """|F| of the push over the run, and its arrow ending at the CoM while it acts."""
    force, t, style = result.push_force, result.plant.t, rec.style
    magnitude = np.linalg.norm(force, axis=1)
    vectors = force * style.arrow_m_per_N
    rec.arrows_series(E_PUSH, t, result.plant.com_pos - vectors, vectors, magnitude > 0.0, style.push)
    rec.series(SCALAR_ENTITIES["push_force"], t, magnitude, name="push |F|", rgba=style.push)


def _log_updates(rec: Recorder, result: IpfResult) -> None:
    """The 10 Hz NMPC updates: every planned and reference footstep, solver figures, the next footstep's plan."""
    u, style = result.updates, rec.style
    half, lift = drawn_foot_half_size(result, style.point_foot_half_size_m), style.footstep_lift_m
    for entity, steps, rgba in ((E_FOOTSTEPS_PLANNED, u.step_locations, style.footstep_planned),
                                (E_FOOTSTEPS_REF, u.step_locations_ref, style.footstep_reference)):
        rec.strips_series(entity, u.t, [[sole_rectangle(p, half, lift) for p in row] for row in steps], rgba)
    log_solver(rec, u.t, u.slacks, u.solve_ms, u.iterations, u.status)
    log_step_plan(rec, u.t, u.step_locations[:, 0], u.step_locations_ref[:, 0], u.final_dcm_offset, u.dcm_bounds)


def _log_steps(rec: Recorder, result: IpfResult) -> None:
    """Per finished step: the landed footsteps so far, the final DCMs so far, the bound region (10) of the
    latest step around its new support, and the final DCM offset at landing."""
    style, lift = rec.style, rec.style.footstep_lift_m
    footholds = result.footholds
    times = np.array([0.0] + [step.t_end for step in result.steps])
    half = drawn_foot_half_size(result, style.point_foot_half_size_m)
    rec.boxes_series(E_FOOTSTEPS_LANDED, times, [footholds[: i + 1] for i in range(times.size)],
                     (half[0], half[1], style.landed_sole_half_thickness_m), style.footstep_landed)
    if not result.steps:
        return
    landing = footholds[1:]
    offset = np.array([step.final_dcm_offset for step in result.steps])
    rec.growing_points(E_FINAL_DCM, times[1:], np.column_stack([landing[:, :2] + offset, landing[:, 2] + lift]),
                       style.final_dcm)
    regions = [[region_outline(step.landing[:2], step.bounds, step.landing[2] + lift)] for step in result.steps]
    rec.strips_series(E_DCM_REGION, times[1:], regions, style.dcm_region)
    for k, axis in enumerate("xy"):
        rec.series(SCALAR_ENTITIES[f"final_dcm_offset_{axis}_landed"], times[1:], offset[:, k],
                   name=f"final DCM offset {axis} at landing")


def record_ipf(result: IpfResult, path: Path | str, *, style: RecordingStyle = DEFAULT_RECORDING_STYLE) -> Path:
    """Write the recording of an IPF simulation to ``path`` (``.rrd``); returns the path written."""
    with Recorder(path, ipf_blueprint(), style) as rec:
        _log_terrain(rec, result)
        _log_plant(rec, result)
        _log_push(rec, result)
        _log_updates(rec, result)
        _log_steps(rec, result)
    return rec.path
