"""Contact forces and the measured CoP against statics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from holding import GRAVITY, hold_pose_step, settle
from sim.contacts import ContactSensor
from sim.scene import load_model


def test_static_cop_equals_com_projection(mj_model):
    data = settle(mj_model, 2.0)
    sensor = ContactSensor(mj_model)
    contacts = sensor.measure(data)
    mass = mj_model.body_subtreemass[mj_model.body("Waist").id]
    assert contacts.left.in_contact and contacts.right.in_contact
    assert contacts.total_normal_force == pytest.approx(mass * GRAVITY, rel=0.01)
    assert contacts.non_foot_floor_contacts == ()
    com = data.subtree_com[mj_model.body("Waist").id]
    assert np.linalg.norm(data.qvel) < 1e-2
    np.testing.assert_allclose(contacts.global_cop[:2], com[:2], atol=0.005)
    for side in ("left", "right"):
        foot = contacts.foot(side)
        assert foot.cop is not None and foot.num_points > 0


def test_vertical_force_on_one_foot_shifts_cop_as_statics_predicts():
    model = load_model("flat", "finite")
    foot_body = model.body("LFoot").id
    extra_force = 150.0  # N, pressing the left foot down
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    target = data.qpos.copy()
    for _ in range(1000):
        data.xfrc_applied[foot_body, 2] = -extra_force
        hold_pose_step(model, data, target)
    mujoco.mj_forward(model, data)
    contacts = ContactSensor(model).measure(data)
    weight = model.body_subtreemass[model.body("Waist").id] * GRAVITY
    com = data.subtree_com[model.body("Waist").id]
    application_point = data.xipos[foot_body]  # xfrc_applied acts at the body's centre of mass
    expected = (weight * com[:2] + extra_force * application_point[:2]) / (weight + extra_force)
    assert contacts.total_normal_force == pytest.approx(weight + extra_force, rel=0.01)
    np.testing.assert_allclose(contacts.global_cop[:2], expected, atol=0.005)
    # The shift towards the pressed foot is real (several cm), not within the tolerance.
    assert contacts.global_cop[1] - com[1] > 0.02


def test_a_model_without_the_sole_contact_sensors_is_refused_by_name():
    """The sensor reads MuJoCo's sole contact sensors (sim.scene.add_sole_contact_sensors): a scene compiled
    without them is refused at construction, naming the missing sensor."""
    from sim.scene import SCENE_XML, SOLE_CONTACT_SENSORS, add_sole_contact_sensors

    bare = mujoco.MjSpec.from_file(str(SCENE_XML))
    with pytest.raises(ValueError, match=SOLE_CONTACT_SENSORS["left"]):
        ContactSensor(bare.compile())
    add_sole_contact_sensors(bare)
    ContactSensor(bare.compile())


def test_point_feet_have_the_sole_contact_sensors_too():
    model = load_model("flat", "point")
    data = settle(model, 0.5)
    normal_forces, cops = ContactSensor(model).sole_cops(data)
    weight = model.body_subtreemass[model.body("Waist").id] * GRAVITY
    assert normal_forces.sum() == pytest.approx(weight, rel=0.05)
    assert all(cop is not None for cop in cops)


def test_the_contact_threshold_is_any_finite_non_negative_force(mj_model):
    """0 N and a fraction of a newton are thresholds (a foot counts as in contact above them); a negative or
    non-finite one is refused by name. A foot standing with half the weight is in contact at a quarter of it, not at
    twice the weight."""
    data = settle(mj_model, 2.0)
    for threshold in (0.0, 0.5):
        assert ContactSensor(mj_model, min_normal_force=threshold).min_normal_force == threshold
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="min_normal_force"):
            ContactSensor(mj_model, min_normal_force=bad)
    weight = ContactSensor(mj_model).measure(data).total_normal_force
    assert ContactSensor(mj_model, min_normal_force=0.25 * weight).measure(data).left.in_contact  # each foot ~half
    assert not ContactSensor(mj_model, min_normal_force=2.0 * weight).measure(data).left.in_contact


def test_a_foot_counts_as_in_contact_above_five_newtons_by_default(mj_model):
    """The default threshold, ``DEFAULT_MIN_NORMAL_FORCE``: the left sole's sensor written by hand with 4.5 N and
    then 5.5 N of normal force (the sensor gives the wrench on the environment) at the sole site."""
    from sim.scene import SOLE_CONTACT_SENSOR_DIM, SOLE_CONTACT_SENSORS

    data = mujoco.MjData(mj_model)
    mujoco.mj_forward(mj_model, data)
    sensor = ContactSensor(mj_model)
    start = sensor._sensor_start(mj_model, SOLE_CONTACT_SENSORS["left"], SOLE_CONTACT_SENSOR_DIM)
    site = data.site("l_sole").xpos.copy()
    for normal, in_contact in ((4.5, False), (5.0, False), (5.5, True)):
        data.sensordata[start:start + 10] = [1.0, 0.0, 0.0, -normal, 0.0, 0.0, 0.0, *site]
        forces, cops = sensor.sole_cops(data)
        assert forces[0] == normal and (cops[0] is not None) == in_contact, normal
        if in_contact:
            np.testing.assert_allclose(cops[0], site, rtol=0, atol=1e-15)


def test_the_sensor_lookup_finds_the_models_first_sensor_too(mj_model):
    """Sensor id 0 is a sensor like any other: its values start at its address (an id < 0 is a missing one)."""
    name = mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_SENSOR, 0)
    dim = int(mj_model.sensor_dim[0])
    assert ContactSensor._sensor_start(mj_model, name, dim) == int(mj_model.sensor_adr[0])
    with pytest.raises(ValueError, match="no contact sensor 'missing'"):
        ContactSensor._sensor_start(mj_model, "missing", dim)
