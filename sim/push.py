"""External pushes applied through ``data.xfrc_applied`` and switched off exactly.

A push acts during ``[start_time, start_time + duration)``. MuJoCo keeps ``xfrc_applied`` until it is
overwritten, so :meth:`PushSchedule.apply` must be called before every ``mj_step``: it writes the sum of the
active pushes of each managed body and zero otherwise. With a fixed timestep ``dt`` a push of duration ``T``
is active for exactly ``round(T / dt)`` steps, so the impulse delivered is ``F * T``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

DEFAULT_PUSH_BODY = "Waist"
"""Body the paper pushes: the pelvis."""


@dataclass(frozen=True)
class Push:
    """A constant world-frame force applied at a body's centre of mass for a while.

    Attributes:
        force: force vector (N, world frame).
        start_time: simulation time (s) at which the push starts.
        duration: push length (s), >= 0.
        body: name of the pushed body.
    """

    force: tuple[float, float, float]
    start_time: float
    duration: float
    body: str = DEFAULT_PUSH_BODY

    def __post_init__(self) -> None:
        force = tuple(float(value) for value in np.asarray(self.force, dtype=float).ravel())
        if len(force) != 3:
            raise ValueError(f"push force must have 3 components (N), got {self.force!r}")
        if not all(math.isfinite(value) for value in force):
            raise ValueError(f"push force must be finite, got {self.force!r} N")
        if not math.isfinite(self.start_time) or self.start_time < 0.0:
            raise ValueError(f"push start_time must be a finite time >= 0, got {self.start_time!r} s")
        if not math.isfinite(self.duration) or self.duration < 0.0:
            raise ValueError(f"push duration must be a finite time >= 0, got {self.duration!r} s")
        object.__setattr__(self, "force", force)

    @classmethod
    def horizontal(
        cls,
        magnitude: float,
        direction_deg: float,
        start_time: float,
        duration: float,
        body: str = DEFAULT_PUSH_BODY,
    ) -> "Push":
        """A horizontal push of ``magnitude`` (N) towards ``direction_deg`` (deg, 0 = +x forward, 90 = +y left)."""
        if not math.isfinite(magnitude) or magnitude < 0.0:
            raise ValueError(f"push magnitude must be a finite force >= 0, got {magnitude!r} N")
        if not math.isfinite(direction_deg):
            raise ValueError(f"push direction must be finite, got {direction_deg!r} deg")
        angle = math.radians(direction_deg)
        return cls((magnitude * math.cos(angle), magnitude * math.sin(angle), 0.0), start_time, duration, body)

    @property
    def end_time(self) -> float:
        """Time (s) at which the push stops."""
        return self.start_time + self.duration

    @property
    def magnitude(self) -> float:
        """Norm of the force (N)."""
        return float(np.linalg.norm(self.force))

    def is_active(self, time: float, timestep: float = 0.0) -> bool:
        """Whether the push acts during the step starting at ``time``; half a step of tolerance absorbs round-off."""
        tolerance = 0.5 * timestep
        return self.start_time - tolerance <= time < self.end_time - tolerance


class PushSchedule:
    """Applies a list of pushes to a MuJoCo model step by step."""

    def __init__(self, model: mujoco.MjModel, pushes: Sequence[Push] = ()) -> None:
        self.model = model
        self.pushes = tuple(pushes)
        self._body_ids: list[int] = []
        for push in self.pushes:
            body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, push.body)
            if body_id < 0:
                raise ValueError(f"push body {push.body!r} is not a body of the model")
            self._body_ids.append(body_id)
        self._managed = sorted(set(self._body_ids))

    def active_force(self, time: float) -> np.ndarray:
        """Sum of the active push forces (N, world) at ``time``."""
        total = np.zeros(3)
        for push in self.pushes:
            if push.is_active(time, self.model.opt.timestep):
                total += push.force
        return total

    def apply(self, data: mujoco.MjData) -> bool:
        """Write the active pushes into ``data.xfrc_applied``; returns whether any push is active."""
        for body_id in self._managed:
            data.xfrc_applied[body_id, :] = 0.0
        any_active = False
        for push, body_id in zip(self.pushes, self._body_ids):
            if push.is_active(data.time, self.model.opt.timestep):
                data.xfrc_applied[body_id, 0:3] += push.force
                any_active = True
        return any_active
