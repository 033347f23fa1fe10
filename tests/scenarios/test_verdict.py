"""The verdict of a run, on scripted loop figures: each branch and its reason."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.config import RecoveryCriteria
from scenarios.result import LoopRun, PushSide, Verdict, push_side
from scenarios.verdict import final_com_speed, judge
from sim.closed_loop import Ending, LoopOutcome, Termination
from sim.observers import (
    Percentiles,
    SlipFigures,
    SolverFigures,
    SupportCopFigures,
    TimingFigures,
    TorqueFigures,
)
from sim.push import Push
from sim.series import LoopSeries

PUSH = Push(100.0, 0.0, 2.4, 0.1)


def _loop(end_s: float, final_speed: float, termination: Termination | None = None) -> LoopRun:
    t = np.arange(0.0, end_s + 1e-9, 0.01)
    com = np.zeros((t.size, 3))
    com[:, 0] = final_speed * t
    series = LoopSeries(t, com, *(np.zeros((t.size, 3)),) * 4, *(np.zeros((t.size, 2)),) * 3,
                        np.zeros((t.size, 2, 3)), np.zeros((t.size, 2)), np.zeros((t.size, 2)), np.zeros((t.size, 2)),
                        np.zeros((t.size, 30)), np.zeros((t.size, 23)), np.zeros((t.size, 3)))
    nan = Percentiles(np.nan, np.nan)
    return LoopRun(LoopOutcome(end_s, 1.0, termination, int(end_s * 1000)), TorqueFigures(0.0, 0.0, 0.0),
                   SlipFigures(0.0, ()), SupportCopFigures(0, 0, 0, None), SolverFigures(0, None, ()),
                   TimingFigures(nan, nan, nan, nan), series, np.zeros(3), np.zeros(3), 1000.0, 0, 30.854)


CRITERIA = RecoveryCriteria()


def test_recovered_needs_rest_after_the_recovery_time():
    verdict, reason, speed = judge(_loop(10.0, 0.05), PUSH, CRITERIA, 0.8, 0.0)
    assert verdict is Verdict.RECOVERED and speed == pytest.approx(0.05)
    assert "7.5 s after the push" in reason
    verdict, reason, _ = judge(_loop(10.0, 0.2), PUSH, CRITERIA, 0.8, 0.0)
    assert verdict is Verdict.NOT_RECOVERED and "0.20 m/s" in reason
    verdict, reason, _ = judge(_loop(5.0, 0.0), PUSH, CRITERIA, 0.8, 0.0)
    assert verdict is Verdict.NOT_RECOVERED and "2.50 s after the push" in reason


def test_walking_speed_is_the_deviation_from_the_nominal_speed():
    assert final_com_speed(_loop(10.0, 0.19), 0.8, 0.1875) == pytest.approx(0.0025, abs=1e-9)
    assert judge(_loop(10.0, 0.19), None, CRITERIA, 0.8, 0.1875)[0] is Verdict.RECOVERED


@pytest.mark.parametrize("ending, verdict, words", [
    (Ending.FELL, Verdict.FELL, "fell at 3.20 s (pelvis_height: low)"),
    (Ending.DIVERGED, Verdict.DIVERGED, "numerical blow-up: pelvis_height: low"),
    (Ending.INTERRUPTED, Verdict.NOT_RECOVERED, "interrupted at 3.20 s"),
])
def test_early_endings(ending, verdict, words):
    loop = _loop(3.2, 0.0, Termination(ending, 3.2, "pelvis_height: low"))
    got, reason, _ = judge(loop, PUSH, CRITERIA, 0.8, 0.0)
    assert got is verdict and words in reason


@pytest.mark.parametrize("direction, stance_sign, side", [
    (0.0, 1.0, PushSide.FORWARD), (180.0, -1.0, PushSide.BACKWARD),
    (90.0, 1.0, PushSide.INWARD), (90.0, -1.0, PushSide.OUTWARD),
    (270.0, 1.0, PushSide.OUTWARD), (270.0, -1.0, PushSide.INWARD),
    (30.0, -1.0, PushSide.FORWARD), (135.0, 1.0, PushSide.INWARD), (45.0, -1.0, PushSide.OUTWARD),
])
def test_push_side_is_the_nearest_direction_relative_to_the_stance_foot(direction, stance_sign, side):
    assert push_side(direction, stance_sign) is side
