"""Sim layer: contact forces and CoP, pushes, fall detection, scene loading and input validation."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.contacts import ContactSensor
from sim.falls import FallDetector
from sim.push import Push, PushSchedule
from sim.scene import load_model

GRAVITY = 9.81
LEG_STIFFNESS, LEG_DAMPING = 600.0, 30.0  # N m/rad, N m s/rad: legs and waist nearly rigid, ankle rocking damped
ARM_STIFFNESS, ARM_DAMPING = 100.0, 2.0  # lighter arm joints: explicit damping must stay below ~2 * inertia / dt
ARM_JOINT_MARKERS = ("Sh", "Elb")


def pd_gains(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    names = [model.joint(i).name for i in range(1, model.njnt)]
    is_arm = np.array([any(marker in name for marker in ARM_JOINT_MARKERS) for name in names])
    return np.where(is_arm, ARM_STIFFNESS, LEG_STIFFNESS), np.where(is_arm, ARM_DAMPING, LEG_DAMPING)


def hold_pose_step(model: mujoco.MjModel, data: mujoco.MjData, target: np.ndarray) -> None:
    """One step with the joints held at ``target`` (MuJoCo joint order) by a stiff PD plus gravity bias."""
    stiffness, damping = pd_gains(model)
    error = target[7:] - data.qpos[7:]
    torque = stiffness * error - damping * data.qvel[6:] + data.qfrc_bias[6:]
    data.ctrl[:] = np.clip(torque, model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1])
    mujoco.mj_step(model, data)


def settle(model: mujoco.MjModel, seconds: float, push_schedule: PushSchedule | None = None):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    target = data.qpos.copy()
    for _ in range(int(round(seconds / model.opt.timestep))):
        if push_schedule is not None:
            push_schedule.apply(data)
        hold_pose_step(model, data, target)
    mujoco.mj_forward(model, data)
    return data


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


def test_push_changes_linear_momentum_by_impulse():
    model = load_model("flat", "finite")
    model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    data.qpos[2] += 1.0  # floating, no contact
    force = np.array([180.0, -100.0, 40.0])
    push = Push(tuple(force), start_time=0.05, duration=0.1)
    schedule = PushSchedule(model, [push])
    root = model.body("Waist").id
    mass = model.body_subtreemass[root]
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    momentum_before = mass * data.subtree_linvel[root].copy()
    active_steps = 0
    while data.time < 0.3:
        active_steps += schedule.apply(data)
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    momentum_change = mass * data.subtree_linvel[root] - momentum_before
    assert active_steps == round(push.duration / model.opt.timestep)
    np.testing.assert_allclose(momentum_change, force * push.duration, rtol=0.02)
    assert np.all(data.xfrc_applied == 0.0), "the push must be switched off after it ends"


def test_horizontal_push_direction():
    push = Push.horizontal(100.0, 90.0, start_time=1.0, duration=0.1)
    np.testing.assert_allclose(push.force, (0.0, 100.0, 0.0), atol=1e-12)
    assert push.is_active(1.05) and not push.is_active(1.1, timestep=0.001) and not push.is_active(0.99)


def test_unactuated_robot_falls_and_held_robot_does_not(mj_model):
    detector = FallDetector(mj_model)
    sensor = ContactSensor(mj_model)
    held = settle(mj_model, 0.5)
    assert detector.check(held, sensor.measure(held)) is None
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, mj_model.key("stand").id)
    fall = None
    while data.time < 3.0 and fall is None:
        data.ctrl[:] = 0.0
        mujoco.mj_step(mj_model, data)
        fall = detector.check(data, sensor.measure(data))
    assert fall is not None
    assert fall.kind in {"pelvis_height", "non_foot_contact", "torso_tilt"}
    assert str(fall).startswith(fall.kind)


def test_point_feet_variant_has_spheres_touching_at_sole_sites():
    model = load_model("flat", "point")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    for side, prefix in (("left", "l"), ("right", "r")):
        geom = model.geom(f"{prefix}_sole_geom")
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
        bottom = data.geom_xpos[geom.id] - np.array([0.0, 0.0, geom.size[0]])
        np.testing.assert_allclose(bottom, data.site(f"{prefix}_sole").xpos, atol=1e-9)
    # Same robot: identical masses and inertias as the finite-foot model.
    finite = load_model("flat", "finite")
    np.testing.assert_array_equal(model.body_mass, finite.body_mass)
    np.testing.assert_array_equal(model.body_inertia, finite.body_inertia)


def test_stairs_scene_builds():
    model = load_model("stairs", "finite")
    names = {model.geom(i).name for i in range(model.ngeom)}
    assert {"stair_0", "stair_1", "stair_2"} <= names


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: load_model(scene_path="/nonexistent/coman_missing.xml"), "coman_missing.xml"),
        (lambda: load_model("moon_base"), "moon_base"),
        (lambda: load_model("flat", "hooves"), "hooves"),
        (lambda: Push((math.nan, 0.0, 0.0), 1.0, 0.1), "nan"),
        (lambda: Push((10.0, 0.0, 0.0), 1.0, -0.1), "-0.1"),
        (lambda: Push.horizontal(-5.0, 0.0, 1.0, 0.1), "-5.0"),
    ],
)
def test_bad_input_gives_clear_error(call, message):
    with pytest.raises((ValueError, FileNotFoundError)) as error:
        call()
    assert message in str(error.value)


def test_push_on_unknown_body_is_rejected(mj_model):
    with pytest.raises(ValueError, match="Pelvis2"):
        PushSchedule(mj_model, [Push((1.0, 0.0, 0.0), 0.0, 0.1, body="Pelvis2")])


def test_terrain_ground_height_ignores_ceilings():
    from sim.scene import Terrain, ceiling_terrain, stairs_terrain

    stairs = stairs_terrain(first_edge_x=0.45, step_depth=0.30, step_height=0.05, num_steps=3)
    assert [stairs.ground_height(x) for x in (0.3, 0.6, 0.9, 1.2)] == pytest.approx([0.0, 0.05, 0.10, 0.15])
    ceiling = ceiling_terrain(0.5, 1.0, clearance=0.91)
    assert Terrain(boxes=stairs.boxes + ceiling.boxes).ground_height(0.6) == pytest.approx(0.05)
    assert ceiling.ground_height(0.7) == 0.0
