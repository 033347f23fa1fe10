"""WholeBodyController: the assembled QP is the sum of its terms, the single-support loads follow the stance side,
and the solve policy (cold-start retry, fallback) with injected workspaces."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controller.config import SolverConfig, WbcConfig
from controller.constraints import ConstraintState
from controller.qp_workspace import FaultInjectingQp, ProxQpWorkspace, QpResult, QpStatus
from controller.robot_model import RobotModel
from controller.wbc import STATUS_SOLVED, WbcStatus, WholeBodyController
from sim.scene import ROBOT_XML


class RecordingQp:
    """A ProxQP workspace that keeps copies of what it was asked to solve and which calls were made."""

    def __init__(self, settings: SolverConfig = SolverConfig()) -> None:
        self.inner = ProxQpWorkspace(settings)
        self.calls: list[str] = []
        self.data: list[tuple[np.ndarray, ...]] = []

    def solve(self, *data: np.ndarray) -> QpResult:
        self.calls.append("solve")
        self.data.append(tuple(array.copy() if isinstance(array, np.ndarray) else array for array in data))
        return self.inner.solve(*data)

    def solve_cold(self) -> QpResult:
        self.calls.append("solve_cold")
        return self.inner.solve_cold()


class WarmStartFails(RecordingQp):
    """Every warm-started solve reports the iteration limit (after solving, so the cold re-solve has the data)."""

    def solve(self, *data: np.ndarray) -> QpResult:
        result = super().solve(*data)
        return result._replace(status=QpStatus.MAX_ITER_REACHED, detail="PROXQP_MAX_ITER_REACHED")


def _robot(torque_scale: float = 1.0) -> RobotModel:
    robot = RobotModel.from_mjcf(ROBOT_XML)
    robot.torque_limits = robot.torque_limits * torque_scale
    robot.update(robot.q_reference.copy(), np.zeros(robot.nv))
    return robot


def _state(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    return robot.q_reference.copy(), np.zeros(robot.nv)


# ---------------------------------------------------------------------------------------------------- assembly
def test_assembled_qp_is_the_sum_of_the_terms(robot, random_state, stand_command) -> None:
    """H, g are the tasks' and regularisers' objectives summed; A, b and C, l, u the constraints' rows stacked
    in the documented order ([floating base; contacts], [CoP; friction; torques]); the variables marked zero
    are the unloaded foot's forces, and the torque rows are the ones the solver may defer."""
    qp = RecordingQp()
    wbc = WholeBodyController(robot, WbcConfig(), qp=qp)
    q, v = random_state(20, velocity_std=0.2)
    robot.update(q, v, wbc.extra_frames)
    cmd = replace(stand_command(in_contact=(True, False), loads=(1.0, 0.0)), swing_weight_scale=(1.0, 3.0))
    wbc.step(q, v, cmd, update_model=False)
    h, g, a, b, c, lower, upper, zero, deferred = qp.data[-1]
    assert deferred == wbc.torque_limits.n_rows == robot.nv - 6
    nv = robot.nv
    # the unloaded right foot's force variables are marked as held at zero, the left foot's and v_dot not
    np.testing.assert_array_equal(zero, np.arange(wbc.layout.n) >= wbc.layout.force_slice(1).start)
    expected_h, expected_g = wbc.acc_reg.compute_qp_objective(robot)
    for task in wbc.tasks:
        task_h, task_g = task.compute_qp_objective(robot)
        expected_h, expected_g = expected_h + task_h, expected_g + task_g
    np.testing.assert_allclose(h[:nv, :nv], expected_h, atol=1e-15 * np.abs(expected_h).max())  # measured 2e-16 of it
    np.testing.assert_allclose(g[:nv], expected_g, atol=1e-15 * np.abs(expected_g).max())  # measured 2e-16 of it
    np.testing.assert_array_equal(h[nv:, nv:], wbc.force_reg.compute_qp_objective(robot)[0])
    assert not h[:nv, nv:].any() and not h[nv:, :nv].any() and not g[nv:].any()
    state = ConstraintState.at(robot, wbc.wrench_map, cmd.in_contact, (1.0, 0.0))
    rows = [con.compute_qp_constraints(state) for con in (wbc.dynamics, wbc.contacts)]
    np.testing.assert_array_equal(a, np.vstack([r[0] for r in rows]))
    np.testing.assert_array_equal(b, np.concatenate([r[1] for r in rows]))
    rows = [con.compute_qp_constraints(state) for con in (wbc.cop, wbc.friction, wbc.torque_limits)]
    for actual, i in ((c, 0), (lower, 1), (upper, 2)):
        np.testing.assert_array_equal(actual, np.concatenate([r[i] for r in rows]))


