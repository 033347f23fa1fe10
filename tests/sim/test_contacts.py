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
