"""WholeBodyController guards: a non-finite state or non-finite QP data falls back before the solver is called,
with the documented fallback output (shapes, damped torques whatever the non-finite joint velocities); a
command without a lift-off blend gives a swinging foot its full swing weights; the reported iterations and
times add up over a cold retry; the torque rows bound the torques at the configured share of the limits; the
torque kernel of the tick's output gives what numpy gives."""

from __future__ import annotations

import time

import numpy as np
import pytest

from controller.config import WbcConfig
from controller.constraints import ConstraintState
from controller.qp_workspace import ProxQpWorkspace, QpResult, QpStatus
from controller.robot_model import RobotModel
from controller.tasks import SolePoseTask
from controller.wbc import WbcStatus, WholeBodyController
from sim.scene import ROBOT_XML


class CountingQp:
    """ProxQP that counts its solves (warm and cold)."""

    def __init__(self) -> None:
        self.inner = ProxQpWorkspace()
        self.calls = 0

    def solve(self, *data: np.ndarray) -> QpResult:
        self.calls += 1
        return self.inner.solve(*data)

    def solve_cold(self) -> QpResult:
        self.calls += 1
        return self.inner.solve_cold()


def _standing(stand_command) -> tuple[RobotModel, WholeBodyController, CountingQp, np.ndarray, np.ndarray, object]:
    robot = RobotModel.from_mjcf(ROBOT_XML)
    q, v = robot.q_reference.copy(), np.zeros(robot.nv)
    qp = CountingQp()
    wbc = WholeBodyController(robot, WbcConfig(), qp=qp)
    robot.update(q, v, wbc.extra_frames)
    return robot, wbc, qp, q, v, stand_command(model=robot)


def _assert_fallback_output(wbc: WholeBodyController, out) -> None:
    robot = wbc.robot
    assert out.status is WbcStatus.FALLBACK and not out.ok
    for array, shape in ((out.tau, (robot.na,)), (out.v_dot, (robot.nv,)), (out.foot_forces, (2, 3)),
                         (out.foot_wrenches, (2, 4)), (out.force_variables, (wbc.layout.n_forces,))):
        assert array.shape == shape
    assert not out.v_dot.any() and not out.foot_forces.any() and not out.foot_wrenches.any()
    assert not out.force_variables.any() and np.all(np.isfinite(out.tau))
    assert out.iterations == 0 and out.solve_time_s == 0.0  # no solve was attempted


def test_non_finite_state_holds_the_torques_without_solving(stand_command) -> None:
    robot, wbc, qp, q, v, cmd = _standing(stand_command)
    good = wbc.step(q, v, cmd)
    assert good.ok and qp.calls == 1 and np.abs(good.tau).max() > 1.0
    bad = v.copy()
    bad[6:10] = [np.nan, np.inf, -np.inf, 0.5]  # joints 0-3: the non-finite ones add no damping
    out = wbc.step(q, bad, cmd)
    assert qp.calls == 1
    assert out.failure_reason == "non-finite state" and out.status_text == "fallback: non-finite state"
    _assert_fallback_output(wbc, out)
    s = wbc.config.solver
    expected = s.fallback_torque_decay * good.tau
    expected[3] -= s.fallback_joint_damping * 0.5
    np.testing.assert_allclose(out.tau, expected, rtol=1e-15, atol=0)  # measured: exact


@pytest.mark.parametrize("source", ["floating-base bias forces", "actuated bias forces", "loads"])
def test_non_finite_qp_data_falls_back_without_solving(stand_command, source: str) -> None:
    """A non-finite model term (the floating-base bias forces: the equality right-hand side b; the actuated ones:
    the torque bounds l, u; g stays finite) or non-finite loads (the CoP bounds) never reach the solver."""
    robot, wbc, qp, q, v, cmd = _standing(stand_command)
    if source == "loads":
        cmd = stand_command(loads=(np.nan, 1.0), model=robot)
    elif source == "floating-base bias forces":
        robot.bias_forces[:6] = np.inf  # the model's own array: read by the assembly of this tick
    else:
        robot.bias_forces[6:] = np.inf
    out = wbc.step(q, v, cmd, update_model=False)
    assert qp.calls == 0
    assert out.failure_reason == "non-finite QP data"
    _assert_fallback_output(wbc, out)
    np.testing.assert_array_equal(out.tau, np.zeros(robot.na))  # nothing to hold yet, the robot at rest


