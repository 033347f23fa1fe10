"""The Rerun recording of a closed-loop MuJoCo run (:class:`~scenarios.result.RunResult`).

3-D: the robot's geoms posed from ``qpos`` (100 Hz), terrain, CoM and reference, measured CoP and DCM on the
support height, the soles in contact, the NMPC's planned and reference footsteps, planned final DCM with its bound
region and planned CoP (10 Hz), the push arrow. Time series: :data:`viz.entities.SCALAR_ENTITIES`, per-joint
torques against the actuator limits, per-foot contact forces and loads, the hip strategy's angular momentum and
CoP - CMP offset, planned against measured. Open it with ``rerun PATH.rrd``.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from scenarios.result import RunResult
from sim.scene import RobotFacts
from viz.closed_loop_view import SIDES, ClosedLoopView
from viz.entities import (
    BOUND_KEYS,
    E_COM,
    E_COM_REF,
    E_COP,
    E_COP_PLANNED,
    E_DCM,
    E_DCM_REGION,
    E_FINAL_DCM,
    E_FOOTSTEPS_PLANNED,
    E_FOOTSTEPS_REF,
    E_PUSH,
    E_SOLES,
    E_STATUS_LOG,
    SCALAR_ENTITIES,
    contact_entity,
    torque_entity,
    torque_ratio_entity,
)
from viz.geometry import region_outline, sole_rectangle
from viz.layouts import closed_loop_blueprint
from viz.mujoco_geoms import log_body_poses, log_model
from viz.nmpc_recording import log_solver, log_step_plan
from viz.recorder import Recorder
from viz.style import DEFAULT_RECORDING_STYLE, RecordingStyle


def _on_ground(xy: np.ndarray, z: np.ndarray, lift: float) -> np.ndarray:
    return np.column_stack([xy[:, :2], z + lift])


def _log_balance(rec: Recorder, view: ClosedLoopView) -> None:
    """CoM and reference (3-D and height above the support), measured CoP and DCM, body angles."""
    s, style, ground, t = view.series, rec.style, view.ground, view.series.t
    lift = style.footstep_lift_m
    rec.points_series(E_COM, t, s.com, style.com)
    rec.points_series(E_COM_REF, t, s.com_ref, style.com_ref, radius=style.reference_point_radius_m)
    rec.series(SCALAR_ENTITIES["com_height"], t, s.com[:, 2] - ground, name="CoM height above support",
               rgba=style.com)
    rec.series(SCALAR_ENTITIES["com_height_ref"], t, s.com_ref[:, 2] - ground, name="reference", rgba=style.com_ref)
    rec.points_series(E_COP, t, _on_ground(s.cop, ground, lift), style.cop)  # no point while no foot touches
    rec.points_series(E_DCM, t, _on_ground(s.dcm, ground, lift), style.dcm)
    for k, axis in enumerate("xy"):
        rec.series(SCALAR_ENTITIES[f"cop_{axis}"], t, s.cop[:, k], name=f"CoP {axis} measured", rgba=style.cop)
        rec.series(SCALAR_ENTITIES[f"dcm_{axis}"], t, s.dcm[:, k], name=f"DCM {axis}", rgba=style.dcm)
    for k, angle in enumerate(("roll", "pitch")):
        rec.series(SCALAR_ENTITIES[angle], t, s.body_rpy[:, k], name=angle)
        rec.series(SCALAR_ENTITIES[f"{angle}_ref"], t, s.body_rpy_ref[:, k], name=f"{angle} reference")


def _log_support(rec: Recorder, view: ClosedLoopView) -> None:
    """The support region's bounds and the outline of every sole in contact."""
    s, style = view.series, rec.style
    for i, key in enumerate(BOUND_KEYS):
        axis, side = key.split("_")
        rec.series(SCALAR_ENTITIES[f"cop_{axis}_{side}"], s.t, view.support_bounds[:, i], name=f"support {key}",
                   rgba=style.bound)
    lift = style.footstep_lift_m
    rects = [[sole_rectangle(s.sole_pos[i, k], view.sole_half_sizes[k], lift) for k in range(2) if s.in_contact[i, k]]
             for i in range(s.t.size)]
    rec.strips_series(E_SOLES, s.t, rects, style.footstep_landed)


