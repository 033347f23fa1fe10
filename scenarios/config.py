"""One closed-loop configuration: the NMPC, its bridge to the controller, the whole-body QP and the verdict.

The defaults of :class:`ClosedLoopConfig` are what production runs (the ``push`` demo, ``max-push``, the push gate);
:data:`CLOSED_LOOP_PRESETS` names the variants the scenarios use. Why each value is what it is, with the
measurements, is in ``docs/tuning.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

from controller.config import WBC_QP_BACKENDS, TaskWeights, WbcConfig
from planner import DYNAMIC_FINITE_FEET, DYNAMIC_POINT_FEET, NmpcConfig, NmpcLimits, Strategies
from planner.config import CHANNELS, QP_SOLVER_NAMES
from scenarios.errors import ConfigError
from scenarios.flywheel import FlywheelDerivation, upper_body_flywheel
from scenarios.nmpc_reference import NmpcLoopConfig

COM_HEIGHT_BAND_M = 0.05
"""Half width of the CoM height band about h_c in the closed loop [m] (straight legs: about 4 cm above)."""
STAIRS_LEG_POSTURE_WEIGHT = 0.005
"""The whole-body QP's leg posture weight where the CoM height must follow the plan (stairs) [1/(rad/s^2)^2]."""
ANGULAR_MOMENTUM_TRACKING_WEIGHT = 1.0
"""Weight of the whole-body QP's task on the planned centroidal angular momentum [1/(N m)^2] (K 10 /s; the rows'
shares are ``ANGULAR_MOMENTUM_AXES``). Built only with the hip strategy on and the step strategy off
(``ClosedLoopConfig.momentum_task_with_step``), and handed each axis of the plan's momentum only while the plan's
CoP needs slack across it (``NmpcLoopConfig.momentum_only_with_slack``): {ankle, hip} 146.9 -> 156.2 N forward.
Handed the momentum whenever the hip strategy is on, it cost {ankle, hip} 6.2 N inward; with stepping too the
default strategies lost 56 N forward and, gated on the plan's footstep adjustment, 9-12 N outward
(docs/tuning.md)."""
FLYWHEEL_ACCELERATION_WEIGHT = 1000.0
"""gamma of the body pitch in the closed loop's NMPC (Table II: 10) [cost / (rad/s^2)^2]: with the upper body's
flywheel (``upper_body_flywheel``) Table II's value let the plan swing it between its bounds from one sample to
the next (docs/tuning.md)."""
FLYWHEEL_POSITION_WEIGHT = 2e3
"""alpha of the body pitch in the closed loop's NMPC (Table II: 2e4) [cost / rad^2]: the upper body leans longer
before it is brought back upright."""
ROLL_PLAN_CONSISTENCY_WEIGHT = 300.0
"""kappa of the body roll where the hip holds a push alone (``HipAlone.roll_plan_consistency``) [cost /
(rad/s^2)^2]: the plan's roll accelerations pay for departing from the previous plan's, against the roll's
alternation from one update to the next after an outward push (docs/tuning.md, "Seventh pass")."""
FORWARD_PITCH_RATE_WITH_STEP = 1.0
"""Largest rate at which the NMPC may plan the upper body to lean forward where the hip and the step strategy are
both on [rad/s] (``ClosedLoopConfig.forward_pitch_rate_with_step``): unbounded, the plan leans it at full speed and
brakes it at full torque in the recovery step's double support (docs/tuning.md, "Fourth pass")."""
ANGULAR_MOMENTUM_AXES = (0.05, 1.0, 0.0)
"""Shares of that task's weight on its roll, pitch and yaw rows: the roll at a twentieth of the pitch ({ankle, hip}
at 90 deg 71.9 -> 78.1 N, at 270 deg unchanged; at the pitch's share it reached 90.7 N inward but cost 25 N
outward, docs/tuning.md)."""
CLOSED_LOOP_TASK_WEIGHTS = TaskWeights(angular_momentum_tracking=ANGULAR_MOMENTUM_TRACKING_WEIGHT,
                                       angular_momentum_axes=ANGULAR_MOMENTUM_AXES)
"""The whole-body QP's task weights in the closed loop."""


