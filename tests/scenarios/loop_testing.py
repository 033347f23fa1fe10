"""Helper of the closed-loop tests: run the loop with a reference source built from the initial state."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from controller.config import WbcConfig
from controller.reference import ReferenceSource
from scenarios.result import LoopRun
from scenarios.run import build_loop, run_loop
from scenarios.sources import InitialState
from sim.push import Push


def run_source(make_source: Callable[[InitialState], ReferenceSource], duration_s: float | None = None, *,
               feet: str = "finite", pushes: Sequence[Push] = (), wbc: WbcConfig = WbcConfig(),
               qp: object | None = None, observers: Sequence = ()) -> tuple[LoopRun, ReferenceSource]:
    """Run the closed loop with the source ``make_source`` builds (for ``duration_s``, default its end time)."""
    setup = build_loop(feet, None, wbc, 0, qp)
    source = make_source(setup.initial)
    run, _ = run_loop(setup, source, duration_s if duration_s is not None else source.end_time, pushes,
                      extra_observers=observers)
    return run, source