def _log_torques_and_contacts(rec: Recorder, view: ClosedLoopView, model: mujoco.MjModel) -> None:
    """Torques [N m] and torque / limit per actuator (limits: ``actuator_ctrlrange``), contact forces and loads."""
    s, t = view.series, view.series.t
    limits = np.asarray(model.actuator_ctrlrange, dtype=float)[:, 1]
    scale = np.where(limits > 0.0, limits, np.inf)
    for a in range(model.nu):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"actuator_{a}"
        rec.series(torque_entity(name), t, s.tau[:, a], name=name)
        rec.series(torque_ratio_entity(name), t, s.tau[:, a] / scale[a], name=name)
    ends = t[[0, -1]]
    rec.series(SCALAR_ENTITIES["torque_ratio_limit_max"], ends, np.ones(2), name="limit", rgba=rec.style.bound)
    rec.series(SCALAR_ENTITIES["torque_ratio_limit_min"], ends, -np.ones(2), name="limit", rgba=rec.style.bound)
    for k, side in enumerate(SIDES):
        rec.series(contact_entity(side, "normal_force_N"), t, s.measured_normal_force[:, k],
                   name=f"{side} normal force [N]")
        rec.series(contact_entity(side, "load"), t, s.load[:, k], name=f"{side} load share")


def _log_push_and_failures(rec: Recorder, view: ClosedLoopView) -> None:
    """The push (|F| and an arrow ending at the CoM while it acts) and the whole-body QP's failures."""
    s, style = view.series, rec.style
    magnitude = np.linalg.norm(s.push_force, axis=1)
    rec.series(SCALAR_ENTITIES["push_force"], s.t, magnitude, name="push |F|", rgba=style.push)
    vectors = s.push_force * style.arrow_m_per_N
    rec.arrows_series(E_PUSH, s.t, s.com - vectors, vectors, magnitude > 0.0, style.push)
    failures = np.asarray(view.result.loop.solver.qp_failure_times_s, dtype=float)
    if failures.size:
        rec.series(SCALAR_ENTITIES["wbc_qp_failed"], failures, np.ones(failures.size), name="whole-body QP failed",
                   rgba=style.cop)
        rec.text_series(f"{E_STATUS_LOG}/wbc", failures, ["whole-body QP failed"] * failures.size,
                        ["WARN"] * failures.size)


def _log_angular_momentum(rec: Recorder, view: ClosedLoopView) -> None:
    """The hip strategy's chain (:mod:`sim.momentum`): planned against measured angular momentum, the rate the
    plan asks for, the whole-body QP commands and the contact gives, and the CoP - CMP offset they make."""
    s, style = view.series, rec.style
    if s.angular_momentum.shape[0] != s.t.size:
        return  # a series recorded without the momentum samples
    for k, axis in enumerate("xy"):
        rec.series(SCALAR_ENTITIES[f"angular_momentum_{axis}"], s.t, s.angular_momentum[:, k],
                   name=f"L_{axis} measured", rgba=style.com)
        rec.series(SCALAR_ENTITIES[f"angular_momentum_{axis}_ref"], s.t, s.angular_momentum_ref[:, k],
                   name=f"L_{axis} planned", rgba=style.com_ref)
        for suffix, values, label, color in (("_ref", s.angular_momentum_rate_ref, "planned", style.com_ref),
                                             ("_qp", s.angular_momentum_rate_qp, "whole-body QP", style.dcm),
                                             ("_contact", s.angular_momentum_rate_contact, "contact", style.com)):
            rec.series(SCALAR_ENTITIES[f"angular_momentum_rate_{axis}{suffix}"], s.t, values[:, k],
                       name=f"dL_{axis} {label}", rgba=color)
        rec.series(SCALAR_ENTITIES[f"cmp_offset_{axis}"], s.t, s.cmp_offset[:, k], name=f"CoP - CMP {axis} measured",
                   rgba=style.cop)
        rec.series(SCALAR_ENTITIES[f"cmp_offset_{axis}_ref"], s.t, s.cmp_offset_ref[:, k],
                   name=f"CoP - CMP {axis} planned", rgba=style.cop_planned)


