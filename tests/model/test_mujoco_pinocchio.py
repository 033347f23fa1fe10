"""MuJoCo and Pinocchio load the same MJCF: their dynamics must agree to 1e-8 at random states."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim.state import base_velocity_map, mujoco_to_pinocchio, pinocchio_to_mujoco

NUM_SAMPLES = 20
TOLERANCE = 1e-8


def random_state(model: mujoco.MjModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    qpos = np.zeros(model.nq)
    qpos[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    low, high = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
    qpos[7:] = rng.uniform(low, high)
    qvel = rng.normal(scale=1.0, size=model.nv)
    return qpos, qvel


def mujoco_terms(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    mujoco.mj_forward(model, data)
    mass_matrix = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass_matrix)
    return mass_matrix, data.qfrc_bias.copy()


@pytest.fixture(scope="module")
def samples(mj_model):
    rng = np.random.default_rng(20261212)
    return [random_state(mj_model, rng) for _ in range(NUM_SAMPLES)]


def test_joint_order_matches(mj_model, pin_model):
    mj_names = [mj_model.joint(i).name for i in range(1, mj_model.njnt)]
    pin_names = list(pin_model.names)[2:]
    assert pin_model.nq == mj_model.nq and pin_model.nv == mj_model.nv
    assert pin_names == mj_names


def test_state_conversion_round_trip(mj_model, samples):
    for qpos, qvel in samples:
        q, v = mujoco_to_pinocchio(qpos, qvel)
        back_qpos, back_qvel = pinocchio_to_mujoco(q, v)
        np.testing.assert_allclose(back_qpos, qpos, atol=1e-14)
        np.testing.assert_allclose(back_qvel, qvel, atol=1e-14)
        np.testing.assert_allclose(base_velocity_map(qpos) @ qvel, v, atol=1e-14)


def test_mass_matrix_and_bias_forces_agree(mj_model, pin_model, samples):
    mj_data = mujoco.MjData(mj_model)
    pin_data = pin_model.createData()
    for qpos, qvel in samples:
        mj_data.qpos[:], mj_data.qvel[:] = qpos, qvel
        mass_mj, bias_mj = mujoco_terms(mj_model, mj_data)
        q, v = mujoco_to_pinocchio(qpos, qvel)
        mass_pin = pin.crba(pin_model, pin_data, q)
        bias_pin = pin.nonLinearEffects(pin_model, pin_data, q, v)
        velocity_map = base_velocity_map(qpos)
        # v_pin = T qvel, so a_pin = T a_mj + c with c = d/dt(T) qvel = (-omega x v_lin_local, 0, ...).
        drift = np.zeros(mj_model.nv)
        drift[0:3] = -np.cross(v[3:6], v[0:3])
        np.testing.assert_allclose(velocity_map.T @ mass_pin @ velocity_map, mass_mj, atol=TOLERANCE, rtol=0)
        np.testing.assert_allclose(
            velocity_map.T @ (bias_pin + mass_pin @ drift), bias_mj, atol=TOLERANCE, rtol=0
        )


def test_com_and_sole_sites_agree(mj_model, pin_model, samples):
    mj_data = mujoco.MjData(mj_model)
    pin_data = pin_model.createData()
    root = mj_model.body("Waist").id
    for qpos, qvel in samples:
        mj_data.qpos[:], mj_data.qvel[:] = qpos, qvel
        mujoco.mj_forward(mj_model, mj_data)
        q, _ = mujoco_to_pinocchio(qpos, qvel)
        com = pin.centerOfMass(pin_model, pin_data, q)
        np.testing.assert_allclose(com, mj_data.subtree_com[root], atol=TOLERANCE, rtol=0)
        pin.updateFramePlacements(pin_model, pin_data)
        for site in ("l_sole", "r_sole"):
            placement = pin_data.oMf[pin_model.getFrameId(site)]
            np.testing.assert_allclose(placement.translation, mj_data.site(site).xpos, atol=TOLERANCE, rtol=0)
            np.testing.assert_allclose(
                placement.rotation, mj_data.site(site).xmat.reshape(3, 3), atol=TOLERANCE, rtol=0
            )
