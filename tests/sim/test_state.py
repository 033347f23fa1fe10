"""sim/state.py: the quaternion's rotation matrix against MuJoCo's, and the sizes and ranks a state must have."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.state import mujoco_to_pinocchio, quat_to_rotation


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
