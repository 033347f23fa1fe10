"""The NMPC as the controller's reference source: quintic fade and continuity across 10 Hz updates."""

from __future__ import annotations

import numpy as np
import pytest

from controller.reference import MeasuredState
from planner import GaitSchedule, NmpcConfig, Strategies
from scenarios.nmpc_reference import (
    NmpcLoopConfig,
    NmpcReference,
    quintic_fade,
    quintic_fade_matrix,
    write_quintic_fade,
)

COM_HEIGHT = 0.508
SOLES = np.array([[0.0, 0.0726, 0.0], [0.0, -0.0726, 0.0]])


def test_quintic_fade_boundary_conditions():
    rng = np.random.default_rng(3)
    value, rate, acc = rng.normal(size=(3, 5))
    at_start = quintic_fade(value, rate, acc, 0.0, 0.1)
    for got, expected in zip(at_start, (value, rate, acc)):
        np.testing.assert_allclose(got, expected, atol=1e-12)
    near_end = quintic_fade(value, rate, acc, 0.1 - 1e-10, 0.1)  # the end jerk is O(60 e / d^3)
    for got in near_end:
        np.testing.assert_allclose(got, 0.0, atol=1e-4)
    after = quintic_fade(value, rate, acc, 0.2, 0.1)
    assert all(np.all(part == 0.0) for part in after)
    # the derivatives are consistent with the value (finite differences)
    tau, h = 0.037, 1e-6
    plus, minus = quintic_fade(value, rate, acc, tau + h, 0.1), quintic_fade(value, rate, acc, tau - h, 0.1)
    middle = quintic_fade(value, rate, acc, tau, 0.1)
    np.testing.assert_allclose((plus[0] - minus[0]) / (2 * h), middle[1], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose((plus[1] - minus[1]) / (2 * h), middle[2], rtol=1e-5, atol=1e-5)


def _fade_entries_in_python(tau: float, d: float) -> list[float]:
    """The fade map's entries, the formula of :func:`write_quintic_fade` evaluated by Python."""
    s = tau / d
    s2, s3, s4, s5 = s * s, s**3, s**4, s**5
    return [1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5, d * (s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5),
            0.5 * d * d * (s2 - 3.0 * s3 + 3.0 * s4 - s5), (-30.0 * s2 + 60.0 * s3 - 30.0 * s4) / d,
            1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4, d * (s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4),
            (-60.0 * s + 180.0 * s2 - 120.0 * s3) / (d * d), (-36.0 * s + 96.0 * s2 - 60.0 * s3) / d,
            1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3]


def test_the_fade_kernel_writes_the_formula_bit_for_bit_and_zero_after_the_fade():
    """The 1 kHz path fills its buffer with the compiled entries: the numbers of the same formula in Python, bit
    for bit (libm's powers, no fused multiply-add), over the whole fade; the matrix is them row by row; zero from
    the fade's end on, whatever the buffer held."""
    rng = np.random.default_rng(3)
    buffer = np.empty(9)
    for tau in [0.0, 0.013, 0.1499, 0.2999, *rng.uniform(0.0, 0.3, 2000)]:
        write_quintic_fade(float(tau), 0.3, buffer)
        assert buffer.tolist() == _fade_entries_in_python(float(tau), 0.3), tau
        np.testing.assert_array_equal(quintic_fade_matrix(tau, 0.3), buffer.reshape(3, 3))
    np.testing.assert_array_equal(quintic_fade_matrix(0.0, 0.3), np.eye(3))
    for tau in (0.3, 0.4):
        buffer[:] = 1.0
        write_quintic_fade(tau, 0.3, buffer)
        np.testing.assert_array_equal(buffer, np.zeros(9))


def test_quintic_fade_is_the_quintic_through_its_boundary_conditions():
    """The basis of :func:`quintic_fade_matrix` against the quintic's coefficients solved from its six
    boundary conditions."""
    rng = np.random.default_rng(7)
    value, rate, acc = rng.normal(size=(3, 5))
    d = 0.3
    times = np.array([[d**3, d**4, d**5], [3 * d**2, 4 * d**3, 5 * d**4], [6 * d, 12 * d**2, 20 * d**3]])
    start = np.array([value + rate * d + 0.5 * acc * d * d, rate + acc * d, acc])
    c3, c4, c5 = np.linalg.solve(times, -start)  # delta, delta', delta'' = 0 at d
    for tau in (0.0, 0.05, 0.17, 0.29):
        expected = (value + rate * tau + 0.5 * acc * tau**2 + c3 * tau**3 + c4 * tau**4 + c5 * tau**5,
                    rate + acc * tau + 3 * c3 * tau**2 + 4 * c4 * tau**3 + 5 * c5 * tau**4,
                    acc + 6 * c3 * tau + 12 * c4 * tau**2 + 20 * c5 * tau**3)
        for got, want in zip(quintic_fade(value, rate, acc, tau, d), expected):
            np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)


