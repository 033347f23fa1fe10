"""The hip strategy (the IPF flywheel = the upper body turned through the waist) in the closed loop.

Fast: the flywheel derived from the model lies between the upper body's own inertia and its inertia about the
waist, its bounds inside the waist joints' ranges and torque limits; with ``hip`` off the NMPC keeps the flywheel
at its reference (upright, at rest) under a push, and with it on it turns it. Slow (closed loop): with ``hip``
off the planned flywheel and its momentum stay zero for the whole pushed run, and with it on and the
angular-momentum task in the QP the measured centroidal angular momentum follows the planned flywheel momentum.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, NmpcLimits, NmpcState, Strategies
from scenarios.config import ROLL_PLAN_CONSISTENCY_WEIGHT, ClosedLoopConfig
from scenarios.flywheel import FlywheelDerivation, upper_body_flywheel

PUSHED_VELOCITY = np.array([0.45, 0.0, 0.0])
"""CoM velocity [m/s] right after a 0.1 s, 140 N forward push (delta-v 0.454 m/s)."""


HELD_TOLERANCE = 1e-12
"""A body angle [rad] (rate [rad/s], acceleration [rad/s^2], momentum [N m s]) this small is the held reference."""


def _pushed_state(config, gait: GaitSchedule) -> NmpcState:
    """Early in the first single support on the left foot, the CoM over the sole and moving forward."""
    time = gait.liftoff_time(0) + 0.1
    sole = np.array([0.0, 0.0726, 0.0])
    com = np.array([0.0, 0.06, config.com_height])
    return NmpcState(time=time, com_pos=com, com_vel=PUSHED_VELOCITY.copy(), theta=np.zeros(2),
                     theta_rate=np.zeros(2), support_foot_pos=sole, support_side="left",
                     step_index=int(gait.step_index(time)))


def test_flywheel_is_the_upper_body_within_the_waist_limits(robot) -> None:
    import pinocchio as pin

    flywheel, derivation = upper_body_flywheel(), FlywheelDerivation()
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, robot.q_reference)
    pin.crba(model, data, robot.q_reference)
    root = model.getJointId(derivation.roll_joint)
    upper = data.oMi[root].act(data.Ycrb[root])
    # the reduced-mass term lies between the upper body's own inertia and its inertia about the waist
    lever = upper.lever - data.oMi[root].translation
    about_waist_x = upper.inertia[0, 0] + upper.mass * (lever[1] ** 2 + lever[2] ** 2)
    about_waist_y = upper.inertia[1, 1] + upper.mass * (lever[0] ** 2 + lever[2] ** 2)
    assert upper.inertia[1, 1] < flywheel.inertia_y < about_waist_y
    assert upper.inertia[0, 0] < flywheel.inertia_x < about_waist_x
    for joint, (low, high), torque in ((derivation.roll_joint, flywheel.roll_range, flywheel.roll_torque),
                                       (derivation.pitch_joint, flywheel.pitch_range, flywheel.pitch_torque)):
        index = model.joints[model.getJointId(joint)].idx_q
        assert model.lowerPositionLimit[index] < low < 0.0 < high < model.upperPositionLimit[index]
        assert 0.0 < torque < robot.torque_limits[model.joints[model.getJointId(joint)].idx_v - 6]
    nmpc = ClosedLoopConfig().nmpc  # the closed loop takes the pitch flywheel; the roll keeps the paper's
    assert nmpc.inertia_y == flywheel.inertia_y and nmpc.inertia_x == NmpcConfig().inertia_x
    assert nmpc.limits.pitch_range == flywheel.pitch_range
    assert nmpc.limits.pitch_torque_range == (-flywheel.pitch_torque, flywheel.pitch_torque)
    assert nmpc.limits.roll_range == NmpcLimits().roll_range


@pytest.mark.parametrize("strategies, hip_alone", [
    ("ankle,hip", True), ("hip", True), ("ankle,hip,height", True), ("ankle", False), ("ankle,step", False),
    ("ankle,hip,step", False), ("ankle,hip,step,height,timing", False), (None, False)])
def test_where_the_hip_holds_alone_the_plan_starts_from_the_measured_upper_body_with_the_models_roll(
        strategies: str | None, hip_alone: bool) -> None:
    """Hip on and step off: the bridge feeds the measured upper-body angles to the NMPC, the roll flywheel is the
    model's and the plan's roll pays for departing from the previous plan; everywhere else (and with ``HipAlone``
    switched off, and on point feet) none of these."""
    from dataclasses import replace

    from scenarios.config import CLOSED_LOOP_PRESETS, HipAlone

    flywheel = upper_body_flywheel()
    chosen = None if strategies is None else Strategies.from_names(strategies)
    for closed_loop, applies in ((ClosedLoopConfig(), hip_alone),
                                 (replace(ClosedLoopConfig(), hip_alone=HipAlone(False, False, 0.0)), False),
                                 (CLOSED_LOOP_PRESETS["point-feet"], False)):
        config = closed_loop.for_strategies(chosen)
        assert config.bridge.body_angle_feedback is applies
        if applies:
            assert config.nmpc.inertia_x == flywheel.inertia_x
            assert config.nmpc.limits.roll_range == flywheel.roll_range
            assert config.nmpc.limits.roll_torque_range == (-flywheel.roll_torque, flywheel.roll_torque)
            assert config.nmpc.weights.consistency == (0.0, 0.0, 0.0, ROLL_PLAN_CONSISTENCY_WEIGHT, 0.0)
        else:
            assert config.nmpc.inertia_x == closed_loop.nmpc.inertia_x
            assert config.nmpc.limits.roll_range == closed_loop.nmpc.limits.roll_range
            assert config.nmpc.weights.consistency == (0.0,) * 5
        # the pitch flywheel is the closed loop's either way
        assert config.nmpc.inertia_y == closed_loop.nmpc.inertia_y
    each = replace(ClosedLoopConfig(), hip_alone=HipAlone(model_roll_flywheel=False)).for_strategies(
        Strategies.from_names("ankle,hip"))
    assert each.bridge.body_angle_feedback and each.nmpc.inertia_x == ClosedLoopConfig().nmpc.inertia_x
    each = replace(ClosedLoopConfig(), hip_alone=HipAlone(body_angle_feedback=False)).for_strategies(
        Strategies.from_names("ankle,hip"))
    assert not each.bridge.body_angle_feedback and each.nmpc.inertia_x == flywheel.inertia_x
    each = replace(ClosedLoopConfig(), hip_alone=HipAlone(roll_plan_consistency=0.0)).for_strategies(
        Strategies.from_names("ankle,hip"))
    assert each.bridge.body_angle_feedback and each.nmpc.weights.consistency == (0.0,) * 5


@pytest.mark.parametrize("scenario, feet, applies", [("push", "finite", True), ("push", "point", False),
                                                     ("point-feet", "point", False), ("point-feet", "finite", True)])
def test_a_run_takes_hip_alone_with_the_nmpc_of_its_feet(scenario: str, feet: str, applies: bool) -> None:
    """A run on the other foot type than its scenario's gets that foot type's NMPC and what it adds where the hip
    holds alone: on point feet nothing (the paper's roll, the reference's own flywheel state)."""
    from scenarios.experiment import Experiment, resolve
    from scenarios.run import robot_facts

    facts = robot_facts()
    resolved = resolve(Experiment(scenario, feet=feet, strategies=Strategies.from_names("hip,height")),
                       facts.mass_kg * facts.gravity, facts.mass_kg)
    assert resolved.config.bridge.body_angle_feedback is applies
    assert (resolved.config.nmpc.inertia_x == upper_body_flywheel().inertia_x) is applies


def test_hip_alone_switches_that_are_not_bools_are_refused_by_name() -> None:
    from scenarios.config import HipAlone
    from scenarios.errors import ConfigError

    with pytest.raises(ConfigError, match="HipAlone.body_angle_feedback"):
        HipAlone(body_angle_feedback="yes")
    with pytest.raises(ConfigError, match="HipAlone.model_roll_flywheel"):
        HipAlone(model_roll_flywheel=1)
    with pytest.raises(ConfigError, match="ClosedLoopConfig.hip_alone"):
        ClosedLoopConfig(hip_alone=True)
    for bad in (-1.0, math.nan, math.inf, True, "300"):
        with pytest.raises(ConfigError, match="HipAlone.roll_plan_consistency"):
            HipAlone(roll_plan_consistency=bad)


@pytest.mark.parametrize("hip", [False, True])
def test_planned_flywheel_stays_at_its_reference_with_hip_off(hip: bool) -> None:
    gait = GaitSchedule()
    config = ClosedLoopConfig().nmpc.with_(strategies=Strategies(hip=hip, step=False, height=False))
    nmpc = Nmpc(config, gait, solver="quadprog")
    plan = nmpc.update(_pushed_state(config, gait))
    if not hip:  # the held channel is not optimised: only the QP's round-off (measured 7e-19 rad) is left
        for values in (plan.theta, plan.theta_rate, plan.theta_acc):
            np.testing.assert_allclose(values, 0.0, rtol=0, atol=HELD_TOLERANCE)
    else:  # the push is answered by a forward pitch of the upper body (measured: 0.31 rad at the 3rd sample)
        assert plan.theta[:, 1].max() > 0.1


def _push_run(strategies: str, force_N: float, momentum_task_weight: float | None = None,
              body_angle_feedback: bool | None = None):
    """The push scenario, 3.4 s, a forward push at 2.4 s; with ``momentum_task_weight``, the closed loop's QP with
    the angular-momentum task of that weight, and with ``body_angle_feedback`` that bridge setting."""
    from dataclasses import replace

    from scenarios.experiment import Experiment
    from scenarios.run import _source, build_loop, robot_facts, run_experiment, run_loop
    from sim.push import Push

    experiment = Experiment("push", push=Push(force_N, 0.0, 2.4, 0.1), duration_s=3.4,
                            strategies=Strategies.from_names(strategies))
    if momentum_task_weight is None:
        return run_experiment(experiment).loop
    from scenarios.experiment import resolve

    facts = robot_facts()
    resolved = resolve(experiment, facts.mass_kg * facts.gravity, facts.mass_kg)
    wbc = resolved.config.wbc
    wbc = replace(wbc, weights=replace(wbc.weights, angular_momentum_tracking=momentum_task_weight))
    bridge = resolved.config.bridge
    if body_angle_feedback is not None:
        bridge = replace(bridge, body_angle_feedback=body_angle_feedback)
    resolved = replace(resolved, config=replace(resolved.config, wbc=wbc, bridge=bridge))
    setup = build_loop(resolved.feet, None, wbc)
    source, _ = _source(resolved, setup)
    return run_loop(setup, source, resolved.duration_s, (resolved.push,))[0]


@pytest.mark.slow
def test_with_hip_off_no_angular_momentum_is_planned_in_a_pushed_run() -> None:
    series = _push_run("ankle,step", 140.0).series
    assert series.t.size > 300
    for values in (series.angular_momentum_ref, series.angular_momentum_rate_ref, series.body_rpy_ref[:, :2],
                   series.cmp_offset_ref):
        np.testing.assert_allclose(values, 0.0, rtol=0, atol=HELD_TOLERANCE)


REALISED_MOMENTUM_TOLERANCE = 0.3
"""Root-mean-square error of the measured centroidal angular momentum about the pitch axis against the planned
flywheel momentum, as a share of the planned one's root mean square, over the 0.4 s from when the plan leans the
upper body (|L_ref| > 0.3 N m s) [-], with the angular-momentum task (weight 1) and the plan starting from its own
flywheel state: measured 0.22 at 150 N (0.46 without the task: the torso's orientation task alone realises
less). With body-angle feedback (what runs with the hip alone, ``HipAlone``) the plan leans 0.1 s earlier, while
the push's own momentum (about 0.9 N m s, the legs turning forward about the feet) is still in the robot: 1.36."""
LEAN_START_MOMENTUM = 0.3
"""Planned pitch momentum [N m s] that marks the start of the hip strategy's lean."""
LEAN_WINDOW_S = 0.4
"""Length of the compared window [s]."""


