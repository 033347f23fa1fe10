"""RobotModel (Pinocchio) against MuJoCo and finite differences."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from controller.g1 import g1_robot
from controller.robot_description import COMAN
from controller.robot_model import RobotModel
from sim.scene import load_model
from sim.state import mujoco_to_pinocchio





def _random_state(robot: RobotModel, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = robot.q_reference.copy()
    q[:3] += rng.normal(0.0, 0.05, 3)
    quat = pin.Quaternion(pin.exp3(rng.normal(0.0, 0.2, 3)))
    q[3:7] = quat.coeffs()
    q[7:] += rng.normal(0.0, 0.2, robot.na)
    return q, rng.normal(0.0, 0.5, robot.nv)


def test_mass_limits_and_keyframe_match_mujoco(robot: RobotModel) -> None:
    model = load_model()
    data = mujoco.MjData(model)
    assert robot.mass == pytest.approx(float(model.body_subtreemass[1]), rel=1e-9)
    assert robot.na == model.nu == 23
    for a in range(model.nu):
        joint = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.actuator_trnid[a, 0]))
        k = robot.actuated_joint_names.index(joint)
        assert robot.torque_limits[k] == pytest.approx(model.actuator_ctrlrange[a, 1])
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    q, v = mujoco_to_pinocchio(data.qpos, data.qvel)
    np.testing.assert_allclose(q, robot.q_reference, atol=1e-12)
    robot.update(q, v)
    np.testing.assert_allclose(robot.com_pos, data.subtree_com[1], atol=1e-9)
    for k, site in enumerate(("l_sole", "r_sole")):
        np.testing.assert_allclose(robot.sole_placement(k).translation, data.site(site).xpos, atol=1e-9)


def test_velocities_match_mujoco(robot: RobotModel) -> None:
    model = load_model()
    data = mujoco.MjData(model)
    q, v = _random_state(robot, 1)
    from sim.state import pinocchio_to_mujoco

    data.qpos[:], data.qvel[:] = pinocchio_to_mujoco(q, v)
    mujoco.mj_forward(model, data)
    robot.update(q, v)
    vel6 = np.zeros(6)
    for k, site in enumerate(("l_sole", "r_sole")):
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, model.site(site).id, vel6, 0)
        np.testing.assert_allclose(robot.sole_velocity(k)[:3], vel6[3:], atol=1e-9)
        np.testing.assert_allclose(robot.sole_velocity(k)[3:], vel6[:3], atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_drift_terms_match_finite_differences(robot: RobotModel, seed: int) -> None:
    """J_dot v from the zero-acceleration pass equals d/dt (J v) along (q, v) at zero v_dot."""
    q, v = _random_state(robot, seed)
    h = 1e-6
    robot.update(q, v)
    sole_v0 = [robot.sole_velocity(k).copy() for k in range(2)]
    com_v0 = robot.com_vel.copy()
    drift = [robot.sole_drift(k).copy() for k in range(2)]
    com_drift = robot.com_drift.copy()
    q1 = pin.integrate(robot.model, q, v * h)
    robot.update(q1, v)
    for k in range(2):
        # the LOCAL_WORLD_ALIGNED velocity derivative is the classical acceleration
        np.testing.assert_allclose((robot.sole_velocity(k) - sole_v0[k]) / h, drift[k], atol=1e-4, rtol=1e-4)
    np.testing.assert_allclose((robot.com_vel - com_v0) / h, com_drift, atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("seed", [4, 5])
def test_drift_terms_equal_an_explicit_zero_acceleration_pass(robot: RobotModel, seed: int) -> None:
    """The drifts read from computeAllTerms' accelerations are those of a forwardKinematics(q, v, 0) pass,
    bit for bit (update() relies on computeAllTerms leaving them in data.a)."""
    q, v = _random_state(robot, seed)
    extra = (robot.frame_id(COMAN.torso),)
    robot.update(q, v, extra)
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, q, v, np.zeros(robot.nv))
    pin.updateFramePlacements(model, data)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for k, fid in enumerate(robot.sole_ids):
        expected = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
        np.testing.assert_array_equal(robot.sole_drift(k), expected)
    expected = pin.getFrameClassicalAcceleration(model, data, extra[0], lwa).angular
    np.testing.assert_array_equal(robot.frame_angular_drift(extra[0]), expected)
    pin.centerOfMass(model, data, pin.KinematicLevel.ACCELERATION, False)
    np.testing.assert_array_equal(robot.com_drift, data.acom[0])
    assert np.abs(robot.com_drift).max() > 0.0  # a state with velocity: the drifts are not trivially zero


def test_com_jacobian_matches_finite_differences(robot: RobotModel) -> None:
    q, _ = _random_state(robot, 3)
    robot.update(q, np.zeros(robot.nv))
    jac = robot.com_jacobian.copy()
    com0 = robot.com_pos.copy()
    h = 1e-7
    numeric = np.zeros_like(jac)
    for i in range(robot.nv):
        dv = np.zeros(robot.nv)
        dv[i] = h
        robot.update(pin.integrate(robot.model, q, dv), np.zeros(robot.nv))
        numeric[:, i] = (robot.com_pos - com0) / h
    np.testing.assert_allclose(numeric, jac, atol=1e-5)


def test_g1_urdf_builds_with_sole_frames() -> None:
    robot = g1_robot()
    assert robot.mass == pytest.approx(33.34, abs=0.05)
    assert robot.na == 29
    assert np.all(np.isfinite(robot.torque_limits)) and np.all(robot.torque_limits > 0)
    robot.update(robot.q_reference, np.zeros(robot.nv))
    assert min(robot.sole_placement(k).translation[2] for k in range(2)) == pytest.approx(0.0, abs=1e-12)


def _data_reads(model: RobotModel) -> dict[str, np.ndarray]:
    """The accessors' arrays read from ``model.data`` afresh."""
    data = model.data
    return {"mass_matrix": data.M, "bias_forces": data.nle, "com_pos": data.com[0], "com_vel": data.vcom[0],
            "com_jacobian": data.Jcom, "centroidal_map": data.Ag}