def _stepping_gait() -> GaitSchedule:
    """Stepping in place from 0.6 s: 0.8 s steps with 20 % double support, the left foot first."""
    return GaitSchedule(step_period=0.8, double_support_fraction=0.2, step_length=0.0, step_width=0.1452,
                        first_support_foot="left", start_time=0.6)


def make_source() -> NmpcReference:
    gait = _stepping_gait()
    return NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), gait, SOLES, num_steps=4,
                         loop=NmpcLoopConfig(body_angle_feedback=True))


def test_reference_is_continuous_across_updates_when_the_robot_lags():
    source = make_source()
    dt = 0.001
    previous = None
    jumps = []
    for tick in range(350):
        t = tick * dt
        # a robot that lags its reference by a growing error, so every replan starts off the previous plan
        lag = np.array([0.0, -0.01 * t, 0.002 * t])
        com = np.array([0.0, 0.0, COM_HEIGHT]) + (previous.com_position - np.array([0.0, 0.0, COM_HEIGHT]) if previous else 0.0) + lag * dt
        measured = MeasuredState(t, com, np.zeros(3), SOLES, np.array([150.0, 150.0]), np.zeros(3))
        ref = source.reference(t, measured)
        if previous is not None:
            jumps.append(
                (
                    np.abs(ref.com_position - previous.com_position).max(),
                    np.abs(ref.com_velocity - previous.com_velocity).max(),
                )
            )
        previous = ref
    jumps = np.array(jumps)
    assert len(source.updates) == 4
    # Between ticks the position moves by at most v dt and the velocity by at most a dt: no jumps at updates.
    assert jumps[:, 0].max() < 1e-3
    assert jumps[:, 1].max() < 0.05
    assert all(record.status in {"solved", "max_iterations"} for record in source.updates)


def test_swing_target_is_the_adjusted_footstep():
    source = make_source()
    dt = 0.001
    for tick in range(900):
        t = tick * dt
        measured = MeasuredState(t, np.array([0.0, 0.05, COM_HEIGHT]), np.zeros(3), SOLES, np.array([300.0, 0.0]),
                                 np.zeros(3))
        ref = source.reference(t, measured)
    # at 0.9 s the right foot swings (step 0: lift-off 0.76 s, touch-down 1.4 s) towards the planned step
    right = ref.feet[1]
    assert not right.in_contact and ref.feet[0].in_contact
    np.testing.assert_allclose(right.target_position, source.plan.step_locations[0])
    assert right.touchdown_time == pytest.approx(1.4)


def test_bad_loop_configuration_is_rejected():
    with pytest.raises(ValueError, match="update_period"):
        NmpcLoopConfig(update_period=-0.1)
    gait = GaitSchedule(step_period=0.8)
    with pytest.raises(ValueError, match="0.05"):
        NmpcReference(NmpcConfig.finite_feet(dt=0.05), gait, SOLES, num_steps=2)


@pytest.mark.parametrize("field, value", [("solver", "osqp"), ("body_angle_feedback", "yes"),
                                          ("blend_body_pitch", 1), ("momentum_only_with_slack", "yes")])
def test_bad_bridge_choice_is_refused_naming_it(field, value):
    with pytest.raises(ValueError, match=f"NmpcLoopConfig.{field}"):
        NmpcLoopConfig(**{field: value})


def _drive(source: NmpcReference, ticks: int, com_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0),
           from_s: float = 0.1):
    """``ticks`` ms of the bridge with the measured CoM at the origin, at rest and from ``from_s`` moving at
    ``com_velocity`` [m/s] (a push no plan foresaw), both feet loaded; the last reference."""
    moving = np.array(com_velocity, dtype=float)
    reference = None
    for tick in range(ticks):
        t = tick * 0.001
        velocity = moving if t >= from_s else np.zeros(3)
        reference = source.reference(t, MeasuredState(t, np.array([0.0, 0.0, COM_HEIGHT]), velocity.copy(), SOLES,
                                                      np.array([150.0, 150.0]), np.zeros(3)))
    return reference


