"""``run_sim.py``: run an experiment headless, print what happened, write its files.

Exit status: 0 when the run completed (whatever the verdict), 2 for an option or input that cannot run as asked
(one line on stderr, before anything runs), 130 when interrupted with Ctrl-C (what was produced so far is kept);
``gate`` exits 1 when a check falls short (the job's ``exit_status``).
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from types import FrameType

from cli.jobs import Job, make_job
from cli.options import PROG, build_parser, with_default_scenario
from cli.progress import ProgressBar
from scenarios.errors import ConfigError

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
"""Exit statuses."""


class StopRequest:
    """Turns the first Ctrl-C into a request that the run checks between ticks; a second one aborts at once."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: object = None

    def __call__(self) -> bool:
        return self.requested

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> "StopRequest":
        self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        signal.signal(signal.SIGINT, self._previous)  # type: ignore[arg-type]


def _parse(argv: list[str]) -> argparse.Namespace:
    """Parse ``argv``; a ``--config`` file's ``scenario`` picks the scenario when the command line names none."""
    parser = build_parser()
    defaulted = not argv or argv[0].startswith("-")
    args = parser.parse_args(with_default_scenario(argv))
    if defaulted and getattr(args, "config", None) is not None:
        from cli.config_file import load_scenario_config

        chosen = load_scenario_config(args.config).scenario
        if chosen is not None and chosen != args.command:
            args = parser.parse_args([chosen, *argv])
    return args


def _run(job: Job, quiet: bool) -> int:
    with StopRequest() as stop, ProgressBar(job.label, quiet=quiet) as progress:
        outcome = job.run(progress, stop)
    files = job.write(outcome)
    if not quiet:
        print(job.summary(outcome, files))
    if job.interrupted(outcome):
        where = ", ".join(str(path) for _, path in files) or "nothing"
        print(f"{PROG}: interrupted; kept {where}", file=sys.stderr)
        return EXIT_INTERRUPTED
    exit_status = getattr(job, "exit_status", None)  # gate: 1 when a check falls short
    return EXIT_OK if exit_status is None else int(exit_status(outcome))


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``) and return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = _parse(argv)
        job = make_job(args, " ".join([PROG, *argv]))
    except ConfigError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exit_:  # argparse: --help (0) or a bad option (2, one line already printed)
        return int(exit_.code or 0)
    start = time.perf_counter()
    try:
        status = _run(job, bool(getattr(args, "quiet", False)))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted after {time.perf_counter() - start:.1f} s", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ConfigError as error:  # refused while running (a bad value found by a solver's own checks)
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    return status


__all__ = ["main", "EXIT_OK", "EXIT_FAILED", "EXIT_USAGE", "EXIT_INTERRUPTED"]
