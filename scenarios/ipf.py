"""The paper's IPF simulations (Section IV-A) as scenarios.

The plant is the nonlinear IPF: CoM and flywheel double integrators driven by the accelerations of the
current plan plus the push force / m, integrated exactly (piecewise-constant inputs) at 1 kHz. The CoP of
the plant is eq. (1) evaluated with the plant state and the applied plan accelerations (the push is an
external force, not a contact force). The NMPC replans at 10 Hz from the plant state. When a step ends,
the new support location is the planned ``step_locations[0]`` of the latest plan (the plant lands exactly
there) and the final DCM offset (10) of the finished step is checked against (11).

Run one with ``run_ipf_scenario("ipf-stairs-push")``; :func:`ipf_scenarios` lists them for the scenario registry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from planner.config import NmpcConfig
from planner.gait import GaitSchedule, periodic_lip_state
from planner.ipf_model import cop as ipf_cop
from planner.ipf_model import dcm as ipf_dcm
from planner.ipf_model import integrate_constant_acceleration, natural_frequency
from planner.nmpc import Nmpc, NmpcState
from planner.plan import Plan
from planner.qp_solvers import ProxQpSolver
from scenarios.errors import ConfigError
from scenarios.ipf_result import (
    DCM_TOLERANCE_M,
    DIVERGENCE_DISTANCE_M,
    DIVERGENCE_HEIGHT_M,
    PUSH_SETTLE_S,
    TIME_TOLERANCE_S,
    HardCopComparison,
    HardCopRun,
    IpfFigures,
    IpfResult,
    PlantSeries,
    StepRecord,
    UpdateSeries,
    push_active,
)
from scenarios.scenario import Scenario
from sim.push import Push

__all__ = [
    "DCM_TOLERANCE_M",
    "DIVERGENCE_DISTANCE_M",
    "DIVERGENCE_HEIGHT_M",
    "PLANT_DT_S",
    "PUSH_SETTLE_S",
    "RECORD_RATE_HZ",
    "IpfScenario",
    "ipf_scenario",
    "ipf_scenarios",
    "run_ipf_scenario",
    "simulate_ipf",
]

PLANT_DT_S = 1e-3
"""Plant integration step [s] (1 kHz)."""
RECORD_RATE_HZ = 100.0
"""Recording rate of the plant time series [Hz]."""


@dataclass(frozen=True, kw_only=True)
class IpfScenario(Scenario):
    """An IPF simulation: NMPC configuration, gait, push, duration.

    Attributes:
        config: the NMPC configuration.
        gait: the gait schedule (step timing, lengths, terrain heights).
        compare_hard_cop: also run hard CoP constraints and compare (``ipf-point-feet``).
        initial_velocity_noise: std of a random initial CoM velocity perturbation [m/s].
    """

    config: NmpcConfig
    gait: GaitSchedule
    compare_hard_cop: bool = False
    initial_velocity_noise: float = 0.0


def _stairs_push() -> IpfScenario:
    return IpfScenario(
        name="ipf-stairs-push",
        description=(
            "finite feet, T=0.8 s, 0.15 m steps, 0.145 m width, 5 cm stairs up in the 2nd-4th steps, "
            "0.1 s push at 2 s of (180, 100) N"
        ),
        duration_s=6.4,
        feet="finite",
        push=Push.from_vector((180.0, 100.0), 2.0, 0.1),
        config=NmpcConfig.finite_feet(),
        gait=GaitSchedule(
            step_period=0.8, step_length=0.15, step_width=0.145, first_support_foot="left",
            terrain_heights=(0.0, 0.05, 0.10, 0.15),
        ),
    )


def _point_feet() -> IpfScenario:
    gait = GaitSchedule(step_period=0.2, step_length=0.05, step_width=0.145, first_support_foot="left")
    config = NmpcConfig.point_feet()
    # the 1 s horizon spans 5 steps of 0.2 s: give every one of them its own footstep
    num_steps = math.ceil(config.horizon_steps * config.dt / gait.step_period - TIME_TOLERANCE_S)
    return IpfScenario(
        name="ipf-point-feet",
        description="point feet (zero CoP region), T=0.2 s, point-foot weights; hard vs soft CoP constraints",
        duration_s=4.0,
        feet="point",
        config=config.with_(num_future_steps=num_steps),
        gait=gait,
        compare_hard_cop=True,
    )


def ipf_scenarios() -> list[IpfScenario]:
    """The IPF scenarios of the paper: ``ipf-stairs-push`` and ``ipf-point-feet``."""
    return [_stairs_push(), _point_feet()]


def ipf_scenario(name: str) -> IpfScenario:
    """The IPF scenario called ``name``."""
    for scenario in ipf_scenarios():
        if scenario.name == name:
            return scenario
    names = ", ".join(s.name for s in ipf_scenarios())
    raise ConfigError(f"unknown IPF scenario {name!r}; known: {names}")


# ---------------------------------------------------------------------------------------------------------------
# the simulation
# ---------------------------------------------------------------------------------------------------------------
@dataclass
class _PlantState:
    """The plant's state between two NMPC updates (arrays are replaced, never changed in place)."""

    com_pos: np.ndarray
    com_vel: np.ndarray
    theta: np.ndarray = field(default_factory=lambda: np.zeros(2))
    theta_rate: np.ndarray = field(default_factory=lambda: np.zeros(2))
    support: np.ndarray = field(default_factory=lambda: np.zeros(3))
    side: str = "left"
    step_index: int = 0


