"""Step-duration adaptation, the ``timing`` strategy: the paper's "next focus" (Conclusion; its refs [21], [28]).

Formulation: a search over candidate timings, each solved by the NMPC itself. When the measured DCM has left the
previous plan by more than :attr:`StepTimingConfig.trigger_dcm_error_m` (a push), or when the update solved with
the current timing needs the CoP beyond its region by more than :attr:`StepTimingConfig.slack_tolerance_m` (a plan
the robot cannot follow, however close the DCM is to it), the update is solved for a grid
of touch-down times of the current step and a few durations of the next step, from the same warm start, and the
cheapest feasible candidate is taken: cost (4), constants included, plus ``timing_cost`` times the squared
changes of the two durations. A candidate is feasible when every QP succeeded without dropping the state-bound
rows, so the final DCM constraint (10) holds at the candidate's own end of the step, and its CoP slack is within
:attr:`StepTimingConfig.slack_tolerance_m`: a plan that needs the CoP beyond the sole is one the robot cannot
follow, so candidates are ranked by (QP failed or relaxed, slack beyond the tolerance, cost). The current step keeps its
adapted timing, and is searched again at every update until it ends, as are the
:attr:`StepTimingConfig.steps_searched_after_change` steps after it (a local search around their current timing):
right after a recovery step the DCM is often just under the trigger while the next step still needs retiming.

Why a search and not Khadiv's tau = e^{w T} variable (Khadiv et al., TRO 2020), which keeps the step/DCM relation
linear: that QP models the DCM under a CoP fixed at the stance foot, so it chooses a duration that the NMPC's ankle,
hip and height strategies and its CoP and DCM constraints then have to live with. The search scores each duration
with the NMPC's own model and constraints (the double-support CoP region, the footstep limits, the terrain), at the
cost of a dozen warm-started solves (about 1.5 ms each) in the few updates after a push; without a push it costs
nothing and the timing stays nominal.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .config import StepTimingConfig
from .gait import GaitSchedule
from .nmpc import Nmpc, NmpcCandidate
from .plan import Plan
from .state import NmpcState

__all__ = ["StepTimingSearch", "TimingChoice", "TimingDecision", "current_timing", "next_durations",
           "timing_candidates", "touchdown_bounds"]

_TIME_TOLERANCE_S = 1e-9
"""Round-off tolerance on times [s]."""


@dataclass(frozen=True)
class TimingChoice:
    """One candidate timing and how it scored.

    Attributes:
        touchdown_s: end of the current step (its touch-down) [s].
        next_duration_s: duration of the next step [s].
        cost: the NMPC's cost (4) plus the timing cost.
        feasible: every constraint held (the QPs, and the CoP within its region to the slack tolerance).
        slack_m: the plan's largest CoP slack [m].
        status: the NMPC status label.
    """

    touchdown_s: float
    next_duration_s: float
    cost: float
    feasible: bool
    slack_m: float
    status: str


@dataclass(frozen=True)
class TimingDecision:
    """The outcome of one update with the timing strategy.

    Attributes:
        plan: the plan taken.
        searched: the candidates were solved (the trigger fired).
        touchdown_s: end of the current step in the plan taken [s].
        next_duration_s: duration of the next step in the plan taken [s].
        candidates: every candidate solved, in order (empty when not searched).
        solve_time_s: wall time of the update, all candidates included [s].
    """

    plan: Plan
    searched: bool
    touchdown_s: float
    next_duration_s: float
    candidates: tuple[TimingChoice, ...]
    solve_time_s: float


def touchdown_bounds(gait: GaitSchedule, step: int, time_s: float, config: StepTimingConfig) -> tuple[float, float]:
    """Earliest and latest touch-down of ``step`` at ``time_s`` [s]: the swing bounds from its lift-off, and no
    touch-down closer than ``min_time_to_touchdown_s``."""
    liftoff = gait.liftoff_time(step)
    lower = max(time_s + config.min_time_to_touchdown_s, liftoff + config.min_swing_s)
    return lower, max(lower, liftoff + config.max_swing_s)


def next_durations(gait: GaitSchedule, config: StepTimingConfig) -> list[float]:
    """Candidate durations of the next step [s]: T and the scaled ones its swing can do."""
    period = gait.step_period
    shortest = gait.double_support_duration + config.min_swing_s
    return [period] + [scale * period for scale in config.next_step_scales
                       if scale * period >= shortest - _TIME_TOLERANCE_S and scale != 1.0]


def current_timing(gait: GaitSchedule, step: int) -> tuple[float, float]:
    """(touch-down time [s], next-step duration [s]) of ``step`` in ``gait``: the timing the update starts from."""
    return gait.step_end_time(step), gait.step_duration(step + 1)


def timing_candidates(gait: GaitSchedule, step: int, time_s: float, config: StepTimingConfig,
                      touchdowns: list[float] | None = None) -> list[tuple[float, float]]:
    """(touch-down time [s], next-step duration [s]) of the candidates for ``step`` at ``time_s``: the current
    timing first, then each touch-down (default: the grid within :func:`touchdown_bounds`, with the nominal end)
    with every next duration of :func:`next_durations`. Only the current timing when its touch-down is too close
    to move."""
    current = current_timing(gait, step)
    if current[0] - time_s < config.min_time_to_touchdown_s - _TIME_TOLERANCE_S:
        return [current]
    lower, upper = touchdown_bounds(gait, step, time_s, config)
    if touchdowns is None:
        nominal_end = min(max(gait.step_start_time(step) + gait.step_period, lower), upper)
        touchdowns = list(np.arange(lower, upper + _TIME_TOLERANCE_S, config.touchdown_grid_s)) + [nominal_end]
    rounded = sorted({round(min(max(float(t), lower), upper), 9) for t in touchdowns})
    return [current] + [(t, d) for t in rounded for d in next_durations(gait, config)
                        if abs(t - current[0]) > _TIME_TOLERANCE_S or abs(d - current[1]) > _TIME_TOLERANCE_S]


class StepTimingSearch:
    """Chooses the current step's touch-down and the next step's duration at every NMPC update.

    Args:
        config: bounds, candidates, trigger and cost of the search.
    """

    def __init__(self, config: StepTimingConfig) -> None:
        self.config = config
        self._adapted_step: int | None = None

    def _timing_cost(self, gait: GaitSchedule, step: int, touchdown: float, duration: float) -> float:
        nominal_end = gait.step_start_time(step) + gait.step_period
        return self.config.timing_cost * ((touchdown - nominal_end) ** 2 + (duration - gait.step_period) ** 2)

    def _score(self, gait: GaitSchedule, step: int, candidate: NmpcCandidate, touchdown: float,
               duration: float) -> TimingChoice:
        cost = candidate.cost + self._timing_cost(gait, step, touchdown, duration)
        slack = float(np.abs(candidate.plan.slacks).max())
        feasible = candidate.feasible and slack <= self.config.slack_tolerance_m
        return TimingChoice(touchdown, duration, cost, feasible, slack, candidate.plan.stats.label)

    def _rank(self, choice: TimingChoice, qp_feasible: bool) -> tuple[bool, float, float]:
        """Sort key: QP feasibility first, then the slack beyond the tolerance, then the cost."""
        return (not qp_feasible, max(0.0, choice.slack_m - self.config.slack_tolerance_m), choice.cost)

    def _solve(self, nmpc: Nmpc, state: NmpcState, options: list[tuple[float, float]],
               solved: dict[tuple[float, float], tuple[TimingChoice, NmpcCandidate]]) -> None:
        """Solve the options not solved yet, into ``solved``."""
        gait, step = nmpc.gait, state.step_index
        for touchdown, duration in options:
            if (touchdown, duration) in solved:
                continue
            timed = gait.with_step_timing(step, touchdown, None if duration == gait.step_period else duration)
            candidate = nmpc.solve(state, timed)
            solved[touchdown, duration] = (self._score(gait, step, candidate, touchdown, duration), candidate)

    def _item_rank(self, item: tuple[TimingChoice, NmpcCandidate]) -> tuple[bool, float, float]:
        """:meth:`_rank` of a solved candidate (its choice and its NMPC candidate)."""
        return self._rank(item[0], item[1].feasible)

    def _best(self, solved: dict) -> tuple[TimingChoice, NmpcCandidate]:
        return min(solved.values(), key=self._item_rank)

    def _search(self, nmpc: Nmpc, state: NmpcState, options: list[tuple[float, float]], local: bool,
                solved: dict) -> dict:
        """The candidates solved, added to ``solved`` (the ones it holds are not solved again); ``options`` are
        :func:`timing_candidates` of the update, the full grid. Full search: every
        touch-down of the grid with the current next-step duration, then the two best touch-downs with every other
        next duration. Local search (a step already adapted, no new disturbance): the current touch-down and its
        two neighbours on the grid, with every next duration."""
        gait, step, grid = nmpc.gait, state.step_index, self.config.touchdown_grid_s
        if local:
            current = gait.step_end_time(step)
            self._solve(nmpc, state, timing_candidates(gait, step, state.time, self.config,
                                                       [current - grid, current, current + grid]), solved)
            return solved
        current_duration = options[0][1]
        self._solve(nmpc, state, [option for option in options if option[1] == current_duration], solved)
        ranked = sorted(solved.values(), key=self._item_rank)
        best = [item[0].touchdown_s for item in ranked[:2]]
        self._solve(nmpc, state, [option for option in options if option[0] in best], solved)
        return solved

    def _follows_a_change(self, step: int) -> bool:
        """``step`` is one whose timing the search changed, or within ``steps_searched_after_change`` after it."""
        return self._adapted_step is not None and step - self._adapted_step <= self.config.steps_searched_after_change

    def update(self, nmpc: Nmpc, state: NmpcState, dcm_error_m: float) -> TimingDecision:
        """Plan the update of ``state`` and take the timing of the best-ranked candidate. ``dcm_error_m`` is the
        distance between the measured DCM and the previous plan's [m]. Without a trigger, the update is solved with
        the current timing, and searched from there only when that plan is not feasible (:meth:`_score`)."""
        start = time.perf_counter()
        gait, step = nmpc.gait, state.step_index
        current = current_timing(gait, step)
        disturbed = dcm_error_m > self.config.trigger_dcm_error_m
        solved: dict = {}
        if not (disturbed or self._follows_a_change(step)):
            candidate = nmpc.solve(state)
            solved[current] = (self._score(gait, step, candidate, *current), candidate)
            if solved[current][0].feasible:  # the candidates' grid is built only for a search
                return TimingDecision(nmpc.accept(candidate), False, *current, (), time.perf_counter() - start)
            disturbed = True  # a plan the robot cannot follow: search in full
        options = timing_candidates(gait, step, state.time, self.config)
        if len(options) <= 1:  # the touch-down is too close to move
            plan = nmpc.accept(solved[current][1]) if solved else nmpc.update(state)
            return TimingDecision(plan, False, *current, (), time.perf_counter() - start)
        solved = self._search(nmpc, state, options, local=not disturbed, solved=solved)
        choice, best = self._best(solved)
        if not (math.isclose(choice.touchdown_s, current[0]) and math.isclose(choice.next_duration_s, current[1])):
            self._adapted_step = step
        return TimingDecision(nmpc.accept(best), True, choice.touchdown_s, choice.next_duration_s,
                              tuple(item[0] for item in solved.values()), time.perf_counter() - start)
