"""Shared helpers of the planner tests (no tests here)."""

from __future__ import annotations

import numpy as np

from planner import GaitSchedule, NmpcConfig, NmpcState, natural_frequency, periodic_lip_state


def walking_state(
    config: NmpcConfig,
    gait: GaitSchedule,
    *,
    time: float = 0.0,
    extra_velocity: tuple[float, float] = (0.0, 0.0),
    side: str = "left",
    step_index: int = 0,
) -> NmpcState:
    """A state on the periodic LIP gait at the start of a step, optionally pushed (extra CoM velocity)."""
    omega = natural_frequency(config.gravity, config.com_height)
    rel, vel = periodic_lip_state(gait, omega, side)
    foot = np.array([0.0, 0.5 * gait.step_width if side == "left" else -0.5 * gait.step_width, 0.0])
    com = np.array([foot[0] + rel[0], foot[1] + rel[1], config.com_height])
    v = np.array([vel[0] + extra_velocity[0], vel[1] + extra_velocity[1], 0.0])
    return NmpcState(time, com, v, np.zeros(2), np.zeros(2), foot, side, step_index)
