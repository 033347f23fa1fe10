"""What the workers' fork server (:mod:`scenarios.workers`) loads once for all its workers: the closed loop and
everything below it, and the NMPC's compiled kernels (:func:`planner.warm_up.load_kernels`)."""

from __future__ import annotations

import scenarios.run  # noqa: F401  (imported for the workers)
from planner.warm_up import load_kernels

load_kernels()
