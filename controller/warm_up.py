"""Loading the whole-body controller's compiled kernels (:mod:`controller.jit`) before a closed loop's first tick.

A process loads each kernel from numba's cache on its first call (about 0.2 s for a controller tick's kernels),
so without this the first ticks of a loop pay it and the loop's wall time (its real-time factor) is not the
loop's. :func:`load_kernels_once` runs a throwaway controller of the same robot and configuration for a few ticks
(both feet down, then each foot swinging, one swing re-planned) at the loop's starting state; the loop's own controller is not touched.
The NMPC's kernels have their own warm-up (:mod:`planner.warm_up`).
"""

from __future__ import annotations

import copy

import numpy as np

from controller.locomotion import LocomotionController
from controller.reference import ControllerReference, FootReference

__all__ = ["kernels_loaded", "load_kernels", "load_kernels_once"]

_loaded = False
"""Whether this process (or the process it was forked from) has loaded the controller's kernels."""
_SWING_DURATION_S = 0.4
"""Duration of the warm-up's swings [s]: any positive one, no tick of it is kept."""
_RETARGET_M = 0.01
"""How far the warm-up moves a swinging foot's landing point [m]: beyond the swing's re-planning tolerance."""


def kernels_loaded() -> bool:
    """Whether this process, or the process it was forked from, has run :func:`load_kernels`."""
    return _loaded


def _references(controller: LocomotionController) -> list[ControllerReference]:
    """A standing reference at the robot's current CoM and soles, then the left foot swinging in place, then to a
    landing point moved by :data:`_RETARGET_M` (a swing re-planned), then the right foot swinging."""
    robot = controller.robot
    soles = [robot.sole_translation(k).copy() for k in range(2)]
    com, dt = robot.com_pos.copy(), controller.wbc.config.dt

    def reference(time: float, swinging: int | None, moved: float = 0.0) -> ControllerReference:
        feet = tuple(
            FootReference(k != swinging, 1.0 if k != swinging else 0.0, soles[k] + np.array([moved, 0.0, 0.0]),
                          liftoff_time=0.0, touchdown_time=_SWING_DURATION_S)
            for k in range(2))
        return ControllerReference(time, com.copy(), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3),
                                   np.zeros(3), feet, angular_momentum=np.zeros(3))  # type: ignore[arg-type]

    return [reference(0.0, None), reference(dt, 0), reference(2.0 * dt, 0, _RETARGET_M), reference(3.0 * dt, 1)]


def load_kernels(controller: LocomotionController) -> None:
    """Step a throwaway copy of ``controller`` (its robot model copied, its configuration shared, its QP
    workspace a new one of the same back-end) through the references of :func:`_references`, from the state its
    model was last updated with; ``controller`` itself is left as it was."""
    global _loaded
    robot = copy.deepcopy(controller.robot)
    spare = LocomotionController(robot, controller.wbc.config, controller.swing_config, controller.wbc.point_feet)
    q, v = robot.q.copy(), robot.v.copy()
    for reference in _references(spare):
        spare.update_model(q, v)
        spare.step(q, v, reference)
    _loaded = True


def load_kernels_once(controller: LocomotionController) -> None:
    """:func:`load_kernels` of ``controller``, unless this process has loaded the kernels already (a worker of the
    fork server, or a process that ran a loop before)."""
    if not _loaded:
        load_kernels(controller)