def _log_nmpc(rec: Recorder, view: ClosedLoopView) -> None:
    """The NMPC updates (10 Hz): footsteps, final DCM and its region (10), planned CoP, the DCM off the plan, solver
    figures."""
    nmpc, style = view.nmpc, rec.style
    assert nmpc is not None
    t, lift = nmpc.t, style.footstep_lift_m
    halves = view.swing_half_sizes()
    rec.strips_series(E_FOOTSTEPS_PLANNED, t, [[sole_rectangle(p, h, lift)] for p, h in zip(nmpc.step_location, halves)],
                      style.footstep_planned)
    rec.strips_series(E_FOOTSTEPS_REF, t, [[sole_rectangle(p, h, lift)] for p, h in zip(nmpc.step_location_ref, halves)],
                      style.footstep_reference)
    step = nmpc.step_location
    rec.points_series(E_FINAL_DCM, t, np.column_stack([step[:, :2] + nmpc.final_dcm_offset, step[:, 2] + lift]),
                      style.final_dcm)
    rec.strips_series(E_DCM_REGION, t, [[region_outline(p[:2], b, p[2] + lift)] for p, b in zip(step, nmpc.dcm_bounds)],
                      style.dcm_region)
    for k, axis in enumerate("xy"):
        rec.series(SCALAR_ENTITIES[f"cop_{axis}_planned"], t, nmpc.planned_cop[:, k], name=f"CoP {axis} planned (NMPC)",
                   rgba=style.cop_planned)
        rec.series(SCALAR_ENTITIES[f"dcm_error_{axis}"], t, nmpc.dcm_error[:, k], name=f"DCM {axis} minus the plan's",
                   rgba=style.dcm)
    rec.points_series(E_COP_PLANNED, t, _on_ground(nmpc.planned_cop, nmpc.support_location[:, 2], lift),
                      style.cop_planned)
    log_solver(rec, t, nmpc.slacks, nmpc.solve_ms, nmpc.iterations, nmpc.status)
    log_step_plan(rec, t, nmpc.step_location, nmpc.step_location_ref, nmpc.final_dcm_offset, nmpc.dcm_bounds)


def record_closed_loop(result: RunResult, path: Path | str, model: mujoco.MjModel, *,
                       style: RecordingStyle = DEFAULT_RECORDING_STYLE) -> Path:
    """Write the recording of a closed-loop run to ``path`` (``.rrd``); returns the path written.

    ``model`` is the run's MuJoCo model (its geoms are drawn, its soles sized, its actuator limits used).

    Raises:
        ValueError: the result has no series, or its qpos / tau widths do not match the model.
    """
    view = ClosedLoopView.of(result, RobotFacts.from_model(model))
    if view.series.tau.shape[1] != model.nu:
        raise ValueError(f"series 'tau' has {view.series.tau.shape[1]} joints per sample, the model has "
                         f"nu={model.nu} actuators")
    with Recorder(path, closed_loop_blueprint(), style) as rec:
        bodies = log_model(rec, model)
        log_body_poses(rec, model, bodies, view.series.t, view.series.qpos)
        _log_balance(rec, view)
        _log_support(rec, view)
        _log_torques_and_contacts(rec, view, model)
        _log_push_and_failures(rec, view)
        _log_angular_momentum(rec, view)
        if view.nmpc is not None:
            _log_nmpc(rec, view)
    return rec.path
