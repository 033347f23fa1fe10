"""Closed-loop runner of the whole-body controller in MuJoCo (used by ``run_sim.py``).

Controller rate: **1 kHz**. The MuJoCo timestep is 0.001 s and the controller runs once per
``mj_step`` (zero-order hold of the torques over the step). The controller state is MuJoCo ground
truth converted with :mod:`sim.state` (Pinocchio conventions).

Per tick: convert the state -> ``LocomotionController.update_model`` (kinematics + dynamics) ->
measured state -> ``ReferenceSource.reference(t, measured)`` -> QP -> torques -> pushes -> ``mj_step``.
The timed part (``wbc_step_ms``) is model update + QP build + solve; the real-time factor is
simulated time over the wall time of the whole loop, MuJoCo included.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from controller.config import GRAVITY, GaitConfig, WbcConfig
from controller.initial_posture import com_over_soles_configuration
from controller.lip_reference import LipSteppingReference
from controller.locomotion import LocomotionController
from controller.reference import ControllerReference, MeasuredState, ReferenceSource
from controller.robot_model import RobotModel
from controller.standing_reference import BodyPitchConfig, StandingReference, SwayConfig
from controller.wbc import STATUS_SOLVED_WITHOUT_FRICTION
from sim.contacts import ContactSensor, combine_cops
from sim.falls import Fall, FallDetector
from sim.push import Push, PushSchedule
from sim.scene import ROBOT_XML, Terrain, load_model
from sim.state import mujoco_to_pinocchio, pinocchio_to_mujoco

SCENARIOS = ("stand", "sway", "step-in-place", "walk")
"""Scenarios of :func:`run_wbc_scenario`."""
DEFAULT_DURATIONS = {"stand": 10.0, "sway": 6.0}
"""Default simulated durations [s]; stepping scenarios default to the end of their schedule."""
WALK_STEP_LENGTH = 0.10
"""Forward step length of the ``walk`` scenario [m]."""
WALK_STEPS = 10
"""Number of steps of the ``walk`` scenario."""
POINT_FEET_GAIT = GaitConfig(step_period=0.4, double_support_fraction=0.2, initial_standing=0.3,
                             final_standing=0.0, footstep_adjustment_gain=1.0, max_footstep_adjustment=0.15,
                             footstep_adjustment_deadband=0.0, relative_footstep_adjustment=True,
                             footstep_lock_time=0.05, footstep_adjustment_time_constant=0.01)
"""Point feet cannot stand still: start with the CoM above the contact points, short initial standing,
0.4 s steps (it also steps at 0.25 and 0.3 s; the paper uses 0.2 s), capture-point footstep feedback
relative to the measured stance foot, no dead-band, a short footstep lock and filter."""
FALL_CHECK_PERIOD = 10
"""Ticks between fall checks."""
SERIES_DECIMATION = 10
"""Ticks between two samples of the recorded time series (100 Hz)."""
SEED_JOINT_VELOCITY_STD = 1e-3
"""Standard deviation of the initial joint-velocity perturbation drawn for a non-zero seed [rad/s]."""
SLIP_CONTACT_SETTLE = 0.02
"""Time after a touch-down before the stance sole position is latched for the slip measure [s]."""


@dataclass(frozen=True)
class PushSpec:
    """Horizontal push: force [N], direction [deg] (0 = +x, 90 = +y), start time [s], duration [s]."""

    force: float
    direction_deg: float
    time: float
    duration: float


def _rpy(rotation: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) of R = Rz Ry Rx [rad]."""
    pitch = -math.asin(max(-1.0, min(1.0, rotation[2, 0])))
    return np.array([math.atan2(rotation[2, 1], rotation[2, 2]), pitch, math.atan2(rotation[1, 0], rotation[0, 0])])


def _percentile_ms(values: list[float], pct: float) -> float:
    return float(np.percentile(values, pct) * 1e3) if values else float("nan")


