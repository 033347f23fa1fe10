"""PostureTask: the objective the controller assembles against the hand-derived joint-space PD target."""

from __future__ import annotations

import numpy as np
import pytest

from controller.config import PdGains
from controller.tasks import PostureTask

GAINS = PdGains(kp=10.0, kd=2.0)


def test_objective_is_joint_space_pd_with_per_joint_weights(robot, random_state) -> None:
    """H = diag(0 (base), w_j), g = -w_j (kp (q_ref - q)_j - kd v_j) on the joint columns, 0 on the base."""
    q, v = random_state(6)
    robot.update(q, v)
    weights = np.linspace(0.1, 2.0, robot.na)
    task = PostureTask(robot.nv, robot.q_reference, 1.0, GAINS, joint_weights=weights)
    h, g = task.compute_qp_objective(robot)
    expected_h = np.zeros((robot.nv, robot.nv))
    expected_h[6:, 6:] = np.diag(weights)
    np.testing.assert_allclose(h, expected_h, atol=2e-15)  # measured 4e-16
    target = GAINS.kp * (robot.q_reference[7:] - q[7:]) - GAINS.kd * v[6:]
    np.testing.assert_allclose(g, np.concatenate((np.zeros(6), -weights * target)), atol=5e-15)  # measured 2e-15


def test_uniform_weight_and_weight_validation(robot) -> None:
    assert PostureTask(robot.nv, robot.q_reference, 0.3, GAINS).row_scales() == pytest.approx(np.sqrt(0.3))
    with pytest.raises(ValueError, match="shape"):
        PostureTask(robot.nv, robot.q_reference, 1.0, GAINS, joint_weights=np.ones(3))
    with pytest.raises(ValueError, match="-1.0"):
        PostureTask(robot.nv, robot.q_reference, 1.0, GAINS, joint_weights=-np.ones(robot.na))
