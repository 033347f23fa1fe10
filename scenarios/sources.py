"""The reference sources of the scenarios: the NMPC (through its bridge), the LIP/DCM stepping baseline and the
standing references, each built from the robot's initial state."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from controller.config import GaitConfig, WbcConfig
from controller.lip_reference import LipSteppingReference
from controller.standing_reference import StandingReference, SwayConfig
from planner import GaitSchedule, NmpcConfig, Strategies
from scenarios.config import ClosedLoopConfig
from scenarios.nmpc_reference import NmpcReference
from scenarios.registry import StandingScenario, SteppingScenario
from scenarios.step_geometry import LateralStepLimits

LIP_POINT_FEET_GAIT = GaitConfig(step_period=0.4, double_support_fraction=0.2, initial_standing=0.3,
                                 final_standing=0.0, footstep_adjustment_gain=1.0, max_footstep_adjustment=0.15,
                                 footstep_adjustment_deadband=0.0, relative_footstep_adjustment=True,
                                 footstep_lock_time=0.05, footstep_adjustment_time_constant=0.01)
"""The LIP baseline on point feet, which cannot stand still: short initial standing, 0.4 s steps, capture-point
footstep feedback relative to the measured stance foot, no dead-band, a short footstep lock and filter."""


@dataclass(frozen=True)
class InitialState:
    """The robot at the start of a run, as the reference sources need it.

    Attributes:
        com: CoM position (3,) [m].
        soles: (2, 3) left and right sole positions [m].
        mass_kg: the robot's mass [kg].
        gravity: gravitational acceleration [m/s^2].
        dt: controller period [s].
    """

    com: np.ndarray
    soles: np.ndarray
    mass_kg: float
    gravity: float
    dt: float

    @property
    def ground_height(self) -> float:
        """Mean height of the soles [m]."""
        return float(np.mean(self.soles[:, 2]))


def timing_model(nmpc: NmpcConfig, wbc: WbcConfig, lateral: LateralStepLimits) -> NmpcConfig:
    """The NMPC of the step-timing strategy. Ranking candidate timings needs a plan the robot can follow, so this
    NMPC also models the double-support hand-over of the CoP (the whole-body QP's load ramp), keeps the CoP the
    whole-body QP's margin inside the sole, and takes its lateral step limits from the model's geometry
    (docs/tuning.md has the measurements; the paper's fixed-timing mode keeps the paper's model)."""
    (x_low, x_high), _ = nmpc.cop_x_bounds, nmpc.cop_y_bounds
    margin = min(wbc.contact.cop_margin, 0.5 * (x_high - x_low), 0.5 * (nmpc.cop_y_bounds[1] - nmpc.cop_y_bounds[0]))
    limits = replace(nmpc.limits, step_width_range=(lateral.min_width_m, lateral.max_width_m))
    return nmpc.with_(double_support_handover=True, cop_margin=margin, limits=limits)


def nmpc_source(spec: SteppingScenario, config: ClosedLoopConfig, strategies: Strategies, num_steps: int,
                initial: InitialState, lateral: LateralStepLimits | None = None) -> NmpcReference:
    """The NMPC of the closed loop for ``spec``: gait from the scenario and the robot's stance, h_c from its CoM;
    with the timing strategy, :func:`timing_model` with the ``lateral`` step limits of the model."""
    ground = initial.ground_height
    com_height = float(initial.com[2] - ground)
    knots = tuple((t, com_height + offset) for t, offset in spec.com_height_offsets) or None
    gait = GaitSchedule(
        step_period=spec.step_period,
        double_support_fraction=config.double_support_fraction,
        step_length=spec.step_length,
        step_length_pattern=spec.step_length_pattern,
        step_width=float(initial.soles[0, 1] - initial.soles[1, 1]),
        first_support_foot="left",
        terrain_heights=tuple(ground + height for height in
                              spec.foothold_heights(float(np.mean(initial.soles[:, 0])), num_steps)),
        com_height_schedule=knots,
        start_time=config.stepping_start_time_s,
    )
    nmpc = config.nmpc.with_(com_height=com_height, mass=initial.mass_kg, strategies=strategies,
                             gravity=initial.gravity)
    if strategies.timing:
        if lateral is None:
            raise ValueError("the timing strategy needs the model's lateral step limits")
        nmpc = timing_model(nmpc, config.wbc, lateral)
    nmpc = nmpc.with_(num_future_steps=max(nmpc.num_future_steps, _future_steps_needed(nmpc, spec.step_period)))
    return NmpcReference(nmpc, gait, initial.soles, num_steps, contact=config.wbc.contact, loop=config.bridge)


def _future_steps_needed(nmpc: NmpcConfig, period: float) -> int:
    """Footsteps that every step inside the horizon needs: the paper's N_f = 2 covers T = 0.8 s; with step timing
    the current step may end within ``min_time_to_touchdown_s`` and the next one may be shortened."""
    horizon = nmpc.horizon_steps * nmpc.dt
    needed = math.ceil(horizon / period - 1e-9)
    if nmpc.strategies.timing:
        timing = nmpc.step_timing
        shortest_next = min([period] + [scale * period for scale in timing.next_step_scales])
        rest = max(0.0, horizon - timing.min_time_to_touchdown_s - shortest_next)
        needed = max(needed, 1 + math.ceil(rest / period - 1e-9))
    return needed


def lip_source(spec: SteppingScenario, duration_s: float, num_steps: int, wbc: WbcConfig,
               initial: InitialState) -> LipSteppingReference:
    """The LIP/DCM stepping baseline for ``spec``; on point feet it steps until the end of the run."""
    if spec.feet == "finite":
        gait = GaitConfig(step_period=spec.step_period, step_length=spec.step_length, n_steps=num_steps)
    else:
        gait = replace(LIP_POINT_FEET_GAIT, step_length=spec.step_length,
                       n_steps=math.ceil(duration_s / LIP_POINT_FEET_GAIT.step_period) + 1)
    return LipSteppingReference(gait, initial.com, initial.soles, wbc.contact, initial.dt,
                                point_feet=(spec.feet == "point"), gravity=initial.gravity)


def standing_source(spec: StandingScenario, initial: InitialState) -> StandingReference:
    """Standing (with the lateral sway of ``sway``)."""
    return StandingReference(initial.com, initial.soles, sway=SwayConfig() if spec.sway else None)