@dataclass(frozen=True)
class RecoveryCriteria:
    """When a run counts as recovered.

    Attributes:
        time_after_push_s: the run must go on this long after the push without a fall [s].
        max_final_com_speed_mps: the horizontal CoM speed, averaged over the last step period (minus the nominal
            walking speed), must be below this [m/s].
    """

    time_after_push_s: float = 4.0
    max_final_com_speed_mps: float = 0.15

    def __post_init__(self) -> None:
        for name in ("time_after_push_s", "max_final_com_speed_mps"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"RecoveryCriteria.{name} must be > 0, got {value!r}")


def holds_with_hip_alone(strategies: Strategies | None) -> bool:
    """Whether the hip strategy holds a push without stepping under ``strategies`` (hip on, step off; None: no
    NMPC)."""
    return strategies is not None and strategies.hip and not strategies.step


@dataclass(frozen=True)
class HipAlone:
    """What the closed loop adds where the hip strategy holds a push without stepping (hip on, step off). With
    stepping on, each of these cost recoveries (docs/tuning.md), so those runs go without them.

    Attributes:
        body_angle_feedback: each NMPC update starts from the measured upper-body roll and pitch and their rates
            (``NmpcLoopConfig.body_angle_feedback``) instead of the reference's own flywheel state: after a push
            the upper body lags, and the plan starts from where it is.
        model_roll_flywheel: the NMPC's roll flywheel is the upper body's of the robot model
            (:func:`~scenarios.flywheel.upper_body_flywheel`: its inertia, angle and torque bounds) instead of the
            paper's (0.31 kg m^2, -5..10 deg).
        roll_plan_consistency: the NMPC's plan-consistency weight on the roll's accelerations
            (``NmpcWeights.consistency``) [cost / (rad/s^2)^2]; 0 leaves the term out.
    """

    body_angle_feedback: bool = True
    model_roll_flywheel: bool = True
    roll_plan_consistency: float = ROLL_PLAN_CONSISTENCY_WEIGHT

    def __post_init__(self) -> None:
        for name in ("body_angle_feedback", "model_roll_flywheel"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"HipAlone.{name} must be a bool, got {getattr(self, name)!r}")
        weight = self.roll_plan_consistency
        is_number = isinstance(weight, (int, float)) and not isinstance(weight, bool)
        if not (is_number and math.isfinite(weight) and weight >= 0.0):
            raise ConfigError(f"HipAlone.roll_plan_consistency must be a finite number >= 0, got {weight!r}")

    def applied_to(self, config: "ClosedLoopConfig") -> "ClosedLoopConfig":
        """``config`` with these additions."""
        if self.body_angle_feedback:
            config = replace(config, bridge=replace(config.bridge, body_angle_feedback=True))
        if self.model_roll_flywheel:
            config = replace(config, nmpc=upper_body_flywheel().applied_to(config.nmpc, roll=True))
        if self.roll_plan_consistency > 0.0:
            weights = config.nmpc.weights
            consistency = list(weights.consistency)
            consistency[CHANNELS.index("theta_roll")] = float(self.roll_plan_consistency)
            config = replace(config, nmpc=config.nmpc.with_(weights=replace(weights, consistency=tuple(consistency))))
        return config


def _closed_loop_wbc() -> WbcConfig:
    """The whole-body QP of the closed loop: the angular momentum task and the arms swinging with the flywheel."""
    return WbcConfig(weights=CLOSED_LOOP_TASK_WEIGHTS, arm_swing=upper_body_flywheel().arm_swing)


@lru_cache(maxsize=1)
def _finite_feet_nmpc() -> NmpcConfig:
    # the pitch flywheel is the upper body's (upper_body_flywheel); the roll keeps the paper's (docs/tuning.md)
    weights = replace(DYNAMIC_FINITE_FEET, alpha=(*DYNAMIC_FINITE_FEET.alpha[:4], FLYWHEEL_POSITION_WEIGHT),
                      gamma=(*DYNAMIC_FINITE_FEET.gamma[:4], FLYWHEEL_ACCELERATION_WEIGHT))
    nmpc = NmpcConfig.finite_feet(limits=NmpcLimits(com_height_band=COM_HEIGHT_BAND_M)).with_(weights=weights)
    return upper_body_flywheel(FlywheelDerivation()).applied_to(nmpc)


def _point_feet_nmpc() -> NmpcConfig:
    return NmpcConfig.point_feet(limits=NmpcLimits(com_height_band=COM_HEIGHT_BAND_M)).with_(weights=DYNAMIC_POINT_FEET)


