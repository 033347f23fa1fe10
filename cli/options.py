"""The command line's options: one subcommand per scenario, each with only the options that apply to it.

An option a scenario does not take is refused by argparse, by name. Every option defaults to None ("not given"),
so that the command line, a ``--config`` file and the scenario's defaults compose without guessing; a scenario's
``--help`` shows its defaults.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import NoReturn

from controller.config import WBC_QP_BACKENDS
from planner import STRATEGY_NAMES, Strategies
from planner.config import QP_SOLVER_NAMES
from scenarios.experiment import PLANNERS
from scenarios.max_push import DEFAULT_MAX_FORCE, DEFAULT_RESOLUTION, MAX_PUSH_SCENARIOS, SearchRange
from scenarios.registry import DEFAULT_SCENARIO, PUSH_TEST_DURATION_S, PUSH_TEST_TIME_S, SCENARIOS, Scenario
from scenarios.registry import StandingScenario, SteppingScenario
from sim.scene import FEET_TYPES

PROG = "run_sim.py"
"""The program name in messages."""
MAX_PUSH = "max-push"
"""The max-push search command."""
GATE = "gate"
"""The push-gate command."""
PUSH_MAP = "push-map"
"""The push-recovery capability map command (cli/push_map.py)."""


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (and exit 2), naming the option."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# ---------------------------------------------------------------------------------------------------------------
# value parsers
# ---------------------------------------------------------------------------------------------------------------
def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def positive_time(text: str) -> float:
    value = _number(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive time in seconds, got {text!r}")
    return value


def non_negative(text: str) -> float:
    value = _number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def finite(text: str) -> float:
    return _number(text)


def directions(text: str) -> list[float]:
    items = [item for item in text.split(",") if item.strip()]
    if not items:
        raise argparse.ArgumentTypeError(f"must be degrees or a comma list of degrees, got {text!r}")
    return [_number(item) for item in items]


def strategies(text: str) -> Strategies:
    try:
        return Strategies.from_names(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return value


# ---------------------------------------------------------------------------------------------------------------
# option groups
# ---------------------------------------------------------------------------------------------------------------
def _outputs(parser: argparse.ArgumentParser, recording: bool = True) -> None:
    group = parser.add_argument_group("outputs (by default a recording and a plot go to runs/)")
    group.add_argument("--json", type=Path, metavar="PATH", help="write the run's figures to this JSON file")
    if recording:
        group.add_argument("--rrd", type=Path, metavar="PATH", help="write the Rerun recording here (open: rerun PATH)")
    group.add_argument("--plot", type=Path, metavar="PATH", help="write the figure here (.png, .pdf or .svg)")
    group.add_argument("--no-output", action="store_true", help="write no recording or plot unless asked for")
    group.add_argument("--quiet", action="store_true", help="print nothing but errors (no progress bar)")


def phase(text: str) -> float:
    value = _number(text)
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"must be a fraction of the step in [0, 1), got {text!r}")
    return value


def _push(parser: argparse.ArgumentParser, default: str, stepping: bool) -> None:
    group = parser.add_argument_group(f"push (each option changes one field of the scenario's push: {default})")
    force = group.add_mutually_exclusive_group()
    force.add_argument("--push-force", type=non_negative, metavar="N", help="push magnitude [N]; 0 = no push")
    force.add_argument("--push-dv", type=non_negative, metavar="M/S",
                       help="push magnitude as the velocity change it gives the robot: force = m dv / duration [m/s]")
    group.add_argument("--push-direction", type=finite, metavar="DEG",
                       help="push direction [deg], 0 = +x forward, 90 = +y left")
    start = group.add_mutually_exclusive_group()
    start.add_argument("--push-time", type=non_negative, metavar="S", help="push start [s]")
    if stepping:
        start.add_argument("--push-phase", type=phase, metavar="F",
                           help=f"push start as the fraction in [0, 1) of the step in progress at "
                                f"{PUSH_TEST_TIME_S:g} s (0 = the start of its double support)")
    group.add_argument("--push-duration", type=positive_time, metavar="S", help="push length [s], > 0")


def _run(parser: argparse.ArgumentParser, duration: float) -> None:
    parser.add_argument("--duration", type=positive_time, metavar="S",
                        help=f"simulated time [s] (default {duration:g} s, extended to 4 s after a push)")
    parser.add_argument("--seed", type=int, metavar="N", help="seed of the initial perturbation (default 0: none)")
    parser.add_argument("--config", type=Path, metavar="PATH", help="TOML file of options (see docs/config.md)")
    parser.add_argument("--viewer", action="store_true", help="replay the run in the MuJoCo viewer (needs a display)")
    parser.add_argument("--video", type=Path, metavar="PATH.mp4",
                        help='render an MP4 at 30 fps offscreen (needs pip install -e ".[video]")')


def _nmpc(parser: argparse.ArgumentParser, feet_default: str, strategies_default: str) -> None:
    parser.add_argument("--planner", choices=PLANNERS, default=None,
                        help="nmpc (the paper's NMPC at 10 Hz, default) or lip (the LIP/DCM stepping baseline)")
    parser.add_argument("--feet", choices=FEET_TYPES, default=None, help=f"foot type (default {feet_default})")
    parser.add_argument("--strategies", type=strategies, metavar="LIST",
                        help=f"the NMPC's balance strategies, a comma list of {', '.join(STRATEGY_NAMES)} "
                             f"(default {strategies_default}; without timing, the paper's fixed step timing)")


def add_search_options(parser: argparse.ArgumentParser) -> None:
    """--max-force and --resolution of a max-push search, in a group of their own (:func:`search_range`)."""
    search = parser.add_argument_group("search")
    search.add_argument("--max-force", type=non_negative, metavar="N",
                        help=f"upper end of the searched range [N] (default {DEFAULT_MAX_FORCE:g})")
    search.add_argument("--resolution", type=non_negative, metavar="N",
                        help=f"final bracket width [N] (default {DEFAULT_RESOLUTION:g})")


def search_range(args: argparse.Namespace) -> SearchRange:
    """The search range of the parsed --max-force and --resolution, the defaults for those not given.

    Raises:
        ConfigError: a range that is no positive force, or a resolution outside (0, max force), named.
    """
    max_force = DEFAULT_MAX_FORCE if args.max_force is None else args.max_force
    return SearchRange(max_force, DEFAULT_RESOLUTION if args.resolution is None else args.resolution)


def add_solver_options(parser: argparse.ArgumentParser, nmpc: bool) -> None:
    """--nmpc-solver (with ``nmpc``) and --wbc-solver, in a group of their own."""
    group = parser.add_argument_group("QP solvers (default: the closed loop's, docs/tuning.md)")
    if nmpc:
        group.add_argument("--nmpc-solver", choices=QP_SOLVER_NAMES, default=None,
                           help="the QP back-end of the NMPC's SQP (default daqp; NMPC only)")
    group.add_argument("--wbc-solver", choices=WBC_QP_BACKENDS, default=None,
                       help="the whole-body QP's back-end (default daqp)")


def push_text(spec: Scenario) -> str:
    push = spec.push
    if push is None:
        return "none"
    return f"{push.force_N:g} N toward {push.direction_deg:g} deg at {push.time_s:g} s for {push.duration_s:g} s"


def _defaults_text(spec: Scenario) -> str:
    lines = [f"defaults of {spec.name}:", f"  duration   {spec.duration_s:g} s", f"  push       {push_text(spec)}",
             f"  feet       {spec.feet}"]
    if isinstance(spec, SteppingScenario):
        lines += [f"  step       {spec.step_period:g} s period, {spec.mean_step_length:g} m forward",
                  "  planner    nmpc (lip: " + ("available" if spec.lip_supported else "not on this terrain") + ")"]
    return "\n".join(lines)


def _scenario_parser(sub, spec: Scenario) -> None:
    kind = "IPF simulation" if not isinstance(spec, (SteppingScenario, StandingScenario)) else "closed loop"
    parser = sub.add_parser(spec.name, help=spec.description, description=f"{spec.description} ({kind}).",
                            epilog=_defaults_text(spec), formatter_class=argparse.RawDescriptionHelpFormatter)
    if isinstance(spec, (SteppingScenario, StandingScenario)):
        _run(parser, spec.duration_s)
        _push(parser, push_text(spec) if spec.push else f"none; given a force: 0 deg at {PUSH_TEST_TIME_S:g} s for "
                                                        f"{PUSH_TEST_DURATION_S:g} s",
              stepping=isinstance(spec, SteppingScenario))
        if isinstance(spec, SteppingScenario):
            _nmpc(parser, spec.feet, spec.strategies.label)
        add_solver_options(parser, nmpc=isinstance(spec, SteppingScenario))
        _outputs(parser)
    else:
        parser.add_argument("--duration", type=positive_time, metavar="S",
                            help=f"simulated time [s] (default {spec.duration_s:g} s)")
        parser.add_argument("--seed", type=int, metavar="N", help="seed of the initial perturbation (default 0)")
        _outputs(parser)


def _max_push_parser(sub) -> None:
    parser = sub.add_parser(
        MAX_PUSH, help=f"largest recovered push while stepping in place (bisection to {DEFAULT_RESOLUTION:g} N in "
                       f"[0, {DEFAULT_MAX_FORCE:g}] N)",
        description=f"Largest recovered 0.1 s pelvis push of the push scenario, found by bracketing and bisection "
                    f"(by default to {DEFAULT_RESOLUTION:g} N in [0, {DEFAULT_MAX_FORCE:g}] N); every force tried "
                    f"and its verdict are listed.")
    parser.add_argument("--push-direction", type=directions, metavar="DEG[,DEG...]",
                        help="push direction(s) [deg], 0 = +x forward, 90 = +y left (default 0)")
    start = parser.add_mutually_exclusive_group()
    start.add_argument("--push-time", type=non_negative, metavar="S", help=f"push start [s] (default {PUSH_TEST_TIME_S:g})")
    start.add_argument("--push-phase", type=phase, metavar="F",
                       help=f"push start as the fraction in [0, 1) of the step in progress at {PUSH_TEST_TIME_S:g} s")
    parser.add_argument("--push-duration", type=positive_time, metavar="S",
                        help=f"push length [s] (default {PUSH_TEST_DURATION_S:g})")
    _nmpc(parser, "finite", f"the scenario's: {SCENARIOS['push'].strategies.label} for push")
    parser.add_argument("--scenario", choices=MAX_PUSH_SCENARIOS, default=None,
                        help="the stepping scenario pushed (default push, or point-feet with --feet point)")
    parser.add_argument("--seed", type=int, metavar="N", help="seed of the initial perturbation (default 0)")
    parser.add_argument("--processes", type=positive_int, metavar="N", help="worker processes (default 2, the cores)")
    add_solver_options(parser, nmpc=True)
    add_search_options(parser)
    _outputs(parser, recording=False)


def _gate_parser(sub) -> None:
    parser = sub.add_parser(
        GATE, help="the push gate: every check of a TOML file, pass (exit 0) or fail (exit 1)",
        description="Run every check of a gate file (max push, strategy ladder, ratio, scenario recovered) on the "
                    "available cores, print a table of threshold, measured value and margin, and exit 0 when all "
                    "pass, 1 when one falls short, 2 for a bad file.")
    parser.add_argument("--config", type=Path, metavar="PATH", help="the gate file (default gates/default.toml)")
    parser.add_argument("--junit", type=Path, metavar="PATH", help="write a JUnit XML report, one test case per check")
    parser.add_argument("--processes", type=positive_int, metavar="N", help="worker processes (default: the cores)")
    _outputs(parser, recording=False)


def build_parser() -> OneLineParser:
    """The parser of ``run_sim.py``: ``run_sim.py [SCENARIO] [options]``."""
    lines = "\n".join(f"  {name:<18} {spec.description}" for name, spec in SCENARIOS.items())
    parser = OneLineParser(
        prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Run a versatile-locomotion experiment headless (default: the push demo, 150 N forward).",
        epilog=f"scenarios:\n{lines}\n  {MAX_PUSH:<18} largest recovered push (bisection)\n"
               f"  {GATE:<18} the push gate (pass/fail, JUnit report)\n"
               f"  {PUSH_MAP:<18} push-recovery capability map (directions x step phases)\n\n"
               f"{PROG} SCENARIO --help shows a scenario's options and defaults.")
    sub = parser.add_subparsers(dest="command", metavar="SCENARIO", parser_class=OneLineParser)
    for spec in SCENARIOS.values():
        _scenario_parser(sub, spec)
    _max_push_parser(sub)
    _gate_parser(sub)
    from cli.push_map import add_push_map_parser

    add_push_map_parser(sub)
    return parser


def with_default_scenario(argv: list[str]) -> list[str]:
    """``argv`` with the default scenario inserted when it starts with an option (or is empty)."""
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        return [DEFAULT_SCENARIO, *argv]
    return argv
