"""Pushes: the impulse delivered, the direction, switching off exactly, bad input."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.push import Push, PushSchedule
from sim.scene import load_model


def test_push_changes_linear_momentum_by_impulse():
    model = load_model("flat", "finite")
    model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    data.qpos[2] += 1.0  # floating, no contact
    push = Push.from_vector((180.0, -100.0), time_s=0.05, duration_s=0.1)
    schedule = PushSchedule(model, [push])
    root = model.body("Waist").id
    mass = model.body_subtreemass[root]
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    momentum_before = mass * data.subtree_linvel[root].copy()
    active_steps = 0
    while data.time < 0.3:
        active_steps += schedule.apply(data)
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    momentum_change = mass * data.subtree_linvel[root] - momentum_before
    assert active_steps == round(push.duration_s / model.opt.timestep) == schedule.applied_steps[0]
    # measured 1.8 % below F T along x and 0.2 % along y (joint damping and armature of the limp robot)
    np.testing.assert_allclose(momentum_change[:2], [180.0 * 0.1, -100.0 * 0.1], rtol=0.03)
    assert abs(momentum_change[2]) < 0.05
    assert np.all(data.xfrc_applied == 0.0), "the push must be switched off after it ends"
    assert push.delta_v(mass) == pytest.approx(math.hypot(18.0, 10.0) / mass)


def test_push_direction_and_timing():
    push = Push(100.0, 90.0, time_s=1.0, duration_s=0.1)
    np.testing.assert_allclose(push.force, (0.0, 100.0, 0.0), atol=1e-12)
    assert push.is_active(1.05) and not push.is_active(1.1, timestep=0.001) and not push.is_active(0.99)
    back = Push.from_vector((-3.0, -4.0), 0.0, 0.1)
    assert back.force_N == pytest.approx(5.0) and back.direction_deg == pytest.approx(-126.8699, abs=1e-4)
    assert push.end_s == pytest.approx(1.1) and push.impulse_Ns == pytest.approx(10.0)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: Push(math.nan, 0.0, 1.0, 0.1), "nan"),
        (lambda: Push(10.0, 0.0, 1.0, -0.1), "-0.1"),
        (lambda: Push(10.0, 0.0, 1.0, 0.0), "duration_s"),
        (lambda: Push(-5.0, 0.0, 1.0, 0.1), "-5.0"),
        (lambda: Push(5.0, 0.0, -1.0, 0.1), "time_s"),
    ],
)
def test_bad_push_gives_clear_error(call, message):
    with pytest.raises(ValueError) as error:
        call()
    assert message in str(error.value)


def test_push_on_unknown_body_is_rejected(mj_model):
    with pytest.raises(ValueError, match="Pelvis2"):
        PushSchedule(mj_model, [Push(1.0, 0.0, 0.0, 0.1, body="Pelvis2")])


@pytest.mark.parametrize("time_s, duration_s", [(2.4, 0.1), (0.0, 0.05), (1.2345, 0.0101), (2.4003, 0.0002),
                                                (2.0005, 0.01)],
                         ids=["on-a-step", "at-zero", "between-steps", "shorter-than-a-step",
                              "half-a-step-rounded-down"])
def test_the_first_active_step_is_the_first_step_the_push_acts_in(time_s, duration_s):
    """The index a branched run pauses at: the first step whose start the push covers (found by scanning every
    step), or, for a push that falls between two step starts and never acts, an index after its end."""
    dt = 0.001
    push = Push(100.0, 0.0, time_s, duration_s)
    first = push.first_active_step(dt)
    active = [k for k in range(int((time_s + duration_s) / dt) + 3) if push.is_active(k * dt, dt)]
    if active:
        assert first == active[0]
    else:
        assert first * dt >= push.end_s and not push.is_active(first * dt, dt)
