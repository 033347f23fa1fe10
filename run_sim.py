#!/usr/bin/env python3
"""Command line of the versatile-locomotion stack (see ``cli.main``).

Examples:
    python run_sim.py                                   # the default: the push demo, 150 N forward at 2.4 s
    python run_sim.py push --push-force 120 --json out.json
    python run_sim.py step-in-place --planner lip --no-output
    python run_sim.py max-push --push-direction 0,90 --strategies ankle,hip
    python run_sim.py ipf-stairs-push --json out.json   # the paper's IPF simulation (Section IV-A)
    python run_sim.py SCENARIO --help                   # a scenario's options and defaults

Exit status: 0 when the run completed (whatever the verdict), 2 for an option or input that cannot run as asked,
130 when interrupted (what was produced so far is kept).
"""

from __future__ import annotations

import sys

from cli.main import main

if __name__ == "__main__":
    sys.exit(main())