def test_a_command_without_lift_off_blend_gives_the_full_swing_weights(stand_command) -> None:
    robot, wbc, qp, q, v, _ = _standing(stand_command)
    cmd = stand_command(in_contact=(False, True), loads=(0.0, 1.0), model=robot)  # swing_weight_scale: default
    assert wbc.step(q, v, cmd).ok
    left, right = (task for task in wbc.tasks if isinstance(task, SolePoseTask))
    assert left.is_active() and (left.position_weight, left.orientation_weight) == left.swing_weights
    assert min(left.swing_weights) > 0.0 and not right.is_active()


class TimedColdRetry:
    """ProxQP whose warm solve reports the iteration limit; both calls report fixed iterations and times."""

    WARM, COLD = (7, 0.25), (11, 0.5)

    def __init__(self) -> None:
        self.inner = ProxQpWorkspace()

    def solve(self, *data: np.ndarray) -> QpResult:
        result = self.inner.solve(*data)
        return result._replace(status=QpStatus.MAX_ITER_REACHED, iterations=self.WARM[0],
                               solve_time_s=self.WARM[1])

    def solve_cold(self) -> QpResult:
        return self.inner.solve_cold()._replace(iterations=self.COLD[0], solve_time_s=self.COLD[1])


def test_iterations_and_solve_time_add_up_over_the_cold_retry(stand_command) -> None:
    robot = RobotModel.from_mjcf(ROBOT_XML)
    q, v = robot.q_reference.copy(), np.zeros(robot.nv)
    wbc = WholeBodyController(robot, WbcConfig(), qp=TimedColdRetry())
    robot.update(q, v, wbc.extra_frames)
    cmd = stand_command(model=robot)
    start = time.perf_counter()
    out = wbc.step(q, v, cmd)
    wall = time.perf_counter() - start
    assert out.ok
    assert out.iterations == 7 + 11
    assert out.solve_time_s == pytest.approx(0.25 + 0.5, rel=1e-15)
    assert 0.0 < out.build_time_s < wall  # the assembly alone: measured 0.5 ms of a 1.3 ms first tick


def test_torque_rows_bound_the_torques_at_the_margin(stand_command) -> None:
    robot, wbc, qp, q, v, cmd = _standing(stand_command)
    wbc.step(q, v, cmd, update_model=False)
    state = ConstraintState.at(robot, wbc.wrench_map)
    _, lower, upper = wbc.torque_limits.compute_qp_constraints(state)
    bias = robot.bias_forces[6:]
    limit = wbc.config.torque_limit_margin * robot.torque_limits
    assert wbc.config.torque_limit_margin < 1.0
    np.testing.assert_allclose(upper + bias, limit, rtol=1e-12)  # tau = C x + h_a <= margin x limit
    np.testing.assert_allclose(lower + bias, -limit, rtol=1e-12)


def test_the_torque_kernel_equals_numpys_bias_and_clamp_bit_for_bit() -> None:
    """``tau += h[6:]`` then ``np.maximum(np.minimum(tau, limit), -limit)``: signed zeros, values at and past the
    limits, and NaNs of the torque or of a limit as numpy gives them."""
    from controller.wbc import _add_bias_and_clamp

    rng = np.random.default_rng(11)
    limits = rng.uniform(5.0, 50.0, 23)
    bias = rng.normal(0.0, 10.0, 29)
    for trial in range(200):
        tau = rng.normal(0.0, 40.0, 23)
        tau[:4] = [limits[0] - bias[6], -limits[1] - bias[7], 0.0, -0.0]
        trial_limits = limits.copy()
        if trial % 3 == 1:
            tau[5] = np.nan
        if trial % 3 == 2:
            trial_limits[8] = np.nan
        expected = tau + bias[6:]
        np.minimum(expected, trial_limits, out=expected)
        np.maximum(expected, -trial_limits, out=expected)
        _add_bias_and_clamp(tau, bias, trial_limits)
        nan = np.isnan(expected)
        assert np.array_equal(np.isnan(tau), nan) and tau[~nan].tobytes() == expected[~nan].tobytes()