@pytest.mark.slow
def test_with_hip_on_the_momentum_task_realises_the_planned_flywheel_momentum() -> None:
    """150 N forward (above what {ankle} alone recovers, 143.8 N): the plan leans the upper body and, with the
    angular-momentum task, the measured momentum follows the planned one (the push's own 0.7 N m s, which the plan
    does not know, is damped out by then)."""
    series = _push_run("ankle,hip", 150.0, momentum_task_weight=1.0, body_angle_feedback=False).series
    planned_all = series.angular_momentum_ref[:, 1]
    assert np.abs(planned_all).max() > 1.0  # the plan uses the flywheel [N m s]
    start = series.t[np.argmax(np.abs(planned_all) > LEAN_START_MOMENTUM)]
    window = (series.t >= start) & (series.t < start + LEAN_WINDOW_S)
    planned, measured = planned_all[window], series.angular_momentum[window, 1]
    error = np.sqrt(np.mean((measured - planned) ** 2)) / np.sqrt(np.mean(planned ** 2))
    assert error < REALISED_MOMENTUM_TOLERANCE


@pytest.mark.parametrize("strategies, bounded", [
    ("ankle,hip,step", True), ("ankle,hip,step,height,timing", True), ("hip,step", True), ("ankle,hip", False),
    ("ankle,hip,height", False), ("ankle,step", False), ("ankle,step,height,timing", False), (None, False)])
