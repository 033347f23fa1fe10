"""Contact schedule: double/single support phases with a smooth force hand-over.

Each foot's ``load`` in [0, 1] scales its normal-force bounds in the QP. Over the double support
before a lift-off the leaving foot unloads 1 -> 0 (smoothstep), over the double support after a
touch-down the arriving foot loads 0 -> 1, so no force or torque jumps at lift-off or touch-down.
Touch-down happens at the scheduled time or earlier, when the measured normal force of the swing foot
exceeds a threshold after a minimum fraction of the swing, whichever comes first.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


def smoothstep(x: float) -> float:
    """C1 ramp 3x^2 - 2x^3 on [0, 1], clamped."""
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class StepTiming:
    """One step: which foot swings, and when.

    Attributes:
        foot: 0 left, 1 right.
        liftoff_time: [s]; touchdown_time: scheduled touch-down [s].
    """

    foot: int
    liftoff_time: float
    touchdown_time: float


class FootContactState(NamedTuple):
    """Contact state of one foot at one tick (a named tuple: immutable, and cheaper to build each tick than a
    frozen dataclass).

    Attributes:
        in_contact: stance (constraint active).
        load: normal-force share in [0, 1].
        step_index: index of the current (swinging) or next step of this foot, or -1 when none.
    """

    in_contact: bool
    load: float
    step_index: int


class ContactSchedule:
    """Timeline of steps with touch-down detection.

    Args:
        steps: steps in chronological order.
        double_support_duration: hand-over ramp duration [s].
        touchdown_force_threshold: measured normal force for an early touch-down [N].
        touchdown_min_swing_fraction: early touch-down accepted only after this swing fraction [-].
    """

    def __init__(
        self,
        steps: list[StepTiming],
        double_support_duration: float,
        touchdown_force_threshold: float,
        touchdown_min_swing_fraction: float,
    ) -> None:
        if double_support_duration <= 0.0:
            raise ValueError("double_support_duration must be > 0")
        if not 0.0 <= touchdown_min_swing_fraction <= 1.0:  # NaN refused too
            raise ValueError(f"touchdown_min_swing_fraction must be within [0, 1], got {touchdown_min_swing_fraction}")
        self.steps = list(steps)
        self.double_support = double_support_duration
        self.force_threshold = touchdown_force_threshold
        self.min_fraction = touchdown_min_swing_fraction
        self.actual_touchdown = np.array([s.touchdown_time for s in self.steps])
        # the same times as Python floats, read every tick (a numpy scalar is slower to read and compare)
        self._touchdowns = self.actual_touchdown.tolist()
        self._liftoff_times = [s.liftoff_time for s in self.steps]
        self._by_foot = [[i for i, s in enumerate(self.steps) if s.foot == k] for k in range(2)]
        # per foot: how many of its first steps are over (touched down, load ramp ended) from which time on
        self._over: list[tuple[int, float]] = [(0, -math.inf), (0, -math.inf)]

    def retime(self, index: int, liftoff_time: float, touchdown_time: float) -> None:
        """Give step ``index`` new lift-off and scheduled touch-down times [s] (step-timing adaptation). A
        touch-down already detected earlier than scheduled stays where it happened; the lift-off times must stay in
        chronological order."""
        old = self.steps[index]
        if not touchdown_time > liftoff_time:
            raise ValueError(f"step {index}: touch-down {touchdown_time!r} s must come after lift-off {liftoff_time!r} s")
        landed_early = self._touchdowns[index] < old.touchdown_time
        self.steps[index] = StepTiming(old.foot, liftoff_time, touchdown_time)
        self._liftoff_times[index] = liftoff_time
        self._over[old.foot] = (0, -math.inf)
        if not landed_early:
            self._set_touchdown(index, touchdown_time)

    def _set_touchdown(self, index: int, time: float) -> None:
        """Step ``index`` touches down at ``time`` [s] (both copies of the touch-down times)."""
        self.actual_touchdown[index] = time
        self._touchdowns[index] = float(self.actual_touchdown[index])
        self._over[self.steps[index].foot] = (0, -math.inf)

    @property
    def end_time(self) -> float:
        """Scheduled end of the last double support [s]."""
        return (self.steps[-1].touchdown_time + self.double_support) if self.steps else 0.0

    def update(self, t: float, normal_forces: np.ndarray) -> None:
        """Register early touch-downs from the measured normal forces (2,) [N] at time t."""
        last = bisect.bisect_right(self._liftoff_times, t) - 1
        for i in range(max(last - 1, 0), last + 1):
            s = self.steps[i]
            if s.liftoff_time <= t < self._touchdowns[i]:
                fraction = (t - s.liftoff_time) / (s.touchdown_time - s.liftoff_time)
                if fraction >= self.min_fraction and normal_forces[s.foot] > self.force_threshold:
                    self._set_touchdown(i, t)

    def foot_state(self, t: float, foot: int) -> FootContactState:
        """In-contact flag, load and step index of ``foot`` at time t.

        The foot's steps that are over (touched down and their load ramp ended) change nothing, so the scan
        starts after those it found over at an earlier call, when ``t`` is not earlier than that call's."""
        load = 1.0
        index = -1
        steps, touchdowns, order = self.steps, self._touchdowns, self._by_foot[foot]
        first, since = self._over[foot]
        if t < since:
            first = 0
        for position in range(first, len(order)):
            i = order[position]
            s = steps[i]
            touchdown = touchdowns[i]
            if t < s.liftoff_time:
                index = i
                load = min(load, smoothstep((s.liftoff_time - t) / self.double_support))
                break
            if t < touchdown:
                return FootContactState(False, 0.0, i)
            ramp_end = max(s.touchdown_time, touchdown) + self.double_support
            if t < ramp_end:
                load = min(load, smoothstep((t - touchdown) / (ramp_end - touchdown)))
            else:  # over: the foot's steps are in chronological order, so those before it are over too
                self._over[foot] = (position + 1, t)
            index = -1
        return FootContactState(True, load, index)

    def in_single_support(self, t: float) -> bool:
        """Exactly one foot in contact."""
        return self.foot_state(t, 0).in_contact != self.foot_state(t, 1).in_contact
