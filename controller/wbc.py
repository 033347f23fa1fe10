"""Whole-body inverse-dynamics QP (assembly; the solver is a :class:`~controller.qp_workspace.QpWorkspace`).

Decision variables x = [v_dot (nv); f_hat (n_f)], f = m g f_hat: per finite foot the 4 sole-corner
normal forces plus the tangential force and yaw moment, per point foot one 3-D force (see
:mod:`controller.constraints.layout`), always present (fixed dimension: the solver's workspace and the
stacked rows are allocated once).

    minimise    sum_tasks w ||A v_dot - b||^2 + f_hat^T W_f f_hat
    subject to  M_u v_dot + h_u = J_c,u^T f                        (floating base, 6)
                J_k v_dot + J_k_dot v = -K_d J_k v   (stance k)      (contacts)
                l_load <= f_z,i <= u_load, |f_t| <= mu F_z           (unilateral, CoP, friction)
                -tau_max <= M_a v_dot + h_a - J_c,a^T f <= tau_max   (torque limits)

The tasks come from :func:`~controller.tasks.build_tasks` and are assembled by one
:class:`~controller.tasks.TaskStack`; each constraint writes its rows into its block of the preallocated
A, b, C, l, u; the torque limits come last in C, and the solver may defer them (solve without them, then
check them). The torques follow from the actuated rows. A failed solve returns the previous torques,
decayed and joint-damped, with status :attr:`WbcStatus.FALLBACK` and the reason in
``WbcOutput.failure_reason``; the torques are never NaN.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from controller.config import WbcConfig
from controller.constraints import (
    ConstraintState,
    ContactAcceleration,
    ContactLayout,
    ContactWrenchMap,
    CopSupportConstraint,
    EqualityConstraint,
    FloatingBaseDynamics,
    FrictionPyramid,
    InequalityConstraint,
    TorqueLimits,
)
from controller.jit import all_finite, kernel
from controller.qp_workspace import QpResult, QpWorkspace, make_workspace
from controller.reference import ALL_AXES
from controller.robot_model import RobotModel
from controller.tasks import (
    AccelerationRegularisation,
    ForceRegularisation,
    TaskStack,
    build_tasks,
)


class WbcStatus(str, Enum):
    """Outcome of a controller tick."""

    SOLVED = "solved"
    """The QP was solved."""
    FALLBACK = "fallback"
    """No solution: damped previous torques (the reason is in ``WbcOutput.failure_reason``)."""


STATUS_SOLVED = WbcStatus.SOLVED
"""Alias of :attr:`WbcStatus.SOLVED`."""


@dataclass(slots=True)
class WbcCommand:
    """Low-level per-tick targets of the QP (world frame, SI).

    Attributes:
        com_position, com_velocity, com_acceleration: CoM target [m, m/s, m/s^2].
        body_rpy, body_rpy_rate, body_rpy_acceleration: upper-body orientation target [rad, rad/s, rad/s^2].
        in_contact: per foot, stance constraint active.
        loads: per foot normal-force share in [0, 1].
        sole_positions, sole_velocities, sole_accelerations: (2, 3) sole targets (used for swing feet) [m, m/s, m/s^2].
        sole_rotations: (2, 3, 3) sole orientation targets.
        angular_momentum_rate: feed-forward centroidal angular momentum rate [N m].
        swing_weight_scale: per foot multiplier of the swing-task weights (lift-off blending) [-].
        angular_momentum: planned centroidal angular momentum about the CoM [N m s] (None: none planned).
        angular_momentum_axes: the axes of ``angular_momentum`` the angular-momentum task tracks this tick.
    """

    com_position: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    body_rpy: np.ndarray
    body_rpy_rate: np.ndarray
    body_rpy_acceleration: np.ndarray
    in_contact: tuple[bool, bool]
    loads: np.ndarray
    sole_positions: np.ndarray
    sole_velocities: np.ndarray
    sole_accelerations: np.ndarray
    sole_rotations: np.ndarray
    angular_momentum_rate: np.ndarray
    swing_weight_scale: tuple[float, float] = (1.0, 1.0)
    angular_momentum: np.ndarray | None = None
    angular_momentum_axes: tuple[bool, bool, bool] = ALL_AXES


@dataclass(slots=True)
class WbcOutput:
    """Result of one controller tick.

    Attributes:
        tau: actuated joint torques, Pinocchio order (nv - 6,) [N m].
        status: :class:`WbcStatus` of the tick.
        v_dot: generalized accelerations of the QP (zeros on fallback).
        foot_forces: (2, 3) total world force per foot from the QP [N].
        foot_wrenches: (2, 4) per foot [f_x, f_y, f_z, tau_z] at the sole [N, N m].
        force_variables: the normalised contact variables f_hat of the QP (f = m g f_hat).
        iterations: solver iterations (retries included).
        solve_time_s: wall time of the QP update + solve (retries included) [s].
        build_time_s: wall time of the QP assembly (targets, tasks, constraints) [s].
        failure_reason: why the tick fell back, e.g. ``"solver status primal_infeasible (daqp exit flag -1)"``,
            ``"non-finite state"`` ("" when solved).
    """

    tau: np.ndarray
    status: WbcStatus
    v_dot: np.ndarray
    foot_forces: np.ndarray
    foot_wrenches: np.ndarray
    force_variables: np.ndarray
    iterations: int
    solve_time_s: float
    build_time_s: float = 0.0
    failure_reason: str = ""

    @property
    def ok(self) -> bool:
        """The torques come from a solved QP."""
        return self.status is not WbcStatus.FALLBACK

    @property
    def status_text(self) -> str:
        """The status as one line for logs: ``"solved"`` or ``"fallback: <reason>"``."""
        if self.status is WbcStatus.FALLBACK:
            return f"{self.status.value}: {self.failure_reason}"
        return self.status.value


_RowBlock = tuple[EqualityConstraint | InequalityConstraint, tuple[np.ndarray, ...]]


def _stack_constraints(
    constraints: Sequence[EqualityConstraint] | Sequence[InequalityConstraint], n: int, n_vectors: int
) -> tuple[np.ndarray, list[np.ndarray], list[_RowBlock], list[slice]]:
    """Preallocate the stacked rows (matrix and ``n_vectors`` right-hand sides or bounds) of ``constraints``,
    write their constant parts; return the arrays, per constraint its views, and its rows."""
    rows = sum(con.n_rows for con in constraints)
    matrix = np.zeros((rows, n))
    vectors = [np.zeros(rows) for _ in range(n_vectors)]
    blocks: list[_RowBlock] = []
    slices: list[slice] = []
    row = 0
    for con in constraints:
        block = slice(row, row + con.n_rows)
        views = (matrix[block], *(vector[block] for vector in vectors))
        con.write_constant(*views)
        blocks.append((con, views))
        slices.append(block)
        row += con.n_rows
    return matrix, vectors, blocks, slices


class WholeBodyController:
    """Assembles the tasks and constraints and solves the QP with one reused workspace.

    Args:
        robot: robot model (updated by :meth:`step`).
        config: controller configuration.
        point_feet: one 3-D force per foot at the sole site instead of 4 corner forces.
        qp: the QP workspace (default: the one of ``config.solver.backend``,
            :func:`~controller.qp_workspace.make_workspace`); tests inject failing ones.
    """

    def __init__(self, robot: RobotModel, config: WbcConfig = WbcConfig(), point_feet: bool = False,
                 qp: QpWorkspace | None = None) -> None:
        self.robot = robot
        self.config = config
        self.point_feet = point_feet
        w, contact = config.weights, config.contact
        self.layout = layout = ContactLayout(robot.nv, 1 if point_feet else 4, robot.mass * robot.gravity)
        # objective
        self.tasks = build_tasks(config, robot, point_feet)
        self.task_stack = TaskStack(self.tasks, robot.nv)
        self.acc_reg = AccelerationRegularisation(robot.nv, w.acceleration_regularisation)
        self.force_reg = ForceRegularisation(w.force_regularisation, w.leaving_foot_force, layout.forces_per_foot)
        self.pelvis_id = robot.frame_id(config.pelvis_frame)
        self.torso_id = robot.frame_id(config.torso_frame) if config.torso_frame else None
        self.extra_frames = tuple(dict.fromkeys(fid for task in self.tasks for fid in task.frames))
        # constraints: equalities [floating base; contacts], inequalities [CoP; friction; torques]
        self.dynamics = FloatingBaseDynamics(layout)
        self.contacts = ContactAcceleration(layout, config.gains.contact_damping)
        self.torque_limits = TorqueLimits(layout, robot.torque_limits * config.torque_limit_margin)
        self.cop = CopSupportConstraint(layout, contact.max_normal_force_factor, contact.min_normal_force)
        self.friction = FrictionPyramid(layout, contact.friction_coefficient, contact.torsional_friction_radius)
        self.wrench_map = ContactWrenchMap(robot, layout, contact.cop_margin)
        self.qp: QpWorkspace = qp if qp is not None else make_workspace(config.solver)
        self._allocate_qp()
        self.previous_tau = np.zeros(robot.na)
        self.failures = 0

    def _allocate_qp(self) -> None:
        """Allocate H, g, A, b, C, l, u and the constraint inputs once; write the constant parts."""
        nv, n = self.robot.nv, self.layout.n
        self._h = np.zeros((n, n))
        h_diagonal = self._h.reshape(-1)[:: n + 1]  # writable view of diag(H)
        self._h_vv, self._h_diagonal_v, self._h_diagonal_f = self._h[:nv, :nv], h_diagonal[:nv], h_diagonal[nv:]
        self._g = np.zeros(n)
        self._g_v = self._g[:nv]
        self._a, (self._b,), self._eq_blocks, _ = _stack_constraints([self.dynamics, self.contacts], n, 1)
        # the torque limits last: the solver may defer them (QpWorkspace.solve's ``deferred``)
        self._c, (self._l, self._u), self._in_blocks, (_, _, rows_tau) = _stack_constraints(
            [self.cop, self.friction, self.torque_limits], n, 2)
        self._torque_rows = self._c[rows_tau]  # tau = C_tau x + h_a
        self._support_loads = np.zeros(2)
        self._zero = np.zeros(n, dtype=bool)  # the force variables of an unloaded foot, held at zero by its rows
        self._unloaded = (False, False)
        jc_t = np.zeros((nv, self.layout.n_forces))
        robot = self.robot
        self._state = ConstraintState(robot, robot.mass_matrix, robot.bias_forces, jc_t, (True, True),
                                      self._support_loads)

    # ------------------------------------------------------------------ assembly
    def _assemble(self, cmd: WbcCommand) -> None:
        robot = self.robot
        for task in self.tasks:
            task.apply_command(cmd)
        self.task_stack.write_objective(robot, self._h_vv, self._g_v)
        self.acc_reg.add_to_hessian_diagonal(self._h_diagonal_v)
        self.force_reg.set_loads(cmd.loads)
        self.force_reg.write_hessian_diagonal(self._h_diagonal_f)
        state = self._state
        self.wrench_map.compute(robot, out=state.jc_t)
        state.mass_matrix, state.bias_forces = robot.mass_matrix, robot.bias_forces
        state.in_contact = cmd.in_contact
        # the normal-force bounds of a foot not in contact are zero whatever its load
        loads = self._support_loads
        loads[0] = cmd.loads[0] if cmd.in_contact[0] else 0.0
        loads[1] = cmd.loads[1] if cmd.in_contact[1] else 0.0
        unloaded = (loads[0] == 0.0, loads[1] == 0.0)
        if unloaded != self._unloaded:
            # zero normal bounds hold the foot's corner normals at zero, and through its friction rows its
            # tangential forces and yaw moment: the solver may leave them out (QpWorkspace.solve's ``zero``)
            self._unloaded = unloaded
            for foot in range(2):
                self._zero[self.layout.force_slice(foot)] = unloaded[foot]
        for con, views in self._eq_blocks:
            con.write(state, *views)
        for con, views in self._in_blocks:
            con.write(state, *views)

    def _solve(self) -> tuple[QpResult, int, float]:
        """Solve the assembled QP, retrying cold after a failed warm start; returns (last result, total
        iterations, total solve time [s])."""
        qp, solver = self.qp, self.config.solver
        zero = self._zero if self._unloaded[0] or self._unloaded[1] else None
        # the torque limits are seldom active: the solver may solve without them first, then check them
        result = qp.solve(self._h, self._g, self._a, self._b, self._c, self._l, self._u, zero,
                          self.torque_limits.n_rows)
        iterations, solve_time = result.iterations, result.solve_time_s
        if not result.solved and solver.warm_start:
            # a warm start across a contact change can trip the solver (ProxQP's infeasibility test): retry cold
            result = qp.solve_cold()
            iterations, solve_time = iterations + result.iterations, solve_time + result.solve_time_s
        return result, iterations, solve_time

    # ------------------------------------------------------------------ tick
    def step(self, q: np.ndarray, v: np.ndarray, cmd: WbcCommand, update_model: bool = True) -> WbcOutput:
        """One controller tick: update the model, build and solve the QP, return torques.

        Args:
            q, v: state in Pinocchio conventions.
            cmd: targets of this tick.
            update_model: run ``robot.update(q, v)`` first (False when the caller already did).
        """
        robot = self.robot
        if not (all_finite(q) and all_finite(v)):
            return self._fallback(v, "non-finite state")
        if update_model:
            robot.update(q, v, self.extra_frames)
        t_build = time.perf_counter()
        self._assemble(cmd)
        build_time = time.perf_counter() - t_build
        # a non-finite task Jacobian also makes g non-finite (g = -J^T b), and non-finite loads the CoP bounds
        if not (all_finite(self._g) and all_finite(self._b) and all_finite(self._l)):
            return self._fallback(v, "non-finite QP data", build_time=build_time)
        result, iterations, solve_time = self._solve()
        x = result.x
        if not result.solved or not all_finite(x):
            return self._fallback(v, f"solver status {result.status.value} ({result.detail})", iterations, solve_time,
                                  build_time)
        v_dot = x[: robot.nv].copy()
        f_hat = x[robot.nv :]
        tau = self._torque_rows.dot(x)  # M_a v_dot - J_c,a^T f_hat (the @ operator's bits)
        _add_bias_and_clamp(tau, robot.bias_forces, robot.torque_limits)  # + h_a, within the limits
        self.previous_tau = tau
        wrenches = self.layout.foot_wrenches(f_hat)
        return WbcOutput(tau.copy(), WbcStatus.SOLVED, v_dot, wrenches[:, :3].copy(), wrenches, f_hat.copy(), iterations,
                         solve_time, build_time)

    def _fallback(self, v: np.ndarray, reason: str, iterations: int = 0, solve_time: float = 0.0,
                  build_time: float = 0.0) -> WbcOutput:
        """Safe output on failure: previous torques, decayed, plus joint damping; never NaN."""
        self.failures += 1
        s = self.config.solver
        joint_v = np.nan_to_num(v[6:], nan=0.0, posinf=0.0, neginf=0.0)
        tau = s.fallback_torque_decay * self.previous_tau - s.fallback_joint_damping * joint_v
        tau = np.clip(np.nan_to_num(tau), -self.robot.torque_limits, self.robot.torque_limits)
        self.previous_tau = tau
        return WbcOutput(tau, WbcStatus.FALLBACK, np.zeros(self.robot.nv), np.zeros((2, 3)), np.zeros((2, 4)),
                         np.zeros(self.layout.n_forces), iterations, solve_time, build_time, reason)


@kernel
def _add_bias_and_clamp(tau: np.ndarray, bias_forces: np.ndarray, limits: np.ndarray) -> None:  # pragma: no cover
    """``tau += bias_forces[6:]`` (the actuated joints' h), then clamped to ``[-limits, limits]`` as
    ``np.maximum(np.minimum(tau, limits), -limits)`` does, a NaN of either side propagated."""
    offset = bias_forces.shape[0] - tau.shape[0]
    for j in range(tau.shape[0]):
        value = tau[j] + bias_forces[offset + j]
        high = limits[j]
        if value > high or math.isnan(high):  # NaN semantics of np.minimum
            value = high
        low = -high
        if value < low or math.isnan(low):  # NaN semantics of np.maximum
            value = low
        tau[j] = value
