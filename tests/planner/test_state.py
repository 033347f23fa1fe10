"""Measured state (planner/state.py): a bad field gives a ValueError naming it."""

from __future__ import annotations

import numpy as np
import pytest

from planner import NmpcState


def test_bad_state_names_the_field() -> None:
    ok = dict(time=0.0, com_pos=np.zeros(3), com_vel=np.zeros(3))
    NmpcState(**ok)
    with pytest.raises(ValueError, match="com_pos"):
        NmpcState(**{**ok, "com_pos": np.zeros(2)})
    with pytest.raises(ValueError, match="com_vel"):
        NmpcState(**{**ok, "com_vel": np.array([0.0, np.nan, 0.0])})
    with pytest.raises(ValueError, match="support_side"):
        NmpcState(**ok, support_side="up")
    with pytest.raises(ValueError, match="time"):
        NmpcState(**{**ok, "time": float("inf")})
    with pytest.raises(ValueError, match="step_index"):
        NmpcState(**ok, step_index=-1)


def test_bad_trailing_foot_is_rejected():
    with pytest.raises(ValueError, match="trailing_foot_pos"):
        NmpcState(time=0.0, com_pos=[0, 0, 0.5], com_vel=[0, 0, 0], trailing_foot_pos=[0.0, np.nan, 0.0])
