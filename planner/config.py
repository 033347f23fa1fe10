"""Configuration of the NMPC planner (frozen dataclasses, SI units).

The weight presets reproduce Table II of the paper (left column: IPF with finite-sized feet,
right column: IPF with point feet); ``DYNAMIC_FINITE_FEET`` and ``DYNAMIC_POINT_FEET`` are the columns
re-weighted for the whole-body simulation, where the CoP cannot leave the sole (or the point foot).
Physical limits follow the authors' implementation notes (not part of this repository) where the paper is
silent. The measurements behind the dynamic presets are in docs/tuning.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Sequence

__all__ = [
    "CHANNELS",
    "STRATEGY_NAMES",
    "NmpcWeights",
    "NmpcLimits",
    "Strategies",
    "StepTimingConfig",
    "QpSettings",
    "NmpcConfig",
    "TABLE_II_FINITE_FEET",
    "TABLE_II_POINT_FEET",
    "DYNAMIC_FINITE_FEET",
    "DYNAMIC_POINT_FEET",
    "WEIGHT_PRESETS",
    "COMAN_MASS_KG",
    "COMAN_COM_HEIGHT_M",
    "COMAN_FLYWHEEL_RADIUS_M",
    "STANDARD_GRAVITY",
]

#: Motion channels of eq. (2)-(4), in the order of the decision vector (5).
CHANNELS: tuple[str, ...] = ("cx", "cy", "cz", "theta_roll", "theta_pitch")
#: Termination rules of the SQP loop (see NmpcConfig.sqp_termination).
SQP_TERMINATIONS: tuple[str, ...] = ("min_block", "max_block", "fixed_count")
#: Names accepted by :meth:`Strategies.from_names`.
STRATEGY_NAMES: tuple[str, ...] = ("ankle", "hip", "step", "height", "timing")

#: Standard gravity [m/s^2].
STANDARD_GRAVITY = 9.81
#: COMAN total mass [kg] (paper: 31 kg; COMAN parameter table: 30.86 kg for the walking model).
COMAN_MASS_KG = 30.86
#: COMAN nominal CoM height above the sole h_c [m] (authors' implementation notes: z_c about 0.46-0.47 m).
COMAN_COM_HEIGHT_M = 0.47
#: Flywheel radius of gyration r [m]; the flywheel inertia is I = m r^2 (authors' implementation notes).
COMAN_FLYWHEEL_RADIUS_M = 0.1


def _check_finite(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")


def _check_positive(name: str, value: float) -> None:
    _check_finite(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")


def _check_non_negative(name: str, value: float) -> None:
    _check_finite(name, value)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")


def _check_range(name: str, bounds: Sequence[float]) -> None:
    if len(bounds) != 2:
        raise ValueError(f"{name} must be a (min, max) pair, got {bounds!r}")
    lo, hi = float(bounds[0]), float(bounds[1])
    _check_finite(f"{name}[0]", lo)
    _check_finite(f"{name}[1]", hi)
    if lo > hi:
        raise ValueError(f"{name}: min {lo!r} > max {hi!r}")


@dataclass(frozen=True)
class NmpcWeights:
    """Weights of the cost (4), paper naming (Table II).

    Every tuple is ordered like :data:`CHANNELS` (cx, cy, cz, theta_roll, theta_pitch).

    Attributes:
        alpha: position tracking weights alpha_x [cost / m^2] or [cost / rad^2].
        beta: velocity regularisation weights beta_x [cost / (m/s)^2] or [cost / (rad/s)^2].
        gamma: acceleration regularisation weights gamma_x [cost / (m/s^2)^2] or [cost / (rad/s^2)^2].
        delta: footstep tracking weights (delta_dx, delta_dy, delta_dz) [cost / m^2]. delta_dz is not in
            Table II: d_z is held at the terrain height by an equality; its weight only keeps the Hessian
            positive definite (required by Goldfarb-Idnani).
        slack: CoP relaxation weight lambda_xi [cost / m^2] (one value for the four slacks).
        consistency: plan-consistency weights kappa_x on each channel's accelerations' departure from the previous
            plan's, shifted to this update (the warm start) [cost / (m/s^2)^2] or [cost / (rad/s^2)^2]. Not in
            the paper's cost (4): zero, the default, leaves the term out.
    """

    alpha: tuple[float, float, float, float, float]
    beta: tuple[float, float, float, float, float]
    gamma: tuple[float, float, float, float, float]
    delta: tuple[float, float, float]
    slack: float
    consistency: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name, values, size in (
            ("alpha", self.alpha, 5),
            ("beta", self.beta, 5),
            ("gamma", self.gamma, 5),
            ("delta", self.delta, 3),
            ("consistency", self.consistency, 5),
        ):
            if len(values) != size:
                raise ValueError(f"NmpcWeights.{name} needs {size} entries, got {len(values)}")
            for i, v in enumerate(values):
                _check_non_negative(f"NmpcWeights.{name}[{i}]", float(v))
        for i, v in enumerate(self.gamma):
            # The acceleration weights make the Hessian positive definite (quadprog needs it).
            _check_positive(f"NmpcWeights.gamma[{i}]", float(v))
        for i, v in enumerate(self.delta):
            _check_positive(f"NmpcWeights.delta[{i}]", float(v))
        _check_positive("NmpcWeights.slack", float(self.slack))


#: Table II, left column (IPF with finite-sized feet).
TABLE_II_FINITE_FEET = NmpcWeights(
    alpha=(1e4, 5e3, 2e7, 8e3, 2e4),
    beta=(100.0, 100.0, 100.0, 100.0, 100.0),
    gamma=(10.0, 10.0, 50.0, 10.0, 10.0),
    delta=(5e7, 1e7, 1e7),
    slack=5e8,
)

#: Table II, right column (IPF with point feet).
TABLE_II_POINT_FEET = NmpcWeights(
    alpha=(1e7, 5e5, 1e9, 5e8, 5e8),
    beta=(10.0, 10.0, 10.0, 10.0, 10.0),
    gamma=(100.0, 100.0, 100.0, 100.0, 100.0),
    delta=(5e8, 1e9, 1e9),
    slack=1e7,
)

#: Finite feet in the whole-body (MuJoCo) simulation: Table II's left column with the CoP slack 10x dearer and the
#: footsteps cheaper, so a push is answered by a step before the plan puts the CoP off the sole (docs/tuning.md).
DYNAMIC_FINITE_FEET = replace(TABLE_II_FINITE_FEET, delta=(5e6, 5e6, 1e7), slack=5e9)

#: Point feet in the whole-body (MuJoCo) simulation: Table II's right column with the CoP slack much dearer than a
#: footstep adjustment, because the robot cannot realise a CoP off the point foot (docs/tuning.md).
DYNAMIC_POINT_FEET = replace(TABLE_II_POINT_FEET, delta=(3e6, 3e6, 1e9), slack=1e10)

#: The weight presets by name (the CLI's ``[weights] preset``): Table II's columns and their dynamic versions.
WEIGHT_PRESETS: dict[str, NmpcWeights] = {
    "finite-feet": TABLE_II_FINITE_FEET,
    "point-feet": TABLE_II_POINT_FEET,
    "finite-feet-dynamic": DYNAMIC_FINITE_FEET,
    "point-feet-dynamic": DYNAMIC_POINT_FEET,
}


@dataclass(frozen=True)
class NmpcLimits:
    """Physical limits ("other physical limitations", Section III-D-3).

    The numbers come from the authors' implementation notes where the paper gives none.

    Attributes:
        step_x_range: forward distance of a footstep from the previous foot (next step minus current support,
            second minus next, ...) [m]. Also s_x^min, s_x^max of the DCM offset bounds (11).
        step_width_range: lateral distance between consecutive feet (always positive, the side follows the
            support foot) [m]. Also the lateral step-width limits of the lateral DCM offset bounds.
        step_rate_x: change of the next footstep x between consecutive updates, per second [m/s]
            (multiplied by dt; not applied at the support-switch instant).
        step_rate_y: same for y [m/s].
        com_height_band: half width of the CoM height band about terrain + h_c [m].
        roll_range: body roll bounds while standing on the LEFT foot [rad]; mirrored on the right foot.
        pitch_range: body pitch bounds [rad].
        roll_torque_range: flywheel roll torque bounds on the LEFT foot [N m]; mirrored on the right foot.
            Enforced as angular-acceleration bounds torque / I_x.
        pitch_torque_range: flywheel pitch torque bounds [N m], enforced as torque / I_y.
        forward_pitch_rate_max: largest body pitch rate leaning forward (the upper body turning towards +x) at every
            sample [rad/s]; inf: none (the paper's). Backward rates are not bounded.
        min_vertical_acc_margin: c_z_dd >= -g + margin [m/s^2] keeps g + c_z_dd (the normal force / m)
            strictly positive so the CoP (1) stays defined (the authors' code used margin 0).
    """

    step_x_range: tuple[float, float] = (-0.2, 0.3)
    step_width_range: tuple[float, float] = (0.11, 0.345)
    step_rate_x: tuple[float, float] = (-2.0, 3.0)
    step_rate_y: tuple[float, float] = (-2.0, 2.0)
    com_height_band: float = 0.1
    roll_range: tuple[float, float] = (math.radians(-5.0), math.radians(10.0))
    pitch_range: tuple[float, float] = (math.radians(-10.0), math.radians(10.0))
    roll_torque_range: tuple[float, float] = (-60.0, 80.0)
    pitch_torque_range: tuple[float, float] = (-80.0, 80.0)
    forward_pitch_rate_max: float = math.inf
    min_vertical_acc_margin: float = 1.0

    def __post_init__(self) -> None:
        for name in (
            "step_x_range",
            "step_width_range",
            "step_rate_x",
            "step_rate_y",
            "roll_range",
            "pitch_range",
            "roll_torque_range",
            "pitch_torque_range",
        ):
            _check_range(f"NmpcLimits.{name}", getattr(self, name))
        if self.step_width_range[0] < 0.0:
            raise ValueError(f"NmpcLimits.step_width_range min must be >= 0, got {self.step_width_range[0]!r}")
        _check_positive("NmpcLimits.com_height_band", self.com_height_band)
        if not (self.forward_pitch_rate_max > 0.0):  # inf allowed, NaN refused
            raise ValueError(f"NmpcLimits.forward_pitch_rate_max must be > 0 (inf: none), "
                             f"got {self.forward_pitch_rate_max!r}")
        _check_non_negative("NmpcLimits.min_vertical_acc_margin", self.min_vertical_acc_margin)


@dataclass(frozen=True)
class Strategies:
    """The balance strategies: the paper's four, which can be switched off one by one, and step timing, which is
    off unless asked for (at least one stays on).

    Attributes:
        ankle: CoP modulation inside the foot (off: point foot, zero CoP region).
        hip: upper-body rotation (off: body angles held at zero).
        step: footstep adjustment (off: footsteps equal to the reference).
        height: CoM height variation within its band (off: CoM height held at the reference (6)).
        timing: step-duration adaptation, the paper's "next focus" (off: fixed step timing, the paper's mode);
            see :class:`StepTimingConfig` and :mod:`planner.step_timing`.

    Raises:
        ValueError: every strategy off (the NMPC would have nothing to balance with).
    """

    ankle: bool = True
    hip: bool = True
    step: bool = True
    height: bool = True
    timing: bool = False

    def __post_init__(self) -> None:
        if not any(getattr(self, name) for name in STRATEGY_NAMES):
            raise ValueError(f"no balance strategy enabled: switch on at least one of {', '.join(STRATEGY_NAMES)}")

    @classmethod
    def from_names(cls, names: str | Sequence[str]) -> "Strategies":
        """Strategies enabled by a comma list, e.g. ``"ankle,step"``; the others are off.

        Raises:
            ValueError: an unknown strategy name (named in the message), or an empty list.
        """
        if isinstance(names, str):
            items = [s.strip() for s in names.split(",") if s.strip()]
        else:
            items = [str(s).strip() for s in names]
        unknown = [s for s in items if s not in STRATEGY_NAMES]
        if unknown:
            raise ValueError(f"unknown strategy name(s) {unknown!r}; known: {', '.join(STRATEGY_NAMES)}")
        if not items:
            raise ValueError(f"empty strategy list {names!r}: name at least one of {', '.join(STRATEGY_NAMES)}")
        return cls(**{name: name in items for name in STRATEGY_NAMES})

    def names(self) -> tuple[str, ...]:
        """Names of the enabled strategies."""
        return tuple(n for n in STRATEGY_NAMES if getattr(self, n))

    @property
    def label(self) -> str:
        """The enabled strategies as a comma list, e.g. ``"ankle,hip,step,height"``."""
        return ",".join(self.names())


QP_SOLVER_NAMES = ("proxqp", "quadprog", "daqp")
"""The QP back-ends of the SQP by name (``planner.qp_solvers.QP_SOLVERS`` has a class for each)."""


@dataclass(frozen=True)
class QpSettings:
    """Settings of the QP sub-problem solvers.

    Attributes:
        eps_abs: ProxQP absolute accuracy on the scaled problem (cost divided by its largest Hessian diagonal,
            inequality rows by their infinity norms) [-].
        max_iter: ProxQP iteration cap [-].
        compute_preconditioner: ProxQP equilibration at init (off: init + solve faster, docs/tuning.md).
        feasibility_tolerance: a returned QP solution is accepted only if it violates no (scaled) constraint
            row by more than this [-]; otherwise the QP counts as failed.
        proxqp_mu_in: initial inequality penalty mu_in of ProxQP (None: ProxQP's default 1e-1).
        proxqp_dual_warm_start: start each ProxQP solve from Delta X = 0 and the multipliers of the previous
            solve (the active set changes little between SQP iterations and 10 Hz updates; docs/tuning.md).
        proxqp_eps_infeasibility: ProxQP eps_primal_inf / eps_dual_inf. The default 1e-4 declared feasible
            pushed QPs (solved by quadprog) primal infeasible.
        backup_solver: QP back-end ('quadprog', 'proxqp', 'daqp' or None) tried once when the primary one fails,
            before the planner falls back to the shifted previous plan (ProxQP calls a few feasible QPs infeasible).
        daqp_primal_tol: DAQP's primal feasibility tolerance on the rows as given [-].
        daqp_iter_limit: DAQP's active-set iteration cap [-].
    """

    eps_abs: float = 1e-9
    max_iter: int = 200
    compute_preconditioner: bool = False
    feasibility_tolerance: float = 1e-6
    proxqp_mu_in: float | None = 1e-3
    proxqp_dual_warm_start: bool = True
    proxqp_eps_infeasibility: float = 1e-8
    backup_solver: str | None = "quadprog"
    daqp_primal_tol: float = 1e-9
    daqp_iter_limit: int = 1000

    def __post_init__(self) -> None:
        _check_positive("QpSettings.eps_abs", self.eps_abs)
        _check_positive("QpSettings.daqp_primal_tol", self.daqp_primal_tol)
        if isinstance(self.daqp_iter_limit, bool) or not isinstance(self.daqp_iter_limit, int) \
                or self.daqp_iter_limit < 1:
            raise ValueError(f"QpSettings.daqp_iter_limit must be an integer >= 1, got {self.daqp_iter_limit!r}")
        _check_positive("QpSettings.proxqp_eps_infeasibility", self.proxqp_eps_infeasibility)
        if self.backup_solver is not None and self.backup_solver not in QP_SOLVER_NAMES:
            raise ValueError(f"QpSettings.backup_solver must be None or one of {', '.join(QP_SOLVER_NAMES)}, "
                             f"got {self.backup_solver!r}")
        if self.proxqp_mu_in is not None:
            _check_positive("QpSettings.proxqp_mu_in", self.proxqp_mu_in)
        if self.max_iter < 1:
            raise ValueError(f"QpSettings.max_iter must be >= 1, got {self.max_iter!r}")
        _check_positive("QpSettings.feasibility_tolerance", self.feasibility_tolerance)


@dataclass(frozen=True)
class StepTimingConfig:
    """The step-duration adaptation (the ``timing`` strategy): bounds, candidates, trigger and cost.

    Attributes:
        min_swing_s: shortest single support (swing) the swing leg can do [s].
        max_swing_s: longest single support [s].
        min_time_to_touchdown_s: a touch-down is moved only when both its old and its new time are at least this
            far ahead [s] (the swing trajectory ignores later changes).
        touchdown_grid_s: spacing of the candidate touch-down times of the current step [s].
        next_step_scales: candidate durations of the next step, as multiples of the nominal period T [-] (1.0 is
            always a candidate).
        trigger_dcm_error_m: the search runs when the measured DCM is this far from where the previous plan put
            it, for the rest of a step whose timing it changed, and for ``steps_searched_after_change`` steps
            after it [m].
        steps_searched_after_change: number of steps after the last one whose timing the search changed that are
            searched at every update too [-] (0: only that step).
        timing_cost: cost of moving the touch-down, and of changing the next step's duration, from nominal
            [cost / s^2] (the cost (4) is in the same units as the footstep and slack terms).
        slack_tolerance_m: a candidate whose plan puts the CoP more than this beyond its region (CoP slack) is
            ranked after every candidate that does not, by its slack [m]: the robot cannot realise such a CoP. The
            search also runs when the plan with the current timing needs more than this.
    """

    min_swing_s: float = 0.2
    max_swing_s: float = 0.84
    min_time_to_touchdown_s: float = 0.1
    touchdown_grid_s: float = 0.05
    next_step_scales: tuple[float, ...] = (0.5, 0.75)
    trigger_dcm_error_m: float = 0.015
    steps_searched_after_change: int = 1
    timing_cost: float = 1e4
    slack_tolerance_m: float = 0.002

    def __post_init__(self) -> None:
        for name in ("min_swing_s", "max_swing_s", "min_time_to_touchdown_s", "touchdown_grid_s",
                     "trigger_dcm_error_m"):
            _check_positive(f"StepTimingConfig.{name}", getattr(self, name))
        _check_non_negative("StepTimingConfig.timing_cost", self.timing_cost)
        _check_non_negative("StepTimingConfig.slack_tolerance_m", self.slack_tolerance_m)
        steps = self.steps_searched_after_change
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError("StepTimingConfig.steps_searched_after_change must be an integer >= 0, "
                             f"got {self.steps_searched_after_change!r}")
        if self.min_swing_s > self.max_swing_s:
            raise ValueError(f"StepTimingConfig: min_swing_s {self.min_swing_s!r} > max_swing_s {self.max_swing_s!r}")
        for scale in self.next_step_scales:
            _check_positive("StepTimingConfig.next_step_scales", scale)


@dataclass(frozen=True)
class NmpcConfig:
    """NMPC configuration (Sections II-III of the paper).

    Attributes:
        dt: sampling time Delta t of (2) [s].
        horizon_steps: N_h, number of samples of the prediction horizon [-].
        num_future_steps: N_f, number of future footsteps in the decision vector [-].
        sqp_max_iterations: N_s of the termination rule (12) [-].
        sqp_epsilon: epsilon of the termination rule (12) [m/s^2, rad/s^2 or m, per block].
        sqp_termination: 'min_block' = eq. (12) as in the paper (min over the channel blocks of max |Delta X|:
            the SQP stops as soon as ONE block has settled); 'max_block' = the stricter max over the blocks
            (every block settled), for converged solutions in tests and analyses; 'fixed_count' = exactly
            N_s iterations whatever (12) reads (reported as 'min_block'), as Table I's timings are taken.
        weights: cost weights (4), Table II presets.
        limits: physical limits.
        strategies: enabled balance strategies.
        hard_cop: True = hard CoP constraints (slacks fixed to zero), for comparison.
        mass: robot mass m [kg].
        inertia_x: flywheel moment of inertia I_x about the x axis (roll) [kg m^2].
        inertia_y: flywheel moment of inertia I_y about the y axis (pitch) [kg m^2].
        com_height: nominal pendulum height h_c (CoM above the sole) [m]; the gait may schedule it over time.
        cop_x_bounds: CoP region (p_x^min, p_x^max) about the support centre of the sole [m].
        cop_y_bounds: CoP region (p_y^min, p_y^max) about the support centre [m].
        cop_margin: safety margin that shrinks the CoP region on every side [m].
        gravity: gravitational acceleration g [m/s^2].
        qp: QP solver settings.
        held_channel_frequency: natural frequency (rad/s, critically damped) with which a switched-off channel
            (CoM height with the height strategy off, body angles with the hip strategy off) returns to its
            reference; the channel is then not optimised.
        step_timing: the step-duration adaptation, used when ``strategies.timing`` is on.
        roll_flywheel: with the hip strategy on, the body roll is a flywheel as the pitch is (True, the paper's),
            or held like both angles with the hip off (False: the hip strategy turns the upper body in pitch only).
        double_support_handover: the CoP moves to a new foot over the double support at the start of its step,
            following the whole-body controller's load ramp (True), or at once at the step's start (False, the
            paper's model).
    """

    dt: float = 0.1
    horizon_steps: int = 10
    num_future_steps: int = 2
    sqp_max_iterations: int = 3
    sqp_epsilon: float = 1e-8
    sqp_termination: str = "min_block"
    weights: NmpcWeights = TABLE_II_FINITE_FEET
    limits: NmpcLimits = field(default_factory=NmpcLimits)
    strategies: Strategies = field(default_factory=Strategies)
    hard_cop: bool = False
    mass: float = COMAN_MASS_KG
    inertia_x: float = COMAN_MASS_KG * COMAN_FLYWHEEL_RADIUS_M**2
    inertia_y: float = COMAN_MASS_KG * COMAN_FLYWHEEL_RADIUS_M**2
    com_height: float = COMAN_COM_HEIGHT_M
    cop_x_bounds: tuple[float, float] = (-0.10, 0.10)
    cop_y_bounds: tuple[float, float] = (-0.05, 0.05)
    cop_margin: float = 0.0
    gravity: float = STANDARD_GRAVITY
    qp: QpSettings = field(default_factory=QpSettings)
    held_channel_frequency: float = 4.0
    step_timing: StepTimingConfig = field(default_factory=StepTimingConfig)
    double_support_handover: bool = False
    roll_flywheel: bool = True

    def __post_init__(self) -> None:
        _check_positive("dt", self.dt)
        if not isinstance(self.roll_flywheel, bool):
            raise ValueError(f"NmpcConfig.roll_flywheel must be a bool, got {self.roll_flywheel!r}")
        if int(self.horizon_steps) != self.horizon_steps or self.horizon_steps < 1:
            raise ValueError(f"horizon_steps (Nh) must be an integer >= 1, got {self.horizon_steps!r}")
        if int(self.num_future_steps) != self.num_future_steps or self.num_future_steps < 1:
            raise ValueError(f"num_future_steps (Nf) must be an integer >= 1, got {self.num_future_steps!r}")
        if int(self.sqp_max_iterations) != self.sqp_max_iterations or self.sqp_max_iterations < 1:
            raise ValueError(f"sqp_max_iterations (N_s) must be an integer >= 1, got {self.sqp_max_iterations!r}")
        _check_non_negative("sqp_epsilon", self.sqp_epsilon)
        if self.sqp_termination not in SQP_TERMINATIONS:
            raise ValueError(
                f"sqp_termination must be one of {SQP_TERMINATIONS!r}, got {self.sqp_termination!r}"
            )
        _check_positive("mass", self.mass)
        _check_positive("inertia_x", self.inertia_x)
        _check_positive("inertia_y", self.inertia_y)
        _check_positive("com_height", self.com_height)
        _check_positive("gravity", self.gravity)
        _check_positive("held_channel_frequency", self.held_channel_frequency)
        _check_range("cop_x_bounds", self.cop_x_bounds)
        _check_range("cop_y_bounds", self.cop_y_bounds)
        _check_non_negative("cop_margin", self.cop_margin)
        for name in ("cop_x_bounds", "cop_y_bounds"):
            lo, hi = getattr(self, name)
            if lo > 0.0 or hi < 0.0:
                raise ValueError(f"{name} {(lo, hi)!r} must contain the support centre 0")
            if lo + self.cop_margin > hi - self.cop_margin:
                raise ValueError(
                    f"cop_margin {self.cop_margin!r} leaves an empty CoP region for {name} {(lo, hi)!r}"
                )

    @property
    def num_variables(self) -> int:
        """Size of the decision vector (5): 5 N_h + 3 N_f + 4."""
        return 5 * self.horizon_steps + 3 * self.num_future_steps + 4

    @property
    def effective_cop_bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((p_x^min, p_x^max), (p_y^min, p_y^max)) after the margin; zero region with the ankle strategy off."""
        if not self.strategies.ankle:
            return (0.0, 0.0), (0.0, 0.0)
        m = self.cop_margin
        return (
            (self.cop_x_bounds[0] + m, self.cop_x_bounds[1] - m),
            (self.cop_y_bounds[0] + m, self.cop_y_bounds[1] - m),
        )

    def with_(self, **changes: object) -> "NmpcConfig":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    @classmethod
    def finite_feet(cls, **changes: object) -> "NmpcConfig":
        """COMAN with finite-sized feet (0.20 x 0.10 m sole) and the Table II left-column weights."""
        return cls(weights=TABLE_II_FINITE_FEET, **changes)  # type: ignore[arg-type]

    @classmethod
    def point_feet(cls, **changes: object) -> "NmpcConfig":
        """COMAN with point feet (zero CoP region) and the Table II right-column weights."""
        strategies = changes.pop("strategies", Strategies(ankle=False))
        return cls(
            weights=TABLE_II_POINT_FEET,
            strategies=strategies,  # type: ignore[arg-type]
            cop_x_bounds=(0.0, 0.0),
            cop_y_bounds=(0.0, 0.0),
            **changes,  # type: ignore[arg-type]
        )
