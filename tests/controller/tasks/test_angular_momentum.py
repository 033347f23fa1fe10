"""The centroidal angular-momentum task of the whole-body QP (the hip strategy realised by the whole body).

Its Jacobian is the angular part of Pinocchio's centroidal map, its drift A_g_dot v the time derivative of the
angular momentum at zero acceleration (central differences along the motion), its target L_dot_ref + K (L_ref -
L) - drift; the factory builds it only with a tracking weight; and on the standing robot the whole-body QP's
solution realises a commanded angular-momentum rate.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from controller.config import TaskWeights, WbcConfig
from controller.robot_model import RobotModel
from controller.tasks import AngularMomentumDamping, CentroidalAngularMomentumTask, InvalidTaskParameter, build_tasks
from controller.wbc import WbcCommand, WholeBodyController

FD_STEP = 1e-6
"""Time step of the central differences [s]."""


def _state(robot: RobotModel, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The stand keyframe with perturbed joints and a tilted, moving base."""
    rng = np.random.default_rng(seed)
    q = robot.q_reference.copy()
    q[3:7] = pin.Quaternion(pin.exp3(rng.normal(0.0, 0.1, 3))).coeffs()
    q[7:] += rng.normal(0.0, 0.2, robot.na)
    return q, rng.normal(0.0, 0.5, robot.nv)