def test_with_the_hip_and_the_step_on_the_planned_pitch_rate_is_bounded(strategies: str | None,
                                                                        bounded: bool) -> None:
    """``ClosedLoopConfig.forward_pitch_rate_with_step`` reaches the NMPC exactly where the hip and the step strategy
    are both on; at inf nowhere."""
    import math
    from dataclasses import replace

    from scenarios.config import FORWARD_PITCH_RATE_WITH_STEP

    chosen = None if strategies is None else Strategies.from_names(strategies)
    config = ClosedLoopConfig().for_strategies(chosen)
    assert config.nmpc.limits.forward_pitch_rate_max == (FORWARD_PITCH_RATE_WITH_STEP if bounded else math.inf)
    unbounded = replace(ClosedLoopConfig(), forward_pitch_rate_with_step=math.inf).for_strategies(chosen)
    assert unbounded.nmpc.limits.forward_pitch_rate_max == math.inf
    halved = replace(ClosedLoopConfig(), forward_pitch_rate_with_step=FORWARD_PITCH_RATE_WITH_STEP / 2)
    assert halved.for_strategies(chosen).nmpc.limits.forward_pitch_rate_max == (
        FORWARD_PITCH_RATE_WITH_STEP / 2 if bounded else math.inf)


@pytest.mark.parametrize("scenario, feet", [("push", "finite"), ("push", "point"), ("point-feet", "point"),
                                            ("point-feet", "finite")])
