"""The verdict of a closed-loop run: recovered, fell, diverged or not recovered, with the reason in words.

A run is *recovered* when the robot does not fall until the end, the run lasts at least
``RecoveryCriteria.time_after_push_s`` after the push, and the horizontal CoM speed averaged over the last step
period (minus the nominal walking speed) is below ``RecoveryCriteria.max_final_com_speed_mps``.
"""

from __future__ import annotations

import numpy as np

from scenarios.config import RecoveryCriteria
from scenarios.result import LoopRun, Verdict
from sim.push import Push

_TIME_TOLERANCE_S = 1e-6
"""Round-off tolerance on the run's end time [s]."""


def final_com_speed(loop: LoopRun, window_s: float, nominal_speed_mps: float) -> float | None:
    """Horizontal CoM speed averaged over the last ``window_s`` of the series, minus the nominal forward speed
    [m/s]; None when the series is too short."""
    series = loop.series
    if series is None or series.t.size <= 2:
        return None
    window = series.t >= series.t[-1] - window_s
    if np.count_nonzero(window) < 2:
        return None
    times, com = series.t[window], series.com[window]
    velocity = (com[-1, :2] - com[0, :2]) / (times[-1] - times[0])
    return float(np.linalg.norm(velocity - np.array([nominal_speed_mps, 0.0])))


def judge(loop: LoopRun, push: Push | None, criteria: RecoveryCriteria, window_s: float,
          nominal_speed_mps: float) -> tuple[Verdict, str, float | None]:
    """(verdict, reason, final CoM speed [m/s]) of a run that applied ``push`` (None: no push)."""
    termination = loop.outcome.termination
    speed = final_com_speed(loop, window_s, nominal_speed_mps)
    if loop.diverged and termination is not None:
        return Verdict.DIVERGED, f"numerical blow-up: {termination.reason}", speed
    if loop.fell and termination is not None:
        return Verdict.FELL, f"fell at {termination.time_s:.2f} s ({termination.reason})", speed
    if loop.interrupted and termination is not None:
        return Verdict.NOT_RECOVERED, f"interrupted at {termination.time_s:.2f} s, before the end of the run", speed
    end = loop.outcome.sim_time_s
    if push is not None and end < push.end_s + criteria.time_after_push_s - _TIME_TOLERANCE_S:
        return (Verdict.NOT_RECOVERED, f"the run ended {end - push.end_s:.2f} s after the push; "
                f"{criteria.time_after_push_s:g} s without a fall are needed", speed)
    if speed is None:
        return Verdict.NOT_RECOVERED, "the run is too short to measure the final CoM speed", speed
    if speed >= criteria.max_final_com_speed_mps:
        return (Verdict.NOT_RECOVERED, f"no fall, but the CoM still moved at {speed:.2f} m/s over the last "
                f"{window_s:g} s (recovered below {criteria.max_final_com_speed_mps:g} m/s)", speed)
    after = f"{end - push.end_s:.1f} s after the push" if push is not None else f"the whole {end:.1f} s run"
    return Verdict.RECOVERED, f"no fall for {after}, final CoM speed {speed:.3f} m/s", speed
