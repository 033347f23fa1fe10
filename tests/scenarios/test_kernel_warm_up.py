"""The compiled kernels of the NMPC and of the whole-body controller are loaded before a closed loop starts, not in
its first updates and ticks."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

_COUNT_LOADS_IN_THE_LOOP = textwrap.dedent("""
    import sys
    sys.path.insert(0, {root!r})
    import numba.core.dispatcher as dispatcher
    import sim.closed_loop as closed_loop
    from planner.warm_up import kernels_loaded

    loads, in_loop = [], [False]
    compile_for_args = dispatcher._DispatcherBase._compile_for_args

    def counted(self, *args, **kwargs):
        if in_loop[0]:
            loads.append(self.py_func.__qualname__)
        return compile_for_args(self, *args, **kwargs)

    run = closed_loop.ClosedLoop.run

    def watched(self, *args, **kwargs):
        in_loop[0] = True
        try:
            return run(self, *args, **kwargs)
        finally:
            in_loop[0] = False

    dispatcher._DispatcherBase._compile_for_args = counted
    closed_loop.ClosedLoop.run = watched
    from scenarios import Experiment, run_experiment

    assert not kernels_loaded()
    result = run_experiment(Experiment("step-in-place", duration_s=0.35))  # the series sampled, as by default
    assert result.loop.outcome.ticks == 350, result.loop.outcome
    print("loaded in the loop:", ",".join(sorted(set(loads))))
""")


@pytest.mark.slow
def test_a_stepping_run_in_a_fresh_process_loads_no_kernel_inside_its_loop():
    """The default closed loop (step timing, the forward pitch-rate bound, double supports with the trailing
    foot down) loads every kernel variant its NMPC updates and its controller ticks (double and single support)
    use before the loop's clock starts."""
    out = subprocess.run([sys.executable, "-c", _COUNT_LOADS_IN_THE_LOOP.format(root=str(ROOT))],
                         capture_output=True, text=True, check=True, cwd=ROOT).stdout
    assert "loaded in the loop: \n" in out, out