def _run_bridge(loop: NmpcLoopConfig, ticks: int = 250, pitch_push: float = 0.0) -> NmpcReference:
    """The bridge over ``ticks`` ms of stepping in place; from 0.1 s the measured CoM moves forward at
    ``pitch_push`` m/s, so the plans lean the flywheel."""
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), _stepping_gait(), SOLES, num_steps=2,
                           loop=loop)
    _drive(source, ticks, (pitch_push, 0.0, 0.0))
    return source


@pytest.mark.parametrize("solver, qp_status", [("quadprog", "solved"), ("proxqp", "PROXQP_SOLVED"),
                                               ("daqp", "solved")])
def test_the_bridge_solves_with_the_configured_qp_solver_and_reports_it(solver, qp_status):
    source = _run_bridge(NmpcLoopConfig(solver=solver))
    assert source.nmpc.solver.name == solver
    assert source.plan.stats.qp_statuses[0].startswith(qp_status)
    report = source.report()
    assert report.qp_solver == solver and report.figures_json()["nmpc_qp_solver"] == solver


def test_the_report_names_the_backup_solver_and_counts_the_qps_it_solved():
    """With ProxQP asked for, the backup (quadprog, ``QpSettings.backup_solver``) is named; every QP it solves
    is counted, in the report and its JSON figures."""
    from planner.qp_solvers import QpResult

    source = _run_bridge(NmpcLoopConfig(solver="proxqp"), ticks=1)
    report = source.report()
    assert (report.backup_qp_solver, report.backup_qp_solves) == ("quadprog", 0)
    primary = source.nmpc.solver
    failures = []

    def failing(problem):
        failures.append(1)
        return QpResult(np.zeros(problem.H.shape[0]), False, "forced failure", 0, 0.0)

    primary.solve = failing  # every ProxQP solve of the next updates fails: quadprog solves them
    for tick in range(1, 250):
        t = tick * 0.001
        source.reference(t, MeasuredState(t, np.array([0.0, 0.0, COM_HEIGHT]), np.zeros(3), SOLES,
                                          np.array([150.0, 150.0]), np.zeros(3)))
    figures = source.report().figures_json()
    assert figures["nmpc_backup_qp_solver"] == "quadprog"
    assert figures["nmpc_backup_qp_solves"] == len(failures) >= 2  # two updates, at 0.1 and 0.2 s
    assert _run_bridge(NmpcLoopConfig(solver="quadprog"), ticks=1).report().backup_qp_solver is None


def test_blend_body_pitch_fades_the_new_plans_pitch_or_takes_it_as_planned():
    offsets = {}
    for blend in (True, False):
        source = _run_bridge(NmpcLoopConfig(blend_body_pitch=blend), ticks=301, pitch_push=0.4)
        offsets[blend] = source._blend.offsets.copy()
    assert np.abs(offsets[True][:, 4]).max() > 1e-6  # the pitch jump of the 0.3 s update is faded out
    assert np.all(offsets[False][:, 4] == 0.0)  # taken as planned
    assert np.abs(offsets[False][:, :3]).max() > 1e-6  # the CoM is faded either way


@pytest.mark.parametrize("strategies", ["ankle,hip", "ankle,hip,step,height", "ankle,step"])
def test_the_reference_carries_the_planned_flywheel_momentum_with_hip(strategies):
    """I theta_dot of the reference's flywheel (what the QP's angular-momentum task tracks, and the recording's
    planned momentum) with the hip strategy on, None with it off."""
    config = NmpcConfig.finite_feet(com_height=COM_HEIGHT, strategies=Strategies.from_names(strategies))
    source = NmpcReference(config, _stepping_gait(), SOLES, num_steps=2)
    reference = _drive(source, 301, (0.4, 0.0, 0.0))  # from 0.1 s at 0.4 m/s forward: the plans turn the flywheel
    acceleration = reference.body_rpy_acceleration  # the feed-forward rate is the flywheel's I theta_dd
    np.testing.assert_allclose(reference.angular_momentum_rate, [config.inertia_x * acceleration[0],
                                                                 config.inertia_y * acceleration[1], 0.0])
    if not config.strategies.hip:
        assert reference.angular_momentum is None
        return
    assert abs(reference.body_rpy_rate[1]) > 0.01  # the flywheel turns [rad/s]
    assert abs(acceleration[1]) > 0.01
    np.testing.assert_allclose(reference.angular_momentum, [config.inertia_x * reference.body_rpy_rate[0],
                                                            config.inertia_y * reference.body_rpy_rate[1], 0.0])


