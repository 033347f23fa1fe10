"""build_tasks: the controller's task list from the configuration."""

from __future__ import annotations

import numpy as np
import pytest

from controller.config import TaskWeights, WbcConfig
from controller.tasks import (
    AngularMomentumDamping,
    BodyOrientationTask,
    CoMTask,
    PostureTask,
    SolePoseTask,
    build_tasks,
)


@pytest.mark.parametrize("body_rotation", ["pelvis", "torso"])
def test_task_list_follows_the_body_rotation_mode(robot, body_rotation: str) -> None:
    tasks = build_tasks(WbcConfig(body_rotation=body_rotation), robot)
    assert [type(t) for t in tasks] == [CoMTask, BodyOrientationTask, BodyOrientationTask, SolePoseTask, SolePoseTask,
                                        PostureTask, AngularMomentumDamping]
    pelvis, torso = tasks[1], tasks[2]
    assert (pelvis.frame_id, torso.frame_id) == (robot.frame_id("Waist"), robot.frame_id("DWYTorso"))
    assert pelvis.level == (body_rotation == "torso") and not torso.level
    assert [t.sole_index for t in tasks[3:5]] == [0, 1]


def test_without_torso_frame_the_pelvis_tracks_the_body_angles(robot) -> None:
    tasks = build_tasks(WbcConfig(torso_frame=None, body_rotation="torso"), robot)
    orientation = [t for t in tasks if isinstance(t, BodyOrientationTask)]
    assert len(orientation) == 1 and not orientation[0].level


def test_point_feet_keep_the_stance_sole_orientation(robot) -> None:
    assert all(t.stance_orientation for t in build_tasks(WbcConfig(), robot, point_feet=True)
               if isinstance(t, SolePoseTask))
    assert not any(t.stance_orientation for t in build_tasks(WbcConfig(), robot) if isinstance(t, SolePoseTask))


def test_leg_posture_weight_applies_to_the_leg_joints_only(robot) -> None:
    tasks = build_tasks(WbcConfig(weights=TaskWeights(posture=0.05, leg_posture=0.005)), robot)
    posture = next(t for t in tasks if isinstance(t, PostureTask))
    weights = dict(zip(robot.actuated_joint_names, posture.row_scales() ** 2))
    assert weights["LKneeSag"] == pytest.approx(0.005) and weights["RHipLat"] == pytest.approx(0.005)
    assert weights["WaistSag"] == pytest.approx(0.05) and weights["LElbj"] == pytest.approx(0.05)
    uniform = next(t for t in build_tasks(WbcConfig(), robot) if isinstance(t, PostureTask))
    np.testing.assert_allclose(uniform.row_scales() ** 2, 0.05, rtol=1e-15)
