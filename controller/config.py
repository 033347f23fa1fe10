"""Configuration of the whole-body controller (frozen dataclasses, SI units).

Every numeric constant used by the controller code paths lives here, with its unit
in the docstring of the field's dataclass.
"""

from __future__ import annotations

import math

from dataclasses import dataclass, field

from controller.robot_description import COMAN

GRAVITY: float = 9.81
"""Standard gravitational acceleration [m/s^2] (the controller itself uses the robot model's gravity)."""
BODY_ROTATION_MODES = ("pelvis", "torso")
"""Ways the whole-body QP realises the planner's body angles (see :class:`WbcConfig`)."""


@dataclass(frozen=True)
class PdGains:
    """Proportional-derivative gains of an acceleration-level task.

    Attributes:
        kp: stiffness [1/s^2].
        kd: damping [1/s].
    """

    kp: float
    kd: float

    def __post_init__(self) -> None:
        if self.kp < 0.0 or self.kd < 0.0:
            raise ValueError(f"gains must be non-negative, got kp={self.kp}, kd={self.kd}")


@dataclass(frozen=True)
class ArmSwingRatio:
    """How one shoulder joint follows the planner's body angles (``controller.tasks.ArmSwingTask``).

    Attributes:
        joint: the joint's name.
        pitch: joint angle per body pitch [rad/rad].
        roll_positive, roll_negative: joint angle per positive / negative body roll [rad/rad].
    """

    joint: str
    pitch: float = 0.0
    roll_positive: float = 0.0
    roll_negative: float = 0.0


@dataclass(frozen=True)
class TaskWeights:
    """Weights of the quadratic cost terms (dimensionless after normalisation).

    Each task's residual is expressed in its natural acceleration unit (m/s^2, rad/s^2) and
    weighted by these numbers; forces are normalised by the robot weight m*g before weighting.

    Attributes:
        com: CoM acceleration task [1/(m/s^2)^2].
        pelvis_orientation: pelvis roll/pitch/yaw acceleration task [1/(rad/s^2)^2].
        torso_orientation: torso (chest) orientation task [1/(rad/s^2)^2].
        swing_foot_position: swing-sole linear acceleration task [1/(m/s^2)^2].
        swing_foot_orientation: swing-sole angular acceleration task [1/(rad/s^2)^2].
        posture: joint-space posture task [1/(rad/s^2)^2].
        leg_posture: posture weight of the leg joints (hip, knee, ankle) [1/(rad/s^2)^2]; None: ``posture``.
            Lower it where the CoM height must follow a reference (see docs/tuning.md).
        angular_momentum: centroidal angular momentum damping [1/(N m)^2].
        angular_momentum_tracking: centroidal angular momentum task tracking the planned flywheel momentum and
            its rate (the hip strategy realised by the whole body, docs/tuning.md) [1/(N m)^2]; 0: no such task
            (the controller alone; the closed loop sets it, ``scenarios.config``).
        angular_momentum_axes: share of ``angular_momentum_tracking`` on the world x (roll), y (pitch) and z (yaw)
            rows of that task [-] (the closed loop tracks the pitch only, docs/tuning.md).
        arm_swing: shoulder joints following the body angles (``WbcConfig.arm_swing``) [1/(rad/s^2)^2].
        acceleration_regularisation: generalized acceleration regularisation [1/(rad/s^2)^2].
        force_regularisation: contact force regularisation at full load [1/(m g)^2] per component.
        leaving_foot_force: largest extra force penalty of an unloading foot (weight = base / load,
            capped at base + this) [1/(m g)^2].
    """

    com: float = 10.0
    pelvis_orientation: float = 3.0
    torso_orientation: float = 1.0
    swing_foot_position: float = 10.0
    swing_foot_orientation: float = 3.0
    posture: float = 0.05
    leg_posture: float | None = None
    angular_momentum: float = 0.01
    angular_momentum_tracking: float = 0.0
    angular_momentum_axes: tuple[float, float, float] = (1.0, 1.0, 1.0)
    arm_swing: float = 1.0
    acceleration_regularisation: float = 1.0e-4
    force_regularisation: float = 1.0e-3
    leaving_foot_force: float = 1.0

    def __post_init__(self) -> None:
        # a weight that is NaN or negative would switch a task off ("> 0") or invert it without a word
        for name, value in vars(self).items():
            values = value if isinstance(value, tuple) else (value,)
            if name == "angular_momentum_axes" and len(values) != 3:
                raise ValueError(f"TaskWeights.angular_momentum_axes must be three shares, got {value!r}")
            if value is not None and not all(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0
                                             for v in values):
                raise ValueError(f"TaskWeights.{name} must be finite and >= 0, got {value!r}")


