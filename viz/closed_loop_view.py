"""What the closed-loop recording and figure draw, derived once from a :class:`~scenarios.result.RunResult`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenarios.nmpc_report import NmpcSeries
from scenarios.result import RunResult
from sim.series import LoopSeries
from sim.scene import RobotFacts
from viz.geometry import active_interval, support_bounds, support_height

SIDES = ("left", "right")
"""Foot order of the series (left, right)."""


@dataclass(frozen=True)
class ClosedLoopView:
    """A closed-loop run as drawn.

    Attributes:
        result: the run.
        series: its 100 Hz series.
        nmpc: its NMPC update series, None without NMPC (or without updates).
        sole_half_sizes: (2, 2) half length and half width of the left and right sole, from the MuJoCo model
            (the contact sphere's radius for point feet) [m].
        point_feet: the soles are point contacts.
        ground: (n,) height of the supporting soles [m].
        support_bounds: (n, 4) axis-aligned bounds of the soles in contact, NaN without contact [m].
    """

    result: RunResult
    series: LoopSeries
    nmpc: NmpcSeries | None
    sole_half_sizes: np.ndarray
    point_feet: bool
    ground: np.ndarray
    support_bounds: np.ndarray

    @classmethod
    def of(cls, result: RunResult, facts: RobotFacts) -> "ClosedLoopView":
        """The view of ``result`` with the soles of ``facts`` (the run's MuJoCo model).

        Raises:
            ValueError: the result has no series (it was run with ``record_series=False``).
        """
        series = result.loop.series
        if series is None or series.t.size == 0:
            raise ValueError(f"the result of {result.scenario!r} has no time series: run it with record_series=True")
        nmpc = result.nmpc.series if result.nmpc is not None and result.nmpc.updates else None
        half = np.asarray(facts.sole_half_sizes, dtype=float)
        region = np.zeros_like(half) if facts.point_feet else half  # a point contact has a point CoP region
        return cls(result, series, nmpc, half, facts.point_feet, support_height(series.sole_pos, series.in_contact),
                   support_bounds(series.sole_pos, series.in_contact, region))

    @property
    def push_interval(self) -> tuple[float, float] | None:
        """Start and end of the push [s]: the applied push, else where the recorded push force acts."""
        if self.result.push is not None:
            push = self.result.push.push
            return push.time_s, push.end_s
        return active_interval(self.series.t, self.series.push_force)

    def swing_half_sizes(self) -> np.ndarray:
        """(m, 2) half sizes of the foot each NMPC update plans a footstep for (the swing foot) [m]."""
        assert self.nmpc is not None
        swing = np.array([1 - SIDES.index(side) for side in self.nmpc.support_side], dtype=int)
        return self.sole_half_sizes[swing]
