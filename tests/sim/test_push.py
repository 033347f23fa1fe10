"""Pushes: the impulse delivered, the direction, switching off exactly, bad input."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.push import DEFAULT_PUSH_BODY, Push, PushSchedule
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
                                                (2.0005, 0.01), (0.0055000000000000005, 0.01)],
                         ids=["on-a-step", "at-zero", "between-steps", "shorter-than-a-step",
                              "half-a-step-rounded-down", "half-a-step-rounded-up"])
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


def test_the_schedule_owns_its_bodies_rows_between_pushes():
    """Overlapping pushes add up; after them the managed rows are zero, and a row written between pushes stays as
    written until the schedule writes again (another data, a push, a replaced push), when it is zeroed."""
    model = load_model("flat", "finite")
    first, second = mujoco.MjData(model), mujoco.MjData(model)
    pushes = [Push(10.0, 0.0, 0.002, 0.003), Push(20.0, 90.0, 0.003, 0.001), Push(5.0, 0.0, 0.010, 0.001)]
    schedule = PushSchedule(model, pushes)
    body = model.body(pushes[0].body).id
    written = []
    for step in range(9):
        first.time = step * 0.001
        active = schedule.apply(first)
        written.append((active, first.xfrc_applied[body, :3].tolist()))
    assert written == [(False, [0.0, 0.0, 0.0])] * 2 + [(True, [10.0, 0.0, 0.0])] + [
        (True, pytest.approx([10.0, 20.0, 0.0], abs=1e-12))] + [(True, [10.0, 0.0, 0.0])] + [(False, [0.0, 0.0, 0.0])] * 4
    assert schedule.applied_steps == [3, 1, 0]
    first.xfrc_applied[body, 2] = 7.0  # someone else's force, between the pushes
    assert not schedule.apply(first) and first.xfrc_applied[body, 2] == 7.0
    second.xfrc_applied[body, 2] = 7.0
    second.time = first.time
    assert not schedule.apply(second) and np.all(second.xfrc_applied == 0.0)  # another data: zeroed
    first.time = 0.010
    assert schedule.apply(first)
    assert first.xfrc_applied[body].tolist() == [5.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    first.time = 0.011
    assert not schedule.apply(first) and np.all(first.xfrc_applied == 0.0)
    later = PushSchedule(model, [Push(1.0, 0.0, 0.020, 0.001)])
    assert not later.apply(first) and np.all(first.xfrc_applied == 0.0)
    thigh = model.body("RThighUpLeg").id
    first.xfrc_applied[thigh, 0] = 3.0
    assert not later.apply(first) and first.xfrc_applied[thigh, 0] == 3.0  # not a managed body
    later.replace_push(0, Push(1.0, 0.0, 0.030, 0.001, body="RThighUpLeg"), from_step=12)
    assert not later.apply(first) and np.all(first.xfrc_applied == 0.0)  # now managed: zeroed


def test_a_replaced_push_acts_in_its_own_window_and_the_old_one_no_longer():
    """A push replaced by one at another time and with another force acts in the new push's steps alone, with its
    force, counted under its index."""
    model = load_model("flat", "finite")
    data = mujoco.MjData(model)
    schedule = PushSchedule(model, [Push(10.0, 0.0, 0.002, 0.002)])
    schedule.replace_push(0, Push(30.0, 90.0, 0.005, 0.002), from_step=0)
    body = model.body(DEFAULT_PUSH_BODY).id
    acted = []
    for step in range(9):
        data.time = step * 0.001
        acted.append(schedule.apply(data))
        if acted[-1]:
            np.testing.assert_allclose(data.xfrc_applied[body, :3], [0.0, 30.0, 0.0], atol=1e-12)
    assert acted == [False] * 5 + [True] * 2 + [False] * 2
    assert schedule.applied_steps == [2]
    np.testing.assert_allclose(schedule.active_force(0.005), [0.0, 30.0, 0.0], atol=1e-12)
    assert not schedule.active_force(0.002).any()
