"""Constants of the viz tests (imported by the tests and the fixtures of this folder)."""

from __future__ import annotations

SERIES_PERIOD_S = 0.01
"""Sampling period of the plant / closed-loop series (100 Hz)."""
NMPC_PERIOD_S = 0.1
"""Period of the NMPC updates (10 Hz)."""
CLOSED_LOOP_DURATION_S = 2.5
"""Simulated time of the real closed-loop run (about 2.5 s of wall time) [s]."""
CLOSED_LOOP_PUSH = (150.0, 0.0, 1.2, 0.1)
"""Its push: force [N], direction [deg], start [s], duration [s] (forward, in single support)."""
IPF_DURATION_S = 3.0
"""Simulated time of the IPF run (covers the push at 2 s) [s]."""
