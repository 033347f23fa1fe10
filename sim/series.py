"""The closed loop sampled at 100 Hz: :class:`LoopSeries` and the observer that records it.

An observer of :class:`~sim.closed_loop.ClosedLoop` like those of :mod:`sim.observers`: it reads the
:class:`~sim.observers.TickRecord` of every ``decimation``-th tick and changes nothing of the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.contacts import combine_cops
from sim.momentum import MOMENTUM_FIELDS, MomentumSampler, contact_moment_about
from sim.observers import TickRecord
from sim.push import PushSchedule

SERIES_DECIMATION = 10
"""Ticks between two samples of the recorded time series (100 Hz at 1 kHz)."""


@dataclass
class LoopSeries:
    """The closed loop sampled at 100 Hz (world frame, SI units; one row per sample).

    Attributes:
        t: (n,) sample times [s].
        com, com_ref: (n, 3) measured and reference CoM [m].
        base_rpy: (n, 3) pelvis roll, pitch, yaw [rad].
        body_rpy: (n, 3) roll, pitch, yaw of the body that realises the body-angle reference [rad].
        body_rpy_ref: (n, 3) the body-angle reference [rad].
        in_contact: (n, 2) stance flags of the reference (left, right).
        load: (n, 2) normal-force shares of the reference [-].
        measured_normal_force: (n, 2) measured vertical contact force per foot [N].
        sole_pos: (n, 2, 3) sole positions [m].
        sole_tilt: (n, 2) angle of each sole's normal from the vertical [rad].
        cop: (n, 2) measured global CoP, NaN when no foot touches [m].
        dcm: (n, 2) measured DCM, CoM + CoM velocity / omega with omega from the CoM height over the lower sole [m].
        qpos: (n, nq) MuJoCo configuration.
        tau: (n, nu) torques in MuJoCo's actuator order [N m].
        push_force: (n, 3) applied push force [N].
        angular_momentum ... cmp_offset_ref: the angular-momentum chain, planned against measured
            (:class:`sim.momentum.MomentumSample`, one row per sample; empty when not sampled).

    Sampled for the verdict alone (``SeriesObserver(verdict_only=True)``), only ``t`` and ``com`` have rows.
    """

    t: np.ndarray
    com: np.ndarray
    com_ref: np.ndarray
    base_rpy: np.ndarray
    body_rpy: np.ndarray
    body_rpy_ref: np.ndarray
    in_contact: np.ndarray
    load: np.ndarray
    measured_normal_force: np.ndarray
    sole_pos: np.ndarray
    sole_tilt: np.ndarray
    cop: np.ndarray
    dcm: np.ndarray
    qpos: np.ndarray
    tau: np.ndarray
    push_force: np.ndarray
    angular_momentum: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    angular_momentum_ref: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    angular_momentum_rate_ref: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    angular_momentum_rate_qp: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    angular_momentum_rate_contact: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    cmp_offset: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    cmp_offset_ref: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def to_json(self) -> dict[str, list]:
        """JSON-ready lists; a missing CoP is ``None``."""
        out: dict[str, list] = {}
        for name in self.__dataclass_fields__:
            out[name] = getattr(self, name).tolist()
        out["cop"] = [None if math.isnan(row[0]) else row for row in out["cop"]]
        return out


class SeriesObserver:
    """Samples the loop every ``decimation`` ticks into a :class:`LoopSeries`.

    Args:
        pushes: the applied pushes (their force is recorded; the torques are recorded as MuJoCo's controls, in
            actuator order).
        gravity: gravitational acceleration for the DCM's natural frequency [m/s^2].
        decimation: ticks between samples.
        sample_momentum: sample the angular-momentum chain too (:class:`sim.momentum.MomentumSampler`, a
            Pinocchio pass and the contact wrenches per sample); without it its fields stay empty.
        verdict_only: sample only the time and the CoM, what a run's verdict reads (``scenarios.verdict``), for
            runs whose series are not kept; every other field stays empty. Not with ``sample_momentum``.
    """

    def __init__(self, pushes: PushSchedule, gravity: float, decimation: int = SERIES_DECIMATION,
                 sample_momentum: bool = True, verdict_only: bool = False) -> None:
        if verdict_only and sample_momentum:
            raise ValueError("SeriesObserver: verdict_only samples the time and the CoM alone, not the momentum chain "
                             "(sample_momentum)")
        self.pushes = pushes
        self.gravity = gravity
        self.decimation = decimation
        self.sample_momentum = sample_momentum
        self.verdict_only = verdict_only
        self._rows: dict[str, list] = {name: [] for name in LoopSeries.__dataclass_fields__}
        self._momentum: MomentumSampler | None = None
        if sample_momentum:  # its kernel loaded now, not in the loop: on views laid out as the sensor's wrenches
            wrench = np.zeros((2, 6))
            contact_moment_about(np.zeros(3), wrench[:, :3], wrench[:, 3:], np.zeros((2, 3)))

    def on_tick(self, tick: TickRecord) -> None:
        if tick.index % self.decimation:
            return
        measured, ref, rows = tick.measured, tick.reference, self._rows
        rows["t"].append(tick.time)
        rows["com"].append(measured.com_position.copy())
        if self.verdict_only:
            return
        rows["com_ref"].append(np.array(ref.com_position, dtype=float))
        rows["base_rpy"].append(measured.base_rpy.copy())
        rows["body_rpy"].append(np.asarray(measured.realising_body_rpy))
        rows["body_rpy_ref"].append(np.array(ref.body_rpy, dtype=float))
        rows["in_contact"].append([foot.in_contact for foot in ref.feet])
        rows["load"].append([foot.load for foot in ref.feet])
        rows["measured_normal_force"].append(tick.normal_forces.copy())
        soles = measured.sole_positions
        rows["sole_pos"].append(soles.copy())
        rows["sole_tilt"].append([math.acos(max(-1.0, min(1.0, float(tick.robot.sole_rotation(k)[2, 2])))) for k in range(2)])
        cop = combine_cops(tick.normal_forces, tick.cops)
        rows["cop"].append(np.full(2, np.nan) if cop is None else cop[:2])
        height = max(measured.com_position[2] - float(soles[:, 2].min()), 1e-3)
        omega = math.sqrt(self.gravity / height)
        rows["dcm"].append(measured.com_position[:2] + measured.com_velocity[:2] / omega)
        rows["qpos"].append(tick.data.qpos.copy())
        rows["tau"].append(tick.data.ctrl.copy())
        rows["push_force"].append(self.pushes.active_force(tick.time))
        if not self.sample_momentum:
            return
        if self._momentum is None:
            self._momentum = MomentumSampler(self.pushes.model, tick.robot.model)
        sample = self._momentum.sample(tick)
        for name in MOMENTUM_FIELDS:
            rows[name].append(getattr(sample, name))

    def report(self) -> LoopSeries:
        rows = {name: values for name, values in self._rows.items() if values or name not in MOMENTUM_FIELDS}
        return LoopSeries(**{name: np.asarray(values, dtype=bool if name == "in_contact" else float)
                             for name, values in rows.items()})
