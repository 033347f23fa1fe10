"""What the workers' fork server (:mod:`scenarios.workers`) loads once for all its workers: the closed loop and
everything below it, and the compiled kernels of the NMPC (:func:`planner.warm_up.load_kernels`) and of the
whole-body controller (:func:`controller.warm_up.load_kernels`)."""

from __future__ import annotations

from controller.warm_up import load_kernels as load_controller_kernels
from planner.warm_up import load_kernels
from scenarios.run import build_loop

load_kernels()
load_controller_kernels(build_loop().controller)