def test_the_measured_body_rates_are_the_filtered_finite_differences():
    """The rates fed back to the NMPC: the first-order filter (time constant ``rate_filter_time_constant``) of the
    measured body angles' finite differences, tick by tick, on a roll and pitch ramp."""
    loop = NmpcLoopConfig(rate_filter_time_constant=0.01)
    gait = _stepping_gait()
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), gait, SOLES, num_steps=2, loop=loop)
    ramp = np.array([-0.2, 0.5])  # [rad/s]
    expected, dt = np.zeros(2), 0.001
    alpha = dt / (loop.rate_filter_time_constant + dt)
    for tick in range(40):
        t = tick * dt
        angles = np.array([*(ramp * t), 0.0])
        source.reference(t, MeasuredState(t, np.array([0.0, 0.0, COM_HEIGHT]), np.zeros(3), SOLES,
                                          np.array([150.0, 150.0]), angles))
        if tick:
            expected += alpha * (ramp - expected)
        np.testing.assert_allclose(source._rpy_rate, expected, rtol=1e-9, atol=1e-12)
    assert expected[1] > 0.9 * ramp[1]


@pytest.mark.parametrize("feedback", [True, False])
def test_body_angle_feedback_switch(feedback):
    gait = _stepping_gait()
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), gait, SOLES, num_steps=2,
                           loop=NmpcLoopConfig(body_angle_feedback=feedback))
    tilted = np.array([0.0, 0.1, 0.0])  # a measured pitch the plan never asked for
    for tick in range(250):
        t = tick * 0.001
        measured = MeasuredState(t, np.array([0.0, 0.0, COM_HEIGHT]), np.zeros(3), SOLES, np.array([150.0, 150.0]),
                                 np.zeros(3), body_rpy=tilted)
        source.reference(t, measured)
    start_pitch = source.plan.theta0[1]
    if feedback:
        assert start_pitch == pytest.approx(0.1)
    else:
        assert abs(start_pitch) < 0.01


def test_the_bridge_hands_over_the_right_feet_and_sides_over_two_steps():
    """Scripted stance over two steps (0.6-1.4 s on the left, 1.4-2.2 s on the right): at every NMPC update the
    planner gets the current stance sole as its support, the other sole as the trailing foot only while it is still
    down (the double support at the start of the step), and the controller gets the matching contact flags."""
    gait = _stepping_gait()
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), gait, SOLES, num_steps=3)
    soles = SOLES + np.array([[0.01, 0.002, 0.0], [-0.02, -0.003, 0.0]])  # distinct measured soles
    seen = []
    for tick in range(2200):
        t = tick * 0.001
        stance = 0 if t < 1.4 else 1  # the swing foot carries nothing after the double support
        swinging = (0.76 <= t < 1.4) or (1.56 <= t < 2.2)
        forces = np.array([150.0, 150.0]) if not swinging else np.where(np.arange(2) == stance, 300.0, 0.0)
        measured = MeasuredState(t, np.array([0.0, 0.0, COM_HEIGHT]), np.zeros(3), soles, forces, np.zeros(3))
        ref = source.reference(t, measured)
        if tick % 100 == 0:
            seen.append((t, source.nmpc_state(t, measured, np.zeros(2)), ref))
    for t, state, ref in seen:
        if t < 0.6:
            continue
        support = 0 if state.support_side == "left" else 1
        assert state.support_side == ("left" if t < 1.4 - 1e-9 else "right"), t
        np.testing.assert_array_equal(state.support_foot_pos, soles[support])
        step_start = 0.6 if t < 1.4 - 1e-9 else 1.4
        in_double_support = t < step_start + 0.16 - 1e-9
        if in_double_support:
            assert state.trailing_foot_pos is not None, t
            np.testing.assert_array_equal(state.trailing_foot_pos, soles[1 - support])
            assert ref.feet[0].in_contact and ref.feet[1].in_contact
        else:
            assert state.trailing_foot_pos is None, t
            assert ref.feet[support].in_contact and not ref.feet[1 - support].in_contact, t


@pytest.mark.parametrize("strategies, with_step, built", [
    ("ankle,hip", False, True), ("ankle", False, False), ("ankle,hip,step,height", False, False),
    ("ankle,hip,step,height,timing", False, False), (None, False, False),
    ("ankle,hip,step,height", True, True), ("ankle,step", True, False)])
