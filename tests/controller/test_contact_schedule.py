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