def _initial_state(scenario: IpfScenario, rng: np.random.Generator) -> _PlantState:
    """On the first support foot, on the periodic LIP orbit of the gait (plus the scenario's velocity noise)."""
    config, gait = scenario.config, scenario.gait
    h_c0 = float(gait.com_height(0.0, config.com_height))
    omega = natural_frequency(config.gravity, h_c0)
    side = gait.first_support_foot
    lateral = 0.5 * gait.step_width if side == "left" else -0.5 * gait.step_width
    support = np.array([0.0, lateral, gait.terrain_height(0)])
    rel, vel = periodic_lip_state(gait, omega, side)
    com_pos = np.array([support[0] + rel[0], support[1] + rel[1], support[2] + h_c0])
    com_vel = np.array([vel[0], vel[1], 0.0])
    if scenario.initial_velocity_noise > 0.0:
        com_vel[:2] += rng.normal(0.0, scenario.initial_velocity_noise, 2)
    return _PlantState(com_pos, com_vel, support=support, side=side)


@dataclass
class _Buffers:
    """Rows of the plant and update series, gathered during the run."""

    plant: dict[str, list[np.ndarray]] = field(
        default_factory=lambda: {name: [] for name in PlantSeries.__dataclass_fields__ if name != "com_height_ref"})
    updates: list[Plan] = field(default_factory=list)
    update_times: list[float] = field(default_factory=list)
    steps: list[StepRecord] = field(default_factory=list)


