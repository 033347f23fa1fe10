"""Experiments are resolved into exactly what runs, or refused with one line naming what cannot run."""

from __future__ import annotations

import pytest

from planner import Strategies
from scenarios.errors import ConfigError
from scenarios.experiment import MAX_PUSH_FORCE_WEIGHTS, Experiment, resolve
from scenarios.registry import DEFAULT_PUSH
from sim.push import Push

WEIGHT_N = 302.7  # 30.854 kg x 9.81 m/s^2


def test_the_scenario_push_extends_the_run_to_the_recovery_time():
    resolved = resolve(Experiment("push"), WEIGHT_N)
    assert resolved.push == DEFAULT_PUSH and resolved.duration_s == 10.0
    late = resolve(Experiment("push", push=Push(100.0, 0.0, 7.0, 0.1)), WEIGHT_N)
    assert late.duration_s == pytest.approx(11.1)  # 7.1 s + the 4 s recovery time
    assert resolve(Experiment("push", push=None), WEIGHT_N).push is None
    assert resolve(Experiment("push", push=Push(0.0, 0.0, 2.4, 0.1)), WEIGHT_N).push is None  # 0 N: no push


def test_gait_and_feet_overrides_are_applied():
    resolved = resolve(Experiment("walk", step_period_s=0.6, step_length_m=0.1, feet="point"), WEIGHT_N)
    assert (resolved.spec.step_period, resolved.spec.step_length, resolved.feet) == (0.6, 0.1, "point")
    assert resolved.config.nmpc.cop_x_bounds == (0.0, 0.0)  # the point-feet NMPC follows the feet
    assert resolved.num_steps == 18  # ceil((10.4 - 0.6) / 0.6) + 1
    assert resolve(Experiment("stairs"), WEIGHT_N).config.wbc.weights.leg_posture == pytest.approx(0.005)


def test_strategies_and_weights_reach_the_nmpc_only():
    resolved = resolve(Experiment("push", strategies=Strategies.from_names("ankle,hip"),
                                  weights_preset="finite-feet"), WEIGHT_N)
    assert resolved.strategies.label == "ankle,hip"
    assert resolved.config.nmpc.weights.slack == pytest.approx(5e8)  # Table II's lambda
    assert resolve(Experiment("push", planner="lip"), WEIGHT_N).strategies is None


def test_the_solvers_asked_for_reach_the_nmpc_and_the_whole_body_qp():
    default = resolve(Experiment("push"), WEIGHT_N).config
    assert (default.bridge.solver, default.wbc.solver.backend) == ("daqp", "daqp")
    asked = resolve(Experiment("push", nmpc_solver="proxqp", wbc_solver="proxqp"), WEIGHT_N).config
    assert (asked.bridge.solver, asked.wbc.solver.backend) == ("proxqp", "proxqp")
    assert asked.wbc.weights == default.wbc.weights and asked.nmpc == default.nmpc  # nothing else changes
    lip = resolve(Experiment("push", planner="lip", wbc_solver="proxqp"), WEIGHT_N).config
    assert lip.wbc.solver.backend == "proxqp"
    stand = resolve(Experiment("stand", wbc_solver="proxqp"), WEIGHT_N).config
    assert stand.wbc.solver.backend == "proxqp"
    stairs = resolve(Experiment("stairs", nmpc_solver="daqp"), WEIGHT_N).config
    assert stairs.bridge.solver == "daqp" and stairs.wbc.weights.leg_posture == pytest.approx(0.005)
    assert resolve(Experiment("push", nmpc_solver="daqp"), WEIGHT_N).solver_names() == {"nmpc": "daqp",
                                                                                         "whole_body": "daqp"}
    assert resolve(Experiment("stand", wbc_solver="proxqp"), WEIGHT_N).solver_names() == {"nmpc": None,
                                                                                          "whole_body": "proxqp"}


@pytest.mark.parametrize("name, timing", [("push", True), ("step-in-place", True), ("walk", True),
                                          ("stairs", False), ("passage", False), ("point-feet", False)])
def test_without_strategies_a_scenario_runs_its_own(name, timing):
    """Step timing is the default where it was measured better (flat ground, finite feet); elsewhere the paper's
    four strategies with fixed timing."""
    strategies = resolve(Experiment(name), WEIGHT_N).strategies
    assert strategies == Strategies(timing=timing)
    paper = resolve(Experiment(name, strategies=Strategies()), WEIGHT_N).strategies
    assert paper == Strategies() and not paper.timing


@pytest.mark.parametrize(
    "experiment, message",
    [
        (Experiment("push", duration_s=2.0), "does not fall inside the 2 s run"),
        (Experiment("push", push=Push(100.0, 0.0, 5.0, 0.1), duration_s=3.0), "from 5 s to 5.1 s"),
        (Experiment("push", push=Push(MAX_PUSH_FORCE_WEIGHTS * WEIGHT_N + 1.0, 0.0, 2.4, 0.1)), "times the robot's"),
        (Experiment("push", step_period_s=0.05), "shorter than the NMPC interval"),
        (Experiment("walk", step_length_m=0.5), "outside the reach"),
        (Experiment("stairs", planner="lip"), "LIP baseline"),
        (Experiment("push", planner="lip", strategies=Strategies()), "NMPC only"),
        (Experiment("push", planner="rrt"), "unknown planner 'rrt'"),
        (Experiment("stand", planner="lip"), "--planner does not apply to 'stand'"),
        (Experiment("sway", weights_preset="finite-feet"), "[weights] does not apply"),
        (Experiment("stand", feet="point"), "point feet cannot stand"),
        (Experiment("moonwalk"), "unknown scenario 'moonwalk'"),
        (Experiment("push", feet="hooves"), "unknown feet 'hooves'"),
        (Experiment("push", weights_preset="heavy"), "unknown weights preset 'heavy'"),
        (Experiment("ipf-point-feet"), "IPF simulation"),
        (Experiment("push", nmpc_solver="cvxopt"), "unknown NMPC QP solver 'cvxopt'"),
        (Experiment("push", wbc_solver="quadprog"), "unknown whole-body QP solver 'quadprog'"),
        (Experiment("stand", wbc_solver="osqp"), "unknown whole-body QP solver 'osqp'"),
        (Experiment("push", planner="lip", nmpc_solver="proxqp"), "--nmpc-solver ([solvers] nmpc) applies to the NMPC only"),
        (Experiment("sway", nmpc_solver="proxqp"), "--nmpc-solver ([solvers] nmpc) does not apply to 'sway'"),
    ],
)
def test_what_cannot_run_as_asked_is_refused_by_name(experiment, message):
    with pytest.raises(ConfigError) as error:
        resolve(experiment, WEIGHT_N)
    assert message in str(error.value) and "\n" not in str(error.value)