def test_a_run_with_the_hip_and_the_step_takes_the_forward_pitch_rate_max_of_its_feet(scenario: str, feet: str) -> None:
    from scenarios.config import CLOSED_LOOP_PRESETS
    from scenarios.experiment import Experiment, resolve
    from scenarios.run import robot_facts

    facts = robot_facts()
    resolved = resolve(Experiment(scenario, feet=feet, strategies=Strategies.from_names("ankle,hip,step")),
                       facts.mass_kg * facts.gravity, facts.mass_kg)
    preset = CLOSED_LOOP_PRESETS["point-feet" if feet == "point" else "finite-feet"]
    assert resolved.config.nmpc.limits.forward_pitch_rate_max == preset.forward_pitch_rate_with_step


@pytest.mark.parametrize("bound", [0.0, -1.0, float("nan"), "1", True])
def test_a_forward_pitch_rate_with_step_that_is_not_positive_is_refused_by_name(bound) -> None:
    from scenarios.errors import ConfigError

    with pytest.raises(ConfigError, match="ClosedLoopConfig.forward_pitch_rate_with_step"):
        ClosedLoopConfig(forward_pitch_rate_with_step=bound)


@pytest.mark.parametrize("strategies, held", [
    ("ankle,hip,step", True), ("ankle,hip,step,height,timing", True), ("ankle,hip", False),
    ("ankle,step,height,timing", False), (None, False)])