def test_the_closed_loop_builds_the_momentum_task_with_hip_and_without_step_unless_asked(strategies, with_step,
                                                                                         built):
    """The resolved run's whole-body QP has the angular-momentum task exactly for hip on and step off, or with
    ``momentum_task_with_step`` for hip on (a task that must not act is not built: its zero rows would still
    change the QP's round-off)."""
    from dataclasses import replace

    from controller.robot_model import RobotModel
    from controller.tasks import CentroidalAngularMomentumTask, build_tasks
    from scenarios.config import ANGULAR_MOMENTUM_TRACKING_WEIGHT, ClosedLoopConfig
    from sim.scene import ROBOT_XML

    weight = 2.0  # any weight: the switches, not the value, decide where the task is built
    closed_loop = ClosedLoopConfig()
    wbc = replace(closed_loop.wbc, weights=replace(closed_loop.wbc.weights, angular_momentum_tracking=weight))
    closed_loop = replace(closed_loop, wbc=wbc, momentum_task_with_step=with_step)
    config = closed_loop.for_strategies(None if strategies is None else Strategies.from_names(strategies))
    tasks = build_tasks(config.wbc, RobotModel.from_mjcf(ROBOT_XML))
    assert any(isinstance(task, CentroidalAngularMomentumTask) for task in tasks) is built
    assert config.wbc.weights.angular_momentum_tracking == (weight if built else 0.0)
    assert config.bridge.momentum_only_with_slack is built
    production = ClosedLoopConfig().for_strategies(Strategies.from_names("ankle,hip"))
    assert production.bridge.momentum_only_with_slack
    assert production.wbc.weights.angular_momentum_tracking == ANGULAR_MOMENTUM_TRACKING_WEIGHT > 0.0


def test_resolve_gives_the_run_the_closed_loop_for_its_strategies(monkeypatch):
    from dataclasses import replace

    import scenarios.experiment as experiment_module
    from scenarios.config import ClosedLoopConfig
    from scenarios.experiment import Experiment, resolve

    closed_loop = ClosedLoopConfig()
    with_task = replace(closed_loop, wbc=replace(closed_loop.wbc, weights=replace(
        closed_loop.wbc.weights, angular_momentum_tracking=1.0)))
    monkeypatch.setattr(experiment_module, "_closed_loop_config", lambda *args: with_task)
    for strategies, built in (("ankle,hip", True), ("ankle,hip,step,height,timing", False), ("ankle", False)):
        config = resolve(Experiment("push", strategies=Strategies.from_names(strategies)), 300.0, 30.0).config
        assert (config.wbc.weights.angular_momentum_tracking > 0.0) is built
    assert resolve(Experiment("stand"), 300.0).config.wbc.weights.angular_momentum_tracking == 0.0


@pytest.mark.parametrize("velocity, slack_only, carried", [(0.0, True, False), (0.8, True, True), (0.0, False, True)])
def test_with_the_slack_switch_the_momentum_is_carried_only_while_the_plan_needs_x_slack(velocity, slack_only,
                                                                                       carried):
    """Standing, the plan needs no CoP slack; after 0.2 s of a measured 0.8 m/s forward CoM velocity it does
    (19 mm at 0.3 s) and turns the pitch flywheel; the roll, which needs no slack on y, is not handed over."""
    config = NmpcConfig.finite_feet(com_height=COM_HEIGHT, strategies=Strategies.from_names("ankle,hip"))
    source = NmpcReference(config, _stepping_gait(), SOLES, num_steps=2,
                           loop=NmpcLoopConfig(momentum_only_with_slack=slack_only))
    reference = _drive(source, 301, (velocity, 0.0, 0.0))
    assert bool(np.abs(source.plan.slacks[:2]).max() > 0.0) == (velocity > 0.0)
    if not carried:
        assert reference.angular_momentum is None
        return
    np.testing.assert_allclose(reference.angular_momentum[1], config.inertia_y * reference.body_rpy_rate[1])
    if slack_only:
        assert not np.abs(source.plan.slacks[2:]).max() > 0.0
        assert reference.angular_momentum_axes == (False, True, True) and reference.angular_momentum[0] == 0.0
    else:
        assert reference.angular_momentum_axes == (True, True, True)
        np.testing.assert_allclose(reference.angular_momentum[0], config.inertia_x * reference.body_rpy_rate[0])


