"""External pushes: the one push type of the stack, and its application through ``data.xfrc_applied``.

A :class:`Push` is a constant horizontal force on a body during ``[time_s, time_s + duration_s)``. It is what the
command line parses, what the scenarios validate and record, and what MuJoCo receives. MuJoCo keeps
``xfrc_applied`` until it is overwritten, so :meth:`PushSchedule.apply` must be called before every ``mj_step``: it
writes the sum of the active pushes of each managed body and zero otherwise (between pushes it leaves the zeros it
wrote as they are: the pushes own those rows). With a fixed timestep ``dt`` a push of
duration ``T`` is active for exactly ``round(T / dt)`` steps, so the impulse delivered is ``F * T``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from controller.robot_description import COMAN
from sim.data_views import DataViews

DEFAULT_PUSH_BODY = COMAN.pelvis
"""Body the paper pushes: the pelvis."""


@dataclass(frozen=True)
class Push:
    """A constant horizontal world-frame force applied at a body's centre of mass for a while.

    Attributes:
        force_N: magnitude of the force [N], >= 0.
        direction_deg: direction of the force in the ground plane [deg], 0 = +x forward, 90 = +y left.
        time_s: simulation time at which the push starts [s], >= 0.
        duration_s: how long it acts [s], > 0.
        body: name of the pushed body.
    """

    force_N: float
    direction_deg: float
    time_s: float
    duration_s: float
    body: str = DEFAULT_PUSH_BODY

    def __post_init__(self) -> None:
        for name in ("force_N", "direction_deg", "time_s", "duration_s"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f"push {name} must be finite, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if self.force_N < 0.0:
            raise ValueError(f"push force_N must be >= 0, got {self.force_N!r} N")
        if self.time_s < 0.0:
            raise ValueError(f"push time_s must be >= 0, got {self.time_s!r} s")
        if self.duration_s <= 0.0:
            raise ValueError(f"push duration_s must be > 0, got {self.duration_s!r} s")

    @classmethod
    def from_vector(cls, force_xy: Sequence[float], time_s: float, duration_s: float,
                    body: str = DEFAULT_PUSH_BODY) -> "Push":
        """The push of a horizontal force vector (f_x, f_y) [N]."""
        fx, fy = (float(value) for value in force_xy)
        return cls(math.hypot(fx, fy), math.degrees(math.atan2(fy, fx)), time_s, duration_s, body)

    @property
    def force(self) -> np.ndarray:
        """The force vector (3,) in the world frame [N]."""
        angle = math.radians(self.direction_deg)
        return np.array([self.force_N * math.cos(angle), self.force_N * math.sin(angle), 0.0])

    @property
    def end_s(self) -> float:
        """Time at which the push stops [s]."""
        return self.time_s + self.duration_s

    @property
    def impulse_Ns(self) -> float:
        """Magnitude of the impulse F T [N s]."""
        return self.force_N * self.duration_s

    def delta_v(self, mass_kg: float) -> float:
        """Velocity change the push gives a body of ``mass_kg`` [m/s]: impulse over mass."""
        return self.impulse_Ns / mass_kg

    def first_active_step(self, timestep: float) -> int:
        """Index of the first step of length ``timestep`` [s] (from t = 0) during which the push acts (a push
        that falls between two steps: an index after its end)."""
        # the first t = k dt >= time_s - dt / 2; the neighbours absorb round-off in the division
        guess = max(0, math.ceil(self.time_s / timestep - 0.5))
        for step in range(max(0, guess - 1), guess + 2):
            if self.is_active(step * timestep, timestep):
                return step
        return guess + 2  # shorter than a step and between two: it never acts, nothing before it does either

    def active_window(self, timestep: float = 0.0) -> tuple[float, float]:
        """(start, end) [s]: the push acts during the steps of length ``timestep`` whose start time t has start <= t
        < end; half a step of tolerance absorbs round-off."""
        tolerance = 0.5 * timestep
        return self.time_s - tolerance, self.end_s - tolerance

    def is_active(self, time: float, timestep: float = 0.0) -> bool:
        """Whether the push acts during the step starting at ``time`` (:meth:`active_window`)."""
        start, end = self.active_window(timestep)
        return start <= time < end


class PushSchedule:
    """Applies a list of pushes to a MuJoCo model step by step, and counts the steps each was applied."""

    def __init__(self, model: mujoco.MjModel, pushes: Sequence[Push] = ()) -> None:
        self.model = model
        self.pushes = tuple(pushes)
        self._body_ids = [self._body_id(push) for push in self.pushes]
        self._managed = sorted(set(self._body_ids))
        self._forces = [push.force for push in self.pushes]
        self.applied_steps = [0] * len(self.pushes)
        self._timestep = float(model.opt.timestep)  # read once: ``model.opt`` makes a new object at every access
        self._windows = [push.active_window(self._timestep) for push in self.pushes]  # read at every step
        self._views = DataViews("xfrc_applied")
        self._cleared: mujoco.MjData | None = None  # the data whose managed rows the last call zeroed, no push active

    def _body_id(self, push: Push) -> int:
        body_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, push.body)
        if body_id < 0:
            raise ValueError(f"push body {push.body!r} is not a body of the model")
        return body_id

    def first_active_step(self) -> int | None:
        """Index of the first MuJoCo step during which a push acts (None without pushes)."""
        timestep = float(self.model.opt.timestep)
        return min((push.first_active_step(timestep) for push in self.pushes), default=None)

    def replace_push(self, index: int, push: Push, from_step: int) -> None:
        """Apply ``push`` instead of push ``index`` from step ``from_step`` on (a run branched before its
        pushes). Refused once the push being replaced has acted, or when ``push`` would have acted earlier."""
        if self.applied_steps[index]:
            raise ValueError(f"push {index} has already acted for {self.applied_steps[index]} steps")
        first = push.first_active_step(float(self.model.opt.timestep))
        if first < from_step:
            raise ValueError(f"the push at {push.time_s:g} s acts from step {first}, before step {from_step}")
        body_id = self._body_id(push)
        pushes = list(self.pushes)
        pushes[index] = push
        self.pushes = tuple(pushes)
        self._body_ids[index] = body_id
        self._managed = sorted(set(self._body_ids) | set(self._managed))
        self._forces[index] = push.force
        self._windows[index] = push.active_window(self._timestep)
        self._cleared = None  # a newly managed body's row is zeroed by the next call

    def _active(self, time: float) -> list[int]:
        """Indices of the pushes acting during the step that starts at ``time`` [s] (their kept windows)."""
        return [index for index, (start, end) in enumerate(self._windows) if start <= time < end]

    def active_force(self, time: float) -> np.ndarray:
        """Sum of the active push forces (N, world) at ``time``."""
        total = np.zeros(3)
        for index in self._active(time):
            total += self._forces[index]
        return total

    def apply(self, data: mujoco.MjData) -> bool:
        """Write the active pushes into ``data.xfrc_applied``; returns whether any push is active."""
        active = self._active(data.time)
        if not active and self._cleared is data:
            return False  # the managed rows hold the zeros the last call wrote
        (xfrc_applied,) = self._views.of(data)
        for body_id in self._managed:
            xfrc_applied[body_id, :] = 0.0
        for index in active:
            xfrc_applied[self._body_ids[index], 0:3] += self._forces[index]
            self.applied_steps[index] += 1
        self._cleared = None if active else data
        return bool(active)