@dataclass(frozen=True)
class ClosedLoopConfig:
    """Everything the closed loop runs, in one object.

    Attributes:
        nmpc: the NMPC (weights re-weighted for the whole-body simulation, the CoM height band); the robot's mass
            and nominal CoM height, the strategies and the number of footsteps are set per run.
        bridge: how the NMPC drives the controller (update rate, blending, solver, flywheel state).
        wbc: the whole-body QP (the torso realises the body angles).
        double_support_fraction: share of each step in double support, at its start [-].
        stepping_start_time_s: double support before the first step, while the CoM shifts over the first stance
            foot [s].
        recovery: when a run counts as recovered.
        momentum_task_with_step: the whole-body QP's angular-momentum task (``ANGULAR_MOMENTUM_TRACKING_WEIGHT``)
            tracks the plan's flywheel momentum also when the step strategy is on (True), or only when it is off
            (False, what production runs): the task damps the centroidal momentum towards the
            flywheel's, and the recovery steps need that momentum; gated on the plan's footstep adjustment instead
            it still cost the default strategies 9-12 N outward (docs/tuning.md). With the hip strategy off the
            task is never built.
        hip_alone: what the closed loop adds where the hip strategy holds a push without stepping (hip on, step
            off): body-angle feedback to the NMPC, the model's roll flywheel and the roll's plan consistency
            (:class:`HipAlone`).
        forward_pitch_rate_with_step: the NMPC's ``NmpcLimits.forward_pitch_rate_max`` where the hip and the step
            strategy are both on [rad/s] (inf: none): with stepping, a fast forward lean of the upper body costs
            more in the recovery steps than it buys before them.
        roll_flywheel_with_step: the NMPC's ``NmpcConfig.roll_flywheel`` where the hip and the step strategy are
            both on: the body roll is a flywheel (True, the paper's) or held, the hip turning the upper body in
            pitch only (False, what production runs on finite feet: with stepping the roll cost the default
            strategies over the push map; docs/tuning.md, "Tenth pass").
    """

    nmpc: NmpcConfig = field(default_factory=_finite_feet_nmpc)
    bridge: NmpcLoopConfig = field(default_factory=NmpcLoopConfig)
    wbc: WbcConfig = field(default_factory=_closed_loop_wbc)
    double_support_fraction: float = 0.2
    stepping_start_time_s: float = 0.6
    recovery: RecoveryCriteria = field(default_factory=RecoveryCriteria)
    momentum_task_with_step: bool = False
    hip_alone: HipAlone = field(default_factory=HipAlone)
    forward_pitch_rate_with_step: float = FORWARD_PITCH_RATE_WITH_STEP
    roll_flywheel_with_step: bool = False

    def __post_init__(self) -> None:
        rate = self.forward_pitch_rate_with_step
        if isinstance(rate, bool) or not (isinstance(rate, (int, float)) and rate > 0.0):  # inf allowed, NaN not
            raise ConfigError(f"ClosedLoopConfig.forward_pitch_rate_with_step must be > 0 rad/s (inf: none), "
                              f"got {self.forward_pitch_rate_with_step!r}")
        for name in ("roll_flywheel_with_step", "momentum_task_with_step"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"ClosedLoopConfig.{name} must be a bool, got {getattr(self, name)!r}")
        if not isinstance(self.hip_alone, HipAlone):
            raise ConfigError(f"ClosedLoopConfig.hip_alone must be a HipAlone, got {self.hip_alone!r}")
        if not 0.0 < self.double_support_fraction < 1.0:
            raise ConfigError(f"double_support_fraction must be in (0, 1), got {self.double_support_fraction!r}")
        if not (math.isfinite(self.stepping_start_time_s) and self.stepping_start_time_s >= 0.0):
            raise ConfigError(f"stepping_start_time_s must be >= 0, got {self.stepping_start_time_s!r} s")

    def tracks_momentum(self, strategies: Strategies | None) -> bool:
        """Whether the angular-momentum task tracks the plan's flywheel momentum under ``strategies`` (None: no
        NMPC): the hip strategy on and, unless ``momentum_task_with_step``, the step strategy off."""
        return holds_with_hip_alone(strategies) or (strategies is not None and strategies.hip
                                                     and self.momentum_task_with_step)

    def for_strategies(self, strategies: Strategies | None) -> "ClosedLoopConfig":
        """A copy for a run with ``strategies`` (None: no NMPC): the whole-body QP keeps its angular-momentum task
        only where it tracks the plan's momentum (:meth:`tracks_momentum`), and there the bridge hands each axis of
        the momentum over only while the plan's CoP needs slack across it (``NmpcLoopConfig
        .momentum_only_with_slack``).
        A task that must not act is not built:
        its zero rows alone would change the QP's round-off, which near a limit moves a max-push search by a
        bisection step (docs/tuning.md). With the hip on and the step off it also adds :attr:`hip_alone`; with both
        on, the NMPC's forward pitch rate is bounded by :attr:`forward_pitch_rate_with_step`, and its roll is held
        unless :attr:`roll_flywheel_with_step`."""
        config = self.hip_alone.applied_to(self) if holds_with_hip_alone(strategies) else self
        hip_with_step = strategies is not None and strategies.hip and strategies.step
        if hip_with_step and math.isfinite(self.forward_pitch_rate_with_step):
            limits = replace(config.nmpc.limits, forward_pitch_rate_max=self.forward_pitch_rate_with_step)
            config = replace(config, nmpc=config.nmpc.with_(limits=limits))
        if hip_with_step and not self.roll_flywheel_with_step:
            config = replace(config, nmpc=config.nmpc.with_(roll_flywheel=False))
        if config.wbc.weights.angular_momentum_tracking == 0.0:
            return config
        if config.tracks_momentum(strategies):
            return replace(config, bridge=replace(config.bridge, momentum_only_with_slack=True))
        weights = replace(config.wbc.weights, angular_momentum_tracking=0.0)
        return replace(config, wbc=replace(config.wbc, weights=weights))

    def with_solvers(self, nmpc: str | None = None, whole_body: str | None = None) -> "ClosedLoopConfig":
        """A copy whose NMPC solves its QPs with ``nmpc`` (``NmpcLoopConfig.solver``) and whose whole-body QP is
        solved by ``whole_body`` (``SolverConfig.backend``); None keeps the back-end of this configuration.

        Raises:
            ConfigError: an unknown back-end, named.
        """
        config = self
        if nmpc is not None:
            if nmpc not in QP_SOLVER_NAMES:
                raise ConfigError(f"unknown NMPC QP solver {nmpc!r}; choose one of {', '.join(QP_SOLVER_NAMES)}")
            config = replace(config, bridge=replace(config.bridge, solver=nmpc))
        if whole_body is not None:
            if whole_body not in WBC_QP_BACKENDS:
                raise ConfigError(f"unknown whole-body QP solver {whole_body!r}; choose one of "
                                  f"{', '.join(WBC_QP_BACKENDS)}")
            config = replace(config, wbc=replace(config.wbc, solver=replace(config.wbc.solver, backend=whole_body)))
        return config

    def with_weights(self, preset: str) -> "ClosedLoopConfig":
        """A copy whose NMPC uses the named weights (``planner.WEIGHT_PRESETS``)."""
        from planner import WEIGHT_PRESETS

        if preset not in WEIGHT_PRESETS:
            raise ConfigError(f"unknown weights preset {preset!r}; choose one of {', '.join(WEIGHT_PRESETS)}")
        return replace(self, nmpc=self.nmpc.with_(weights=WEIGHT_PRESETS[preset]))


