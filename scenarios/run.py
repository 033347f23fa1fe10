"""Running closed-loop experiments: build the MuJoCo scene, the controller and the reference source, run the
:class:`~sim.closed_loop.ClosedLoop`, and judge the result.

:func:`run_experiment` runs what a user asks for (an :class:`~scenarios.experiment.Experiment`) and returns a
:class:`~scenarios.result.RunResult`. :func:`build_loop` and :func:`run_loop` are the two steps underneath, for
tests and benchmarks that bring their own reference source or controller settings.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import mujoco
import numpy as np

from controller.config import WbcConfig
from controller.initial_posture import com_over_soles_configuration
from controller.locomotion import LocomotionController
from controller.reference import ReferenceSource
from controller.robot_model import RobotModel
from controller.warm_up import load_kernels_once
from scenarios.experiment import Experiment, ResolvedExperiment, resolve
from scenarios.nmpc_reference import NmpcReference
from scenarios.phase import push_phase
from scenarios.registry import StandingScenario, SteppingScenario
from scenarios.result import AppliedPush, LoopRun, Provenance, RunResult, push_side
from scenarios.sources import InitialState, lip_source, nmpc_source, standing_source
from scenarios.step_geometry import lateral_step_limits
from scenarios.verdict import judge
from sim.closed_loop import ClosedLoop, LoopPause
from sim.observers import (
    Observer,
    PushObserver,
    SlipObserver,
    SolverObserver,
    SupportCopObserver,
    TimingObserver,
    TorqueObserver,
)
from sim.push import Push, PushSchedule
from sim.series import SeriesObserver
from sim.scene import ROBOT_XML, RobotFacts, Terrain, load_model, reset_to_keyframe
from sim.state import mujoco_to_pinocchio, pinocchio_to_mujoco

STANDING_SPEED_WINDOW_S = 1.0
"""Window of the final CoM speed of a standing run, which has no step period [s]."""


@dataclass
class LoopSetup:
    """A MuJoCo scene with the robot at its initial state and a whole-body controller for it.

    Attributes:
        model, data: the MuJoCo scene and its data.
        facts: mass, gravity and sole sizes read from the model.
        controller: the whole-body controller, its model updated to the initial state.
        initial: the initial CoM and soles, for the reference sources.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    facts: RobotFacts
    controller: LocomotionController
    initial: InitialState


def build_loop(feet: str = "finite", terrain: Terrain | None = None, wbc: WbcConfig = WbcConfig(), seed: int = 0,
               qp: object | None = None) -> LoopSetup:
    """The scene of ``feet`` and ``terrain`` with the robot at the stand keyframe (perturbed by ``seed``), and a
    controller with ``wbc`` (``qp``: a QP workspace to use instead of the configured one, for tests)."""
    model = load_model(feet=feet, terrain=terrain)
    data = mujoco.MjData(model)
    reset_to_keyframe(model, data, seed)
    dt = float(model.opt.timestep)
    robot = RobotModel.from_mjcf(ROBOT_XML)
    if feet == "point":  # point feet cannot balance on their own: start with the CoM above the contact points
        q_start, _ = mujoco_to_pinocchio(data.qpos, data.qvel)
        q_balanced = com_over_soles_configuration(robot, q_start, wbc.pelvis_frame)
        qvel = data.qvel.copy()
        data.qpos[:], _ = pinocchio_to_mujoco(q_balanced, np.zeros(robot.nv))
        data.qvel[:] = qvel
        mujoco.mj_forward(model, data)
        robot.q_reference = q_balanced.copy()
    extra = {} if qp is None else {"qp": qp}
    controller = LocomotionController(robot, replace(wbc, dt=dt), point_feet=(feet == "point"), **extra)
    q, v = mujoco_to_pinocchio(data.qpos, data.qvel)
    controller.update_model(q, v)
    facts = RobotFacts.from_model(model)
    soles = np.stack([robot.sole_translation(k).copy() for k in range(2)])
    initial = InitialState(robot.com_pos.copy(), soles, facts.mass_kg, facts.gravity, dt)
    return LoopSetup(model, data, facts, controller, initial)