def test_with_the_slack_switch_a_lateral_push_hands_over_the_roll_only():
    """After 0.2 s of a measured 0.5 m/s lateral CoM velocity the plan needs CoP slack on y, not on x: the roll of
    its flywheel momentum is handed over, the pitch is not (it reads zero)."""
    config = NmpcConfig.finite_feet(com_height=COM_HEIGHT, strategies=Strategies.from_names("ankle,hip"))
    source = NmpcReference(config, _stepping_gait(), SOLES, num_steps=2,
                           loop=NmpcLoopConfig(momentum_only_with_slack=True))
    reference = _drive(source, 301, (0.0, 0.5, 0.0))
    assert np.abs(source.plan.slacks[2:]).max() > 0.0 and not np.abs(source.plan.slacks[:2]).max() > 0.0
    assert reference.angular_momentum_axes == (True, False, True)
    assert reference.angular_momentum[1] == 0.0 and abs(reference.body_rpy_rate[0]) > 0.01
    np.testing.assert_allclose(reference.angular_momentum[0], config.inertia_x * reference.body_rpy_rate[0])


def test_a_non_bool_momentum_task_switch_is_refused_by_name():
    from scenarios.config import ClosedLoopConfig
    from scenarios.errors import ConfigError

    with pytest.raises(ConfigError, match="ClosedLoopConfig.momentum_task_with_step"):
        ClosedLoopConfig(momentum_task_with_step="no")


def test_the_dcm_error_is_the_measured_minus_the_reference_dcm():
    """How far the robot ran from the plan being tracked: xi_measured - xi_reference on x and y, xi = c + c_dot /
    omega at the gait's CoM height; None before a plan."""
    from planner.ipf_model import natural_frequency

    source = _run_bridge(NmpcLoopConfig(), ticks=1)
    previous = np.zeros((3, 5))
    previous[0, :3] = [0.01, 0.01, COM_HEIGHT]
    previous[1, :3] = [0.05, 0.0, 0.0]
    measured = MeasuredState(0.0, np.array([0.04, 0.05, COM_HEIGHT]), np.array([0.1, -0.2, 0.0]), SOLES,
                             np.array([150.0, 150.0]), np.zeros(3))
    omega = natural_frequency(source.config.gravity, source.gait.com_height(0.0, source.config.com_height))
    np.testing.assert_allclose(source._dcm_error(0.0, measured, previous),
                               [0.03 + 0.05 / omega, 0.04 - 0.2 / omega], rtol=0, atol=1e-15)
    assert source._dcm_error(0.0, measured, None) is None


def _record_dcm_errors(source: NmpcReference) -> list:
    """Wraps the bridge's ``_dcm_error``: the list collects what it returns."""
    seen: list = []
    original = source._dcm_error

    def recording(t, measured, previous):
        seen.append(original(t, measured, previous))
        return seen[-1]

    source._dcm_error = recording
    return seen


def test_each_update_records_how_far_the_dcm_ran_from_the_plan_and_the_report_its_largest():
    """The measured CoM jumps to 0.3 m/s forward at 0.1 s, which no plan foresaw: the update records the DCM's
    distance from the reference (NaN at the first update), the report and its JSON the largest."""
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), _stepping_gait(), SOLES, num_steps=2)
    seen = _record_dcm_errors(source)
    _drive(source, 250, (0.3, 0.0, 0.0))
    series = source.report().series
    assert len(seen) == series.t.size == 3 and seen[0] is None
    assert np.isnan(series.dcm_error[0]).all()
    np.testing.assert_array_equal(series.dcm_error[1:], np.array(seen[1:]))
    assert series.dcm_error[1, 0] > 0.5 * 0.3 / 4.0  # the unforeseen velocity, over omega ~ 4.6 /s
    report = source.report()
    largest = float(np.linalg.norm(np.array(seen[1:]), axis=1).max())
    assert report.max_dcm_error_m == largest and report.figures_json()["max_dcm_error_m"] == largest
    assert report.series.to_json()["dcm_error"][1] == list(seen[1])


def test_the_step_timing_search_is_triggered_by_the_distance_of_the_dcm_from_the_plan():
    """The step-timing search gets |dcm_error| (0 before a plan)."""
    config = NmpcConfig.finite_feet(com_height=COM_HEIGHT, strategies=Strategies.from_names("ankle,step,timing"))
    source = NmpcReference(config, _stepping_gait(), SOLES, num_steps=2)
    seen = _record_dcm_errors(source)
    distances: list[float] = []
    original = source.timing.update

    def update(nmpc, state, dcm_error_m):
        distances.append(dcm_error_m)
        return original(nmpc, state, dcm_error_m)

    source.timing.update = update
    _drive(source, 150, (0.3, 0.0, 0.0), from_s=0.05)
    assert distances[0] == 0.0 and seen[0] is None
    assert distances[1:] == [float(np.linalg.norm(error)) for error in seen[1:]] and distances[1] > 0.01