class _IpfSimulation:
    """The NMPC on the IPF plant, one 10 Hz update at a time."""

    def __init__(self, scenario: IpfScenario, solver: str, seed: int) -> None:
        self.scenario = scenario
        self.config, self.gait = scenario.config, scenario.gait
        self.nmpc = Nmpc(self.config, self.gait, solver=solver)
        self.substeps = int(round(self.config.dt / PLANT_DT_S))
        self.record_every = max(1, int(round(1.0 / (RECORD_RATE_HZ * PLANT_DT_S))))
        self.state = _initial_state(scenario, np.random.default_rng(seed))
        self.buffers = _Buffers()

    def finish_step(self, t: float, plan: Plan) -> None:
        """The current step ends at ``t``: land on the plan's next footstep and check (11) for the finished step."""
        state, config = self.state, self.config
        new_support = plan.step_locations[0].copy()
        omega = natural_frequency(config.gravity, float(self.gait.com_height(t, config.com_height)))
        offset = ipf_dcm(state.com_pos, state.com_vel, omega) - new_support[:2]
        b, tol = plan.dcm_bounds, DCM_TOLERANCE_M
        ok = bool(b[0] - tol <= offset[0] <= b[1] + tol and b[2] - tol <= offset[1] <= b[3] + tol)
        self.buffers.steps.append(StepRecord(state.step_index, t, state.side, offset, b.copy(), ok, new_support))
        state.support = new_support
        state.side = "right" if state.side == "left" else "left"
        state.step_index += 1

    def update(self, t: float) -> Plan:
        """Replan from the plant state at ``t``."""
        s = self.state
        plan = self.nmpc.update(NmpcState(t, s.com_pos, s.com_vel, s.theta, s.theta_rate, s.support, s.side,
                                          s.step_index))
        self.buffers.updates.append(plan)
        self.buffers.update_times.append(t)
        return plan

    def advance(self, t: float, plan: Plan) -> None:
        """Integrate the plant over one NMPC period from ``t`` with the plan's first accelerations plus the push."""
        config, state, n = self.config, self.state, self.substeps
        t_sub = t + PLANT_DT_S * np.arange(n)
        plan_acc = np.repeat(plan.com_acc[:1], n, axis=0)
        acc = plan_acc
        push = self.scenario.push
        if push is not None:
            acc = acc + np.outer(push_active(push, t_sub, PLANT_DT_S), push.force / config.mass)
        theta_acc = np.repeat(plan.theta_acc[:1], n, axis=0)
        pos, vel = integrate_constant_acceleration(state.com_pos, state.com_vel, acc, PLANT_DT_S)
        theta, theta_rate = integrate_constant_acceleration(state.theta, state.theta_rate, theta_acc, PLANT_DT_S)
        start_pos = np.vstack([state.com_pos[None, :], pos[:-1]])
        start_vel = np.vstack([state.com_vel[None, :], vel[:-1]])
        cop = ipf_cop(start_pos, plan_acc, theta_acc, state.support[2], mass=config.mass,
                      inertia_x=config.inertia_x, inertia_y=config.inertia_y, gravity=config.gravity)
        omega = natural_frequency(config.gravity, np.asarray(self.gait.com_height(t_sub, config.com_height)))
        dcm = ipf_dcm(start_pos, start_vel, omega)
        theta_start = np.vstack([state.theta[None, :], theta[:-1]])
        sel = slice(0, n, self.record_every)
        rows = self.buffers.plant
        for name, values in (("t", t_sub), ("com_pos", start_pos), ("com_vel", start_vel), ("cop", cop),
                             ("dcm", dcm), ("theta", theta_start)):
            rows[name].append(values[sel])
        rows["support_location"].append(np.tile(state.support, (len(t_sub[sel]), 1)))
        state.com_pos, state.com_vel, state.theta, state.theta_rate = pos[-1], vel[-1], theta[-1], theta_rate[-1]

    def divergence(self, t: float) -> str | None:
        """Why the plant state at ``t`` counts as diverged, None when it does not."""
        s = self.state
        h_ref = float(self.gait.com_height(t, self.config.com_height))
        if not (np.all(np.isfinite(s.com_pos)) and np.all(np.isfinite(s.com_vel))):
            return f"non-finite plant state at t={t:.2f} s"
        if np.linalg.norm(s.com_pos[:2] - s.support[:2]) > DIVERGENCE_DISTANCE_M:
            return f"CoM more than {DIVERGENCE_DISTANCE_M} m from the support foot at t={t:.2f} s"
        if abs(s.com_pos[2] - s.support[2] - h_ref) > DIVERGENCE_HEIGHT_M:
            return f"CoM height off by more than {DIVERGENCE_HEIGHT_M} m at t={t:.2f} s"
        return None

    def run(self, duration_s: float) -> str | None:
        """Simulate ``duration_s``; returns the divergence reason (None: no divergence)."""
        dt = self.config.dt
        plan: Plan | None = None
        for k in range(int(round(duration_s / dt))):
            t = k * dt
            if plan is not None and t >= self.gait.step_end_time(self.state.step_index) - TIME_TOLERANCE_S:
                self.finish_step(t, plan)
            plan = self.update(t)
            self.advance(t, plan)
            reason = self.divergence(t + dt)
            if reason is not None:
                return reason
        return None

    def plant_series(self) -> PlantSeries:
        rows = {name: np.concatenate(values) for name, values in self.buffers.plant.items()}
        height = np.asarray(self.gait.com_height(rows["t"], self.config.com_height), dtype=float).reshape(-1)
        return PlantSeries(**rows, com_height_ref=height)

    def update_series(self) -> UpdateSeries:
        plans = self.buffers.updates
        return UpdateSeries(
            t=np.array(self.buffers.update_times),
            slacks=np.array([p.slacks for p in plans]),
            step_locations=np.array([p.step_locations for p in plans]),
            step_locations_ref=np.array([p.step_locations_ref for p in plans]),
            final_dcm_offset=np.array([p.final_dcm_offset for p in plans]),
            dcm_bounds=np.array([p.dcm_bounds for p in plans]),
            status=tuple(p.stats.label for p in plans),
            solve_ms=np.array([1e3 * p.stats.solve_time_s for p in plans]),
            iterations=np.array([p.stats.iterations for p in plans], dtype=int),
            epsilon=np.array([p.stats.epsilon for p in plans], dtype=float),
            delta_max=np.array([p.stats.delta_max for p in plans], dtype=float),
        )