def _parts_us(parts: list[tuple[float, float, float]]) -> dict:
    """Median / p99 [us] of model update (kinematics + dynamics), QP build and QP solve."""
    if not parts:
        return {}
    arr = np.array(parts) * 1e6
    return {name: {"median": float(np.median(arr[:, i])), "p99": float(np.percentile(arr[:, i], 99))}
            for i, name in enumerate(("kinematics_dynamics", "qp_build", "qp_solve"))}


def make_reference_source(
    scenario: str,
    planner: str,
    feet: str,
    initial_com: np.ndarray,
    initial_soles: np.ndarray,
    config: WbcConfig,
    body_pitch_deg: float | None = None,
    gait: GaitConfig | None = None,
) -> ReferenceSource:
    """The built-in reference source of a scenario (the NMPC source is added by the closed-loop issue)."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; choose one of {', '.join(SCENARIOS)}")
    pitch = BodyPitchConfig(pitch=math.radians(body_pitch_deg)) if body_pitch_deg is not None else None
    if scenario == "stand":
        return StandingReference(initial_com, initial_soles, body_pitch=pitch)
    if scenario == "sway":
        return StandingReference(initial_com, initial_soles, sway=SwayConfig(), body_pitch=pitch)
    if planner != "lip":
        raise ValueError(f"planner {planner!r} is not available in sim.loop; only 'lip' is built in")
    if gait is None:
        gait = POINT_FEET_GAIT if feet == "point" else GaitConfig()
        if scenario == "walk":
            gait = replace(gait, step_length=WALK_STEP_LENGTH, n_steps=WALK_STEPS)
    return LipSteppingReference(gait, initial_com, initial_soles, config.contact, config.dt,
                                point_feet=(feet == "point"))


def run_wbc_scenario(
    scenario: str,
    *,
    planner: str = "lip",
    feet: str = "finite",
    duration_s: float | None = None,
    push: PushSpec | tuple[float, float, float, float] | dict[str, float] | None = None,
    seed: int = 0,
    reference_source: ReferenceSource | Callable[..., ReferenceSource] | None = None,
    config: WbcConfig | None = None,
    gait: GaitConfig | None = None,
    body_pitch_deg: float | None = None,
    force_qp_failure_at: tuple[float, float] | None = None,
    record_series: bool = True,
    terrain: Terrain | None = None,
    progress: Callable[[float], None] | None = None,
) -> dict:
    """Run one closed-loop scenario and return a JSON-ready summary.

    Args:
        scenario: ``stand``, ``sway``, ``step-in-place`` or ``walk``.
        planner: ``lip`` (built-in DCM/LIP stepping reference) for the stepping scenarios.
        feet: ``finite`` or ``point``.
        duration_s: simulated time [s] (default per scenario / end of the step schedule).
        push: (force N, direction deg, start s, duration s), a :class:`PushSpec`, or the CLI's dict
            {"force_N", "direction_deg", "time_s", "duration_s"}.
        seed: seed of the (small, deterministic) initial-state perturbation; 0 = none.
        reference_source: a ready source, or a factory ``f(initial_com, initial_soles) -> source``.
        config: controller configuration; gait: stepping gait override.
        body_pitch_deg: pelvis pitch reference for ``stand``/``sway`` [deg].
        force_qp_failure_at: (start, end) [s] window in which every QP is declared failed (test hook).
        record_series: include the 100 Hz time series.
        terrain: static boxes (stairs, ceiling) added to the flat scene.
        progress: called with the completed fraction of the run, about 100 times per run.
    """
    return _run(scenario, planner=planner, feet=feet, duration_s=duration_s, push=push, seed=seed,
                reference_source=reference_source, config=config, gait=gait, body_pitch_deg=body_pitch_deg,
                force_qp_failure_at=force_qp_failure_at, record_series=record_series, terrain=terrain,
                progress=progress)


def _run(
    scenario: str,
    *,
    planner: str,
    feet: str,
    duration_s: float | None,
    push: PushSpec | tuple[float, float, float, float] | dict[str, float] | None,
    seed: int,
    reference_source: ReferenceSource | Callable[..., ReferenceSource] | None,
    config: WbcConfig | None,
    gait: GaitConfig | None,
    body_pitch_deg: float | None,
    force_qp_failure_at: tuple[float, float] | None,
    record_series: bool,
    terrain: Terrain | None,
    progress: Callable[[float], None] | None,
) -> dict:
    config = config or WbcConfig()
    model = load_model(feet=feet, terrain=terrain)
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "stand")
    mujoco.mj_resetDataKeyframe(model, data, key)
    if seed:
        rng = np.random.default_rng(seed)
        data.qvel[6:] += rng.normal(0.0, SEED_JOINT_VELOCITY_STD, model.nv - 6)
    mujoco.mj_forward(model, data)
    dt = float(model.opt.timestep)
    robot = RobotModel.from_mjcf(ROBOT_XML)
    if feet == "point":
        # point feet: start with the CoM above the contact points (and hold that posture)
        q_start, _ = mujoco_to_pinocchio(data.qpos, data.qvel)
        q_bal = com_over_soles_configuration(robot, q_start, config.pelvis_frame)
        qvel = data.qvel.copy()
        data.qpos[:], _ = pinocchio_to_mujoco(q_bal, np.zeros(robot.nv))
        data.qvel[:] = qvel
        mujoco.mj_forward(model, data)
        robot.q_reference = q_bal.copy()
    controller = LocomotionController(robot, replace(config, dt=dt), point_feet=(feet == "point"))
    names = robot.actuated_joint_names
    actuator_to_pin = np.array([
        names.index(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.actuator_trnid[a, 0])))
        for a in range(model.nu)
    ])
    limits = robot.torque_limits
    falls = FallDetector(model)
    sensor = ContactSensor(model)
    body_frame = controller.wbc.torso_id if config.body_rotation == "torso" and controller.wbc.torso_id is not None \
        else controller.wbc.pelvis_id
    pushes: list[Push] = []
    if push is not None:
        if isinstance(push, PushSpec):
            p = push
        elif isinstance(push, dict):
            p = PushSpec(push["force_N"], push["direction_deg"], push["time_s"], push["duration_s"])
        else:
            p = PushSpec(*push)
        pushes.append(Push.horizontal(p.force, p.direction_deg, p.time, p.duration))
    push_schedule = PushSchedule(model, pushes)

    q, v = mujoco_to_pinocchio(data.qpos, data.qvel)
    controller.update_model(q, v)
    com0 = robot.com_pos.copy()
    soles0 = np.stack([robot.sole_placement(k).translation.copy() for k in range(2)])
    if reference_source is None:
        source = make_reference_source(scenario, planner, feet, com0, soles0, config, body_pitch_deg, gait)
    elif callable(reference_source) and not hasattr(reference_source, "reference"):
        source = reference_source(com0, soles0)
    else:
        source = reference_source  # type: ignore[assignment]
    if duration_s is None:
        duration_s = DEFAULT_DURATIONS.get(scenario, getattr(source, "end_time", 10.0))
    n_ticks = int(round(duration_s / dt))
    progress_every = max(1, n_ticks // 100)

    half = np.array([[s.half_length, s.half_width] for s in robot.soles])
    step_times: list[float] = []
    part_times: list[tuple[float, float, float]] = []
    series: dict[str, list] = {k: [] for k in (
        "t", "com", "com_ref", "base_rpy", "body_rpy_ref", "in_contact", "load", "measured_normal_force",
        "sole_pos", "sole_tilt", "cop", "dcm", "qpos", "tau", "push_force", "body_rpy")}
    fell, fall_time, fall_reason = False, None, None
    qp_failures, status_first_failure, qp_without_friction = 0, None, 0
    failure_times: list[float] = []
    max_ratio = 0.0
    previous_tau: np.ndarray | None = None
    max_jump, max_jump_time = 0.0, 0.0
    max_slip = 0.0
    slip_anchor: list[np.ndarray | None] = [None, None]
    slip_per_step: list[float] = []
    current_slip = [0.0, 0.0]
    contact_since = [0.0, 0.0]
    ss_ticks, ss_cop_outside, ss_cop_missing, ss_min_margin = 0, 0, 0, float("inf")
    non_foot_ticks = 0
    non_foot_names: set[str] = set()
    tau_nan = False
    prev_contact = [True, True]
    wall0 = time.perf_counter()
    for tick in range(n_ticks):
        t = tick * dt
        data.time = t
        q, v = mujoco_to_pinocchio(data.qpos, data.qvel)
        t0 = time.perf_counter()
        controller.update_model(q, v)
        t_model = time.perf_counter() - t0
        normal_forces, cops = sensor.sole_cops(data)
        soles = np.stack([robot.sole_placement(k).translation for k in range(2)])
        base_rot = robot.frame_placement(controller.wbc.pelvis_id).rotation
        body_rpy = _rpy(robot.frame_placement(body_frame).rotation)
        measured = MeasuredState(t, robot.com_pos.copy(), robot.com_vel.copy(), soles, normal_forces,
                                 _rpy(base_rot), base_rot @ v[3:6], robot.centroidal_momentum[3:].copy(), body_rpy)
        ref: ControllerReference = source.reference(t, measured)
        failing = force_qp_failure_at is not None and force_qp_failure_at[0] <= t < force_qp_failure_at[1]
        t1 = time.perf_counter()
        out = controller.step(q, v, ref, force_failure=failing)
        t_step = time.perf_counter() - t1
        step_times.append(t_model + t_step)
        part_times.append((t_model, t_step - out.solve_time_s, out.solve_time_s))
        if out.status == STATUS_SOLVED_WITHOUT_FRICTION:
            qp_without_friction += 1
        if not out.ok:
            qp_failures += 1
            status_first_failure = status_first_failure or out.status
            failure_times.append(t)
        tau = out.tau
        if not math.isfinite(float(tau.sum())):
            tau_nan = True
            tau = np.zeros_like(tau)
        max_ratio = max(max_ratio, float(np.max(np.abs(tau) / limits)))
        if previous_tau is not None:
            jump = float(np.max(np.abs(tau - previous_tau)))
            if jump > max_jump:
                max_jump, max_jump_time = jump, t
        previous_tau = tau
        data.ctrl[:] = tau[actuator_to_pin]
        # --- metrics: slip per stance period, CoP in the stance sole in single support
        in_contact = [f.in_contact for f in ref.feet]
        for k in range(2):
            if in_contact[k] and not prev_contact[k]:
                contact_since[k] = t
                slip_anchor[k] = None
            if not in_contact[k] and prev_contact[k] and slip_anchor[k] is not None:
                slip_per_step.append(current_slip[k])
                slip_anchor[k] = None
            if in_contact[k] and cops[k] is not None and t - contact_since[k] >= SLIP_CONTACT_SETTLE:
                if slip_anchor[k] is None:
                    slip_anchor[k] = soles[k][:2].copy()
                    current_slip[k] = 0.0
                current_slip[k] = max(current_slip[k], float(np.linalg.norm(soles[k][:2] - slip_anchor[k])))
                max_slip = max(max_slip, current_slip[k])
            prev_contact[k] = in_contact[k]
        if in_contact[0] != in_contact[1]:
            k = 0 if in_contact[0] else 1
            cop = cops[k]
            ss_ticks += 1
            if cop is None:
                ss_cop_missing += 1
                ss_cop_outside += 1
            else:
                local = robot.sole_placement(k).rotation.T @ (cop - soles[k])
                margin = float(np.min(half[k] - np.abs(local[:2])))
                ss_min_margin = min(ss_min_margin, margin)
                if margin < 0.0:
                    ss_cop_outside += 1
        if record_series and tick % SERIES_DECIMATION == 0:
            series["t"].append(t)
            series["com"].append(measured.com_position.tolist())
            series["com_ref"].append(np.asarray(ref.com_position).tolist())
            series["base_rpy"].append(measured.base_rpy.tolist())
            # the measured body angles: of the body that realises the reference (torso or pelvis)
            series["body_rpy"].append(body_rpy.tolist())
            series["body_rpy_ref"].append(np.asarray(ref.body_rpy).tolist())
            series["in_contact"].append(in_contact)
            series["load"].append([f.load for f in ref.feet])
            series["measured_normal_force"].append(measured.normal_forces.tolist())
            series["sole_pos"].append(soles.tolist())
            global_cop = combine_cops(normal_forces, cops)
            series["cop"].append(None if global_cop is None else global_cop[:2].tolist())
            omega = math.sqrt(GRAVITY / max(measured.com_position[2] - float(np.min(soles[:, 2])), 1e-3))
            series["dcm"].append((measured.com_position[:2] + measured.com_velocity[:2] / omega).tolist())
            series["qpos"].append(data.qpos.tolist())
            series["tau"].append(np.asarray(data.ctrl).tolist())
            series["push_force"].append(push_schedule.active_force(t).tolist())
            series["sole_tilt"].append([
                math.acos(max(-1.0, min(1.0, float(robot.sole_placement(k).rotation[2, 2])))) for k in range(2)])
        push_schedule.apply(data)
        mujoco.mj_step(model, data)
        if progress is not None and tick % progress_every == 0:
            progress(tick / n_ticks)
        if tick % FALL_CHECK_PERIOD == 0 or tick == n_ticks - 1:
            others = sensor.non_foot_contacts(data)
            if others:
                non_foot_ticks += 1
                non_foot_names.update(others)
                fell, fall_time = True, float(data.time)
                fall_reason = str(Fall("non_foot_contact", f"{', '.join(others)} touched the environment"))
                break
            fall = falls.check(data)
            if fall is not None:
                fell, fall_time, fall_reason = True, float(data.time), str(fall)
                break
    for k in range(2):
        if slip_anchor[k] is not None:
            slip_per_step.append(current_slip[k])
    wall = time.perf_counter() - wall0
    sim_time = float(data.time)
    q, v = mujoco_to_pinocchio(data.qpos, data.qvel)
    robot.update(q, v)
    com_final = robot.com_pos.copy()
    return {
        "scenario": scenario,
        "planner": planner,
        "feet": feet,
        "seed": seed,
        "controller_rate_hz": 1.0 / dt,
        "fell": fell,
        "fall_time_s": fall_time,
        "fall_reason": fall_reason,
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else float("nan"),
        "wbc_step_ms": {"median": _percentile_ms(step_times, 50), "p99": _percentile_ms(step_times, 99)},
        "wbc_step_parts_us": _parts_us(part_times),
        "max_foot_slip_m": max_slip,
        "max_foot_slip_per_step_m": slip_per_step,
        "qp_failures": qp_failures,
        "qp_solved_without_friction": qp_without_friction,
        "push": None if not pushes else {"force_N": float(np.linalg.norm(pushes[0].force)),
                                         "start_s": pushes[0].start_time, "duration_s": pushes[0].duration},
        "first_failure_status": status_first_failure,
        "qp_failure_times_s": failure_times[:100],
        "torques_finite": not tau_nan,
        "max_abs_torque_ratio": max_ratio,
        "max_torque_step_Nm": max_jump,
        "max_torque_step_time_s": max_jump_time,
        "com_initial": com0.tolist(),
        "com_final": com_final.tolist(),
        "com_drift_m": float(np.linalg.norm(com_final - com0)),
        "single_support_ticks": ss_ticks,
        "single_support_cop_outside_ticks": ss_cop_outside,
        "single_support_cop_missing_ticks": ss_cop_missing,
        "single_support_min_cop_margin_m": ss_min_margin if math.isfinite(ss_min_margin) else None,
        "non_foot_contact_checks": non_foot_ticks,
        "non_foot_contact_geoms": sorted(non_foot_names),
        "step_period_s": getattr(getattr(source, "gait", None), "step_period", None),
        "n_steps_completed": int(sum(1 for s in getattr(getattr(source, "schedule", None), "steps", [])
                                     if s.touchdown_time <= sim_time)),
        "series": series if record_series else None,
        **(source.figures() if hasattr(source, "figures") else {}),
        **({"nmpc": source.series()} if hasattr(source, "series") and record_series else {}),
    }
