"""Shared helpers of the planner tests (no tests here): gait states and QP solvers that fail on purpose."""

from __future__ import annotations

import numpy as np

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcState, Plan, QpProblem, QpResult, QpSolver, Strategies
from planner import natural_frequency, periodic_lip_state
from planner.config import QpSettings
from planner.qp_assembly import RELAXED_BOUND
from planner.qp_solvers import QuadprogSolver

FORCED_FAILURE = "forced_failure"
"""Status string of a QP failed on purpose by the solvers below."""


def walking_state(
    config: NmpcConfig,
    gait: GaitSchedule,
    *,
    time: float = 0.0,
    extra_velocity: tuple[float, float] = (0.0, 0.0),
    side: str = "left",
    step_index: int = 0,
) -> NmpcState:
    """A state on the periodic LIP gait at the start of a step, optionally pushed (extra CoM velocity)."""
    omega = natural_frequency(config.gravity, config.com_height)
    rel, vel = periodic_lip_state(gait, omega, side)
    foot = np.array([0.0, 0.5 * gait.step_width if side == "left" else -0.5 * gait.step_width, 0.0])
    com = np.array([foot[0] + rel[0], foot[1] + rel[1], config.com_height])
    v = np.array([vel[0] + extra_velocity[0], vel[1] + extra_velocity[1], 0.0])
    return NmpcState(time, com, v, np.zeros(2), np.zeros(2), foot, side, step_index)


def is_relaxed(problem: QpProblem) -> bool:
    """True for the retry of an infeasible QP without its state-bound rows."""
    return bool(np.any(problem.u == RELAXED_BOUND))


class ScriptedSolver(QpSolver):
    """Delegates to a real solver (quadprog by default) but fails the calls ``fails(call, problem)`` selects.

    ``call`` counts the solves since construction, from 1. Every solve is recorded: ``statuses`` (the returned
    status) and ``violations`` (largest row violation of an accepted solution, measured when it is returned: the
    planner reuses the problem's row buffers). ``last_problem`` is the problem of the latest call.
    """

    name = "scripted"

    def __init__(self, fails, inner: QpSolver | None = None) -> None:
        super().__init__(QpSettings())
        self.fails = fails
        self.inner = inner if inner is not None else QuadprogSolver(QpSettings())
        self.calls = 0
        self.statuses: list[str] = []
        self.violations: list[float] = []
        self.last_problem: QpProblem | None = None

    def solve(self, problem: QpProblem) -> QpResult:
        self.calls += 1
        if self.fails(self.calls, problem):
            result = QpResult(np.zeros(problem.H.shape[0]), False, FORCED_FAILURE, 0, 0.0)
        else:
            result = self.inner.solve(problem)
        self.statuses.append(result.status)
        if result.success:
            self.violations.append(problem.max_violation(result.x))
        self.last_problem = problem
        return result


def always_fails() -> ScriptedSolver:
    return ScriptedSolver(lambda call, problem: True)


def fails_unless_relaxed() -> ScriptedSolver:
    """Fails every full QP; solves the relaxed retries."""
    return ScriptedSolver(lambda call, problem: not is_relaxed(problem))


def fails_from_call(first_failing_call: int) -> ScriptedSolver:
    """Solves the first ``first_failing_call - 1`` QPs, fails every later one (relaxed retries too)."""
    return ScriptedSolver(lambda call, problem: call >= first_failing_call)


def never_fails() -> ScriptedSolver:
    return ScriptedSolver(lambda call, problem: False)


SLACK_LOWER = np.array([-np.inf, 0.0, -np.inf, 0.0])
SLACK_UPPER = np.array([0.0, np.inf, 0.0, np.inf])
"""Sign bounds of the slacks (xi_xl, xi_xu, xi_yl, xi_yu) of (9)."""


def _excess(value: np.ndarray, lo, hi) -> float:
    """Largest amount by which ``value`` leaves [lo, hi] (0 inside)."""
    return float(np.max(np.maximum(np.maximum(lo - value, value - hi), 0.0), initial=0.0))


def _left_foot_bounds(bounds: tuple[float, float], on_left: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds given for the left foot, mirrored (-max, -min) where ``on_left`` is False."""
    return np.where(on_left, bounds[0], -bounds[1]), np.where(on_left, bounds[1], -bounds[0])


def limit_violations(nmpc: Nmpc, plan: Plan) -> dict[str, float]:
    """Largest violation [m, rad, rad/s^2, m/s^2] of each physical limit and of the DCM offset (10) by ``plan``,
    the last plan of ``nmpc``, computed from the plan (world frame) and the configuration; 0 where it holds."""
    cfg, lim = nmpc.config, nmpc.config.limits
    sched = nmpc.last_data.schedule
    left = sched.sample_left
    mid = plan.state_at(plan.times - 0.5 * plan.dt).theta  # interval midpoints
    roll_lo, roll_hi = _left_foot_bounds(lim.roll_range, left)
    torque_lo, torque_hi = _left_foot_bounds(lim.roll_torque_range, left)
    step = np.diff(np.vstack([nmpc.last_data.origin, plan.step_locations]), axis=0)
    prev_left = sched.step_sides_left[: cfg.num_future_steps]  # the foot each step starts from
    w_min, w_max = lim.step_width_range
    height = plan.support_location[:, 2] + nmpc.gait.com_height(plan.times, cfg.com_height)
    out = {
        "vertical_acc": _excess(plan.com_acc[:, 2], -cfg.gravity + lim.min_vertical_acc_margin, np.inf),
        "roll": max(_excess(plan.theta[:, 0], roll_lo, roll_hi), _excess(mid[:, 0], roll_lo, roll_hi)),
        "pitch": max(_excess(plan.theta[:, 1], *lim.pitch_range), _excess(mid[:, 1], *lim.pitch_range)),
        "roll_acc": _excess(plan.theta_acc[:, 0], torque_lo / cfg.inertia_x, torque_hi / cfg.inertia_x),
        "pitch_acc": _excess(plan.theta_acc[:, 1], lim.pitch_torque_range[0] / cfg.inertia_y,
                             lim.pitch_torque_range[1] / cfg.inertia_y),
        "step_x": _excess(step[:, 0], *lim.step_x_range),
        "step_y": _excess(step[:, 1], np.where(prev_left, -w_max, w_min), np.where(prev_left, -w_min, w_max)),
        "com_height_band": _excess(plan.com_pos[:, 2] - height, -lim.com_height_band, lim.com_height_band),
        "slack_sign": _excess(plan.slacks, SLACK_LOWER, SLACK_UPPER),
        "dcm_offset": 0.0,
    }
    if plan.final_dcm_in_horizon:
        b, off = plan.dcm_bounds, plan.final_dcm_offset
        out["dcm_offset"] = max(_excess(off[0], b[0], b[1]), _excess(off[1], b[2], b[3]))
    return out


def strategy_plan(strategies: Strategies, *, hard_cop: bool = False, push: tuple[float, float] = (0.5, 0.3)) -> Plan:
    """Converged plan (every block settled) of a pushed state at t = 0.2 s on flat ground (a 5 cm step with the
    height held at the discontinuous reference (6) is infeasible under the z-acceleration bound)."""
    cfg = NmpcConfig.finite_feet(
        strategies=strategies, hard_cop=hard_cop, sqp_max_iterations=15, sqp_epsilon=1e-9, sqp_termination="max_block"
    )
    gait = GaitSchedule()
    plan = Nmpc(cfg, gait).update(walking_state(cfg, gait, time=0.2, extra_velocity=push))
    assert not plan.stats.status.qp_failed and not plan.stats.relaxed, plan.stats
    return plan
