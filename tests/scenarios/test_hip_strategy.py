"""How the whole-body QP realises the planner's body angles: torso through the waist (the NMPC's hip strategy)."""

from __future__ import annotations

import math

import mujoco
import pytest

from controller.config import WbcConfig
from sim.loop import run_wbc_scenario
from sim.scene import load_model

PITCH_DEG = 5.0


def test_torso_mode_pitches_the_torso_and_keeps_the_pelvis_level():
    result = run_wbc_scenario("stand", duration_s=2.0, body_pitch_deg=PITCH_DEG,
                              config=WbcConfig(body_rotation="torso"))
    assert not result["fell"]
    model = load_model()
    data = mujoco.MjData(model)
    data.qpos[:] = result["series"]["qpos"][-1]
    mujoco.mj_kinematics(model, data)
    torso_x = data.xmat[model.body("DWYTorso").id].reshape(3, 3)[:, 0]
    torso_pitch = math.degrees(math.atan2(-torso_x[2], torso_x[0]))
    pelvis_pitch = math.degrees(result["series"]["base_rpy"][-1][1])
    assert torso_pitch == pytest.approx(PITCH_DEG, abs=1.0)
    assert abs(pelvis_pitch) < 1.0


def test_unknown_body_rotation_mode_is_rejected():
    with pytest.raises(ValueError, match="hips"):
        WbcConfig(body_rotation="hips")