@dataclass(frozen=True)
class TaskGains:
    """Feedback gains of the tasks (acceleration level).

    Attributes:
        com: CoM position/velocity feedback [1/s^2, 1/s].
        pelvis_orientation: pelvis orientation feedback.
        torso_orientation: torso orientation feedback.
        swing_foot_position: swing-sole position feedback.
        swing_foot_orientation: swing-sole orientation feedback.
        posture: joint posture feedback.
        angular_momentum_damping: centroidal angular momentum damping rate [1/s].
        angular_momentum_tracking: feedback rate of the angular momentum task on the planned momentum [1/s].
        arm_swing: shoulder joints' feedback on their body-angle targets.
        contact_damping: Baumgarte velocity damping of the stance-sole acceleration constraint [1/s].
    """

    com: PdGains = field(default_factory=lambda: PdGains(kp=100.0, kd=20.0))
    pelvis_orientation: PdGains = field(default_factory=lambda: PdGains(kp=200.0, kd=28.0))
    torso_orientation: PdGains = field(default_factory=lambda: PdGains(kp=100.0, kd=20.0))
    swing_foot_position: PdGains = field(default_factory=lambda: PdGains(kp=400.0, kd=40.0))
    swing_foot_orientation: PdGains = field(default_factory=lambda: PdGains(kp=200.0, kd=28.0))
    posture: PdGains = field(default_factory=lambda: PdGains(kp=50.0, kd=14.0))
    angular_momentum_damping: float = 10.0
    angular_momentum_tracking: float = 10.0
    arm_swing: PdGains = field(default_factory=lambda: PdGains(kp=100.0, kd=20.0))
    contact_damping: float = 20.0


@dataclass(frozen=True)
class ContactConfig:
    """Contact model of the QP.

    Attributes:
        friction_coefficient: Coulomb friction coefficient used in the QP (a conservative value
            below the simulated one) [-].
        max_normal_force_factor: upper bound of one foot's total normal force, in robot weights [-].
        min_normal_force: lower bound of each contact point's normal force when fully loaded [N].
        touchdown_force_threshold: measured normal force that declares an early touch-down [N].
        touchdown_min_swing_fraction: fraction of the swing after which an early touch-down is accepted [-].
        cop_margin: the corner forces act this far inside the sole edges, keeping the CoP inside [m].
        torsional_friction_radius: lever arm of the yaw-moment friction bound of a finite foot [m].
    """

    friction_coefficient: float = 0.6
    max_normal_force_factor: float = 2.0
    min_normal_force: float = 0.0
    touchdown_force_threshold: float = 30.0
    touchdown_min_swing_fraction: float = 0.6
    cop_margin: float = 0.01
    torsional_friction_radius: float = 0.05


WBC_QP_BACKENDS = ("daqp", "proxqp")
"""The whole-body QP's solvers (``SolverConfig.backend``)."""


@dataclass(frozen=True)
class SolverConfig:
    """The whole-body QP's solver and failure handling.

    Attributes:
        backend: ``daqp`` (DAQP's dual active set, what the closed loop runs: the same solutions as ProxQP's at
            0.7 of its time in the loop, docs/tuning.md) or ``proxqp`` (ProxQP dense).
        eps_abs: absolute primal tolerance (ProxQP: primal and dual) [-].
        eps_infeasibility: ProxQP's primal and dual infeasibility tolerances [-]. ProxQP's default (1e-4)
            declares feasible but tight QPs infeasible: at a touch-down the landing foot's force bound starts near
            zero (docs/tuning.md).
        max_iter: maximum solver iterations per tick (DAQP: active-set changes) [-].
        warm_start: start from the previous solution (DAQP: its dual solution, i.e. its active set) [-].
        fallback_torque_decay: factor applied to the previous torques on a QP failure (damped hold) [-].
        fallback_joint_damping: joint damping added to the held torques on a QP failure [N m s/rad].
    """

    backend: str = "daqp"
    eps_abs: float = 1.0e-5
    eps_infeasibility: float = 1.0e-10
    max_iter: int = 200
    warm_start: bool = True
    fallback_torque_decay: float = 0.98
    fallback_joint_damping: float = 1.0

    def __post_init__(self) -> None:
        if self.backend not in WBC_QP_BACKENDS:
            raise ValueError(f"SolverConfig.backend must be one of {', '.join(WBC_QP_BACKENDS)}, got {self.backend!r}")
        for name in ("eps_abs", "eps_infeasibility"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"SolverConfig.{name} must be a finite tolerance > 0, got {value!r}")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int) or self.max_iter < 1:
            raise ValueError(f"SolverConfig.max_iter must be an integer >= 1, got {self.max_iter!r}")
        if not isinstance(self.warm_start, bool):
            raise ValueError(f"SolverConfig.warm_start must be a bool, got {self.warm_start!r}")