def test_retiming_keeps_the_references_end_at_the_last_steps_touchdown():
    """After the contact schedule follows the NMPC's gait, the reference ends where the last scheduled step
    does (here the gait is unchanged: the same end)."""
    source = _run_bridge(NmpcLoopConfig(), ticks=1)
    end = source.end_time
    assert end == source.gait.step_end_time(source.num_steps - 1)
    source._retime(1)
    assert source.end_time == end


def _shortened_gait() -> GaitSchedule:
    """Stepping in place from 0.6 s with steps 0, 1 and 2 of 0.8, 0.6 and 0.7 s (later ones 0.8 s)."""
    return _stepping_gait().with_step_timing(0, 1.4, next_duration=0.6).with_step_timing(1, 2.0, next_duration=0.7)


def test_each_update_records_the_plans_first_cop_and_its_steps_times():
    """The record of an update holds the CoP of the plan's first sample, and (without the timing strategy) the
    touch-down and next step's duration of the gait it planned for, here one whose next steps were shortened."""
    gait = _shortened_gait()
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), gait, SOLES, num_steps=2)
    _drive(source, 250, (0.3, 0.0, 0.0))
    record, plan = source.updates[-1], source.plan
    np.testing.assert_array_equal(record.planned_cop, plan.cop[0])
    assert not np.array_equal(plan.cop[0], plan.cop[1])  # the pushed CoM moves the CoP between samples
    step = plan.step_index
    assert (record.touchdown_time, record.next_step_duration) == (gait.step_end_time(step),
                                                                   gait.step_duration(step + 1))
    assert step == 0 and len({gait.step_duration(j) for j in (-1, 0, 1)}) == 3  # 0.7, 0.8, 0.6 s


class _TimingStub:
    """A step-timing search that takes the NMPC's plan and reports the touch-down and next duration it is given
    (the NMPC's gait moved to them)."""

    def __init__(self, touchdown_s: float, next_duration_s: float) -> None:
        self.touchdown_s, self.next_duration_s = touchdown_s, next_duration_s

    def update(self, nmpc, state, dcm_error_m):
        from planner.step_timing import TimingDecision

        nmpc.gait = nmpc.gait.with_step_timing(state.step_index, self.touchdown_s, self.next_duration_s)
        plan = nmpc.update(state)
        return TimingDecision(plan, True, self.touchdown_s, self.next_duration_s, (), plan.stats.solve_time_s)


def test_a_timing_decision_retimes_the_contact_schedule_only_when_it_moves_a_step():
    """The contact schedule follows the step-timing decision: retimed when the touch-down or the next step's
    duration changes (and then to the new times), left alone when neither does; in steps 0 and 1 of a gait whose
    steps differ in duration, so that another step's duration is not taken for the next one's."""
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), _shortened_gait(), SOLES, num_steps=3)
    retimed: list[int] = []
    original = source._retime

    def spy(index):
        retimed.append(index)
        original(index)

    source._retime = spy
    for t, step in ((0.0, 0), (1.5, 1)):
        measured = MeasuredState(t, np.array([0.0, 0.0, COM_HEIGHT]), np.zeros(3), SOLES, np.array([150.0, 150.0]),
                                 np.zeros(3))
        state = source.nmpc_state(t, measured, np.zeros(2))
        assert state.step_index == step
        end, next_duration = source.gait.step_end_time(step), source.gait.step_duration(step + 1)
        for touchdown, duration, expected in ((end, next_duration, []), (end, next_duration - 0.05, [step]),
                                              (end + 0.05, next_duration, [step])):
            source.timing = _TimingStub(touchdown, duration)
            retimed.clear()
            source._plan(state, None)
            assert retimed == expected, (step, touchdown, duration)
            assert source.schedule.steps[step].touchdown_time == pytest.approx(touchdown)
            assert source.schedule.steps[step + 1].touchdown_time == pytest.approx(touchdown + duration)


