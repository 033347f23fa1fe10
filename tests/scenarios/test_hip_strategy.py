"""How the whole-body QP realises the planner's body angles: torso through the waist (the NMPC's hip strategy)."""

from __future__ import annotations

import math

import mujoco
import pytest

from controller.config import WbcConfig
from controller.standing_reference import BodyPitchConfig, StandingReference
from sim.scene import load_model

from loop_testing import run_source

PITCH_DEG = 5.0


def test_torso_mode_pitches_the_torso_and_keeps_the_pelvis_level():
    pitch = BodyPitchConfig(pitch=math.radians(PITCH_DEG))
    run, _ = run_source(lambda initial: StandingReference(initial.com, initial.soles, body_pitch=pitch), 2.0,
                        wbc=WbcConfig(body_rotation="torso"))
    assert not run.fell
    model = load_model()
    data = mujoco.MjData(model)
    data.qpos[:] = run.series.qpos[-1]
    mujoco.mj_kinematics(model, data)
    torso_x = data.xmat[model.body("DWYTorso").id].reshape(3, 3)[:, 0]
    torso_pitch = math.degrees(math.atan2(-torso_x[2], torso_x[0]))
    pelvis_pitch = math.degrees(run.series.base_rpy[-1, 1])
    assert math.degrees(run.series.body_rpy[-1, 1]) == pytest.approx(torso_pitch, abs=1e-6)  # measured: the torso
    assert torso_pitch == pytest.approx(PITCH_DEG, abs=1.0)
    assert abs(pelvis_pitch) < 1.0


def test_unknown_body_rotation_mode_is_rejected():
    with pytest.raises(ValueError, match="hips"):
        WbcConfig(body_rotation="hips")
