"""The closed loop in MuJoCo: one :meth:`ClosedLoop.tick` per 1 kHz controller step.

Each tick reads the MuJoCo state (converted to Pinocchio conventions), updates the controller's model, measures the
contact forces and CoPs, asks the reference source for this tick's reference, steps the whole-body controller,
hands the torques to MuJoCo, lets the observers look, applies the pushes and steps MuJoCo (zero-order hold of the
torques over the 1 ms step). Every tenth tick it checks for a fall; every tick it checks the numerical health.

Reproducibility: the loop itself is deterministic, but numpy's, Eigen's and BLAS's vectorised loops round
differently on differently aligned data, and stepping on contacts amplifies those 1e-15 differences to about
0.1 mm within a second. A run in a worker of ``scenarios.workers.run_pool`` (the gate's runs, the max-push trials
forked from such a worker paused at their push, ``scenarios.push_branches``) is repeatable to the last bit on one
machine; an in-process run agrees to round-off. A force within a few newtons
of a threshold can still flip between machines.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum

import mujoco
import numpy as np

from controller.locomotion import LocomotionController
from controller.reference import MeasuredState, ReferenceSource
from controller.robot_model import RobotModel
from sim.contacts import ContactSensor
from sim.data_views import DataViews
from sim.falls import Fall, FallDetector
from sim.health import HealthMonitor
from sim.observers import Observer, TickRecord
from sim.push import PushSchedule
from sim.state import MEASURED_SIZE, StateConverter, measured_values

FALL_CHECK_PERIOD = 10
"""Ticks between two fall checks."""
PROGRESS_UPDATES = 100
"""Progress callbacks per run."""


class Ending(str, Enum):
    """Why a run stopped before its end."""

    FELL = "fell"
    DIVERGED = "diverged"
    INTERRUPTED = "interrupted"


@dataclass(frozen=True)
class Termination:
    """A run that stopped early: why, when and what was seen.

    Attributes:
        ending: fell, diverged or interrupted.
        time_s: simulation time of the stop [s].
        reason: what happened, in words.
        non_foot_geoms: robot geoms other than the soles that touched the environment (a fall of that kind).
    """

    ending: Ending
    time_s: float
    reason: str
    non_foot_geoms: tuple[str, ...] = ()


@dataclass(frozen=True)
class LoopPause:
    """A point of a run where the loop hands over control before a tick and goes on when it gets it back.

    The max-push trials of one search share everything before their push: the loop pauses just before the
    push's first tick, and ``resume`` forks the process, once per trial, each child going on with its own push
    (:mod:`scenarios.push_branches`). The time spent in ``resume`` is not counted as the loop's wall time.

    Attributes:
        tick: the index of the tick before which ``resume`` is called (0 = before the first).
        resume: called once, at that point.
    """

    tick: int
    resume: Callable[[], None]


@dataclass
class LoopOutcome:
    """How a run of the loop went.

    Attributes:
        sim_time_s: simulated time reached [s].
        wall_time_s: wall time of the loop, MuJoCo included [s].
        termination: why it stopped early, or None when it ran to the end.
        ticks: ticks done.
    """

    sim_time_s: float
    wall_time_s: float
    termination: Termination | None
    ticks: int

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall time [-]."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0.0 else math.nan


@dataclass
class _Sensing:
    """The MuJoCo-side instruments of the loop."""

    contacts: ContactSensor
    falls: FallDetector
    health: HealthMonitor


class ClosedLoop:
    """MuJoCo state -> reference -> whole-body controller -> torques -> MuJoCo, tick by tick.

    Args:
        model, data: the simulated MuJoCo model and its data, at the initial state.
        controller: the whole-body controller (its robot model is built from the same MJCF).
        source: the reference source (NMPC, LIP stepping, standing...).
        pushes: the pushes to apply.
        observers: watchers called every tick.
        body_frame: Pinocchio frame whose attitude is measured as the body angles (torso or pelvis).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        controller: LocomotionController,
        source: ReferenceSource,
        pushes: PushSchedule,
        observers: Sequence[Observer] = (),
        body_frame: int | None = None,
    ) -> None:
        self.model, self.data = model, data
        self.controller = controller
        self.robot: RobotModel = controller.robot
        self.source = source
        self.pushes = pushes
        self.observers = tuple(observers)
        self.dt = float(model.opt.timestep)
        self.sensing = _Sensing(ContactSensor(model), FallDetector(model), HealthMonitor(model, data))
        self._pelvis = controller.wbc.pelvis_id
        self._body = self._pelvis if body_frame is None else body_frame
        self._actuator_to_joint = _actuator_order(model, self.robot)
        self._to_pinocchio = StateConverter(model.nq, model.nv).to_pinocchio
        self._views = DataViews("qpos", "qvel", "ctrl")
        self._tick = 0
        self._previous_tick_s = math.nan
        self.record: TickRecord | None = None
        # what the measured state reads: views the robot model keeps and each update rewrites in place
        robot = self.robot
        self._base_rotation = robot.frame_rotation(self._pelvis)
        self._measured_sources = (robot.com_pos, robot.com_vel, robot.sole_translation(0), robot.sole_translation(1),
                                  self._base_rotation, robot.frame_rotation(self._body), robot.centroidal_momentum)
        # their kernels loaded now, not in the loop
        self._to_pinocchio(*self._views.of(data)[:2])
        measured_values(*self._measured_sources, np.empty(MEASURED_SIZE))

    # ------------------------------------------------------------------ one tick
    def _measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[MeasuredState, np.ndarray, list]:
        normal_forces, cops = self.sensing.contacts.sole_cops(self.data)
        # the state's vectors: views of one new array, written by one kernel and one product
        values = np.empty(MEASURED_SIZE)
        measured_values(*self._measured_sources, values)
        self._base_rotation.dot(v[3:6], out=values[18:21])  # the base's angular velocity, world axes (numpy's product)
        measured = MeasuredState(t, values[0:3], values[3:6], values[6:12].reshape(2, 3), normal_forces,
                                 values[12:15], values[18:21], values[21:24], values[15:18])
        return measured, normal_forces, cops

    def tick(self) -> Termination | None:
        """Advance one controller step; a :class:`Termination` when the run must stop."""
        start_tick = time.perf_counter()
        data, health, t = self.data, self.sensing.health, self._tick * self.dt
        qpos, qvel, ctrl = self._views.of(data)
        data.time = t
        problem = health.check_state(data)
        if problem is not None:
            return Termination(Ending.DIVERGED, t, problem)
        q, v = self._to_pinocchio(qpos, qvel)  # sizes checked at construction, finiteness just now
        start = time.perf_counter()
        self.controller.update_model(q, v)
        model_update = time.perf_counter() - start
        measured, normal_forces, cops = self._measure(t, q, v)
        start_reference = time.perf_counter()
        reference = self.source.reference(t, measured)
        start = time.perf_counter()
        output = self.controller.step(q, v, reference)
        controller_time = time.perf_counter() - start
        problem = health.check_torque(output.tau, t)
        if problem is not None:
            return Termination(Ending.DIVERGED, t, problem)
        output.tau.take(self._actuator_to_joint, out=ctrl)  # data.ctrl[:] = tau[actuator_to_joint]
        self.record = record = TickRecord(self._tick, t, measured, reference, output, output.tau, normal_forces, cops,
                                          self.robot, data, model_update, controller_time, start - start_reference,
                                          self._previous_tick_s)
        for observer in self.observers:
            observer.on_tick(record)
        self.pushes.apply(data)
        mujoco.mj_step(self.model, data)
        self._tick += 1
        problem = health.check_step(data)
        self._previous_tick_s = time.perf_counter() - start_tick
        if problem is not None:
            return Termination(Ending.DIVERGED, float(data.time), problem)
        return None

    def check_fall(self) -> Termination | None:
        """A fall of the current MuJoCo state (a non-foot contact, the pelvis too low, the torso tilted)."""
        others = self.sensing.contacts.non_foot_contacts(self.data)
        if others:
            fall = Fall("non_foot_contact", f"{', '.join(others)} touched the environment")
            return Termination(Ending.FELL, float(self.data.time), str(fall), others)
        fall = self.sensing.falls.check(self.data)
        return None if fall is None else Termination(Ending.FELL, float(self.data.time), str(fall))

    # ------------------------------------------------------------------ a whole run
    def run(
        self,
        duration_s: float,
        progress: Callable[[float], None] | None = None,
        stop_requested: Callable[[], bool] | None = None,
        pause: LoopPause | None = None,
    ) -> LoopOutcome:
        """Tick until ``duration_s`` [s], a fall, a numerical blow-up, or ``stop_requested()`` (checked with the
        falls: a Ctrl-C ends the run cleanly between ticks); call ``pause.resume`` before tick ``pause.tick`` if
        the run gets there."""
        n_ticks = int(round(duration_s / self.dt))
        report_every = max(1, n_ticks // PROGRESS_UPDATES)
        termination: Termination | None = None
        start = time.perf_counter()
        paused_s = 0.0
        with self.sensing.health.capture_warnings():
            for index in range(n_ticks):
                if pause is not None and index == pause.tick:
                    pause_start = time.perf_counter()
                    pause.resume()
                    paused_s += time.perf_counter() - pause_start
                termination = self.tick()
                if termination is not None:
                    break
                if progress is not None and index % report_every == 0:
                    progress(index / n_ticks)
                if index % FALL_CHECK_PERIOD == 0 or index == n_ticks - 1:
                    termination = self.check_fall()
                    if termination is None and stop_requested is not None and stop_requested():
                        termination = Termination(Ending.INTERRUPTED, float(self.data.time), "interrupted by the user")
                    if termination is not None:
                        break
        wall = time.perf_counter() - start - paused_s
        return LoopOutcome(float(self.data.time), wall, termination, self._tick)


def _actuator_order(model: mujoco.MjModel, robot: RobotModel) -> np.ndarray:
    """Index in the controller's torque vector (Pinocchio joint order) of each MuJoCo actuator."""
    names = robot.actuated_joint_names
    return np.array([
        names.index(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.actuator_trnid[a, 0])))
        for a in range(model.nu)
    ])


__all__ = ["ClosedLoop", "Ending", "LoopOutcome", "LoopPause", "Termination", "FALL_CHECK_PERIOD"]
