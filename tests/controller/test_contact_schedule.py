"""Contact schedule: smooth load hand-over, swing phases, early touch-down."""

from __future__ import annotations

import numpy as np
import pytest

from controller.contact_schedule import ContactSchedule, StepTiming, smoothstep
from controller.reference import LEFT, RIGHT


def _schedule() -> ContactSchedule:
    steps = [StepTiming(RIGHT, 1.0, 1.64), StepTiming(LEFT, 1.8, 2.44)]
    return ContactSchedule(steps, 0.16, 30.0, 0.6)


def test_phases_and_loads() -> None:
    s = _schedule()
    assert s.foot_state(0.5, RIGHT).load == 1.0
    assert s.foot_state(0.92, RIGHT).load == pytest.approx(smoothstep(0.5))
    state = s.foot_state(1.2, RIGHT)
    assert not state.in_contact and state.load == 0.0
    assert s.foot_state(1.2, LEFT).in_contact and s.foot_state(1.2, LEFT).load == 1.0
    assert s.in_single_support(1.2)
    assert s.foot_state(1.72, RIGHT).in_contact
    assert s.foot_state(1.72, RIGHT).load == pytest.approx(smoothstep(0.5))
    assert s.foot_state(1.72, LEFT).load == pytest.approx(smoothstep(0.5))
    assert s.end_time == pytest.approx(2.6)


def test_loads_are_continuous() -> None:
    s = _schedule()
    ts = np.arange(0.0, 3.0, 1e-3)
    for foot in (LEFT, RIGHT):
        loads = np.array([s.foot_state(t, foot).load for t in ts])
        assert np.abs(np.diff(loads)).max() < 0.02


def test_early_touchdown_from_force() -> None:
    s = _schedule()
    s.update(1.2, np.array([300.0, 50.0]))  # too early in the swing: ignored
    assert not s.foot_state(1.21, RIGHT).in_contact
    s.update(1.55, np.array([300.0, 50.0]))
    state = s.foot_state(1.56, RIGHT)
    assert state.in_contact and 0.0 < state.load < 1.0


def test_retimed_steps_change_the_phases_and_keep_an_early_touchdown() -> None:
    """Step-timing adaptation: the right swing lands at 1.4 s instead of 1.64 s, the left step follows."""
    s = _schedule()
    s.retime(0, 1.0, 1.4)
    s.retime(1, 1.56, 2.0)
    assert s.foot_state(1.39, RIGHT).in_contact is False
    assert s.foot_state(1.41, RIGHT).in_contact and s.foot_state(1.48, RIGHT).load == pytest.approx(smoothstep(0.5))
    assert s.foot_state(1.6, LEFT).in_contact is False  # the left lifts at 1.56 s now, not 1.8 s
    assert s.end_time == pytest.approx(2.16)
    # a touch-down detected early stays where it happened when its step is retimed
    early = _schedule()
    early.update(1.5, np.array([300.0, 100.0]))  # right foot force after 78 % of its swing
    early.retime(0, 1.0, 1.6)
    assert early.actual_touchdown[0] == pytest.approx(1.5) and early.foot_state(1.55, RIGHT).in_contact
    with pytest.raises(ValueError, match="after lift-off"):
        s.retime(1, 2.0, 1.9)


def test_touchdown_times_stay_in_step_with_their_python_copy() -> None:
    """The schedule reads the touch-down times as Python floats every tick: they follow each early touch-down and
    retiming of the array."""
    s = _schedule()
    s.update(1.55, np.array([300.0, 50.0]))  # early right touch-down
    s.retime(1, 1.9, 2.5)  # a step not landed yet takes its new scheduled time
    assert s._touchdowns == s.actual_touchdown.tolist() == [1.55, 2.5]
    assert all(type(time) is float for time in s._touchdowns)
    assert s.foot_state(1.56, RIGHT).in_contact and type(s.foot_state(1.60, RIGHT).load) is float


def _scanned_state(s: ContactSchedule, t: float, foot: int) -> tuple[bool, float, int]:
    """The foot's state by a scan of all its steps (no step skipped as over)."""
    load, index = 1.0, -1
    for i, step in enumerate(s.steps):
        if step.foot != foot:
            continue
        touchdown = float(s.actual_touchdown[i])
        if t < step.liftoff_time:
            return True, min(load, smoothstep((step.liftoff_time - t) / s.double_support)), i
        if t < touchdown:
            return False, 0.0, i
        ramp_end = max(step.touchdown_time, touchdown) + s.double_support
        if t < ramp_end:
            load = min(load, smoothstep((t - touchdown) / (ramp_end - touchdown)))
        index = -1
    return True, load, index


def test_steps_over_are_skipped_without_changing_any_state() -> None:
    """Twelve steps, times mostly increasing with some going back, early touch-downs and a retimed step on the
    way: every state is the full scan's, bit for bit (the steps over are only skipped from the time they were
    found over)."""
    steps = [StepTiming(RIGHT if k % 2 == 0 else LEFT, 1.0 + 0.8 * k, 1.64 + 0.8 * k) for k in range(12)]
    s = ContactSchedule(steps, 0.16, 30.0, 0.6)
    rng = np.random.default_rng(0)
    t = 0.0
    for tick in range(12000):
        t = max(0.0, t + (1e-3 if tick % 500 else -0.37) + rng.uniform(0.0, 1e-4))
        if tick == 4000:
            s.retime(5, s.steps[5].liftoff_time, s.steps[5].touchdown_time - 0.1)
        s.update(t, np.array([100.0, 100.0]))  # forces above the threshold: early touch-downs
        for foot in (LEFT, RIGHT):
            state = s.foot_state(t, foot)
            assert (state.in_contact, state.load, state.step_index) == _scanned_state(s, t, foot)


@pytest.mark.parametrize(("t", "force", "landed"), [
    (0.6 + 0.59 * 0.64, 300.0, False),  # before the minimum swing fraction (0.6)
    (0.6 + 0.61 * 0.64, 300.0, True),
    (1.21, 300.0, True),  # late in the first step of a run, which lifts off at 0.6 s
    (1.0, 30.0, False),  # at the force threshold: not above it
    (1.0, 30.01, True),
])
def test_an_early_touchdown_needs_its_swing_fraction_and_a_force_above_the_threshold(t, force, landed) -> None:
    s = ContactSchedule([StepTiming(RIGHT, 0.6, 1.24), StepTiming(LEFT, 1.4, 2.04)], 0.16, 30.0, 0.6)
    s.update(t, np.array([300.0, force]))  # (left, right)
    assert s.actual_touchdown[0] == (t if landed else 1.24)
    assert s.foot_state(t + 1e-3, RIGHT).in_contact is landed


@pytest.mark.parametrize("fraction", [-0.1, 1.1, float("nan")])
def test_a_swing_fraction_outside_0_1_is_refused_by_name(fraction) -> None:
    with pytest.raises(ValueError, match="touchdown_min_swing_fraction"):
        ContactSchedule([StepTiming(RIGHT, 0.6, 1.24)], 0.16, 30.0, fraction)
