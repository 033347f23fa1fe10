"""Numerical health: a blow-up is reported with a reason, and MuJoCo's log never lands in the working directory."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.health import HealthLimits, HealthMonitor
from sim.scene import load_model, reset_to_keyframe


def _at_rest():
    model = load_model()
    data = mujoco.MjData(model)
    reset_to_keyframe(model, data)
    return model, data


def test_mujoco_instability_is_a_reason_with_mujocos_own_text(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    model, data = _at_rest()
    monitor = HealthMonitor(model, data)
    assert monitor.check_step(data) is None
    data.qvel[0] = 1e30
    with monitor.capture_warnings():
        mujoco.mj_step(model, data)
    reason = monitor.check_step(data)
    assert reason is not None and "mjWARN_BADQVEL" in reason and "unstable" in reason
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert monitor.check_step(data) is None  # each warning is reported once


def test_base_jump_beyond_the_physical_bound_is_a_reason():
    model, data = _at_rest()
    monitor = HealthMonitor(model, data, HealthLimits(max_base_speed_mps=50.0))
    data.qpos[0] += 0.04  # 40 m/s over one 1 ms tick: below the bound
    assert monitor.check_step(data) is None
    data.qpos[0] += 0.06  # 60 m/s
    reason = monitor.check_step(data)
    assert reason is not None and "jumped 0.06 m" in reason


def test_non_finite_state_and_torque_are_reasons():
    model, data = _at_rest()
    monitor = HealthMonitor(model, data)
    assert monitor.check_state(data) is None
    data.qvel[3] = math.nan
    assert "non-finite MuJoCo state" in monitor.check_state(data)
    assert monitor.check_torque(np.zeros(3), 0.5) is None
    assert "non-finite joint torques" in monitor.check_torque(np.array([0.0, math.inf, 0.0]), 0.5)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), float("nan")])
def test_the_base_speed_bound_is_a_finite_positive_speed(bad):
    with pytest.raises(ValueError, match="max_base_speed_mps must be > 0"):
        HealthLimits(max_base_speed_mps=bad)