def test_the_roll_is_held_where_the_hip_and_the_step_are_on_only_when_configured(strategies: str | None,
                                                                                held: bool) -> None:
    """``ClosedLoopConfig.roll_flywheel_with_step`` False (the default) holds the NMPC's roll exactly where the hip
    and the step strategy are both on; True nowhere; the point-feet preset keeps the roll."""
    from dataclasses import replace

    from scenarios.config import CLOSED_LOOP_PRESETS

    chosen = None if strategies is None else Strategies.from_names(strategies)
    assert ClosedLoopConfig().for_strategies(chosen).nmpc.roll_flywheel is not held
    with_roll = replace(ClosedLoopConfig(), roll_flywheel_with_step=True).for_strategies(chosen)
    assert with_roll.nmpc.roll_flywheel
    assert CLOSED_LOOP_PRESETS["point-feet"].for_strategies(chosen).nmpc.roll_flywheel


@pytest.mark.parametrize("value", [0, 1, "no", None])
def test_a_roll_flywheel_with_step_that_is_not_a_bool_is_refused_by_name(value) -> None:
    from scenarios.errors import ConfigError

    with pytest.raises(ConfigError, match="ClosedLoopConfig.roll_flywheel_with_step"):
        ClosedLoopConfig(roll_flywheel_with_step=value)


@pytest.mark.slow
def test_the_forward_pitch_rate_bound_changes_the_run_read_back_from_its_json(monkeypatch) -> None:
    """{ankle, hip, step}, 175 N forward at 2.4 s, 3.4 s simulated: the run's JSON body-pitch reference leans forward
    at most at the bound (measured 1.000 rad/s), unbounded at 2.6 rad/s (measured)."""
    import math
    from dataclasses import replace

    import scenarios.config as closed_loop
    from scenarios.experiment import Experiment
    from scenarios.result_json import run_result_json
    from scenarios.run import run_experiment
    from sim.push import Push

    rates = {}
    for bound in (closed_loop.FORWARD_PITCH_RATE_WITH_STEP, math.inf):
        preset = replace(closed_loop.CLOSED_LOOP_PRESETS["finite-feet"], forward_pitch_rate_with_step=bound)
        monkeypatch.setitem(closed_loop.CLOSED_LOOP_PRESETS, "finite-feet", preset)
        result = run_experiment(Experiment("push", strategies=Strategies.from_names("ankle,hip,step"),
                                           duration_s=3.4, push=Push(175.0, 0.0, 2.4, 0.1)))
        series = run_result_json(result)["series"]
        pitch = np.asarray(series["body_rpy_ref"])[:, 1]
        rates[bound] = float(np.max(np.diff(pitch) / np.diff(np.asarray(series["t"]))))
    assert rates[closed_loop.FORWARD_PITCH_RATE_WITH_STEP] == pytest.approx(closed_loop.FORWARD_PITCH_RATE_WITH_STEP,
                                                                           abs=1e-6)
    assert rates[math.inf] > 2.0
