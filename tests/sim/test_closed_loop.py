"""The ClosedLoop's endings: a numerical blow-up is `diverged` with MuJoCo's own words, a body on the floor is a
fall, a stop request ends the run between ticks, and the observers see every tick."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from controller.locomotion import LocomotionController
from controller.robot_model import RobotModel
from controller.standing_reference import StandingReference
from sim.closed_loop import ClosedLoop, Ending, LoopOutcome
from sim.push import PushSchedule
from sim.scene import ROBOT_XML, load_model, reset_to_keyframe
from sim.state import mujoco_to_pinocchio


class _Counter:
    def __init__(self) -> None:
        self.ticks = 0

    def on_tick(self, tick) -> None:
        self.ticks += 1


class _BlowUp:
    """An observer that corrupts the state at one tick (MuJoCo then warns and resets)."""

    def __init__(self, at_tick: int) -> None:
        self.at_tick = at_tick

    def on_tick(self, tick) -> None:
        if tick.index == self.at_tick:
            tick.data.qvel[0] = 1e30


def _loop(observers=()):
    model = load_model()
    data = mujoco.MjData(model)
    reset_to_keyframe(model, data)
    robot = RobotModel.from_mjcf(ROBOT_XML)
    controller = LocomotionController(robot)
    q, v = mujoco_to_pinocchio(data.qpos, data.qvel)
    controller.update_model(q, v)
    soles = np.stack([robot.sole_translation(k).copy() for k in range(2)])
    source = StandingReference(robot.com_pos.copy(), soles)
    return ClosedLoop(model, data, controller, source, PushSchedule(model), observers)


def test_a_numerical_blow_up_ends_the_run_as_diverged_with_mujocos_words():
    counter = _Counter()
    outcome = _loop([counter, _BlowUp(at_tick=20)]).run(0.5)
    termination = outcome.termination
    assert termination is not None and termination.ending is Ending.DIVERGED
    assert "mjWARN_BADQVEL" in termination.reason and "unstable" in termination.reason
    assert outcome.ticks == 21 == counter.ticks  # it stops at the tick that blew up
    assert termination.time_s == outcome.sim_time_s


def test_a_body_on_the_floor_is_a_non_foot_contact_fall():
    loop = _loop()
    loop.data.qpos[2] -= 0.3  # sink the robot: knees and more into the floor
    mujoco.mj_forward(loop.model, loop.data)
    termination = loop.check_fall()
    assert termination is not None and termination.ending is Ending.FELL
    assert termination.non_foot_geoms and "touched the environment" in termination.reason
    assert termination.reason.startswith("non_foot_contact")


def test_a_stop_request_ends_the_run_between_ticks():
    counter = _Counter()
    requests = []
    outcome = _loop([counter]).run(1.0, stop_requested=lambda: requests.append(1) or len(requests) >= 3)
    assert outcome.termination.ending is Ending.INTERRUPTED
    assert outcome.ticks == counter.ticks == 21  # checked with the falls, every 10 ticks: ticks 0, 10, 20
    assert outcome.sim_time_s == outcome.ticks * 0.001


def test_a_full_run_calls_the_observers_every_tick():
    counter = _Counter()
    outcome = _loop([counter]).run(0.2)
    assert outcome.termination is None and outcome.ticks == 200 == counter.ticks
    assert outcome.real_time_factor > 0.0


def test_the_falls_are_checked_at_the_last_tick_and_the_progress_runs_from_zero_below_one(monkeypatch):
    """A fall in the ticks after the last periodic check is still found at the run's last tick (never a silent
    "no fall"); the progress callback gets increasing fractions in [0, 1)."""
    from sim.closed_loop import FALL_CHECK_PERIOD, PROGRESS_UPDATES

    loop = _loop()
    n_ticks = 3 * FALL_CHECK_PERIOD + 2  # the last tick is not a multiple of the period
    checked: list[int] = []
    monkeypatch.setattr(loop, "check_fall", lambda: checked.append(loop._tick) or None)
    fractions: list[float] = []
    outcome = loop.run(n_ticks * loop.dt, progress=fractions.append)
    assert outcome.termination is None and outcome.ticks == n_ticks
    assert checked[-1] == n_ticks  # after the last tick's step
    assert fractions and fractions[0] == 0.0 and all(0.0 <= f < 1.0 for f in fractions)
    assert fractions == sorted(fractions) and len(set(fractions)) == len(fractions)
    every = max(1, n_ticks // PROGRESS_UPDATES)  # every so many ticks, not once
    assert fractions == [index / n_ticks for index in range(0, n_ticks, every)]


def test_each_tick_times_its_parts_within_the_previous_ticks_wall_time():
    """The timers of a tick's parts (model update, reference, controller) are wall times: non-negative, and
    together within the whole tick, which the next tick reports."""
    records = []

    class _Times:
        def on_tick(self, tick) -> None:
            records.append((tick.model_update_s, tick.reference_s, tick.controller_s, tick.previous_tick_s))

    _loop([_Times()]).run(0.05)
    assert len(records) == 50 and math.isnan(records[0][3])
    for (update, reference, controller, _), (*_, whole) in zip(records, records[1:]):
        assert min(update, reference, controller) >= 0.0
        assert update + reference + controller <= whole


def test_the_series_dcm_is_the_measured_com_plus_its_velocity_over_omega():
    """The 100 Hz series' DCM (here every tick): c + c_dot / omega on x and y, omega = sqrt(g / h) with h the CoM
    height above the lower sole."""
    from sim.series import SeriesObserver

    measured = []

    class _Measured:
        def on_tick(self, tick) -> None:
            measured.append(tick.measured)

    loop = _loop([_Measured()])
    series = SeriesObserver(loop.pushes, 9.81, decimation=1, sample_momentum=False)
    loop.observers = (*loop.observers, series)
    loop.run(0.02)
    dcm = series.report().dcm
    assert dcm.shape == (20, 2)
    for row, state in zip(dcm, measured):
        omega = math.sqrt(9.81 / (state.com_position[2] - state.sole_positions[:, 2].min()))
        np.testing.assert_allclose(row, state.com_position[:2] + state.com_velocity[:2] / omega, rtol=0, atol=1e-15)
    assert np.abs(np.array([m.com_velocity[:2] for m in measured])).max() > 1e-4  # the velocity term shows


def test_the_measured_state_carries_the_models_momentum_and_the_base_rate_in_world_axes():
    """What the reference sources read besides the CoM and the soles: the centroidal angular momentum (3 axes)
    and the pelvis angular velocity rotated to world axes; the run's wall time is the loop's own."""
    import time

    from controller.robot_description import COMAN

    checks, velocities = [], []

    class _Measured:
        def on_tick(self, tick) -> None:
            measured, robot = tick.measured, tick.robot
            rotation = robot.frame_placement(robot.frame_id(COMAN.pelvis)).rotation
            soles = np.stack([robot.sole_translation(k) for k in range(2)])
            pelvis_rpy = pin.rpy.matrixToRpy(rotation)
            checks.append(np.allclose(measured.angular_momentum, robot.centroidal_momentum[3:], rtol=0, atol=1e-15)
                          and measured.angular_momentum.shape == (3,)
                          and np.allclose(measured.base_angular_velocity, rotation @ robot.v[3:6], rtol=0, atol=1e-15)
                          # the model's state of this tick, not of an earlier one
                          and np.array_equal(measured.com_position, robot.com_pos)
                          and np.array_equal(measured.com_velocity, robot.com_vel)
                          and np.array_equal(measured.sole_positions, soles)
                          and np.allclose(measured.base_rpy, pelvis_rpy, rtol=0, atol=1e-12))
            velocities.append(robot.com_vel.copy())

    loop = _loop([_Measured()])
    start = time.perf_counter()
    outcome = loop.run(0.02)
    elapsed = time.perf_counter() - start
    assert len(checks) == 20 and all(checks)
    assert np.abs(np.diff(velocities, axis=0)).max() > 0.0  # the state moves from tick to tick
    assert 0.0 < outcome.wall_time_s <= elapsed


def test_the_real_time_factor_is_simulated_over_wall_time():
    assert LoopOutcome(10.0, 4.0, None, 10000).real_time_factor == 2.5
    assert math.isnan(LoopOutcome(10.0, 0.0, None, 10000).real_time_factor)


def test_a_termination_is_immutable():
    """What ended a run is a record: its fields cannot be changed after the loop made it."""
    from dataclasses import FrozenInstanceError

    from sim.closed_loop import Termination

    termination = Termination(Ending.FELL, 1.0, "pelvis too low")
    with pytest.raises(FrozenInstanceError):
        termination.reason = "no fall"  # type: ignore[misc]
