"""The NMPC output: a plan over the horizon in the world frame."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .status import RELAXED_SUFFIX, NmpcStatus

__all__ = ["Plan", "PlanStats", "PlanSample"]

#: Tolerance [s] when a query time falls on the horizon limits.
_TIME_TOLERANCE = 1e-9


@dataclass
class PlanStats:
    """Solver statistics of one update.

    Attributes:
        iterations: SQP iterations done (QPs solved successfully).
        solve_time_s: wall time of the whole update [s].
        epsilon: termination value of (12) of the last SQP iteration (min over the free channel blocks of
            max |Delta X|); ``inf`` when no QP succeeded.
        status: how the SQP loop ended (:class:`~planner.status.NmpcStatus`; a string is converted).
        relaxed: True when at least one accepted QP of the update was the retry without the state-bound rows
            (DCM offset (10), CoM height band) after the full QP had failed.
        qp_statuses: status string of every QP solved in this update.
        qp_iterations: solver iterations of every accepted QP.
        max_violation: largest (scaled) constraint violation of the accepted QP solutions.
        epsilon_history: termination value after each SQP iteration.
        delta_max: max over the free channel blocks of max |Delta X| of the last SQP iteration (the strict
            'max_block' measure, reported whatever rule terminates the loop); ``inf`` when no QP succeeded.
    """

    iterations: int
    solve_time_s: float
    epsilon: float
    status: NmpcStatus
    relaxed: bool = False
    qp_statuses: list[str] = field(default_factory=list)
    qp_iterations: list[int] = field(default_factory=list)
    max_violation: float = 0.0
    epsilon_history: list[float] = field(default_factory=list)
    delta_max: float = float("inf")

    def __post_init__(self) -> None:
        self.status = NmpcStatus(self.status)

    @property
    def label(self) -> str:
        """The status as written to JSON: 'solved', 'max_iterations_relaxed', 'qp_failed_partial', ..."""
        return self.status.value + RELAXED_SUFFIX if self.relaxed else self.status.value

    @property
    def converged(self) -> bool:
        """True when the termination value (12) reached epsilon."""
        return self.status is NmpcStatus.SOLVED

    def to_dict(self) -> dict:
        """JSON-ready dictionary; ``status`` is the :attr:`label` string."""
        out = dict(self.__dict__)
        out["status"] = self.label
        return out


@dataclass
class PlanSample:
    """State of the plan at one time (world frame)."""

    com_pos: np.ndarray
    com_vel: np.ndarray
    com_acc: np.ndarray
    theta: np.ndarray
    theta_rate: np.ndarray
    theta_acc: np.ndarray


@dataclass
class Plan:
    """NMPC plan over the horizon (world frame, SI units).

    Sample i (array index i) is the end of interval i+1: ``times[i] = time + (i + 1) dt``; ``com_acc[i]``
    is the constant acceleration applied during that interval; ``cop[i]`` is eq. (1) at that sample.

    Attributes:
        time: time of the update (start of the horizon) [s].
        dt: sampling time [s].
        times: (Nh,) sample times [s].
        com_pos0, com_vel0, theta0, theta_rate0: the initial state the plan starts from.
        com_pos, com_vel, com_acc: (Nh, 3) CoM trajectory [m, m/s, m/s^2].
        theta, theta_rate, theta_acc: (Nh, 2) body roll / pitch [rad, rad/s, rad/s^2].
        cop: (Nh, 2) CoP from (1) [m].
        support_location: (Nh, 3) support foot of every sample (15)-(16) [m].
        step_locations: (Nf, 3) adjusted future footsteps; step_locations[0] is the next landing point [m].
        step_locations_ref: (Nf, 3) their references [m].
        com_ref: (Nh, 3) CoM references (7)-(8) and (6) [m].
        slacks: (4,) CoP slacks (xi_xl, xi_xu, xi_yl, xi_yu) [m].
        final_dcm_offset: (2,) final DCM of the current step minus the next footstep (10) [m]
            (zeros when the step end is beyond the horizon, see ``final_dcm_in_horizon``).
        dcm_bounds: (4,) (b_x^min, b_x^max, b_y^min, b_y^max) of (11) [m].
        final_dcm_in_horizon: whether the current step ends inside the horizon.
        step_index: current step index; support_side: 'left' or 'right'.
        stats: solver statistics.
    """

    time: float
    dt: float
    times: np.ndarray
    com_pos0: np.ndarray
    com_vel0: np.ndarray
    theta0: np.ndarray
    theta_rate0: np.ndarray
    com_pos: np.ndarray
    com_vel: np.ndarray
    com_acc: np.ndarray
    theta: np.ndarray
    theta_rate: np.ndarray
    theta_acc: np.ndarray
    cop: np.ndarray
    support_location: np.ndarray
    step_locations: np.ndarray
    step_locations_ref: np.ndarray
    com_ref: np.ndarray
    slacks: np.ndarray
    final_dcm_offset: np.ndarray
    dcm_bounds: np.ndarray
    final_dcm_in_horizon: bool
    step_index: int
    support_side: str
    stats: PlanStats
    _interval_starts: tuple[np.ndarray, ...] | None = field(default=None, repr=False, compare=False)
    _interval_channels: np.ndarray | None = field(default=None, repr=False, compare=False)
    _propagation: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def horizon_end(self) -> float:
        return self.time + self.dt * self.times.size

    def _scalar_interval(self, t: float) -> tuple[int, float]:
        """Index of the interval holding one time ``t`` [s] and the time into it [s] (the 1 kHz loops)."""
        rel = float(t) - self.time
        if rel < -_TIME_TOLERANCE or rel > self.dt * self.times.size + _TIME_TOLERANCE:
            raise ValueError(f"time {t!r} outside the plan [{self.time}, {self.horizon_end}]")
        i = min(max(math.floor(rel / self.dt + _TIME_TOLERANCE), 0), self.times.size - 1)
        return i, rel - i * self.dt

    def _interval(self, t: float | np.ndarray) -> tuple[np.ndarray | int, np.ndarray | float]:
        if isinstance(t, float) or np.ndim(t) == 0:  # scalar fast path; a float skips np.ndim (about 1 us)
            return self._scalar_interval(t)
        t_arr = np.asarray(t, dtype=float)
        if np.any(t_arr < self.time - _TIME_TOLERANCE) or np.any(t_arr > self.horizon_end + _TIME_TOLERANCE):
            raise ValueError(f"time {t!r} outside the plan [{self.time}, {self.horizon_end}]")
        rel = t_arr - self.time
        idx = np.clip(np.floor(rel / self.dt + _TIME_TOLERANCE).astype(int), 0, self.times.size - 1)
        return idx, rel - idx * self.dt

    def _starts(self) -> tuple[np.ndarray, ...]:
        """CoM position, velocity, body angles and rates at the start of every interval (built on first use)."""
        if self._interval_starts is None:
            self._interval_starts = (
                np.vstack([self.com_pos0[None, :], self.com_pos[:-1]]),
                np.vstack([self.com_vel0[None, :], self.com_vel[:-1]]),
                np.vstack([self.theta0[None, :], self.theta[:-1]]),
                np.vstack([self.theta_rate0[None, :], self.theta_rate[:-1]]),
            )
        return self._interval_starts

    def state_at(self, t: float | np.ndarray) -> PlanSample:
        """Plan state at absolute time(s) t within the horizon.

        Piecewise-constant accelerations integrated from the initial state, so position and velocity are
        continuous. At a sample time the acceleration of the following interval is returned. Vectorised:
        an array of times gives arrays with a leading time axis.
        """
        idx, tau = self._interval(t)
        if np.ndim(tau):
            tau = tau[..., None]
        p0, v0, a0, w0 = self._starts()
        acc = self.com_acc[idx]
        tacc = self.theta_acc[idx]
        return PlanSample(
            com_pos=p0[idx] + v0[idx] * tau + 0.5 * acc * tau * tau,
            com_vel=v0[idx] + acc * tau,
            com_acc=acc,
            theta=a0[idx] + w0[idx] * tau + 0.5 * tacc * tau * tau,
            theta_rate=w0[idx] + tacc * tau,
            theta_acc=tacc,
        )

    def channels_at(self, t: float) -> np.ndarray:
        """(3, 5) plan state at one absolute time ``t``: rows value, rate, acceleration; columns the CoM (x, y, z)
        and the body angles (roll, pitch). The same numbers as :meth:`state_at`, in one product (1 kHz path)."""
        index, tau = self._scalar_interval(t)
        if self._interval_channels is None:  # (Nh, 3, 5) state at the start of every interval, built on first use
            p0, v0, a0, w0 = self._starts()
            self._interval_channels = np.stack([
                np.hstack([p0, a0]), np.hstack([v0, w0]), np.hstack([self.com_acc, self.theta_acc])], axis=1)
        # ndarray.dot: the @ operator's bits, a third of its time at (3, 3) @ (3, 5)
        return self._propagation_matrix(tau).dot(self._interval_channels[index])

    def _propagation_matrix(self, tau: float) -> np.ndarray:
        """(3, 3) propagation over ``tau`` [s] at constant acceleration: value + rate tau + acc tau^2 / 2,
        rate + acc tau, acc. One buffer of the plan, refilled at each call (three entries instead of a new array)."""
        if self._propagation is None:
            self._propagation = np.eye(3)
        propagation = self._propagation
        propagation[0, 1] = tau
        propagation[0, 2] = 0.5 * tau * tau
        propagation[1, 2] = tau
        return propagation

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        out: dict = {}
        for key, value in self.__dict__.items():
            if key.startswith("_"):
                continue
            if isinstance(value, np.ndarray):
                out[key] = value.tolist()
            elif isinstance(value, PlanStats):
                out[key] = value.to_dict()
            else:
                out[key] = value
        return out