def test_the_reference_holds_the_initial_yaw_at_rest_and_gives_the_plans_body_angles():
    """The NMPC plans roll and pitch only: the body's yaw reference is the initial yaw, with zero rate and
    acceleration (and no yaw momentum rate); roll and pitch, their rates and accelerations are the plan's."""
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), _stepping_gait(), SOLES, num_steps=2,
                           initial_yaw=0.3)
    reference = _drive(source, 150, (0.3, 0.0, 0.0))
    channels = source._channels(0.149)
    assert reference.body_rpy[2] == 0.3 and reference.body_rpy_rate[2] == 0.0
    assert reference.body_rpy_acceleration[2] == 0.0 and reference.angular_momentum_rate[2] == 0.0
    np.testing.assert_array_equal(reference.body_rpy[:2], channels[0, 3:])
    np.testing.assert_array_equal(reference.body_rpy_rate[:2], channels[1, 3:])
    np.testing.assert_array_equal(reference.body_rpy_acceleration[:2], channels[2, 3:])
    assert abs(reference.body_rpy_rate[1]) > 0.0  # the plans lean the flywheel after the CoM's jump


def test_the_references_com_rows_are_the_channels_and_each_tick_gets_its_own_vectors():
    """The CoM's position, velocity and acceleration are the sampled channels' rows, bit for bit; the vectors of
    one tick are not those of the next (each tick writes a new array), and none overlaps another."""
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), _stepping_gait(), SOLES, num_steps=2)
    reference = _drive(source, 150, (0.3, 0.0, 0.0))
    channels = source._channels(0.149)
    for row, vector in enumerate((reference.com_position, reference.com_velocity, reference.com_acceleration)):
        np.testing.assert_array_equal(vector, channels[row, :3])
    vectors = (reference.com_position, reference.com_velocity, reference.com_acceleration, reference.body_rpy,
               reference.body_rpy_rate, reference.body_rpy_acceleration, reference.angular_momentum_rate)
    kept = [vector.copy() for vector in vectors]
    following = source.reference(0.150, MeasuredState(0.150, np.array([0.0, 0.0, COM_HEIGHT]),
                                                      np.array([0.3, 0.0, 0.0]), SOLES, np.array([150.0, 150.0]),
                                                      np.zeros(3)))
    for vector, before in zip(vectors, kept):
        np.testing.assert_array_equal(vector, before)
        assert not np.shares_memory(vector, following.com_position)
    for i, first in enumerate(vectors):
        assert all(not np.shares_memory(first, second) for second in vectors[i + 1:])


@pytest.mark.parametrize("axes", [(False, True, True), (True, False, True), (False, False, True)])
def test_each_axis_of_the_momentum_is_handed_over_by_its_own_flag(axes):
    """With the roll and the pitch of the plan both turning, each of the momentum's x and y reads I times its
    angle's rate when its axis is handed over and zero when it is not, whatever the other axes' flags; z is zero."""
    config = NmpcConfig.finite_feet(com_height=COM_HEIGHT, strategies=Strategies.from_names("ankle,hip"))
    source = NmpcReference(config, _stepping_gait(), SOLES, num_steps=2,
                           loop=NmpcLoopConfig(momentum_only_with_slack=True))
    _drive(source, 301, (0.4, 0.5, 0.0))
    source._momentum_axes = axes  # kept until the next update (0.4 s)
    t = 0.301
    reference = source.reference(t, MeasuredState(t, np.array([0.0, 0.0, COM_HEIGHT]), np.array([0.4, 0.5, 0.0]),
                                                  SOLES, np.array([150.0, 150.0]), np.zeros(3)))
    rates = reference.body_rpy_rate
    assert abs(rates[0]) > 0.01 and abs(rates[1]) > 0.01
    assert reference.angular_momentum_axes == axes
    expected = [config.inertia_x * rates[0] if axes[0] else 0.0, config.inertia_y * rates[1] if axes[1] else 0.0, 0.0]
    assert reference.angular_momentum.tolist() == expected


def test_an_update_record_keeps_the_plans_first_entries():
    """Each update's record carries the plan's next step (planned and nominal), its first CoP and support, and
    its slacks, as copies (the plan's own arrays are not the record's)."""
    source = NmpcReference(NmpcConfig.finite_feet(com_height=COM_HEIGHT), _stepping_gait(), SOLES, num_steps=2)
    _drive(source, 250, (0.3, 0.1, 0.0))
    record, plan = source.updates[-1], source.plan
    assert record.time == pytest.approx(0.2)
    assert not np.array_equal(plan.step_locations_ref[0], plan.step_locations_ref[1])
    for kept, planned in ((record.step_location, plan.step_locations[0]),
                          (record.step_location_ref, plan.step_locations_ref[0]), (record.planned_cop, plan.cop[0]),
                          (record.support_location, plan.support_location[0]), (record.slacks, plan.slacks)):
        np.testing.assert_array_equal(kept, planned)
        assert not np.shares_memory(kept, planned)
