"""The paper's IPF simulations (Section IV-A) as scenarios.

The plant is the nonlinear IPF: CoM and flywheel double integrators driven by the accelerations of the
current plan plus the push force / m, integrated exactly (piecewise-constant inputs) at 1 kHz. The CoP of
the plant is eq. (1) evaluated with the plant state and the applied plan accelerations (the push is an
external force, not a contact force). The NMPC replans at 10 Hz from the plant state. When a step ends,
the new support location is the planned ``step_locations[0]`` of the latest plan (the plant lands exactly
there) and the final DCM offset (10) of the finished step is checked against (11).

Run one with ``run_ipf_scenario("ipf-stairs-push")``; ``run_sim.py`` exposes them on the command line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from .config import NmpcConfig
from .gait import GaitSchedule, periodic_lip_state
from .ipf_model import cop as ipf_cop
from .ipf_model import dcm as ipf_dcm
from .ipf_model import integrate_constant_acceleration, natural_frequency
from .nmpc import Nmpc, NmpcState

__all__ = ["IPF_SCENARIOS", "IpfScenario", "PushSpec", "run_ipf_scenario"]

#: Round-off tolerance on times that are sums of time steps [s].
_TIME_TOLERANCE_S = 1e-9
#: Plant integration step [s] (1 kHz).
PLANT_DT_S = 1e-3
#: Recording rate of the plant time series [Hz].
RECORD_RATE_HZ = 100.0
#: A step's final DCM offset counts as satisfying (10) within this tolerance [m].
DCM_TOLERANCE_M = 1e-4
#: Slacks count as "no push" once this long after the end of the last push [s].
PUSH_SETTLE_S = 1.0
#: Divergence: horizontal CoM distance from the support foot [m] ...
DIVERGENCE_DISTANCE_M = 0.5
#: ... or CoM height error about terrain + h_c [m].
DIVERGENCE_HEIGHT_M = 0.3


@dataclass(frozen=True)
class PushSpec:
    """External force on the CoM: ``force`` [N] (world frame) during [start, start + duration) [s]."""

    start: float
    duration: float
    force: tuple[float, float, float]

    def active(self, t: np.ndarray) -> np.ndarray:
        """Mask of the times (plant substep starts) at which the push acts."""
        return (t >= self.start - _TIME_TOLERANCE_S) & (t < self.start + self.duration - _TIME_TOLERANCE_S)


@dataclass(frozen=True)
class IpfScenario:
    """An IPF simulation: NMPC configuration, gait, push, duration."""

    name: str
    description: str
    config: NmpcConfig
    gait: GaitSchedule
    duration_s: float
    push: PushSpec | None = None
    compare_hard_cop: bool = False
    initial_velocity_noise: float = 0.0  # std of a random initial CoM velocity perturbation [m/s]


def _stairs_push() -> IpfScenario:
    return IpfScenario(
        name="ipf-stairs-push",
        description=(
            "finite feet, T=0.8 s, 0.15 m steps, 0.145 m width, 5 cm stairs up in the 2nd-4th steps, "
            "0.1 s push at 2 s of (180, 100) N"
        ),
        config=NmpcConfig.finite_feet(),
        gait=GaitSchedule(
            step_period=0.8, step_length=0.15, step_width=0.145, first_support_foot="left",
            terrain_heights=(0.0, 0.05, 0.10, 0.15),
        ),
        duration_s=6.4,
        push=PushSpec(start=2.0, duration=0.1, force=(180.0, 100.0, 0.0)),
    )


def _point_feet() -> IpfScenario:
    gait = GaitSchedule(step_period=0.2, step_length=0.05, step_width=0.145, first_support_foot="left")
    cfg = NmpcConfig.point_feet()
    # the 1 s horizon spans 5 steps of 0.2 s: give every one of them its own footstep
    nf = math.ceil(cfg.horizon_steps * cfg.dt / gait.step_period - _TIME_TOLERANCE_S)
    return IpfScenario(
        name="ipf-point-feet",
        description="point feet (zero CoP region), T=0.2 s, point-foot weights; hard vs soft CoP constraints",
        config=cfg.with_(num_future_steps=nf),
        gait=gait,
        duration_s=4.0,
        compare_hard_cop=True,
    )


_FACTORIES: dict[str, Callable[[], IpfScenario]] = {"ipf-stairs-push": _stairs_push, "ipf-point-feet": _point_feet}

#: Scenario name -> one-line description.
IPF_SCENARIOS: dict[str, str] = {name: f().description for name, f in _FACTORIES.items()}


def _stats(values: list[float]) -> dict[str, float]:
    if not values:
        return {"median": None, "p99": None, "max": None}
    arr = np.asarray(values, dtype=float)
    return {"median": float(np.median(arr)), "p99": float(np.percentile(arr, 99)), "max": float(arr.max())}


def _finite_median(values: list[float | None]) -> float | None:
    finite = [v for v in values if v is not None]
    return float(np.median(finite)) if finite else None


def _simulate(sc: IpfScenario, duration_s: float, solver: str, seed: int) -> dict:
    cfg = sc.config
    gait = sc.gait
    rng = np.random.default_rng(seed)
    nmpc = Nmpc(cfg, gait, solver=solver)
    dt = cfg.dt
    substeps = int(round(dt / PLANT_DT_S))
    record_every = max(1, int(round(1.0 / (RECORD_RATE_HZ * PLANT_DT_S))))
    h_c0 = float(gait.com_height(0.0, cfg.com_height))
    omega = natural_frequency(cfg.gravity, h_c0)
    side = gait.first_support_foot
    support = np.array([0.0, 0.5 * gait.step_width if side == "left" else -0.5 * gait.step_width, gait.terrain_height(0)])
    rel, vel = periodic_lip_state(gait, omega, side)
    com_pos = np.array([support[0] + rel[0], support[1] + rel[1], support[2] + h_c0])
    com_vel = np.array([vel[0], vel[1], 0.0])
    if sc.initial_velocity_noise > 0.0:
        com_vel[:2] += rng.normal(0.0, sc.initial_velocity_noise, 2)
    theta = np.zeros(2)
    theta_rate = np.zeros(2)
    step_index = 0
    push_force = np.zeros(3) if sc.push is None else np.asarray(sc.push.force, dtype=float)

    rec: dict[str, list] = {k: [] for k in ("t", "com_pos", "com_vel", "cop", "dcm", "theta", "support_location")}
    upd: dict[str, list] = {
        k: []
        for k in (
            "t", "slacks", "step_locations", "step_locations_ref", "final_dcm_offset", "dcm_bounds", "status",
            "solve_ms", "iterations", "epsilon", "delta_max",
        )
    }
    steps_done: list[dict] = []
    diverged = False
    reason = ""
    plan = None
    n_updates = int(round(duration_s / dt))
    for k in range(n_updates):
        t = k * dt
        if plan is not None and t >= gait.step_end_time(step_index) - _TIME_TOLERANCE_S:
            new_support = plan.step_locations[0].copy()
            w_now = natural_frequency(cfg.gravity, float(gait.com_height(t, cfg.com_height)))
            offset = ipf_dcm(com_pos, com_vel, w_now) - new_support[:2]
            b = plan.dcm_bounds
            ok = bool(
                b[0] - DCM_TOLERANCE_M <= offset[0] <= b[1] + DCM_TOLERANCE_M
                and b[2] - DCM_TOLERANCE_M <= offset[1] <= b[3] + DCM_TOLERANCE_M
            )
            steps_done.append(
                {"step_index": step_index, "t_end": t, "support_side": side, "final_dcm_offset": offset.tolist(),
                 "bounds": b.tolist(), "within_bounds": ok, "landing": new_support.tolist()}
            )
            support = new_support
            side = "right" if side == "left" else "left"
            step_index += 1
        state = NmpcState(t, com_pos, com_vel, theta, theta_rate, support, side, step_index)
        plan = nmpc.update(state)
        st = plan.stats
        upd["t"].append(t)
        upd["slacks"].append(plan.slacks.tolist())
        upd["step_locations"].append(plan.step_locations.tolist())
        upd["step_locations_ref"].append(plan.step_locations_ref.tolist())
        upd["status"].append(st.status)
        upd["solve_ms"].append(1e3 * st.solve_time_s)
        upd["iterations"].append(st.iterations)
        # JSON has no inf: a failed update (no successful QP) records None
        upd["epsilon"].append(st.epsilon if math.isfinite(st.epsilon) else None)
        upd["delta_max"].append(st.delta_max if math.isfinite(st.delta_max) else None)
        upd["final_dcm_offset"].append(plan.final_dcm_offset.tolist())
        upd["dcm_bounds"].append(plan.dcm_bounds.tolist())
        # plant: exact integration of the plan's first-interval accelerations plus the push, at 1 kHz
        t_sub = t + PLANT_DT_S * np.arange(substeps)
        acc = np.repeat(plan.com_acc[:1], substeps, axis=0)
        if sc.push is not None:
            acc = acc + np.outer(sc.push.active(t_sub), push_force / cfg.mass)
        tacc = np.repeat(plan.theta_acc[:1], substeps, axis=0)
        pos_s, vel_s = integrate_constant_acceleration(com_pos, com_vel, acc, PLANT_DT_S)
        th_s, thr_s = integrate_constant_acceleration(theta, theta_rate, tacc, PLANT_DT_S)
        start_pos = np.vstack([com_pos[None, :], pos_s[:-1]])
        start_vel = np.vstack([com_vel[None, :], vel_s[:-1]])
        cop_s = ipf_cop(
            start_pos, np.repeat(plan.com_acc[:1], substeps, axis=0), tacc, support[2],
            mass=cfg.mass, inertia_x=cfg.inertia_x, inertia_y=cfg.inertia_y, gravity=cfg.gravity,
        )
        w_s = natural_frequency(cfg.gravity, np.asarray(gait.com_height(t_sub, cfg.com_height)))
        dcm_s = ipf_dcm(start_pos, start_vel, w_s)
        th_start = np.vstack([theta[None, :], th_s[:-1]])
        sel = slice(0, substeps, record_every)
        rec["t"].extend(t_sub[sel].tolist())
        rec["com_pos"].extend(start_pos[sel].tolist())
        rec["com_vel"].extend(start_vel[sel].tolist())
        rec["cop"].extend(cop_s[sel].tolist())
        rec["dcm"].extend(dcm_s[sel].tolist())
        rec["theta"].extend(th_start[sel].tolist())
        rec["support_location"].extend([support.tolist()] * len(t_sub[sel]))
        com_pos, com_vel, theta, theta_rate = pos_s[-1], vel_s[-1], th_s[-1], thr_s[-1]
        h_ref = float(gait.com_height(t + dt, cfg.com_height))
        if not (np.all(np.isfinite(com_pos)) and np.all(np.isfinite(com_vel))):
            diverged, reason = True, f"non-finite plant state at t={t + dt:.2f} s"
        elif np.linalg.norm(com_pos[:2] - support[:2]) > DIVERGENCE_DISTANCE_M:
            diverged, reason = True, f"CoM more than {DIVERGENCE_DISTANCE_M} m from the support foot at t={t + dt:.2f} s"
        elif abs(com_pos[2] - support[2] - h_ref) > DIVERGENCE_HEIGHT_M:
            diverged, reason = True, f"CoM height off by more than {DIVERGENCE_HEIGHT_M} m at t={t + dt:.2f} s"
        if diverged:
            break

    slacks = np.abs(np.asarray(upd["slacks"])).max(axis=1)
    t_upd = np.asarray(upd["t"])
    if sc.push is not None:
        push_end = sc.push.start + sc.push.duration
        no_push = (t_upd < sc.push.start) | (t_upd >= push_end + PUSH_SETTLE_S)
        before = t_upd < sc.push.start
        window = (t_upd >= sc.push.start) & (t_upd < push_end + PUSH_SETTLE_S)
    else:
        no_push = np.ones(t_upd.size, dtype=bool)
        before = no_push
        window = np.zeros(t_upd.size, dtype=bool)
    failures = [s for s in upd["status"] if s.startswith("qp_failed")]
    statuses = {s: upd["status"].count(s) for s in sorted(set(upd["status"]))}
    t_rec = np.asarray(rec["t"])
    cop_dev = np.abs(np.asarray(rec["cop"]) - np.asarray(rec["support_location"])[:, :2])
    theta_abs = np.abs(np.asarray(rec["theta"]))
    com_arr = np.asarray(rec["com_pos"])
    sup_arr = np.asarray(rec["support_location"])
    hc_rec = np.asarray(gait.com_height(t_rec, cfg.com_height))
    height_err = com_arr[:, 2] - sup_arr[:, 2] - hc_rec

    def _window_max(values: np.ndarray, mask: np.ndarray) -> float:
        return float(values[mask].max()) if np.any(mask) else 0.0

    if sc.push is not None:
        rec_before = t_rec < sc.push.start
        rec_window = (t_rec >= sc.push.start) & (t_rec < sc.push.start + sc.push.duration + PUSH_SETTLE_S)
    else:
        rec_before = np.ones(t_rec.size, dtype=bool)
        rec_window = np.zeros(t_rec.size, dtype=bool)
    last = t_upd >= t_upd[-1] - PUSH_SETTLE_S + _TIME_TOLERANCE_S if t_upd.size else no_push
    rec_last = t_rec >= (t_rec[-1] - PUSH_SETTLE_S) if t_rec.size else rec_before
    return {
        "scenario": sc.name,
        "solver": solver,
        "hard_cop": cfg.hard_cop,
        "sqp_max_iterations": cfg.sqp_max_iterations,
        "duration_s": duration_s,
        "simulated_s": float(len(upd["t"]) * dt),
        "seed": seed,
        "diverged": diverged,
        "divergence_reason": reason,
        "dcm_offset_within_bounds": bool(all(s["within_bounds"] for s in steps_done)) and not diverged,
        "dcm_tolerance_m": DCM_TOLERANCE_M,
        "completed_steps": len(steps_done),
        "max_cop_slack_m": float(slacks.max()),
        "max_cop_slack_no_push_m": _window_max(slacks, no_push),
        "max_cop_slack_before_push_m": _window_max(slacks, before),
        "max_cop_slack_push_window_m": _window_max(slacks, window),
        "max_cop_slack_last_1s_m": _window_max(slacks, last),
        "max_cop_offset_before_push_m": [_window_max(cop_dev[:, i], rec_before) for i in range(2)],
        "max_cop_offset_push_window_m": [_window_max(cop_dev[:, i], rec_window) for i in range(2)],
        "max_abs_theta_before_push_rad": [_window_max(theta_abs[:, i], rec_before) for i in range(2)],
        "max_abs_theta_push_window_rad": [_window_max(theta_abs[:, i], rec_window) for i in range(2)],
        "max_com_height_error_last_1s_m": _window_max(np.abs(height_err), rec_last),
        "max_com_distance_from_support_m": float(np.linalg.norm(com_arr[:, :2] - sup_arr[:, :2], axis=1).max()),
        "final_com_pos": com_pos.tolist(),
        "final_support_location": support.tolist(),
        "nmpc_solve_ms": _stats(upd["solve_ms"]),
        "sqp_iterations": {"median": float(np.median(upd["iterations"])), "max": int(max(upd["iterations"]))},
        "termination_epsilon_median": _finite_median(upd["epsilon"]),
        "delta_max_median": _finite_median(upd["delta_max"]),
        "qp_failures": len(failures),
        "statuses": statuses,
        "qp_solver_inits": getattr(nmpc.solver, "num_inits", None),
        # what the plots and recordings need to draw the run without knowing the scenario
        "push": None if sc.push is None else {
            "start_s": sc.push.start, "duration_s": sc.push.duration, "force_N": list(sc.push.force),
        },
        "cop_bounds": [list(bounds) for bounds in cfg.effective_cop_bounds],
        "series": {
            **rec,
            "com_height_ref": np.asarray(hc_rec, dtype=float).reshape(-1).tolist(),
            "update_t": upd["t"],
            "slacks": upd["slacks"],
            "step_locations": upd["step_locations"],
            "step_locations_ref": upd["step_locations_ref"],
            "status": upd["status"],
            "solve_ms": upd["solve_ms"],
            "epsilon": upd["epsilon"],
            "delta_max": upd["delta_max"],
            "planned_final_dcm_offset": upd["final_dcm_offset"],
            "planned_dcm_bounds": upd["dcm_bounds"],
            "sqp_iterations": upd["iterations"],
        },
        "steps": steps_done,
    }


def run_ipf_scenario(
    name: str,
    *,
    duration_s: float | None = None,
    solver: str = "proxqp",
    sqp_max_iterations: int | None = None,
    hard_cop: bool | None = None,
    seed: int = 0,
    sqp_epsilon: float | None = None,
) -> dict:
    """Run an IPF scenario and return a JSON-ready result.

    Args:
        name: 'ipf-stairs-push' or 'ipf-point-feet'.
        duration_s: simulated time [s] (default: the scenario's).
        solver: 'proxqp' or 'quadprog'.
        sqp_max_iterations: override N_s.
        hard_cop: force hard (True) or soft (False) CoP constraints. For 'ipf-point-feet' the default (None)
            runs soft, then hard with ``solver`` (``hard_cop_run``) and hard with quadprog
            (``hard_cop_run_quadprog``, the paper's solver family), and gives the verdict in ``comparison``.
        seed: seed of the random initial perturbation (scenarios without perturbation ignore it).
        sqp_epsilon: override the epsilon of (12) (0 forces exactly N_s SQP iterations, as in Table I).
    """
    if name not in _FACTORIES:
        raise ValueError(f"unknown IPF scenario {name!r}; known: {', '.join(_FACTORIES)}")
    sc = _FACTORIES[name]()
    if duration_s is not None:
        if not (math.isfinite(duration_s) and duration_s > 0.0):
            raise ValueError(f"duration_s must be > 0, got {duration_s!r}")
    dur = sc.duration_s if duration_s is None else float(duration_s)
    cfg = sc.config
    if sqp_max_iterations is not None:
        cfg = cfg.with_(sqp_max_iterations=int(sqp_max_iterations))
    if sqp_epsilon is not None:
        cfg = cfg.with_(sqp_epsilon=float(sqp_epsilon))
    if hard_cop is not None or not sc.compare_hard_cop:
        run = replace(sc, config=cfg.with_(hard_cop=bool(hard_cop)) if hard_cop is not None else cfg)
        return _simulate(run, dur, solver, seed)
    soft = _simulate(replace(sc, config=cfg.with_(hard_cop=False)), dur, solver, seed)
    hard_solvers = [solver] + ([] if solver == "quadprog" else ["quadprog"])  # quadprog: the paper's solver family
    modes: dict[str, dict] = {}
    for name_s in hard_solvers:
        # no backup solver: the hard runs report each back-end on its own
        hard_cfg = cfg.with_(hard_cop=True, qp=replace(cfg.qp, backup_solver=None))
        hard = _simulate(replace(sc, config=hard_cfg), dur, name_s, seed)
        summary = {k: v for k, v in hard.items() if k not in ("series", "steps")}
        summary["series"] = {k: hard["series"][k] for k in ("t", "com_pos", "cop", "update_t", "status")}
        infeasible = hard["qp_failures"] > 0
        if infeasible and hard["diverged"]:
            mode = "infeasible_qp_and_diverged"
        elif infeasible:
            mode = "infeasible_qp"
        elif hard["diverged"]:
            mode = "diverged"
        else:
            mode = "none"
        # with hard constraints the CoP must stay on the point foot; between the samples it need not
        summary["max_cop_offset_m"] = [
            max(a, b) for a, b in zip(hard["max_cop_offset_before_push_m"], hard["max_cop_offset_push_window_m"])
        ]
        modes[name_s] = {
            "failure_mode": mode,
            "qp_failures": hard["qp_failures"],
            "diverged": hard["diverged"],
            "dcm_offset_within_bounds": hard["dcm_offset_within_bounds"],
            "max_cop_offset_between_samples_m": summary["max_cop_offset_m"],
        }
        key = "hard_cop_run" if name_s == solver else f"hard_cop_run_{name_s}"
        soft[key] = summary
    soft["comparison"] = {
        "hard_fails": any(m["failure_mode"] != "none" for m in modes.values()),
        "hard_by_solver": modes,
        "soft_bounded": (not soft["diverged"]) and soft["max_com_distance_from_support_m"] < DIVERGENCE_DISTANCE_M,
        "soft_qp_failures": soft["qp_failures"],
    }
    return soft
