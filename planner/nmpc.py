"""The NMPC: SQP over the QCQP of the paper (Appendix, eq. 13), termination (12), warm start, fallback.

Each update (10 Hz):

1. re-base the state on the current support foot (as the authors' code does) and build the footstep
   mapping (15)-(16) and the references (6)-(8);
2. warm start X0 from the previous solution shifted by the elapsed samples (footsteps shifted at a
   support switch);
3. SQP: linearise the quadratic CoP rows (17) at X0, solve the QP for the step Delta X (cost (4) with
   its constant Hessian, all other rows linear), X0 += Delta X, until (12) holds or N_s QPs are solved;
4. return a :class:`~planner.plan.Plan` in the world frame.

The QP is scaled before solving: the cost is divided by the largest Hessian diagonal entry (weights span
1e1..1e9) and every constraint row by its infinity norm. A failed QP is a status, never an exception:
when the first QP fails the shifted previous plan is returned (status 'qp_failed_fallback').
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from .config import NmpcConfig
from .constraints import (
    ComHeightBandConstraint,
    ConstraintFamily,
    DcmOffsetConstraint,
    build_constraint_families,
    dcm_offset_bounds,
)
from .costs import CostTerm, default_cost_terms
from .gait import SIDES, GaitSchedule, horizon_schedule, lip_reference
from .ipf_model import cop as ipf_cop
from .ipf_model import natural_frequency
from .plan import Plan, PlanStats
from .prediction import prediction_matrices
from .problem import BLOCK_NAMES, DecisionLayout, UpdateData
from .qp_solvers import QpProblem, QpResult, QpSolver, make_qp_solver

__all__ = ["NmpcState", "Nmpc"]

_RELAXABLE = (DcmOffsetConstraint, ComHeightBandConstraint)
"""State-bound families dropped for one retry when a QP is infeasible (status suffix ``_relaxed``)."""
_RELAXED_BOUND = 1e20
"""Bound written into the DCM-offset rows when they are relaxed after an infeasible QP (ProxQP reads it as inf)."""


def _vector(name: str, value: object, size: int) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1) if np.ndim(value) else np.array([value], dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"NmpcState.{name} must have shape ({size},), got {np.shape(value)!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"NmpcState.{name} must be finite, got {arr!r}")
    return arr


@dataclass
class NmpcState:
    """Measured state given to :meth:`Nmpc.update` (world frame, SI units).

    Attributes:
        time: current time [s].
        com_pos: (3,) CoM position [m].
        com_vel: (3,) CoM velocity [m/s].
        theta: (2,) body (flywheel) roll and pitch [rad].
        theta_rate: (2,) their rates [rad/s].
        support_foot_pos: (3,) actual location of the current stance foot / support centre [m].
        support_side: 'left' or 'right'.
        step_index: index of the current step of the gait schedule.
        trailing_foot_pos: (3,) position of the foot the current step leaves behind while it is still on the
            ground, i.e. during the double support at the start of the step [m]; None (the paper's model) =
            the CoP region is the single support foot's throughout. When given, the samples of the current
            step's double support get the CoP region spanning both feet (see ``UpdateData.cop_bounds``).
    """

    time: float
    com_pos: np.ndarray
    com_vel: np.ndarray
    theta: np.ndarray = field(default_factory=lambda: np.zeros(2))
    theta_rate: np.ndarray = field(default_factory=lambda: np.zeros(2))
    support_foot_pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    support_side: str = "left"
    step_index: int = 0
    trailing_foot_pos: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.time, (int, float, np.floating)) and math.isfinite(float(self.time))):
            raise ValueError(f"NmpcState.time must be a finite number, got {self.time!r}")
        self.time = float(self.time)
        self.com_pos = _vector("com_pos", self.com_pos, 3)
        self.com_vel = _vector("com_vel", self.com_vel, 3)
        self.theta = _vector("theta", self.theta, 2)
        self.theta_rate = _vector("theta_rate", self.theta_rate, 2)
        self.support_foot_pos = _vector("support_foot_pos", self.support_foot_pos, 3)
        if self.support_side not in SIDES:
            raise ValueError(f"NmpcState.support_side must be 'left' or 'right', got {self.support_side!r}")
        if int(self.step_index) != self.step_index or self.step_index < 0:
            raise ValueError(f"NmpcState.step_index must be an integer >= 0, got {self.step_index!r}")
        self.step_index = int(self.step_index)
        if self.trailing_foot_pos is not None:
            self.trailing_foot_pos = _vector("trailing_foot_pos", self.trailing_foot_pos, 3)


@dataclass
class _Previous:
    """What the warm start keeps of the previous update."""

    time: float
    step_index: int
    acc: np.ndarray  # (5, Nh)
    steps_world: np.ndarray  # (Nf, 3)
    slacks: np.ndarray  # (4,)


class Nmpc:
    """Nonlinear MPC of the paper (IPF model, soft CoP and hard DCM constraints, SQP).

    Args:
        config: NMPC configuration.
        gait: gait schedule (step timing, footstep references, terrain, h_c schedule).
        solver: 'proxqp' (default) or 'quadprog'.
    """

    def __init__(self, config: NmpcConfig, gait: GaitSchedule, solver: str = "proxqp") -> None:
        if not isinstance(config, NmpcConfig):
            raise ValueError(f"config must be an NmpcConfig, got {type(config).__name__}")
        if not isinstance(gait, GaitSchedule):
            raise ValueError(f"gait must be a GaitSchedule, got {type(gait).__name__}")
        if gait.step_period < config.dt:
            raise ValueError(f"gait.step_period {gait.step_period!r} is shorter than dt {config.dt!r}")
        self.config = config
        self.gait = gait
        self.layout = DecisionLayout(config.horizon_steps, config.num_future_steps)
        self.prediction = prediction_matrices(config.dt, config.horizon_steps)
        self.cost_terms: list[CostTerm] = default_cost_terms(self.layout, self.prediction, config.weights)
        families = build_constraint_families(self.layout, self.prediction, config)
        self.equalities: list[ConstraintFamily] = [f for f in families if f.kind == "equality"]
        ineq = [f for f in families if f.kind != "equality"]
        # iterate-dependent (linearised) rows first, so the constant block below them is written once per update
        self.inequalities: list[ConstraintFamily] = sorted(ineq, key=lambda f: not f.depends_on_iterate)
        nt = self.layout.size
        hessian = sum(term.hessian for term in self.cost_terms)
        self._hessian = np.asarray(hessian)
        # Jacobi scaling X = D Y with D = diag(H)^(-1/2): the scaled Hessian has a unit diagonal, which
        # removes the 1e1..1e9 spread of the weights (without it ProxQP stalls or is inaccurate).
        self._var_scale = 1.0 / np.sqrt(np.diag(self._hessian))
        self._hessian_scaled = self._hessian * np.outer(self._var_scale, self._var_scale)
        self._hessian_scaled.setflags(write=False)
        self._hessian_token = id(self._hessian_scaled)
        self._eq_slices = self._row_slices(self.equalities)
        self._in_slices = self._row_slices(self.inequalities)
        relaxable = [sl for fam, sl in zip(self.inequalities, self._in_slices) if isinstance(fam, _RELAXABLE)]
        self._relaxable_rows = (
            np.concatenate([np.arange(sl.start, sl.stop) for sl in relaxable]) if relaxable else None
        )
        self._n_eq = sum(f.num_rows for f in self.equalities)
        self._n_in = sum(f.num_rows for f in self.inequalities)
        self._a = np.zeros((self._n_eq, nt))
        self._b = np.zeros(self._n_eq)
        self._c = np.zeros((self._n_in, nt))
        self._l = np.zeros(self._n_in)
        self._u = np.zeros(self._n_in)
        self._c_scaled = np.zeros((self._n_in, nt))
        self._c_inv_norm = np.ones(self._n_in)
        self._a_scaled = np.zeros((self._n_eq, nt))
        self._a_inv_norm = np.ones(self._n_eq)
        self._constant_rows_ready = False
        # termination (12): per-block maxima by one reduceat over the contiguous blocks
        blocks = self.layout.blocks()
        self._block_starts = np.array([b.start for b in blocks])
        self._block_end = blocks[-1].stop
        self._free_mask = self._find_free_mask()
        self.solver: QpSolver = make_qp_solver(solver, config.qp)
        backup = config.qp.backup_solver
        self.backup_solver: QpSolver | None = (
            make_qp_solver(backup, config.qp) if backup is not None and backup != solver else None
        )
        #: number of QPs the backup solver rescued since construction
        self.backup_solves = 0
        self._prev: _Previous | None = None
        #: problem data and decision vector X (re-based on the support foot) of the last update
        self.last_data: UpdateData | None = None
        self.last_solution: np.ndarray | None = None

    # ------------------------------------------------------------------ setup helpers
    @staticmethod
    def _row_slices(families: list[ConstraintFamily]) -> list[slice]:
        out, start = [], 0
        for fam in families:
            out.append(slice(start, start + fam.num_rows))
            start += fam.num_rows
        return out

    def _find_free_mask(self) -> np.ndarray:
        """(8,) True for the blocks of (12) not fully fixed by the equality rows.

        A block is fixed when the equality rows restricted to it have full column rank (its Delta is then 0
        by construction after the first iteration). d_z is always fixed to the terrain; strategy switches fix
        more blocks. Taking the minimum of (12) over a fixed block would end every SQP after its first
        iteration, so those blocks are left out.
        """
        eq = np.vstack([fam.rows_matrix() for fam in self.equalities]) if self.equalities else None
        mask = []
        for blk in self.layout.blocks():
            size = blk.stop - blk.start
            fixed = eq is not None and np.linalg.matrix_rank(eq[:, blk]) == size
            mask.append(not fixed)
        out = np.array(mask)
        return out if out.any() else np.ones_like(out)

    @property
    def free_block_names(self) -> tuple[str, ...]:
        """Names of the channel blocks that enter the termination value (12)."""
        return tuple(n for n, free in zip(BLOCK_NAMES, self._free_mask) if free)

    def reset(self) -> None:
        """Forget the warm start."""
        self._prev = None

    # ------------------------------------------------------------------ per update
    def build_data(self, state: NmpcState) -> UpdateData:
        """Re-based problem data (references, mapping, bounds) for ``state``."""
        cfg = self.config
        gait = self.gait
        lay = self.layout
        origin = state.support_foot_pos.copy()
        x_hat = np.empty((5, 2))
        x_hat[:3, 0] = state.com_pos - origin
        x_hat[:3, 1] = state.com_vel
        x_hat[3:, 0] = state.theta
        x_hat[3:, 1] = state.theta_rate
        sched = horizon_schedule(
            gait, state.time, state.step_index, state.support_side, origin[2], cfg.dt,
            cfg.horizon_steps, cfg.num_future_steps, cfg.com_height, z_origin=origin[2],
        )
        h_c = float(gait.com_height(state.time, cfg.com_height))
        omega0 = float(natural_frequency(cfg.gravity, h_c))
        step_ref = gait.reference_step_locations(state.step_index, state.support_side, origin, lay.num_future_steps)
        step_ref -= origin
        steps_prev = self._shifted_steps(state, step_ref)
        # footholds for (7)-(8): current support (origin), planned steps, then nominal continuation
        n_needed = int(sched.step_offset.max()) + 2
        footholds = np.zeros((max(n_needed, lay.num_future_steps + 1), 2))
        footholds[1 : lay.num_future_steps + 1] = steps_prev[:, :2]
        nf = lay.num_future_steps
        if footholds.shape[0] > nf + 1:  # the horizon spans more steps than the decision vector has
            prev = np.arange(nf, footholds.shape[0] - 1)  # step preceding each extra foothold
            prev_left = (prev % 2 == 0) == (state.support_side == "left")
            deltas = np.column_stack(
                [gait.step_advance(state.step_index + prev + 1), np.where(prev_left, -gait.step_width, gait.step_width)]
            )
            footholds[nf + 1 :] = footholds[nf] + np.cumsum(deltas, axis=0)
        refs = np.zeros((5, lay.horizon_steps))
        refs[:2] = lip_reference(sched, gait.step_period, cfg.dt, omega0, x_hat[:2, 0], footholds).T
        refs[2] = sched.sample_terrain + sched.com_height
        prev_next = None
        if self._prev is not None and self._prev.step_index == state.step_index:
            prev_next = self._prev.steps_world[0, :2] - origin[:2]
        support_left = state.support_side == "left"
        data = UpdateData(
            origin=origin,
            x_hat=x_hat,
            schedule=sched,
            refs=refs,
            step_ref=step_ref,
            omega0=omega0,
            support_left=support_left,
            prev_next_step=prev_next,
            dcm_bounds=dcm_offset_bounds(cfg.limits, gait.step_period, omega0, support_left),
            prediction=self.prediction,
            warm_steps=steps_prev,
            cop_bounds=self._cop_bounds(state, sched, origin),
        )
        return data

    def _cop_bounds(self, state: NmpcState, sched, origin: np.ndarray) -> np.ndarray | None:
        """Per-sample CoP region (4, Nh) rows (x upper, x lower, y upper, y lower) about each sample's support.

        None unless the state gives the trailing foot: then the samples of the current step's double support
        (sample time before the step's lift-off) may put the CoP anywhere in the bounding box of both feet's
        regions, as the real support polygon allows.
        """
        if state.trailing_foot_pos is None:
            return None
        gait = self.gait
        (px_min, px_max), (py_min, py_max) = self.config.effective_cop_bounds
        bounds = np.repeat(np.array([[px_max], [px_min], [py_max], [py_min]]), self.layout.horizon_steps, axis=1)
        liftoff = gait.step_start_time(gait.step_index(state.time)) + gait.double_support_fraction * gait.step_period
        in_double_support = (sched.sample_times < liftoff - 1e-9) & (sched.e_c > 0.0)
        offset = state.trailing_foot_pos[:2] - origin[:2]
        bounds[0, in_double_support] = max(px_max, offset[0] + px_max)
        bounds[1, in_double_support] = min(px_min, offset[0] + px_min)
        bounds[2, in_double_support] = max(py_max, offset[1] + py_max)
        bounds[3, in_double_support] = min(py_min, offset[1] + py_min)
        return bounds

    def _shifted_steps(self, state: NmpcState, step_ref: np.ndarray) -> np.ndarray:
        """Previous footsteps (rebased) shifted to the current step index; references where unknown."""
        nf = self.layout.num_future_steps
        if self._prev is None:
            return step_ref.copy()
        m = state.step_index - self._prev.step_index
        if m < 0 or m >= nf:
            return step_ref.copy()
        steps = step_ref.copy()
        steps[: nf - m] = self._prev.steps_world[m:] - state.support_foot_pos
        return steps

    def _warm_start(self, state: NmpcState, data: UpdateData) -> np.ndarray:
        lay = self.layout
        n = lay.horizon_steps
        x = np.zeros(lay.size)
        steps = data.warm_steps
        if self._prev is not None:
            shift = int(round((state.time - self._prev.time) / self.config.dt))
            shift = min(max(shift, 0), n)
            acc = self._prev.acc
            if shift:
                acc = np.concatenate([acc[:, shift:], np.repeat(acc[:, -1:], shift, axis=1)], axis=1)
            x[lay.all_acc] = acc.ravel()
            x[lay.slacks] = self._prev.slacks
        steps = steps.copy()
        steps[:, 2] = data.schedule.future_terrain
        x[lay.all_steps] = steps.T.ravel()
        return x

    def _assemble_constant_rows(self, data: UpdateData, x0: np.ndarray) -> None:
        """Rows that stay fixed during the SQP loop of this update (matrices copied once if constant)."""
        for fam, sl in zip(self.equalities, self._eq_slices):
            c, lo, _ = fam.rows(data, x0)
            if not (fam.constant_matrix and self._constant_rows_ready):
                self._a[sl] = c
            self._b[sl] = lo
        for fam, sl in zip(self.inequalities, self._in_slices):
            if fam.depends_on_iterate:
                continue
            c, lo, hi = fam.rows(data, x0)
            if not (fam.constant_matrix and self._constant_rows_ready):
                self._c[sl] = c
                self._scale_rows(sl)
            self._l[sl] = lo
            self._u[sl] = hi
        if not self._constant_rows_ready:
            a_d = self._a * self._var_scale
            norm = np.max(np.abs(a_d), axis=1) if self._n_eq else np.ones(0)
            norm[norm == 0.0] = 1.0
            self._a_inv_norm = 1.0 / norm
            self._a_scaled = a_d * self._a_inv_norm[:, None]
            self._constant_rows_ready = True

    def _scale_rows(self, sl: slice) -> None:
        """Scaled copy (C D, rows divided by their infinity norm) of the inequality rows ``sl``."""
        c_d = self._c[sl] * self._var_scale
        norm = np.max(np.abs(c_d), axis=1)
        norm[norm == 0.0] = 1.0
        self._c_inv_norm[sl] = 1.0 / norm
        self._c_scaled[sl] = c_d * self._c_inv_norm[sl, None]

    def _assemble_iterate_rows(self, data: UpdateData, x0: np.ndarray) -> None:
        for fam, sl in zip(self.inequalities, self._in_slices):
            if not fam.depends_on_iterate:
                continue
            c, lo, hi = fam.rows(data, x0)
            self._c[sl] = c
            self._l[sl] = lo
            self._u[sl] = hi
            self._scale_rows(sl)

    def step_problem(self, data: UpdateData, x0: np.ndarray, gradient: np.ndarray) -> QpProblem:
        """Scaled QP for the SQP step at iterate x0 (``gradient`` = H x0 + h of the cost).

        The unknown is Y with Delta X = D Y (Jacobi scaling, see ``__init__``); every row is divided by its
        infinity norm. :meth:`unscale` maps the QP solution back to Delta X. Call after the row assembly.
        """
        cx0 = self._c @ x0
        inv_c = self._c_inv_norm
        if self._n_eq:
            b_s = (self._b - self._a @ x0) * self._a_inv_norm
        else:
            b_s = self._b
        return QpProblem(
            H=self._hessian_scaled, g=gradient * self._var_scale, A=self._a_scaled, b=b_s, C=self._c_scaled,
            l=(self._l - cx0) * inv_c, u=(self._u - cx0) * inv_c, hessian_id=self._hessian_token,
        )

    def unscale(self, y: np.ndarray) -> np.ndarray:
        """Delta X from the solution Y of :meth:`step_problem`."""
        return self._var_scale * y

    def block_maxima(self, dx: np.ndarray) -> np.ndarray:
        """max |Delta X| of each of the 8 channel blocks of (12)."""
        return np.maximum.reduceat(np.abs(dx[: self._block_end]), self._block_starts)

    def _solve_checked(self, solver: QpSolver, problem: QpProblem) -> tuple[QpResult | None, float, str]:
        """Solve and verify the solution against every row: (result or None on failure, violation, status)."""
        result = solver.solve(problem)
        if not result.success:
            return None, math.inf, result.status
        viol = problem.max_violation(result.x)
        if viol > self.config.qp.feasibility_tolerance:
            return None, viol, f"{result.status}_violation_{viol:.1e}"
        return result, viol, result.status

    def termination_value(self, dx: np.ndarray) -> float:
        """(12): min over the free channel blocks of max |Delta X_block| ('max_block' config: max over them)."""
        per_block = self.block_maxima(dx)[self._free_mask]
        return float(per_block.max() if self.config.sqp_termination == "max_block" else per_block.min())

    def update(self, state: NmpcState) -> Plan:
        """Plan from the measured ``state``."""
        if not isinstance(state, NmpcState):
            raise ValueError(f"state must be an NmpcState, got {type(state).__name__}")
        t_start = _time.perf_counter()
        cfg = self.config
        data = self.build_data(state)
        self.last_data = data
        x = self._warm_start(state, data)
        x_fallback = x.copy()
        self._assemble_constant_rows(data, x)
        h_lin = sum(term.gradient(data) for term in self.cost_terms)
        statuses: list[str] = []
        qp_iters: list[int] = []
        eps_hist: list[float] = []
        max_viol = 0.0
        status = "max_iterations"
        n_ok = 0
        eps = math.inf
        delta_max = math.inf
        relaxed = False
        for _ in range(cfg.sqp_max_iterations):
            self._assemble_iterate_rows(data, x)
            problem = self.step_problem(data, x, self._hessian @ x + h_lin)
            result, viol, qp_status = self._solve_checked(self.solver, problem)
            if result is None and self.backup_solver is not None:
                result, viol, second = self._solve_checked(self.backup_solver, problem)
                qp_status = f"{qp_status}>{self.backup_solver.name}:{second}"
                self.backup_solves += int(result is not None)
            if result is None and self._relaxable_rows is not None:
                # After a large push the state bounds can be unreachable: the DCM offset (10) with footsteps
                # fixed (stepping off) or at their limits, the body angles when the measured rates are large.
                # Solve once more without those state rows (inputs, CoP and footstep limits stay) rather than
                # fall back to the previous plan.
                relaxed = replace(problem, l=problem.l.copy(), u=problem.u.copy())
                relaxed.l[self._relaxable_rows] = -_RELAXED_BOUND
                relaxed.u[self._relaxable_rows] = _RELAXED_BOUND
                result, viol, third = self._solve_checked(self.solver, relaxed)
                qp_status = f"{qp_status}>relaxed:{third}"
                relaxed = relaxed or result is not None
            statuses.append(qp_status)
            if result is None:
                status = "qp_failed_fallback" if n_ok == 0 else "qp_failed_partial"
                break
            qp_iters.append(result.iterations)
            max_viol = max(max_viol, viol)
            dx = self.unscale(result.x)
            x = x + dx
            n_ok += 1
            per_block = self.block_maxima(dx)[self._free_mask]
            delta_max = float(per_block.max())
            eps = delta_max if cfg.sqp_termination == "max_block" else float(per_block.min())
            eps_hist.append(eps)
            if eps <= cfg.sqp_epsilon:
                status = "solved"
                break
        if status == "qp_failed_fallback":
            x = x_fallback
        elif relaxed:
            status = f"{status}_relaxed"
        self.last_solution = x.copy()
        stats = PlanStats(
            iterations=n_ok, solve_time_s=0.0, epsilon=eps, status=status, qp_statuses=statuses,
            qp_iterations=qp_iters, max_violation=max_viol, epsilon_history=eps_hist, delta_max=delta_max,
        )
        plan = self._make_plan(state, data, x, stats)
        lay = self.layout
        self._prev = _Previous(
            time=state.time,
            step_index=state.step_index,
            acc=x[lay.all_acc].reshape(5, lay.horizon_steps).copy(),
            steps_world=plan.step_locations.copy(),
            slacks=x[lay.slacks].copy(),
        )
        stats.solve_time_s = _time.perf_counter() - t_start
        return plan

    def _make_plan(self, state: NmpcState, data: UpdateData, x: np.ndarray, stats: PlanStats) -> Plan:
        cfg = self.config
        lay = self.layout
        p = self.prediction
        n = lay.horizon_steps
        acc = x[lay.all_acc].reshape(5, n)
        pos = p.pps @ data.x_hat.T + p.ppu @ acc.T  # (Nh, 5)
        vel = p.pvs @ data.x_hat.T + p.pvu @ acc.T
        origin = data.origin
        steps_rel = x[lay.all_steps].reshape(3, lay.num_future_steps).T
        sched = data.schedule
        support_rel = sched.E_c @ steps_rel  # e_c * 0 for the current foot (origin)
        com_pos = pos[:, :3] + origin
        com_acc = acc[:3].T.copy()
        theta_acc = acc[3:].T.copy()
        support = support_rel + origin
        cop = ipf_cop(
            com_pos, com_acc, theta_acc, support[:, 2],
            mass=cfg.mass, inertia_x=cfg.inertia_x, inertia_y=cfg.inertia_y, gravity=cfg.gravity,
        )
        in_horizon = sched.step_end_in_horizon
        if in_horizon:
            state_row, input_row = p.dcm_rows_at(sched.time_remaining, data.omega0)
            final_dcm = data.x_hat[:2] @ state_row + acc[:2] @ input_row - steps_rel[0, :2]
        else:
            final_dcm = np.zeros(2)
        com_ref = data.refs[:3].T + origin
        return Plan(
            time=state.time,
            dt=cfg.dt,
            times=sched.sample_times.copy(),
            com_pos0=state.com_pos.copy(),
            com_vel0=state.com_vel.copy(),
            theta0=state.theta.copy(),
            theta_rate0=state.theta_rate.copy(),
            com_pos=com_pos,
            com_vel=vel[:, :3].copy(),
            com_acc=com_acc,
            theta=pos[:, 3:].copy(),
            theta_rate=vel[:, 3:].copy(),
            theta_acc=theta_acc,
            cop=cop,
            support_location=support,
            step_locations=steps_rel + origin,
            step_locations_ref=data.step_ref + origin,
            com_ref=com_ref,
            slacks=x[lay.slacks].copy(),
            final_dcm_offset=final_dcm,
            dcm_bounds=data.dcm_bounds.copy(),
            final_dcm_in_horizon=bool(in_horizon),
            step_index=state.step_index,
            support_side=state.support_side,
            stats=stats,
        )
