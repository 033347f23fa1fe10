"""sim/state.py: the quaternion's rotation matrix against MuJoCo's, the sizes and ranks a state must have, and the
measured state's vectors against Pinocchio's roll, pitch, yaw and numpy's products."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim.state import MEASURED_SIZE, measured_values, mujoco_to_pinocchio, quat_to_rotation


@pytest.mark.parametrize("scale", [1.0, 3.7], ids=["unit", "not-normalised"])
def test_the_rotation_of_a_quaternion_is_mujocos(scale: float) -> None:
    rng = np.random.default_rng(5)
    for _ in range(20):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        expected = np.zeros(9)
        mujoco.mju_quat2Mat(expected, quat)
        np.testing.assert_allclose(quat_to_rotation(scale * quat), expected.reshape(3, 3), rtol=0, atol=1e-15)


def test_a_state_of_another_rank_or_size_is_refused() -> None:
    nq, nv = 30, 29
    qpos, qvel = np.zeros(nq), np.zeros(nv)
    qpos[3] = 1.0
    mujoco_to_pinocchio(qpos, qvel)  # the right ones
    for bad_qpos, bad_qvel in [(qpos, qvel[None, :]), (qpos[:, None], qvel), (qpos, qvel[:-1]), (qpos[:6], qvel[:5])]:
        with pytest.raises(ValueError, match="free-floating state"):
            mujoco_to_pinocchio(bad_qpos, bad_qvel)
    with pytest.raises(ValueError, match="NaN or inf"):
        mujoco_to_pinocchio(qpos, np.full(nv, np.nan))


def test_the_measured_vectors_are_the_state_and_pinocchios_roll_pitch_yaw() -> None:
    """Random rotations: roll, pitch, yaw as Pinocchio's ``matrixToRpy`` gives them to 1e-12, the vectors copied
    as they are, the base's angular velocity left to the caller. A rotation whose pitch sine rounds
    beyond +-1 gives a pitch of -+90 deg, not NaN."""
    rng = np.random.default_rng(11)
    for index in range(30):
        base = pin.rpy.rpyToMatrix(*rng.uniform(-3.0, 3.0, 3))
        body = pin.rpy.rpyToMatrix(*rng.uniform(-1.5, 1.5, 3))
        com_position, com_velocity, left, right = (rng.normal(size=3) for _ in range(4))
        momentum = rng.normal(size=6)
        out = np.full(MEASURED_SIZE, np.nan)
        measured_values(com_position, com_velocity, left, right, base, body, momentum, out)
        for vector, values in ((com_position, out[0:3]), (com_velocity, out[3:6]), (left, out[6:9]),
                               (right, out[9:12]), (momentum[3:], out[21:24])):
            np.testing.assert_array_equal(values, vector)
        for rotation, rpy in ((base, out[12:15]), (body, out[15:18])):
            np.testing.assert_allclose(rpy, pin.rpy.matrixToRpy(rotation), atol=1e-12)
        assert np.isnan(out[18:21]).all()
    for sine, pitch in ((1.0 + 4e-16, -np.pi / 2), (-1.0 - 4e-16, np.pi / 2)):
        beyond = np.zeros((3, 3))
        beyond[2, 0], beyond[0, 1], beyond[1, 2] = sine, 1.0, 1.0
        out = np.full(MEASURED_SIZE, np.nan)
        measured_values(*(np.zeros(3) for _ in range(4)), beyond, beyond, np.zeros(6), out)
        assert out[13] == out[16] == pitch and np.isfinite(out[12:18]).all()