@dataclass(frozen=True)
class WbcConfig:
    """Whole-body controller configuration.

    Attributes:
        dt: controller period [s] (1 kHz: one tick per MuJoCo step of 0.001 s).
        weights: cost weights.
        gains: task feedback gains.
        contact: contact model.
        solver: solver settings.
        torque_limit_margin: fraction of the model torque limit the QP may use [-].
        pelvis_frame: body frame name of the pelvis / floating base.
        torso_frame: body frame name of the chest (None: no torso task).
        body_rotation: which bodies realise the planner's body roll/pitch: ``torso`` (the torso rotates through
            the waist joints, the pelvis stays level; what the closed loop runs, see docs/tuning.md) or ``pelvis``
            (pelvis and torso rotate together about the hips).
        leg_joint_keywords: a joint whose name contains one of these is a leg joint (``weights.leg_posture``).
        arm_swing: shoulder joints that turn with the body angles, adding the arms to the flywheel (empty: the
            arms hold their posture; the closed loop derives them from the model, ``scenarios.config``).
    """

    dt: float = 0.001
    weights: TaskWeights = field(default_factory=TaskWeights)
    gains: TaskGains = field(default_factory=TaskGains)
    contact: ContactConfig = field(default_factory=ContactConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    torque_limit_margin: float = 0.95
    pelvis_frame: str = COMAN.pelvis
    torso_frame: str | None = COMAN.torso
    body_rotation: str = "torso"
    leg_joint_keywords: tuple[str, ...] = ("Hip", "Knee", "Ank")
    arm_swing: tuple[ArmSwingRatio, ...] = ()

    def __post_init__(self) -> None:
        if self.body_rotation not in BODY_ROTATION_MODES:
            raise ValueError(f"body_rotation must be one of {BODY_ROTATION_MODES}, got {self.body_rotation!r}")


@dataclass(frozen=True)
class SwingConfig:
    """Swing-foot trajectory parameters.

    Attributes:
        lift_height: apex height above the higher of lift-off and landing heights [m].
        landing_penetration: the landing target is placed this far below the ground so the sole
            reaches it just before the scheduled touch-down time [m].
        liftoff_weight_factor: swing-task weight multiplier right at lift-off, blending the hard
            stance constraint into the soft swing task (no torque jump) [-].
        liftoff_blend_duration: time over which the multiplier decays to 1 (smoothstep) [s].
        retarget_lock_time: landing-point changes arriving later than this before touch-down are ignored [s].
    """

    lift_height: float = 0.05
    landing_penetration: float = 0.002
    liftoff_weight_factor: float = 100.0
    liftoff_blend_duration: float = 0.05
    retarget_lock_time: float = 0.05

    def __post_init__(self) -> None:
        if not self.liftoff_weight_factor > 0.0:  # the blend is factor ** (1 - s): a positive weight scale
            raise ValueError(f"liftoff_weight_factor must be > 0, got {self.liftoff_weight_factor}")
        if not self.liftoff_blend_duration > 0.0:
            raise ValueError(f"liftoff_blend_duration must be > 0, got {self.liftoff_blend_duration} s")


@dataclass(frozen=True)
class GaitConfig:
    """Timing and geometry of the built-in DCM/LIP stepping reference.

    Attributes:
        step_period: duration of one step (single + double support) [s].
        double_support_fraction: fraction of the step spent in double support [-].
        step_length: forward displacement per step [m].
        n_steps: number of steps [-].
        initial_standing: double-support time before the first lift-off [s].
        final_standing: double-support time after the last touch-down [s].
        footstep_adjustment_gain: gain on the predicted end-of-step DCM error [-].
        max_footstep_adjustment: bound on the footstep correction per axis [m].
        footstep_adjustment_deadband: predicted touch-down DCM error ignored by the adjustment [m].
        min_step_width: smallest lateral distance of a landing point to the stance sole (no leg crossing) [m].
        footstep_lock_time: the landing point is frozen this long before the touch-down [s].
        footstep_adjustment_time_constant: first-order filter of the adjustment entering the plan, so
            the reference DCM / CoM velocity do not jump [s].
        relative_footstep_adjustment: landing points relative to the measured stance sole (True)
            or to the nominal footstep plan (False) [-].
        dcm_feedback_gain: point feet: VRP = r_ref + gain * (xi_meas - xi_ref) in double support [-].
        lateral_vrp_offset: VRP shift from the sole centre towards the body midline [m].
    """

    step_period: float = 0.8
    double_support_fraction: float = 0.2
    step_length: float = 0.0
    n_steps: int = 20
    initial_standing: float = 0.6
    final_standing: float = 1.0
    footstep_adjustment_gain: float = 1.0
    max_footstep_adjustment: float = 0.05
    footstep_adjustment_deadband: float = 0.02
    footstep_adjustment_time_constant: float = 0.05
    footstep_lock_time: float = 0.1
    min_step_width: float = 0.1
    dcm_feedback_gain: float = 3.0
    relative_footstep_adjustment: bool = False
    lateral_vrp_offset: float = 0.0