def _momentum_rate_fd(robot: RobotModel, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """d/dt L(q(t), v(t)) at t = 0 along q(t) = q (+) (t v + t^2 a / 2), v(t) = v + t a (central differences)."""
    data = robot.model.createData()
    values = []
    for t in (FD_STEP, -FD_STEP):
        q_t = pin.integrate(robot.model, q, t * v + 0.5 * t * t * a)
        values.append(pin.computeCentroidalMomentum(robot.model, data, q_t, v + t * a).angular.copy())
    return (values[0] - values[1]) / (2.0 * FD_STEP)


def _stand_command(robot: RobotModel, rate: np.ndarray, momentum: np.ndarray,
                   body_acceleration: np.ndarray | None = None) -> WbcCommand:
    """Hold the CoM and the soles; the planned momentum and rate, and the body-angle acceleration of the flywheel."""
    soles = np.stack([robot.sole_translation(k).copy() for k in range(2)])
    rotations = np.stack([robot.sole_rotation(k).copy() for k in range(2)])
    z3, z23 = np.zeros(3), np.zeros((2, 3))
    acceleration = z3 if body_acceleration is None else np.asarray(body_acceleration, float)
    return WbcCommand(robot.com_pos.copy(), z3, z3, z3, z3, acceleration, (True, True), np.ones(2), soles, z23, z23,
                      rotations, np.asarray(rate, float), angular_momentum=np.asarray(momentum, float))


def test_jacobian_is_the_angular_centroidal_map(robot: RobotModel) -> None:
    q, v = _state(robot, 3)
    robot.update(q, v)
    weight = 0.7
    task = CentroidalAngularMomentumTask(weight, 5.0)
    task.set_target(np.zeros(3), np.zeros(3))
    h, _ = task.compute_qp_objective(robot)
    angular_map = pin.computeCentroidalMap(robot.model, robot.model.createData(), q)[3:]
    np.testing.assert_allclose(h, weight * angular_map.T @ angular_map, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", [1, 2])
def test_drift_and_jacobian_against_finite_differences(robot: RobotModel, seed: int) -> None:
    """A_g v_dot + drift (the robot model's, which the task uses) equals the time derivative of L along a motion
    with acceleration v_dot."""
    q, v = _state(robot, seed)
    robot.update(q, v)
    acceleration = np.random.default_rng(seed + 10).normal(0.0, 1.0, robot.nv)
    predicted = robot.centroidal_map[3:] @ acceleration + robot.centroidal_angular_drift()
    expected = _momentum_rate_fd(robot, q, v, acceleration)
    # central differences with a 1e-6 s step: agreement to about 1e-6 of the rate (a few N m here)
    np.testing.assert_allclose(predicted, expected, rtol=0, atol=1e-5 * max(1.0, np.abs(expected).max()))
    np.testing.assert_allclose(robot.centroidal_angular_drift(), _momentum_rate_fd(robot, q, v, np.zeros(robot.nv)),
                               rtol=0,
                               atol=1e-5)


def test_target_is_rate_plus_momentum_feedback_minus_drift(robot: RobotModel) -> None:
    q, v = _state(robot, 4)
    robot.update(q, v)
    weight, gain = 0.5, 8.0
    rate, momentum = np.array([1.0, -3.0, 0.2]), np.array([0.4, 0.1, -0.2])
    task = CentroidalAngularMomentumTask(weight, gain)
    task.apply_command(_stand_command(robot, rate, momentum))
    _, g = task.compute_qp_objective(robot)
    angular_map = robot.centroidal_map[3:]
    target = np.linalg.lstsq(angular_map.T, -g, rcond=None)[0] / weight
    expected = rate + gain * (momentum - robot.centroidal_momentum[3:]) - robot.centroidal_angular_drift()
    np.testing.assert_allclose(target, expected, rtol=0, atol=1e-10)


def test_no_planned_momentum_no_task(robot: RobotModel) -> None:
    """A command without a planned momentum (hip off, LIP, standing) leaves the task inactive: zero objective."""
    q, v = _state(robot, 5)
    robot.update(q, v)
    task = CentroidalAngularMomentumTask(1.0, 10.0)
    assert not task.is_active()
    task.apply_command(_stand_command(robot, np.zeros(3), np.zeros(3)))
    assert task.is_active()
    task.apply_command(replace(_stand_command(robot, np.zeros(3), np.zeros(3)), angular_momentum=None))
    assert not task.is_active()
    h, g = task.compute_qp_objective(robot)
    assert not h.any() and not g.any()


def test_zero_gain_tracks_the_rate_alone(robot: RobotModel) -> None:
    """K = 0 is allowed: the target is the planned rate less the drift, whatever the momentum."""
    q, v = _state(robot, 4)
    robot.update(q, v)
    rate, momentum = np.array([1.0, -3.0, 0.2]), np.array([0.4, 0.1, -0.2])
    task = CentroidalAngularMomentumTask(0.5, 0.0)
    task.apply_command(_stand_command(robot, rate, momentum))
    _, g = task.compute_qp_objective(robot)
    target = np.linalg.lstsq(robot.centroidal_map[3:].T, -g, rcond=None)[0] / 0.5
    np.testing.assert_allclose(target, rate - robot.centroidal_angular_drift(), rtol=0, atol=1e-10)


def test_negative_gain_or_axis_share_is_refused(robot: RobotModel) -> None:
    with pytest.raises(InvalidTaskParameter, match="gain"):
        CentroidalAngularMomentumTask(1.0, -1.0)
    with pytest.raises(InvalidTaskParameter, match="gain must be >= 0, got nan"):
        CentroidalAngularMomentumTask(1.0, float("nan"))
    with pytest.raises(InvalidTaskParameter, match="axes"):
        CentroidalAngularMomentumTask(1.0, 1.0, (0.0, -1.0, 0.0))


def test_axis_shares_weight_the_rows(robot: RobotModel) -> None:
    q, v = _state(robot, 6)
    robot.update(q, v)
    task = CentroidalAngularMomentumTask(2.0, 1.0, (0.0, 1.0, 0.5))
    task.set_target(np.zeros(3), np.zeros(3))
    h, _ = task.compute_qp_objective(robot)
    angular_map = robot.centroidal_map[3:]
    expected = 2.0 * (angular_map[1:2].T @ angular_map[1:2] + 0.5 * angular_map[2:3].T @ angular_map[2:3])
    np.testing.assert_allclose(h, expected, rtol=0, atol=1e-12)


def test_only_the_commanded_axes_are_tracked(robot: RobotModel) -> None:
    """The command's ``angular_momentum_axes`` drop the rows of the axes not handed over (objective and target),
    a later command with all axes brings them back, and one with fewer axes drops them again (the cached row scales
    follow the axes both ways)."""
    q, v = _state(robot, 7)
    robot.update(q, v)
    task = CentroidalAngularMomentumTask(2.0, 10.0, (0.5, 1.0, 1.0))
    momentum, rate = np.array([0.4, -0.3, 0.0]), np.array([2.0, 1.0, 0.0])
    command = replace(_stand_command(robot, rate, momentum), angular_momentum_axes=(False, True, True))
    task.apply_command(command)
    h, g = task.compute_qp_objective(robot)
    rows = robot.centroidal_map[3:][1:]
    target = rate[1:] + 10.0 * (momentum[1:] - rows @ v) - robot.centroidal_angular_drift()[1:]
    np.testing.assert_allclose(h, 2.0 * rows.T @ rows, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g, -2.0 * rows.T @ target, rtol=1e-12, atol=1e-12)
    task.apply_command(replace(command, angular_momentum_axes=(True, True, True)))
    h_all, _ = task.compute_qp_objective(robot)
    roll = robot.centroidal_map[3:4]
    np.testing.assert_allclose(h_all - h, 2.0 * 0.5 * roll.T @ roll, rtol=0, atol=1e-12)
    task.apply_command(command)
    h_again, g_again = task.compute_qp_objective(robot)
    np.testing.assert_array_equal(h_again, h)
    np.testing.assert_array_equal(g_again, g)


def test_factory_builds_the_task_only_with_a_tracking_weight(robot: RobotModel) -> None:
    assert not any(isinstance(t, CentroidalAngularMomentumTask) for t in build_tasks(WbcConfig(), robot))
    tasks = build_tasks(WbcConfig(weights=TaskWeights(angular_momentum_tracking=2.0)), robot)
    assert isinstance(tasks[-2], AngularMomentumDamping) and isinstance(tasks[-1], CentroidalAngularMomentumTask)
    assert tasks[-1].weight == 2.0


TRACKING_WEIGHT = 1.0
"""Weight of the angular-momentum task in the standing QP [1/(N m)^2] (the value measured in the closed loop)."""
RATE_TOLERANCE = 0.15
"""The standing robot's QP realises a commanded angular-momentum rate to within this share of it [-] (measured
11 % over: turning the torso about the waist with the feet held gives more momentum than the flywheel's inertia)."""


@pytest.mark.parametrize("rate, axes", [((0.0, 3.0, 0.0), None), ((0.0, -3.0, 0.0), None),
                                        ((3.0, 0.0, 0.0), (1.0, 1.0, 1.0)), ((-3.0, 0.0, 0.0), (1.0, 1.0, 1.0))])
def test_standing_qp_realises_a_commanded_momentum_rate(robot: RobotModel, rate: tuple[float, ...],
                                                        axes: tuple[float, ...] | None) -> None:
    """At rest on both feet, commanded as the closed loop does (the flywheel's rate I theta_ddot and the body
    angles' theta_ddot), the QP's v_dot gives A_g v_dot + A_g_dot v within 15 % of the commanded rate (measured:
    11 %). The closed loop's QP with the task (weight 1) on the pitch row, and for a roll rate on all three rows."""
    from scenarios.config import ClosedLoopConfig

    closed_loop = ClosedLoopConfig()
    model = robot
    q, v = model.q_reference.copy(), np.zeros(model.nv)
    weights = replace(closed_loop.wbc.weights, angular_momentum_tracking=TRACKING_WEIGHT,
                      angular_momentum_axes=axes or (0.0, 1.0, 0.0))
    config = replace(closed_loop.wbc, weights=weights)
    controller = WholeBodyController(model, replace(config, dt=0.001))
    model.update(q, v, controller.extra_frames)
    from scenarios.flywheel import upper_body_flywheel

    flywheel = upper_body_flywheel()  # the upper body's inertia (the closed loop's pitch flywheel)
    inertia = np.array([flywheel.inertia_x, flywheel.inertia_y, 1.0])
    command = _stand_command(model, np.array(rate), np.zeros(3), body_acceleration=np.array(rate) / inertia)
    output = controller.step(q, v, command, update_model=False)
    assert output.ok
    realised = model.centroidal_map[3:] @ output.v_dot
    commanded = np.array(rate)
    assert np.linalg.norm(realised - commanded) <= RATE_TOLERANCE * np.linalg.norm(commanded)


@pytest.mark.parametrize("name, value", [("angular_momentum_tracking", float("nan")), ("angular_momentum_tracking", -1.0),
                                         ("arm_swing", float("inf")), ("angular_momentum_axes", (0.0, float("nan"), 1.0)),
                                         ("angular_momentum_axes", (1.0, 1.0))])
def test_bad_task_weights_are_refused_naming_them(name, value):
    """NaN would silently switch the task off (its factory builds it only for a weight > 0)."""
    from controller.config import TaskWeights

    with pytest.raises(ValueError, match=f"TaskWeights.{name}"):
        TaskWeights(**{name: value})