def _stairs() -> ClosedLoopConfig:
    return ClosedLoopConfig(wbc=replace(_closed_loop_wbc(), weights=replace(CLOSED_LOOP_TASK_WEIGHTS,
                                                                            leg_posture=STAIRS_LEG_POSTURE_WEIGHT)))


FOOT_TYPE_FIELDS = ("nmpc", "hip_alone", "forward_pitch_rate_with_step", "roll_flywheel_with_step")
"""The fields of a :class:`ClosedLoopConfig` that belong to its foot type: a run on the other foot type than its
scenario's takes these from that foot type's preset and keeps the scenario's others (its whole-body QP)."""

CLOSED_LOOP_PRESETS: dict[str, ClosedLoopConfig] = {
    "finite-feet": ClosedLoopConfig(),
    "point-feet": ClosedLoopConfig(nmpc=_point_feet_nmpc(), hip_alone=HipAlone(False, False, 0.0),
                                   roll_flywheel_with_step=True),
    "stairs": _stairs(),
}
"""Named closed-loop configurations: the production default, point feet, and the stairs' soft leg posture. Point
feet keep the paper's roll flywheel, with stepping too, and the reference's own flywheel state where the hip holds
alone (:class:`HipAlone` and ``roll_flywheel_with_step`` were measured on finite feet)."""
