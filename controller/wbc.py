"""Whole-body inverse-dynamics QP (assembly + ProxQP).

Decision variables x = [v_dot (nv); f_hat (n_f)], f = m g f_hat: per finite foot the 4 sole-corner
normal forces plus the tangential force and yaw moment, per point foot one 3-D force (see
:mod:`controller.constraints.layout`), always present (fixed dimension, so the single dense ProxQP
object is initialised once and only updated afterwards).

    minimise    sum_tasks w ||A v_dot - b||^2 + f_hat^T W_f f_hat
    subject to  M_u v_dot + h_u = J_c,u^T f                        (floating base, 6)
                J_k v_dot + J_k_dot v = -K_d J_k v   (stance k)      (contacts)
                l_load <= f_z,i <= u_load, |f_t| <= mu F_z           (unilateral, CoP, friction)
                -tau_max <= M_a v_dot + h_a - J_c,a^T f <= tau_max   (torque limits)

The torques follow from the actuated rows. A failed solve returns the previous torques, decayed
and joint-damped, with the failure in ``WbcOutput.status``; the torques are never NaN.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import proxsuite

from controller.config import GRAVITY, WbcConfig
from controller.constraints import (
    ContactAcceleration,
    ContactLayout,
    ContactWrenchMap,
    CopSupportConstraint,
    FloatingBaseDynamics,
    FrictionPyramid,
    TorqueLimits,
    write_equations_of_motion,
)
from controller.robot_model import RobotModel
from controller.tasks import (
    AccelerationRegularisation,
    AngularMomentumDamping,
    BodyOrientationTask,
    CoMTask,
    ForceRegularisation,
    PostureTask,
    SolePoseTask,
    Task,
)

STATUS_SOLVED = "solved"
"""Status of a tick whose QP was solved."""
STATUS_SOLVED_WITHOUT_FRICTION = "solved_without_friction"
"""Status of a tick solved by the retry without friction rows (``SolverConfig.relax_friction_on_infeasibility``)."""
_PROXQP_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
_PROXQP_PRIMAL_INFEASIBLE = proxsuite.proxqp.QPSolverOutput.PROXQP_PRIMAL_INFEASIBLE
_INF = 1.0e20
"""ProxQP's representation of an absent bound."""


@dataclass(frozen=True)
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


@dataclass(frozen=True)
class WbcOutput:
    """Result of one controller tick.

    Attributes:
        tau: actuated joint torques, Pinocchio order (nv - 6,) [N m].
        status: ``"solved"`` or ``"fallback: <reason>"``.
        v_dot: generalized accelerations of the QP (zeros on fallback).
        foot_forces: (2, 3) total world force per foot from the QP [N].
        foot_wrenches: (2, 4) per foot [f_x, f_y, f_z, tau_z] at the sole [N, N m].
        force_variables: the normalised contact variables f_hat of the QP (f = m g f_hat).
        iterations: ProxQP iterations.
        solve_time_s: wall time of the ProxQP update + solve [s].
        build_time_s: wall time of the QP assembly (targets, tasks, constraints) [s].
    """

    tau: np.ndarray
    status: str
    v_dot: np.ndarray
    foot_forces: np.ndarray
    foot_wrenches: np.ndarray
    force_variables: np.ndarray
    iterations: int
    solve_time_s: float
    build_time_s: float = 0.0

    @property
    def ok(self) -> bool:
        """The torques come from a solved QP (possibly the retry without friction rows)."""
        return self.status in (STATUS_SOLVED, STATUS_SOLVED_WITHOUT_FRICTION)