def _simulate(scenario: IpfScenario, duration_s: float, solver: str, seed: int) -> IpfResult:
    simulation = _IpfSimulation(scenario, solver, seed)
    reason = simulation.run(duration_s)
    plant, updates = simulation.plant_series(), simulation.update_series()
    primary = simulation.nmpc.solver
    return IpfResult(
        scenario=scenario, solver=solver, duration_s=duration_s, seed=seed, plant=plant, updates=updates,
        steps=tuple(simulation.buffers.steps), divergence_reason=reason,
        final_com_pos=simulation.state.com_pos, final_support_location=simulation.state.support,
        qp_solver_inits=primary.num_inits if isinstance(primary, ProxQpSolver) else None,
        figures=IpfFigures.of(plant, updates, scenario.push),
    )


def simulate_ipf(scenario: IpfScenario, duration_s: float | None = None, solver: str = "proxqp",
                 seed: int = 0) -> IpfResult:
    """Run an IPF scenario given as a value (a variant of a registered one, for benchmarks and analyses)."""
    return _simulate(scenario, scenario.duration_s if duration_s is None else float(duration_s), solver, seed)


def _hard_cop_comparison(scenario: IpfScenario, duration_s: float, solver: str, seed: int) -> HardCopComparison:
    """Hard CoP runs with ``solver`` and quadprog (the paper's solver family), without a backup solver, so each
    back-end reports on its own."""
    config = scenario.config
    hard = replace(scenario, config=config.with_(hard_cop=True, qp=replace(config.qp, backup_solver=None)))
    solvers = [solver] + ([] if solver == "quadprog" else ["quadprog"])
    return HardCopComparison(tuple(HardCopRun(_simulate(hard, duration_s, name, seed)) for name in solvers))


def run_ipf_scenario(
    name: str,
    *,
    duration_s: float | None = None,
    solver: str = "proxqp",
    sqp_max_iterations: int | None = None,
    hard_cop: bool | None = None,
    seed: int = 0,
    sqp_epsilon: float | None = None,
    sqp_termination: str | None = None,
) -> IpfResult:
    """Run an IPF scenario.

    Args:
        name: ``ipf-stairs-push`` or ``ipf-point-feet``.
        duration_s: simulated time [s] (default: the scenario's), at least one NMPC period.
        solver: ``proxqp`` or ``quadprog``.
        sqp_max_iterations: override N_s.
        hard_cop: force hard (True) or soft (False) CoP constraints. For ``ipf-point-feet`` the default (None)
            runs soft, then hard with ``solver`` and hard with quadprog, in ``result.comparison``.
        seed: seed of the random initial perturbation (scenarios without perturbation ignore it).
        sqp_epsilon: override the epsilon of (12).
        sqp_termination: override the termination rule (``fixed_count``: exactly N_s SQP iterations, as in
            Table I; epsilon 0 alone still stops when (12) is exactly 0).

    Raises:
        ConfigError: unknown scenario or a duration shorter than one NMPC period.
    """
    scenario = ipf_scenario(name)
    config = scenario.config
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s >= 0.5 * config.dt):
        raise ConfigError(f"duration_s must be at least one NMPC period ({config.dt} s), got {duration_s!r}")
    duration = scenario.duration_s if duration_s is None else float(duration_s)
    if sqp_max_iterations is not None:
        config = config.with_(sqp_max_iterations=int(sqp_max_iterations))
    if sqp_epsilon is not None:
        config = config.with_(sqp_epsilon=float(sqp_epsilon))
    if sqp_termination is not None:
        config = config.with_(sqp_termination=sqp_termination)
    if hard_cop is not None or not scenario.compare_hard_cop:
        run = replace(scenario, config=config.with_(hard_cop=bool(hard_cop)) if hard_cop is not None else config)
        return _simulate(run, duration, solver, seed)
    soft_scenario = replace(scenario, config=config.with_(hard_cop=False))
    soft = _simulate(soft_scenario, duration, solver, seed)
    return replace(soft, comparison=_hard_cop_comparison(replace(scenario, config=config), duration, solver, seed))
