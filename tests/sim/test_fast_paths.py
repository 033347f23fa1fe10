"""The loop's per-tick fast paths against the general code they stand for, bit for bit.

``StateConverter`` against the element-by-element conversion, ``ContactSensor.sole_cops`` against
``measure`` (the full wrenches and ``_cop``), ``TorqueObserver`` against |tau| / limit and |tau - previous| on
numpy arrays (NaNs and infinities included), and the cached MuJoCo views against the data's own arrays.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import mujoco
import numpy as np

from sim.contacts import ContactSensor
from sim.falls import FallDetector
from sim.health import HealthMonitor
from sim.observers import TorqueObserver
from sim.push import Push, PushSchedule
from sim.scene import load_model
from sim.state import StateConverter, _rotate_to_base

from test_contacts_reference import recorded_states


def _elementwise_to_pinocchio(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    q = qpos.copy()
    q[3:6] = qpos[4:7]
    q[6] = qpos[3]
    v = qvel.copy()
    v[0:3] = _rotate_to_base(qpos[3:7].tolist(), qvel[0:3].tolist())
    return q, v


def test_state_converter_equals_the_elementwise_conversion():
    rng = np.random.default_rng(3)
    converter = StateConverter(30, 29)
    for _ in range(200):
        qpos, qvel = rng.normal(size=30), rng.normal(size=29)
        q, v = converter.to_pinocchio(qpos, qvel)
        expected_q, expected_v = _elementwise_to_pinocchio(qpos, qvel)
        assert q.tobytes() == expected_q.tobytes() and v.tobytes() == expected_v.tobytes()
        assert not np.shares_memory(q, qpos) and not np.shares_memory(v, qvel)


def test_sole_cops_equal_the_measurement_bit_for_bit():
    model = load_model("flat", "finite")
    sensor = ContactSensor(model)
    for data in recorded_states(model):
        normal_forces, cops = sensor.sole_cops(data)
        measurement = sensor.measure(data)
        for side, foot in enumerate((measurement.left, measurement.right)):
            assert normal_forces[side] == foot.normal_force
            assert (cops[side] is None) == (foot.cop is None)
            if cops[side] is not None:
                assert cops[side].tobytes() == foot.cop.tobytes()


def _reference_torque_figures(limits: np.ndarray, torques: list[np.ndarray]) -> tuple[float, float, float]:
    """The observer's figures on numpy arrays, as written before its buffers."""
    max_ratio = max_step = max_step_time = 0.0
    previous = None
    for index, torque in enumerate(torques):
        ratio = np.abs(torque) * (1.0 / limits)
        max_ratio = max(max_ratio, float(np.max(ratio)))
        if previous is not None:
            step = float(np.max(np.abs(torque - previous)))
            if step > max_step:
                max_step, max_step_time = step, 0.001 * index
        previous = torque.copy()
    return max_ratio, max_step, max_step_time


def test_torque_observer_equals_the_array_computation():
    rng = np.random.default_rng(5)
    limits = rng.uniform(10.0, 60.0, 23)
    torques = [rng.normal(0.0, 20.0, 23) for _ in range(300)]
    torques[10][:] = 0.0
    torques[11][4] = -0.0
    for start, bad in ((0, None), (0, math.nan), (50, math.inf), (0, -math.inf)):
        run = [torque.copy() for torque in torques[start:]]
        if bad is not None:
            run[20][7] = bad
        observer = TorqueObserver(limits)
        for index, torque in enumerate(run):
            observer.on_tick(SimpleNamespace(torque=torque, time=0.001 * index))
        figures = observer.report()
        expected = _reference_torque_figures(limits, run)
        assert (figures.max_abs_torque_ratio, figures.max_torque_step_Nm, figures.max_torque_step_time_s) == expected


def test_cached_views_follow_the_data():
    model = load_model("flat", "finite")
    first, second = mujoco.MjData(model), mujoco.MjData(model)
    for data in (first, second):
        mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
        mujoco.mj_forward(model, data)
    monitor, sensor, falls = HealthMonitor(model, first), ContactSensor(model), FallDetector(model)
    schedule = PushSchedule(model, (Push(force_N=80.0, direction_deg=90.0, time_s=0.0, duration_s=0.01),))
    for data in (first, second, first):
        assert monitor.check_state(data) is None and monitor.check_step(data) is None
        assert falls.check(data) is None
        assert schedule.apply(data)
        assert data.xfrc_applied[model.body(schedule.pushes[0].body).id, 1] == 80.0
        for _ in range(5):
            mujoco.mj_step(model, data)
        normal_forces, _ = sensor.sole_cops(data)
        assert normal_forces.tolist() == [sensor.measure(data).left.normal_force,
                                          sensor.measure(data).right.normal_force]
    second.qvel[3] = math.nan
    assert monitor.check_state(first) is None and "non-finite" in monitor.check_state(second)


def test_data_views_are_the_datas_arrays_and_follow_another_data():
    from sim.data_views import DataViews

    model = load_model("flat", "finite")
    first, second = mujoco.MjData(model), mujoco.MjData(model)
    views = DataViews("qpos", "warning.number")
    qpos, warnings = views.of(first)
    assert views.of(first)[0] is qpos  # kept for the same data
    qpos[0] = 1.25
    assert first.qpos[0] == 1.25 and np.shares_memory(warnings, first.warning.number)
    assert views.of(second)[0][0] == second.qpos[0] != 1.25  # made again for another data
    (xfrc,) = DataViews("xfrc_applied").of(first)
    assert np.shares_memory(xfrc, first.xfrc_applied)