@pytest.mark.parametrize("copy_model", [False, True])
def test_cached_data_views_follow_every_update(robot: RobotModel, copy_model: bool) -> None:
    """The accessors return kept views of ``data`` (its arrays, the soles' and frames' placements): after each
    update (and in a deep copy, of its own data) they are the values and the storage Pinocchio wrote."""
    model = copy.deepcopy(robot) if copy_model else robot
    for seed in (1, 2):
        q, v = _random_state(model, seed)
        model.update(q, v)
        torso = model.frame_id("DWYTorso")
        model.update(q, v, (torso,))
        placements = {f"sole_rotation({k})": (model.sole_rotation(k), model.data.oMf[model.sole_ids[k]].rotation)
                      for k in range(2)}
        placements.update({f"sole_translation({k})": (model.sole_translation(k),
                                                      model.data.oMf[model.sole_ids[k]].translation)
                           for k in range(2)})
        placements["frame_rotation(torso)"] = (model.frame_rotation(torso), model.data.oMf[torso].rotation)
        reads = {name: (getattr(model, name), fresh) for name, fresh in _data_reads(model).items()}
        for name, (kept, fresh) in (reads | placements).items():
            assert kept.ctypes.data == fresh.ctypes.data, name
            np.testing.assert_array_equal(kept, fresh, err_msg=name)
    if copy_model:
        assert model.mass_matrix.ctypes.data != robot.mass_matrix.ctypes.data


def test_sole_corners_are_the_rectangle_in_the_documented_order() -> None:
    from controller.robot_model import SoleSpec

    corners = SoleSpec("sole", half_length=0.1, half_width=0.05).corners()
    np.testing.assert_array_equal(corners, [[0.1, 0.05, 0.0], [0.1, -0.05, 0.0], [-0.1, 0.05, 0.0],
                                            [-0.1, -0.05, 0.0]])  # front-left, front-right, back-left, back-right


def test_a_model_without_a_free_flyer_root_is_refused(robot: RobotModel) -> None:
    fixed = pin.buildModelFromXML(
        '<robot name="arm"><link name="base"/><link name="tip"><inertial><mass value="1"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="j" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>'
        '<limit effort="1" velocity="1" lower="-1" upper="1"/></joint></robot>')
    with pytest.raises(ValueError, match="free flyer"):
        RobotModel(fixed, robot.soles, np.ones(fixed.nv))