def run_loop(
    setup: LoopSetup,
    source: ReferenceSource,
    duration_s: float,
    pushes: Sequence[Push] = (),
    record_series: bool = True,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
    extra_observers: Sequence[Observer] = (),
    at_push: Callable[[], Push] | None = None,
    sample_momentum: bool = True,
    full_series: bool = True,
) -> tuple[LoopRun, PushObserver]:
    """Run the closed loop of ``setup`` with ``source`` for ``duration_s`` and return what it measured, and
    the stance foot at each push. ``extra_observers`` watch every tick too (tests, analyses). ``at_push``:
    called once just before the first push acts; the push it returns is applied instead of ``pushes[0]``
    (which must be the only push), and must not act earlier. ``sample_momentum``: the series sample the
    angular-momentum chain too (off where only the verdict reads the series). ``full_series``: False samples only
    the series' time and CoM, what the verdict reads (the other fields stay empty, the momentum chain's too)."""
    model, data, controller = setup.model, setup.data, setup.controller
    robot, wbc = controller.robot, controller.wbc
    schedule = PushSchedule(model, pushes)
    observers = {
        "torque": TorqueObserver(robot.torque_limits), "slip": SlipObserver(),
        "support_cop": SupportCopObserver(setup.facts.sole_half_sizes), "solver": SolverObserver(),
        "timing": TimingObserver(), "push": PushObserver(schedule),
    }
    if record_series:
        observers["series"] = SeriesObserver(schedule, setup.facts.gravity,
                                             sample_momentum=sample_momentum and full_series,
                                             verdict_only=not full_series)
    torso = wbc.config.body_rotation == "torso" and wbc.torso_id is not None
    loop = ClosedLoop(model, data, controller, source, schedule, (*observers.values(), *extra_observers),
                      body_frame=wbc.torso_id if torso else wbc.pelvis_id)
    pause = None
    if at_push is not None:
        if len(pushes) != 1:
            raise ValueError(f"a run branched at its push needs exactly one push, got {len(pushes)}")
        first = schedule.first_active_step()
        assert first is not None
        pause = LoopPause(first, lambda: schedule.replace_push(0, at_push(), first))
    load_kernels_once(controller)  # before the loop's clock starts
    outcome = loop.run(duration_s, progress, stop_requested, pause)
    q, v = mujoco_to_pinocchio(data.qpos, data.qvel) if np.isfinite(data.qpos).all() else (robot.q, robot.v)
    robot.update(q, v)
    run = LoopRun(
        outcome=outcome, torque=observers["torque"].report(), slip=observers["slip"].report(),
        support_cop=observers["support_cop"].report(), solver=observers["solver"].report(),
        timing=observers["timing"].report(),
        series=observers["series"].report() if record_series else None,
        com_initial=setup.initial.com.copy(), com_final=robot.com_pos.copy(),
        controller_rate_hz=1.0 / float(model.opt.timestep), steps_completed=source.steps_completed(outcome.sim_time_s),
        mass_kg=setup.facts.mass_kg, wbc_qp_backend=wbc.config.solver.backend,
    )
    return run, observers["push"]


def _source(resolved: ResolvedExperiment, setup: LoopSetup) -> tuple[ReferenceSource, float | None]:
    """The reference source of the experiment and its step period [s] (None when standing)."""
    spec = resolved.spec
    if isinstance(spec, StandingScenario):
        return standing_source(spec, setup.initial), None
    assert isinstance(spec, SteppingScenario)
    if resolved.planner == "lip":
        lip = lip_source(spec, resolved.duration_s, resolved.num_steps, setup.controller.wbc.config, setup.initial)
        return lip, lip.gait.step_period
    assert resolved.strategies is not None
    robot = setup.controller.robot
    lateral = lateral_step_limits(robot.model, float(setup.facts.sole_half_sizes[0, 1]))
    nmpc = nmpc_source(spec, resolved.config, resolved.strategies, resolved.num_steps, setup.initial, lateral)
    return nmpc, nmpc.gait.step_period


