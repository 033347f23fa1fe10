"""Numerical health of a MuJoCo run: a blow-up is a verdict, never a silent "no fall".

MuJoCo reports a bad acceleration, position or velocity through ``data.warning`` and then resets the simulation
to the model's initial state, which teleports the robot. :class:`HealthMonitor` turns each of those, a non-finite
state or torque, and a base that jumps farther in one tick than any physical motion could, into a reason that ends
the run as ``diverged``. MuJoCo's own warning text is routed to Python's logging (and into the reason) instead of
``MUJOCO_LOG.TXT`` in the working directory.
"""

from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Iterator
from dataclasses import dataclass

import mujoco
import numpy as np

from controller.jit import all_finite, kernel
from sim.data_views import DataViews

LOGGER = logging.getLogger("sim.mujoco")
"""Where MuJoCo's warnings go."""
_WATCHED_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                     mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL)


@dataclass(frozen=True)
class HealthLimits:
    """Bounds beyond which a run has blown up numerically.

    Attributes:
        max_base_speed_mps: the pelvis moving faster than this within one tick is a numerical jump, not a fall
            (a falling 1 m pelvis reaches about 5 m/s) [m/s].
    """

    max_base_speed_mps: float = 50.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.max_base_speed_mps) and self.max_base_speed_mps > 0.0):
            raise ValueError(f"max_base_speed_mps must be > 0, got {self.max_base_speed_mps!r} m/s")


class HealthMonitor:
    """Checks a MuJoCo run tick by tick.

    Args:
        model: the simulated model.
        data: its data (the warning counters are read relative to their values at construction).
        limits: the bounds.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, limits: HealthLimits = HealthLimits()) -> None:
        self.model = model
        self.limits = limits
        self._max_jump = limits.max_base_speed_mps * float(model.opt.timestep)
        self._watched = np.array([int(kind) for kind in _WATCHED_WARNINGS])
        self._counts = data.warning.number[self._watched].astype(np.int64)  # the watched counters' last values
        self._base = data.qpos[:3].copy()  # the pelvis position after the last step [m]
        self.messages: list[str] = []
        self._views = DataViews("qpos", "qvel", "warning.number")
        qpos, _, warning_number = self._views.of(data)
        _step_problem(warning_number, self._watched, self._counts, qpos, self._base)  # its kernel loaded now

    def check_state(self, data: mujoco.MjData) -> str | None:
        """A reason when the state is not finite, else None."""
        qpos, qvel, _ = self._views.of(data)
        if not (all_finite(qpos) and all_finite(qvel)):
            return f"non-finite MuJoCo state at t = {data.time:.3f} s"
        return None

    @staticmethod
    def check_torque(torque: np.ndarray, time: float) -> str | None:
        """A reason when the commanded torques are not finite, else None."""
        if not all_finite(torque):
            return f"non-finite joint torques at t = {time:.3f} s"
        return None

    def check_step(self, data: mujoco.MjData) -> str | None:
        """After ``mj_step``: a reason when MuJoCo warned (and reset) or the base jumped, else None."""
        qpos, _, warning_number = self._views.of(data)
        index, jump = _step_problem(warning_number, self._watched, self._counts, qpos, self._base)
        if index >= 0:
            detail = f": {self.messages[-1]}" if self.messages else ""
            return f"MuJoCo warning {_WATCHED_WARNINGS[index].name} at t = {data.time:.3f} s{detail}"
        if not jump <= self._max_jump:
            return (f"the pelvis jumped {jump:.3g} m in one {self.model.opt.timestep:g} s tick at t = {data.time:.3f} s "
                    f"(bound {self.limits.max_base_speed_mps:g} m/s)")
        return None

    @contextlib.contextmanager
    def capture_warnings(self) -> Iterator[None]:
        """Route MuJoCo's warning text to :data:`LOGGER` and :attr:`messages` while the block runs."""
        previous = mujoco.get_mju_user_warning()

        def handler(message: str) -> None:
            text = message.strip()
            self.messages.append(text)
            LOGGER.warning("%s", text)

        mujoco.set_mju_user_warning(handler)
        try:
            yield
        finally:
            mujoco.set_mju_user_warning(previous)


@kernel
def _step_problem(warning_number: np.ndarray, watched: np.ndarray, counts: np.ndarray, qpos: np.ndarray,
                  base: np.ndarray) -> tuple[int, float]:  # pragma: no cover - compiled
    """After a step: (the position in ``watched`` of the first warning whose counter moved from ``counts``, -1 if
    none; how far the pelvis ``qpos[:3]`` moved from ``base`` [m], 0 when a warning moved). Updates ``counts`` when
    a counter moved, else ``base``."""
    moved = -1
    for k in range(watched.shape[0]):
        if warning_number[watched[k]] != counts[k]:
            moved = k
            break
    if moved >= 0:
        for k in range(watched.shape[0]):
            counts[k] = warning_number[watched[k]]
        return moved, 0.0
    dx, dy, dz = qpos[0] - base[0], qpos[1] - base[1], qpos[2] - base[2]
    for i in range(3):
        base[i] = qpos[i]
    return -1, math.sqrt(dx * dx + dy * dy + dz * dz)