@pytest.mark.parametrize("stance", [0, 1])
@pytest.mark.parametrize("loads", [(1.0, 1.0), "stance only"])
def test_single_support_loads_follow_the_stance_side(robot, stand_command, stance: int, loads) -> None:
    """Only the stance foot may push, whatever the loads say about the swing foot: the swing foot's forces are
    zero and the stance foot carries the weight."""
    q, v = _state(robot)
    robot.update(q, v)
    in_contact = (stance == 0, stance == 1)
    loads = tuple(float(contact) for contact in in_contact) if loads == "stance only" else loads
    out = WholeBodyController(robot, WbcConfig()).step(q, v, stand_command(in_contact, loads, robot))
    assert out.status is WbcStatus.SOLVED
    swing = 1 - stance
    np.testing.assert_allclose(out.foot_wrenches[swing], 0.0, atol=5e-4)  # measured 7e-5 N (solver tolerance)
    weight = robot.mass * 9.81
    # the CoM between the feet falls towards the swing side: measured 0.16 % less than m g at the stance foot
    assert out.foot_forces[stance, 2] == pytest.approx(weight, rel=0.01)


# ---------------------------------------------------------------------------------------------------- statuses
def test_status_values_aliases_and_texts() -> None:
    assert [s.value for s in WbcStatus] == ["solved", "fallback"]
    assert STATUS_SOLVED is WbcStatus.SOLVED and STATUS_SOLVED == "solved"


# ---------------------------------------------------------------------------------------------------- solve policy
def test_failed_warm_start_is_retried_cold(stand_command) -> None:
    robot = _robot()
    q, v = _state(robot)
    cmd = stand_command(model=robot)
    reference = WholeBodyController(robot, WbcConfig()).step(q, v, cmd)
    qp = WarmStartFails()
    out = WholeBodyController(robot, WbcConfig(), qp=qp).step(q, v, cmd)
    assert qp.calls == ["solve", "solve_cold"]
    assert out.status is WbcStatus.SOLVED and out.ok and out.failure_reason == ""
    assert out.iterations > reference.iterations  # both solves counted
    np.testing.assert_allclose(out.tau, reference.tau, atol=1e-7)  # measured 3e-8 N m


def test_without_warm_start_a_failed_solve_is_not_retried(stand_command) -> None:
    robot = _robot()
    q, v = _state(robot)
    config = WbcConfig(solver=SolverConfig(warm_start=False))
    qp = WarmStartFails(config.solver)
    out = WholeBodyController(robot, config, qp=qp).step(q, v, stand_command(model=robot))
    assert qp.calls == ["solve"]
    assert out.status is WbcStatus.FALLBACK
    assert out.failure_reason == "solver status max_iter_reached (PROXQP_MAX_ITER_REACHED)"


def test_failing_solver_holds_the_previous_torques_damped(stand_command) -> None:
    robot = _robot()
    q, v = _state(robot)
    qp = FaultInjectingQp(ProxQpWorkspace())
    wbc = WholeBodyController(robot, WbcConfig(), qp=qp)
    good = wbc.step(q, v, stand_command(model=robot))
    assert good.status is WbcStatus.SOLVED and np.abs(good.tau).max() > 1.0
    qp.failing = True
    moving = v.copy()
    moving[6:] = 0.5
    s = wbc.config.solver
    expected = good.tau
    for _ in range(2):
        bad = wbc.step(q, moving, stand_command(model=robot))
        expected = s.fallback_torque_decay * expected - s.fallback_joint_damping * 0.5
        assert bad.status is WbcStatus.FALLBACK and not bad.ok
        assert bad.failure_reason == "solver status not_run (fault injected)"
        assert bad.status_text == "fallback: solver status not_run (fault injected)"
        np.testing.assert_allclose(bad.tau, expected, rtol=1e-15)
        assert not bad.v_dot.any() and not bad.foot_forces.any()
    assert wbc.failures == 2
    qp.failing = False
    assert wbc.step(q, v, stand_command(model=robot)).ok


@pytest.mark.parametrize("backend, reason", [("daqp", "solver status primal_infeasible (daqp exit flag -1)"),
                                             ("proxqp", "solver status max_iter_reached (PROXQP_MAX_ITER_REACHED)")])
def test_infeasible_qp_is_reported_not_raised(stand_command, backend, reason) -> None:
    # stance feet that may not push (zero load) and almost no joint torque: the stance feet cannot
    # stay still while the robot falls, so the QP is infeasible
    robot = _robot(torque_scale=1e-3)
    q, v = _state(robot)
    config = WbcConfig(solver=SolverConfig(backend=backend))
    out = WholeBodyController(robot, config).step(q, v, stand_command(loads=(0.0, 0.0), model=robot))
    assert out.status is WbcStatus.FALLBACK
    assert out.failure_reason == reason  # ProxQP stops at its iteration limit on this one
    assert np.all(np.isfinite(out.tau))