@lru_cache(maxsize=1)
def robot_facts() -> RobotFacts:
    """Mass, gravity and sole sizes of the robot on finite feet."""
    return RobotFacts.from_model(load_model())


def resolve_for_robot(experiment: Experiment) -> ResolvedExperiment:
    """``experiment`` resolved against the robot's weight and mass, as its run resolves it.

    Raises:
        ConfigError: what the run would refuse.
    """
    facts = robot_facts()
    return resolve(experiment, facts.mass_kg * facts.gravity, facts.mass_kg)


def _applied_push(resolved: ResolvedExperiment, observer: PushObserver, loop: LoopRun) -> AppliedPush | None:
    push = resolved.push
    contact = observer.report()[0] if push is not None else None
    if push is None or contact is None:
        return None  # the run ended (fell, diverged, interrupted) before the push started
    ticks = observer.pushes.applied_steps[0]
    side = push_side(push.direction_deg, contact.lateral_sign)
    spec = resolved.spec
    phase = push_phase(spec, resolved.planner, resolved.config, push.time_s) if isinstance(spec, SteppingScenario) \
        else None
    return AppliedPush(push, push.delta_v(loop.mass_kg), side, ("left", "right")[contact.stance_foot], ticks, phase)


def run_experiment(
    experiment: Experiment,
    *,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
    command_line: str | None = None,
    at_push: Callable[[], Push] | None = None,
) -> RunResult:
    """Run ``experiment`` in closed loop and judge it.

    ``at_push`` (an experiment with a push): called once, when the run reaches the first tick of its push;
    the push it returns is applied, judged and reported instead (it must not start earlier). This is how
    the trials of a max-push search share the run up to their push (:mod:`scenarios.push_branches`).

    Raises:
        ConfigError: the experiment cannot run as asked (before anything runs).
    """
    resolved = resolve_for_robot(experiment)
    spec = resolved.spec
    terrain = spec.terrain if isinstance(spec, SteppingScenario) else None
    setup = build_loop(resolved.feet, terrain, resolved.config.wbc, experiment.seed)
    source, step_period = _source(resolved, setup)
    pushes = () if resolved.push is None else (resolved.push,)
    # the series are always sampled, the CoM's at least (the verdict reads it); the rest only when they are kept
    loop, push_observer = run_loop(setup, source, resolved.duration_s, pushes, True, progress, stop_requested,
                                   at_push=at_push, full_series=experiment.record_series)
    if at_push is not None and pushes:  # the push applied: the one ``at_push`` returned
        resolved = replace(resolved, push=push_observer.pushes.pushes[0])
    stepping = isinstance(spec, SteppingScenario)
    window = spec.step_period if stepping else STANDING_SPEED_WINDOW_S
    nominal_speed = spec.mean_step_length / spec.step_period if stepping else 0.0
    verdict, reason, speed = judge(loop, resolved.push, resolved.config.recovery, window, nominal_speed)
    nmpc = source.report() if isinstance(source, NmpcReference) else None
    if not experiment.record_series:
        loop.series = None
    return RunResult(
        scenario=spec.name, planner=resolved.planner, feet=resolved.feet, seed=experiment.seed,
        strategies=resolved.strategies.label if resolved.strategies is not None else None,
        duration_requested_s=resolved.duration_s,
        step_period_s=step_period,
        push=_applied_push(resolved, push_observer, loop), verdict=verdict, verdict_reason=reason,
        final_com_speed_mps=speed, loop=loop, nmpc=nmpc, provenance=Provenance.here(command_line),
    )
