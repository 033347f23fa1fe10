"""Held channels (planner/constraints/equalities.py): with the height or hip strategy off, the rows of the held
channel are the critically damped PD law towards its reference, checked against a step-by-step integration of
that law from a state off the reference (the strategy tests only start on it, where the gains do not show)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planner import GaitSchedule, Nmpc, NmpcConfig, Strategies
from planner.constraints import FixedBodyAngleEquality, FixedHeightEquality

from planner_testing import walking_state


def _pd_accelerations(position: float, velocity: float, reference: np.ndarray, w: float, dt: float) -> np.ndarray:
    """Accelerations of x_dd = -w^2 (x - x_ref) - 2 w x_dot, held over each interval (state and reference of its
    start; the first interval uses the first sample's reference)."""
    out = np.empty(reference.size)
    for i in range(reference.size):
        ref = reference[max(i - 1, 0)]
        acc = -w * w * (position - ref) - 2.0 * w * velocity
        out[i] = acc
        position += velocity * dt + 0.5 * acc * dt * dt
        velocity += acc * dt
    return out


@pytest.mark.parametrize("family, channels", [(FixedHeightEquality, (2,)), (FixedBodyAngleEquality, (3, 4))],
                         ids=["height", "body angles"])
def test_held_channel_rows_are_the_critically_damped_pd_law(family, channels) -> None:
    cfg = NmpcConfig.finite_feet(strategies=Strategies(height=False, hip=False))
    gait = GaitSchedule()
    nmpc = Nmpc(cfg, gait)
    walking = walking_state(cfg, gait, time=0.2, extra_velocity=(0.3, 0.1))
    state = replace(walking, com_pos=walking.com_pos + [0.0, 0.0, 0.02], com_vel=walking.com_vel + [0.0, 0.0, -0.15],
                    theta=[0.05, -0.03], theta_rate=[0.4, -0.3])
    data = nmpc.build_data(state)
    fam = next(f for f in nmpc.equalities if isinstance(f, family))
    lay = nmpc.layout
    c, b, b_upper = fam.rows(data, np.zeros(lay.size))
    np.testing.assert_array_equal(b, b_upper)
    x = np.zeros(lay.size)
    for channel in channels:
        reference = data.refs[2] if channel == 2 else np.zeros(lay.horizon_steps)
        position, velocity = data.x_hat[channel]
        x[lay.acc(channel)] = _pd_accelerations(position, velocity, reference, cfg.held_channel_frequency, cfg.dt)
    scale = np.max(np.abs(b))
    assert scale > 1.0  # off the reference: measured 3.0 m/s^2 (height), 9.8 rad/s^2 (body angles)
    np.testing.assert_allclose(c @ x, b, rtol=0, atol=3e-15 * scale)  # measured 5.8e-16 of the largest target


def test_with_the_roll_flywheel_off_the_hip_strategy_holds_the_roll_and_keeps_the_pitch() -> None:
    """``NmpcConfig.roll_flywheel`` False with the hip on: only the roll is held (the PD law of the hip-off
    equality on channel 3), the pitch still leans, and (12) leaves the held roll block out."""
    from planner.constraints import FixedBodyRollEquality

    gait = GaitSchedule()
    results = {}
    for roll_flywheel in (True, False):
        cfg = NmpcConfig.finite_feet(strategies=Strategies()).with_(roll_flywheel=roll_flywheel)
        nmpc = Nmpc(cfg, gait)
        walking = walking_state(cfg, gait, time=0.2, extra_velocity=(0.6, -0.4))
        state = replace(walking, theta=[0.05, 0.0], theta_rate=[0.4, 0.0])
        plan = nmpc.update(state)
        held = [f for f in nmpc.equalities if isinstance(f, FixedBodyRollEquality)]
        assert len(held) == (0 if roll_flywheel else 1)
        assert not any(isinstance(f, FixedBodyAngleEquality) for f in nmpc.equalities)
        assert ("theta_roll" in nmpc.free_block_names) is roll_flywheel and "theta_pitch" in nmpc.free_block_names
        results[roll_flywheel] = plan
        if not roll_flywheel:
            lay = nmpc.layout
            x = np.zeros(lay.size)
            position, velocity = nmpc.last_data.x_hat[3]
            x[lay.acc(3)] = _pd_accelerations(position, velocity, np.zeros(lay.horizon_steps),
                                              cfg.held_channel_frequency, cfg.dt)
            np.testing.assert_allclose(nmpc.last_solution[lay.acc(3)], x[lay.acc(3)], rtol=0, atol=1e-9)
    assert np.abs(results[False].theta[:, 1]).max() > 1e-3  # the pitch still a flywheel
    assert not np.allclose(results[True].theta[:, 0], results[False].theta[:, 0], atol=1e-6)


def test_roll_flywheel_must_be_a_bool() -> None:
    with pytest.raises(ValueError, match="NmpcConfig.roll_flywheel"):
        NmpcConfig(roll_flywheel=1)