class WholeBodyController:
    """Assembles the tasks and constraints and solves the QP with one reused ProxQP object.

    Args:
        robot: robot model (updated by :meth:`step`).
        config: controller configuration.
        point_feet: one 3-D force per foot at the sole site instead of 4 corner forces.
    """

    def __init__(self, robot: RobotModel, config: WbcConfig = WbcConfig(), point_feet: bool = False) -> None:
        self.robot = robot
        self.config = config
        w, gains, contact = config.weights, config.gains, config.contact
        self.layout = ContactLayout(robot.nv, 1 if point_feet else 4, robot.mass * GRAVITY)
        n = self.layout.n
        # tasks
        self.pelvis_id = robot.frame_id(config.pelvis_frame)
        self.torso_id = robot.frame_id(config.torso_frame) if config.torso_frame else None
        self.extra_frames = (self.pelvis_id,) + ((self.torso_id,) if self.torso_id is not None else ())
        self.com_task = CoMTask(w.com, gains.com)
        self.pelvis_task = BodyOrientationTask(self.pelvis_id, w.pelvis_orientation, gains.pelvis_orientation)
        self.torso_task = (
            BodyOrientationTask(self.torso_id, w.torso_orientation, gains.torso_orientation)
            if self.torso_id is not None
            else None
        )
        self.sole_tasks = [
            SolePoseTask(k, w.swing_foot_position, w.swing_foot_orientation, gains.swing_foot_position,
                         gains.swing_foot_orientation)
            for k in range(2)
        ]
        joint_weights = None
        if w.leg_posture is not None:
            is_leg = [any(key in name for key in config.leg_joint_keywords) for name in robot.actuated_joint_names]
            joint_weights = np.where(is_leg, w.leg_posture, w.posture)
        self.posture_task = PostureTask(robot.nv, robot.q_reference, w.posture, gains.posture, joint_weights)
        self.momentum_task = AngularMomentumDamping(w.angular_momentum, gains.angular_momentum_damping)
        self.acc_reg = AccelerationRegularisation(robot.nv, w.acceleration_regularisation)
        self.force_reg = ForceRegularisation(w.force_regularisation, w.leaving_foot_force)
        self.tasks: list[Task] = [self.com_task, self.pelvis_task]
        if self.torso_task is not None:
            self.tasks.append(self.torso_task)
        self.tasks += [*self.sole_tasks, self.posture_task, self.momentum_task]
        # constraints
        self.dynamics = FloatingBaseDynamics(self.layout)
        self.contacts = ContactAcceleration(self.layout, gains.contact_damping)
        self.friction = FrictionPyramid(self.layout, contact.friction_coefficient, contact.torsional_friction_radius)
        self.cop = CopSupportConstraint(self.layout, contact.max_normal_force_factor, contact.min_normal_force)
        self.torque_limits = TorqueLimits(self.layout, robot.torque_limits * config.torque_limit_margin)
        self.n_eq = self.dynamics.n_rows + self.contacts.n_rows
        self.n_in = self.torque_limits.n_rows + self.cop.n_rows + self.friction.n_rows
        self.wrench_map = ContactWrenchMap(robot, self.layout, contact.cop_margin)
        self._allocate_qp()
        self.qp = proxsuite.proxqp.dense.QP(n, self.n_eq, self.n_in)
        s = self.qp.settings
        s.eps_abs = config.solver.eps_abs
        s.eps_rel = 0.0
        s.max_iter = config.solver.max_iter
        s.verbose = False
        self._warm = config.solver.warm_start
        self._warm_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self._cold_guess = proxsuite.proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
        s.initial_guess = self._warm_guess if self._warm else self._cold_guess
        self._initialised = False
        self.previous_tau = np.zeros(robot.na)
        self.failures = 0

    # ------------------------------------------------------------------ preallocated QP data
    def _allocate_qp(self) -> None:
        """Allocate H, g, A, b, C, l, u once and write their constant parts.

        A = [floating base; contacts] and C = [torques; CoP; friction]. The floating-base and torque rows
        come from one block [M, -J_c^T] built once per tick; the friction rows and the CoP matrix are
        constant and written here. The tasks' weighted rows are stacked in one matrix J (rows sqrt(W) A)
        and one vector (sqrt(W) b), so H_vv = J^T J + reg and g_v = -J^T b are one product each. The
        tasks' per-row PD gains are read here (gains are fixed after construction; weights may change).
        """
        nv, n = self.robot.nv, self.layout.n
        self._h = np.zeros((n, n))
        self._h_diagonal = self._h.reshape(-1)[:: n + 1]  # writable view of diag(H)
        self._g = np.zeros(n)
        nd = self.dynamics.n_rows
        self._a = np.zeros((self.n_eq, n))
        self._c = np.zeros((self.n_in, n))
        self._eom = np.zeros((nv, n))  # [M, -J_c^T]: floating-base rows, then torque rows
        self._torque_rows = self._eom[nd:]
        self._contact_rows = self._a[nd:, :nv]
        self._b = np.zeros(self.n_eq)
        self._b_dynamics, self._b_contact = self._b[:nd], self._b[nd:]
        self._l = np.zeros(self.n_in)
        self._u = np.zeros(self.n_in)
        i0 = self.torque_limits.n_rows
        i1 = i0 + self.cop.n_rows
        self._rows_tau = slice(0, i0)
        self._rows_cop = slice(i0, i1)
        self._rows_fric = slice(i1, self.n_in)
        fc, fl, fu = self.friction.rows()
        self._c[self._rows_fric], self._l[self._rows_fric], self._u[self._rows_fric] = fc, fl, fu
        self._c[self._rows_cop] = self.cop.matrix
        self._l_tau, self._u_tau = self._l[self._rows_tau], self._u[self._rows_tau]
        self._l_cop, self._u_cop = self._l[self._rows_cop], self._u[self._rows_cop]
        self._jc_t = np.zeros((nv, self.layout.n_forces))
        # stacked task rows: weighted Jacobians sqrt(W) A, and the terms of the PD targets
        # b = ff + kp e + kd (v_ref - A v) - drift with their per-row gains and scales sqrt(W)
        rows = sum(t.dim for t in self.tasks)
        self._task_rows = rows
        self._stack_a = np.zeros((rows, nv))
        self._stack_b = np.zeros(rows)
        self._feedforward, self._error, self._velocity_reference, self._drift = (np.zeros(rows) for _ in range(4))
        self._row_scales = np.zeros(rows)
        self._row_kp = np.zeros(rows)
        self._row_kd = np.zeros(rows)
        self._b_work = (np.zeros(rows), np.zeros(rows))
        self._task_blocks: list[tuple[Task, slice, np.ndarray, tuple[np.ndarray, ...]]] = []
        row = 0
        for task in self.tasks:
            block = slice(row, row + task.dim)
            self._row_kp[block], self._row_kd[block] = task.row_gains()
            terms = (self._feedforward[block], self._error[block], self._velocity_reference[block], self._drift[block])
            self._task_blocks.append((task, block, self._stack_a[block], terms))
            row += task.dim
        self._written_scales: list[np.ndarray | None] = [None] * len(self.tasks)
        self._zeroed = [False] * len(self.tasks)
        self._acc_reg_diagonal = np.full(nv, self.acc_reg.weight)
        self._force_diagonal: np.ndarray | None = None

    # ------------------------------------------------------------------ assembly
    def _set_targets(self, cmd: WbcCommand) -> None:
        self.com_task.set_target(cmd.com_position, cmd.com_velocity, cmd.com_acceleration)
        if self.config.body_rotation == "torso" and self.torso_task is not None:
            # The upper body (torso, through the waist) realises the body angles; the pelvis stays level.
            self.torso_task.set_rpy_target(cmd.body_rpy, cmd.body_rpy_rate, cmd.body_rpy_acceleration)
            level = np.array([0.0, 0.0, cmd.body_rpy[2]])
            self.pelvis_task.set_rpy_target(level, np.array([0.0, 0.0, cmd.body_rpy_rate[2]]),
                                            np.array([0.0, 0.0, cmd.body_rpy_acceleration[2]]))
        else:
            self.pelvis_task.set_rpy_target(cmd.body_rpy, cmd.body_rpy_rate, cmd.body_rpy_acceleration)
            if self.torso_task is not None:
                self.torso_task.set_target(self.pelvis_task.rotation, self.pelvis_task.angular_velocity,
                                           self.pelvis_task.angular_acceleration)
        w = self.config.weights
        for k, task in enumerate(self.sole_tasks):
            task.set_target(cmd.sole_positions[k], cmd.sole_velocities[k], cmd.sole_accelerations[k],
                            cmd.sole_rotations[k])
            if not cmd.in_contact[k]:
                task.active = True
                scale = cmd.swing_weight_scale[k]
                task.set_weights(w.swing_foot_position * scale, w.swing_foot_orientation * scale)
            elif self.layout.point_feet:
                # a point foot can rotate about its contact: keep the stance sole's orientation
                task.active = True
                task.set_weights(0.0, w.swing_foot_orientation)
            else:
                task.active = False
        self.momentum_task.set_target(cmd.angular_momentum_rate)

    def _assemble(self, cmd: WbcCommand) -> None:
        robot, nv = self.robot, self.robot.nv
        # tasks: weighted Jacobian rows and PD terms into the stacks (an inactive task has zero rows)
        for i, (task, block, a_out, terms) in enumerate(self._task_blocks):
            if not task.is_active():
                if not self._zeroed[i]:
                    a_out[:] = 0.0
                    self._row_scales[block] = 0.0
                    self._zeroed[i] = True
                    self._written_scales[i] = None
                continue
            self._zeroed[i] = False
            scales = task.row_scales()  # the same array while the weights do not change
            if scales is not self._written_scales[i]:
                self._row_scales[block] = scales
                self._written_scales[i] = scales
                if task.constant_jacobian:
                    task.write_weighted_jacobian(robot, a_out)
            if not task.constant_jacobian:
                task.write_weighted_jacobian(robot, a_out)
            task.write_pd_terms(robot, *terms)
        # sqrt(W) b = sqrt(W) (ff - drift + kp e + kd v_ref) - kd (sqrt(W) A) v, for all rows at once
        b, work = self._b_work
        np.subtract(self._feedforward, self._drift, out=b)
        np.multiply(self._row_kp, self._error, out=work)
        b += work
        np.multiply(self._row_kd, self._velocity_reference, out=work)
        b += work
        b *= self._row_scales
        np.matmul(self._stack_a, robot.v, out=work)
        work *= self._row_kd
        np.subtract(b, work, out=self._stack_b)
        # H_vv = J^T J + reg and g_v = -J^T b
        h_vv, g_v = self._h[:nv, :nv], self._g[:nv]
        np.matmul(self._stack_a.T, self._stack_a, out=h_vv)
        self._h_diagonal[:nv] += self._acc_reg_diagonal
        np.matmul(self._stack_b, self._stack_a, out=g_v)
        np.negative(g_v, out=g_v)
        force_diagonal = self.force_reg.diagonal(cmd.loads, self.layout.forces_per_foot)
        if force_diagonal is not self._force_diagonal:
            self._h_diagonal[nv:] = force_diagonal
            self._force_diagonal = force_diagonal
        # constraints
        self.wrench_map.compute(robot, out=self._jc_t)
        bias = robot.bias_forces
        write_equations_of_motion(robot.mass_matrix, self._jc_t, self._eom)
        nd = self.dynamics.n_rows
        self._a[:nd] = self._eom[:nd]
        self._c[self._rows_tau] = self._torque_rows
        self.dynamics.write_rhs(bias, self._b_dynamics)
        self.torque_limits.write_bounds(bias, self._l_tau, self._u_tau)
        self.contacts.write_rows(robot, cmd.in_contact, self._contact_rows, self._b_contact)
        loads = cmd.loads
        if not (cmd.in_contact[0] and cmd.in_contact[1]):
            loads = (loads[0] if cmd.in_contact[0] else 0.0, loads[1] if cmd.in_contact[1] else 0.0)
        self.cop.write_bounds(np.asarray(loads, dtype=float), self._l_cop, self._u_cop)

    # ------------------------------------------------------------------ tick
    def step(
        self, q: np.ndarray, v: np.ndarray, cmd: WbcCommand, force_failure: bool = False, update_model: bool = True
    ) -> WbcOutput:
        """One controller tick: update the model, build and solve the QP, return torques.

        Args:
            q, v: state in Pinocchio conventions.
            cmd: targets of this tick.
            force_failure: treat this tick's QP as failed (for testing the fallback path).
            update_model: run ``robot.update(q, v)`` first (False when the caller already did).
        """
        robot = self.robot
        lp = self.layout
        if not math.isfinite(float(q.sum() + v.sum())):
            return self._fallback(v, "non-finite state")
        if update_model:
            robot.update(q, v, self.extra_frames)
        t_build = time.perf_counter()
        self._set_targets(cmd)
        self._assemble(cmd)
        build_time = time.perf_counter() - t_build
        # a non-finite task Jacobian also makes g non-finite (g = -J^T b), and non-finite loads the CoP bounds
        if not math.isfinite(float(self._g.sum() + self._b.sum() + self._l.sum())):
            return self._fallback(v, "non-finite QP data")
        t0 = time.perf_counter()
        if not self._initialised:
            self.qp.init(self._h, self._g, self._a, self._b, self._c, self._l, self._u)
            self._initialised = True
        else:
            self.qp.update(self._h, self._g, self._a, self._b, self._c, self._l, self._u)
        self.qp.solve()
        res = self.qp.results
        status = res.info.status
        iterations = int(res.info.iter)
        if status != _PROXQP_SOLVED and self._warm:
            # a warm start across a contact change can trip ProxQP's infeasibility test: retry cold
            self.qp.settings.initial_guess = self._cold_guess
            self.qp.solve()
            self.qp.settings.initial_guess = self._warm_guess
            res = self.qp.results
            status = res.info.status
            iterations += int(res.info.iter)
        relaxed = False
        if status == _PROXQP_PRIMAL_INFEASIBLE and self.config.solver.relax_friction_on_infeasibility:
            # Kinematically forced contact accelerations (a straight trailing leg at touch-down) can ask for
            # forces outside the friction pyramids: solve once more without them, then clip to the torque limits.
            saved_l, saved_u = self._l[self._rows_fric].copy(), self._u[self._rows_fric].copy()
            self._l[self._rows_fric], self._u[self._rows_fric] = -_INF, _INF
            self.qp.settings.initial_guess = self._cold_guess
            self.qp.update(l=self._l, u=self._u)
            self.qp.solve()
            self.qp.settings.initial_guess = self._warm_guess if self._warm else self._cold_guess
            self._l[self._rows_fric], self._u[self._rows_fric] = saved_l, saved_u
            res = self.qp.results
            status = res.info.status
            iterations += int(res.info.iter)
            relaxed = True
        solve_time = time.perf_counter() - t0
        x = res.x
        if force_failure:
            return self._fallback(v, "forced failure", iterations, solve_time)
        if status != _PROXQP_SOLVED or not math.isfinite(float(x.sum())):
            return self._fallback(v, f"solver status {status.name}", iterations, solve_time)
        v_dot = x[: robot.nv].copy()
        f_hat = x[robot.nv :]
        tau = self._torque_rows @ x  # M_a v_dot - J_c,a^T f_hat
        tau += robot.bias_forces[6:]
        limit = robot.torque_limits
        np.minimum(tau, limit, out=tau)
        np.maximum(tau, -limit, out=tau)
        self.previous_tau = tau
        wrenches = lp.foot_wrenches(f_hat)
        status_text = STATUS_SOLVED_WITHOUT_FRICTION if relaxed else STATUS_SOLVED
        return WbcOutput(tau.copy(), status_text, v_dot, wrenches[:, :3].copy(), wrenches, f_hat.copy(),
                         iterations, solve_time, build_time)

    def _fallback(self, v: np.ndarray, reason: str, iterations: int = 0, solve_time: float = 0.0) -> WbcOutput:
        """Safe output on failure: previous torques, decayed, plus joint damping; never NaN."""
        self.failures += 1
        s = self.config.solver
        joint_v = np.nan_to_num(v[6:], nan=0.0, posinf=0.0, neginf=0.0)
        tau = s.fallback_torque_decay * self.previous_tau - s.fallback_joint_damping * joint_v
        tau = np.clip(np.nan_to_num(tau), -self.robot.torque_limits, self.robot.torque_limits)
        self.previous_tau = tau
        return WbcOutput(tau, f"fallback: {reason}", np.zeros(self.robot.nv), np.zeros((2, 3)), np.zeros((2, 4)),
                         np.zeros(self.layout.n_forces), iterations, solve_time)
