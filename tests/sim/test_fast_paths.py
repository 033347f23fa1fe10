"""The loop's per-tick fast paths against the general code they stand for, bit for bit.

``StateConverter`` against the element-by-element conversion, ``ContactSensor``'s sole kernel (``sole_cops``,
``sole_wrenches``, ``measure``) against the element-by-element wrenches and CoPs on Python floats, ``TorqueObserver`` against |tau| / limit and |tau - previous| on
numpy arrays (NaNs and infinities included), and the cached MuJoCo views against the data's own arrays.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import mujoco
import numpy as np

from sim.contacts import ContactSensor, combine_cops
from sim.falls import FallDetector
from sim.health import HealthMonitor
from sim.observers import TorqueObserver
from sim.push import Push, PushSchedule
from sim.scene import SOLE_CONTACT_SENSOR_DIM, SOLE_CONTACT_SENSORS, SOLE_SITES, load_model
from sim.state import StateConverter

from test_contacts_reference import recorded_states


def _elementwise_to_pinocchio(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    q = qpos.copy()
    q[3:6] = qpos[4:7]
    q[6] = qpos[3]
    v = qvel.copy()
    # R^T u on Python floats, R = I + s (w [v]x + [v]x^2) of the quaternion (w, x, y, z), s = 2 / |q|^2
    w, x, y, z = qpos[3:7].tolist()
    s = 2.0 / (w * w + x * x + y * y + z * z)
    r00, r01, r02 = 1.0 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)
    r10, r11, r12 = s * (x * y + w * z), 1.0 - s * (x * x + z * z), s * (y * z - w * x)
    r20, r21, r22 = s * (x * z - w * y), s * (y * z + w * x), 1.0 - s * (x * x + y * y)
    a, b, c = qvel[0:3].tolist()
    v[0:3] = [r00 * a + r10 * b + r20 * c, r01 * a + r11 * b + r21 * c, r02 * a + r12 * b + r22 * c]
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


def _python_sole_measurement(sensor: ContactSensor, data: mujoco.MjData) -> tuple[list, list, list]:
    """Per foot: the wrench on the robot about its sole site, the contact count and the CoP (None without one), on
    Python floats, element by element (the kernel's reference)."""
    model = sensor.model
    wrenches, counts, cops = [], [], []
    for side in ("left", "right"):
        start = int(model.sensor_adr[model.sensor(SOLE_CONTACT_SENSORS[side]).id])
        found, fx, fy, fz, mx, my, mz, cx, cy, cz = data.sensordata[start:start + SOLE_CONTACT_SENSOR_DIM].tolist()
        origin = data.site_xpos[model.site(SOLE_SITES[side]).id].tolist()
        wrench = [0.0] * 6
        if found != 0.0:
            fx, fy, fz, mx, my, mz = -fx, -fy, -fz, -mx, -my, -mz
            lx, ly, lz = cx - origin[0], cy - origin[1], cz - origin[2]
            wrench = [fx, fy, fz, mx + ly * fz - lz * fy, my + lz * fx - lx * fz, mz + lx * fy - ly * fx]
        wrenches.append(wrench)
        counts.append(int(found))
        normal = wrench[2]
        cops.append(None if normal <= sensor.min_normal_force else
                    [origin[0] - wrench[4] / normal, origin[1] + wrench[3] / normal, origin[2]])
    return wrenches, counts, cops


def _same_bits(a, b) -> bool:
    """Equal bit for bit, a NaN equal to any NaN (its sign and payload are not part of the value)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    nan = np.isnan(a)
    return bool(np.array_equal(nan, np.isnan(b))) and a[~nan].tobytes() == b[~nan].tobytes()


def test_the_sole_kernel_equals_the_elementwise_measurement_bit_for_bit():
    model = load_model("flat", "finite")
    sensor = ContactSensor(model)
    states = list(recorded_states(model))
    nan_state = mujoco.MjData(model)  # a NaN normal force keeps its NaN: a NaN CoP, not None
    mujoco.mj_copyData(nan_state, model, states[0])
    start = int(model.sensor_adr[model.sensor(SOLE_CONTACT_SENSORS["left"]).id])
    nan_state.sensordata[start + 3] = math.nan
    for data in (*states, nan_state):
        wrenches, counts, expected_cops = _python_sole_measurement(sensor, data)
        normal_forces, cops = sensor.sole_cops(data)
        forces, moments, kernel_counts = sensor.sole_wrenches(data)
        measurement = sensor.measure(data)
        assert kernel_counts.tolist() == counts
        for side, foot in enumerate((measurement.left, measurement.right)):
            assert _same_bits(np.hstack([forces[side], moments[side]]), wrenches[side])
            assert _same_bits(normal_forces[side], wrenches[side][2])
            assert _same_bits(foot.force, wrenches[side][:3]) and foot.num_points == counts[side]
            assert (cops[side] is None) == (foot.cop is None) == (expected_cops[side] is None) != foot.in_contact
            if cops[side] is not None:
                assert _same_bits(cops[side], expected_cops[side]) and _same_bits(foot.cop, expected_cops[side])
    assert np.isnan(sensor.sole_cops(nan_state)[1][0][:2]).all()  # x and y; z is the sole plane's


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


def _numpy_combined_cop(normal_forces, cops):
    """The force-weighted mean of the CoPs as numpy computes it: the weights' product with the rows, over their sum."""
    active = [(float(force), cop) for force, cop in zip(normal_forces, cops) if cop is not None]
    if not active:
        return None
    weights = np.array([force for force, _ in active])
    return weights @ np.array([cop for _, cop in active]) / weights.sum()


def test_the_combined_cop_is_numpys_weighted_mean_bit_for_bit():
    """Both feet, either alone, none, and products of -0.0 (a zero force on a negative coordinate): the same bits
    as numpy's form; two feet of 100 and 300 N give the point a quarter of the way between their CoPs."""
    rng = np.random.default_rng(8)
    for _ in range(2000):
        forces = rng.uniform(0.0, 400.0, 2)
        both = [rng.normal(size=3), rng.normal(size=3)]
        for cops in (both, [both[0], None], [None, both[1]]):
            assert combine_cops(forces, cops).tobytes() == _numpy_combined_cop(forces, cops).tobytes()
    signed_zero = [np.array([-1.0, 0.5, -0.0]), None]
    np.testing.assert_array_equal(np.signbit(combine_cops(np.array([2.0, 0.0]), signed_zero)),
                                  np.signbit(_numpy_combined_cop(np.array([2.0, 0.0]), signed_zero)))
    assert combine_cops(np.array([1.0, 2.0]), [None, None]) is None
    np.testing.assert_allclose(combine_cops([100.0, 300.0], [np.zeros(3), np.array([0.4, 0.0, 0.0])]),
                               [0.3, 0.0, 0.0], atol=1e-15)
