"""The closed-loop tick outside the controller, part by part: where the speed issue's 80 us would have to come from.

``benchmarks/loop_timing.py`` gives the tick outside the controller and the reference as one figure. This one
runs the same 150 N push run (``python run_sim.py push``, without the 100 Hz series unless ``--series``) with a
timer around each part of that rest, in the loop itself, where every part runs with the caches the rest of the
tick leaves (a part timed alone runs several times faster):

- the state checks and conversion: ``HealthMonitor.check_state``, the conversion to Pinocchio's conventions,
  ``HealthMonitor.check_torque`` and ``HealthMonitor.check_step`` after MuJoCo's step;
- the measured state (the soles' contact forces and CoPs, the state's vectors);
- each observer's ``on_tick``;
- the push schedule and MuJoCo's step;
- "the rest": the tick outside the controller (the whole tick, timed around ``ClosedLoop.tick``, less the model
  update, the controller and the reference the loop times itself) less the parts above: the tick's record, the
  torques' copy to MuJoCo, the timers.

The parts are means per tick, so that they add up to the mean of the tick outside the controller; the run's
median of it (``loop_timing.py``'s figure, with the timers in it) is given too.

Each timer adds about ``timer_us`` (measured on a call that does nothing, and given in the output) to the tick,
counted in its part. Pin it to one core:

    taskset -c 1 python benchmarks/loop_parts.py [--series] [--duration S] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import mujoco

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from loop_timing import TARGET_OUTSIDE_CONTROLLER_US

from scenarios import Experiment, run_experiment
from sim import closed_loop


class _Timed:
    """A callable that adds its wall time to ``totals[name]`` [s]."""

    def __init__(self, name: str, function: Callable, totals: dict[str, float]) -> None:
        self.name, self.function, self.totals = name, function, totals
        totals.setdefault(name, 0.0)

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.function(*args, **kwargs)
        finally:
            self.totals[self.name] += time.perf_counter() - start


class _TimedObserver:
    """An observer whose ``on_tick`` is timed under its class name."""

    def __init__(self, observer: object, totals: dict[str, float]) -> None:
        self.on_tick = _Timed(f"observer {type(observer).__name__}", observer.on_tick, totals)


class _TimedMujoco:
    """The ``mujoco`` module as ``sim.closed_loop`` sees it, with ``mj_step`` timed."""

    def __init__(self, totals: dict[str, float]) -> None:
        self.mj_step = _Timed("MuJoCo's step", mujoco.mj_step, totals)

    def __getattr__(self, name: str) -> object:
        return getattr(mujoco, name)


class _InsideTime:
    """Adds each tick's model update, controller and reference times to ``totals["inside"]`` [s] (the parts the
    loop times itself)."""

    def __init__(self, totals: dict[str, float]) -> None:
        self.totals = totals
        totals["inside"] = 0.0

    def on_tick(self, tick) -> None:
        self.totals["inside"] += tick.model_update_s + tick.controller_s + tick.reference_s


def _install_timers(loop: closed_loop.ClosedLoop, totals: dict[str, float]) -> None:
    """Time the whole tick and the parts of it outside the controller and the reference (instance attributes
    shadow the methods they time; the loop's code is not changed)."""
    loop.tick = _Timed("tick", loop.tick, totals)
    health = loop.sensing.health
    for name in ("check_state", "check_torque", "check_step"):
        setattr(health, name, _Timed(f"health {name}", getattr(health, name), totals))
    loop._to_pinocchio = _Timed("state conversion", loop._to_pinocchio, totals)
    loop._measure = _Timed("measured state", loop._measure, totals)
    loop.pushes.apply = _Timed("push schedule", loop.pushes.apply, totals)
    loop.observers = (*(_TimedObserver(observer, totals) for observer in loop.observers), _InsideTime(totals))


def _best_time_s(function: Callable[[], object], calls: int) -> float:
    """Wall time of ``calls`` calls of ``function``, the best of five rounds [s]."""
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        best = min(best, time.perf_counter() - start)
    return best


def timer_cost_us(calls: int = 20000) -> float:
    """Wall time one timer adds to a call that does nothing [us]."""
    def nothing() -> None:
        return None

    timed = _Timed("nothing", nothing, {})
    return (_best_time_s(timed, calls) - _best_time_s(nothing, calls)) / calls * 1e6


def one_run(series: bool, duration_s: float | None = None) -> dict:
    """The parts' mean time per tick [us] in one push run (``duration_s``: a run that long without the push
    instead), the tick outside the controller (median and mean), the run's ticks and its kept series samples."""
    totals: dict[str, float] = {}
    original_run = closed_loop.ClosedLoop.run

    def timed_run(loop: closed_loop.ClosedLoop, *args, **kwargs):
        _install_timers(loop, totals)
        return original_run(loop, *args, **kwargs)

    closed_loop.ClosedLoop.run = timed_run
    closed_loop.mujoco = _TimedMujoco(totals)
    try:
        push = {} if duration_s is None else {"push": None, "duration_s": duration_s}
        result = run_experiment(Experiment("push", record_series=series, **push))
    finally:
        closed_loop.ClosedLoop.run = original_run
        closed_loop.mujoco = mujoco
    ticks = result.loop.outcome.ticks
    outside_us = (totals.pop("tick") - totals.pop("inside")) / ticks * 1e6
    parts = {name: total / ticks * 1e6 for name, total in sorted(totals.items(), key=lambda item: -item[1])}
    series = result.loop.series
    return {"ticks": ticks, "verdict": result.verdict.value, "series_samples": 0 if series is None else series.t.size,
            "parts_us": parts,
            "outside_controller_median_us": result.loop.timing.outside_controller_us.median,
            "outside_controller_mean_us": outside_us, "rest_us": outside_us - sum(parts.values())}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--series", action="store_true", help="record the 100 Hz series too (as `run_sim.py push` "
                        "does; loop_timing.py runs without them)")
    parser.add_argument("--duration", type=float, help="a run of this many seconds without the push instead (a "
                        "quick look) [s]")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.duration is not None and not args.duration > 0.0:
        parser.error(f"--duration must be > 0 s, got {args.duration:g}")
    out = one_run(args.series, args.duration)
    out["series"] = args.series
    out["timer_us"] = timer_cost_us()
    run = "push 150 N" if args.duration is None else f"{args.duration:g} s without a push"
    print(f"{run}, {out['ticks']} ticks, {out['verdict']}; the tick outside the controller: median "
          f"{out['outside_controller_median_us']:.1f} us, mean {out['outside_controller_mean_us']:.1f} us "
          f"(target <= {TARGET_OUTSIDE_CONTROLLER_US:g} us, median); each timer adds about {out['timer_us']:.2f} us")
    for name, value in out["parts_us"].items():
        print(f"  {name:34s} {value:7.2f} us")
    print(f"  {'the rest (record, torques, timers)':34s} {out['rest_us']:7.2f} us")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
