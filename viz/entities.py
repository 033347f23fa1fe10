"""Entity paths and timeline of the recordings (kept stable, so saved recordings and blueprints stay comparable).

Everything is logged on the timeline :data:`TIMELINE` (seconds of simulated time). The main 3-D entities are
``world/robot/<body>/<geom>``, ``world/terrain/<geom>``, ``world/com``, ``world/cop/measured``,
``world/cop/planned``, ``world/dcm/measured``, ``world/footsteps/{planned,reference,landed}``,
``world/final_dcm/{points,bound_region}`` and ``world/push``; the time series are :data:`SCALAR_ENTITIES`.
"""

from __future__ import annotations

TIMELINE = "sim_time"
"""Name of the recording's timeline (seconds of simulated time)."""
APP_ID = "versatile_locomotion"
"""Rerun application id of the recordings."""
ROBOT_ROOT = "world/robot"
"""Entity root of the robot's geoms (one child per MuJoCo body)."""
TERRAIN_ROOT = "world/terrain"
"""Entity root of the world-body geoms (floor, stairs, ceiling)."""
SLACK_NAMES = ("xi_xl", "xi_xu", "xi_yl", "xi_yu")
"""Names of the four CoP slacks of the NMPC, in the planner's order (x lower, x upper, y lower, y upper) [m]."""
BOUND_KEYS = ("x_min", "x_max", "y_min", "y_max")
"""Order of the four bounds of a region (support region, DCM-offset bounds (11))."""

E_COM = "world/com"
E_COM_REF = "world/com_ref"
E_COP = "world/cop/measured"
E_COP_PLANNED = "world/cop/planned"
E_DCM = "world/dcm/measured"
E_PENDULUM = "world/ipf/pendulum"
E_IPF_BODY = "world/ipf/body"
E_SOLES = "world/soles"
E_FOOTSTEPS_PLANNED = "world/footsteps/planned"
E_FOOTSTEPS_REF = "world/footsteps/reference"
E_FOOTSTEPS_LANDED = "world/footsteps/landed"
E_FINAL_DCM = "world/final_dcm/points"
E_DCM_REGION = "world/final_dcm/bound_region"
E_PUSH = "world/push"
E_STATUS_LOG = "logs/status"

SCALAR_ENTITIES: dict[str, str] = {
    "cop_x": "plots/cop/x/measured",
    "cop_y": "plots/cop/y/measured",
    "cop_x_planned": "plots/cop/x/planned",
    "cop_y_planned": "plots/cop/y/planned",
    "cop_x_min": "plots/cop/x/support_min",
    "cop_x_max": "plots/cop/x/support_max",
    "cop_y_min": "plots/cop/y/support_min",
    "cop_y_max": "plots/cop/y/support_max",
    "dcm_x": "plots/dcm/x/measured",
    "dcm_y": "plots/dcm/y/measured",
    "dcm_error_x": "plots/dcm_off_plan/x",
    "dcm_error_y": "plots/dcm_off_plan/y",
    "final_dcm_offset_x": "plots/final_dcm_offset/x/planned",
    "final_dcm_offset_y": "plots/final_dcm_offset/y/planned",
    "final_dcm_offset_x_min": "plots/final_dcm_offset/x/bound_min",
    "final_dcm_offset_x_max": "plots/final_dcm_offset/x/bound_max",
    "final_dcm_offset_y_min": "plots/final_dcm_offset/y/bound_min",
    "final_dcm_offset_y_max": "plots/final_dcm_offset/y/bound_max",
    "final_dcm_offset_x_landed": "plots/final_dcm_offset/x/at_landing",
    "final_dcm_offset_y_landed": "plots/final_dcm_offset/y/at_landing",
    "com_height": "plots/com_height/measured",
    "com_height_ref": "plots/com_height/reference",
    "roll": "plots/body_angles/roll",
    "pitch": "plots/body_angles/pitch",
    "roll_ref": "plots/body_angles/roll_ref",
    "pitch_ref": "plots/body_angles/pitch_ref",
    **{f"slack_{name}": f"plots/slacks/{name}" for name in SLACK_NAMES},
    "footstep_adjustment_x": "plots/footstep_adjustment/x",
    "footstep_adjustment_y": "plots/footstep_adjustment/y",
    "solve_ms": "plots/nmpc/solve_time_ms",
    "iterations": "plots/nmpc/iterations",
    "status_ok": "plots/nmpc/status_ok",
    "wbc_qp_failed": "plots/nmpc/wbc_qp_failed",
    "push_force": "plots/push/force_N",
    "torque_ratio_limit_max": "plots/torque_ratio/limit_max",
    "torque_ratio_limit_min": "plots/torque_ratio/limit_min",
    **{f"angular_momentum_{axis}{suffix}": f"plots/angular_momentum/{axis}/{name}"
       for axis in "xy" for suffix, name in (("", "measured"), ("_ref", "planned"))},
    **{f"angular_momentum_rate_{axis}{suffix}": f"plots/angular_momentum_rate/{axis}/{name}"
       for axis in "xy" for suffix, name in (("_ref", "planned"), ("_qp", "whole_body_qp"), ("_contact", "contact"))},
    **{f"cmp_offset_{axis}{suffix}": f"plots/cmp_offset/{axis}/{name}"
       for axis in "xy" for suffix, name in (("", "measured"), ("_ref", "planned"))},
}
"""Key -> entity path of the main time series (units: m, rad, ms, N, N m s for the angular momentum, N m for its
rate; ``status_ok`` is 1 for a solved update; ``cmp_offset`` is the CoP minus the CMP, :mod:`sim.momentum`;
``dcm_error`` is the measured DCM minus the plan's at each NMPC update, ``NmpcSeries.dcm_error``).

Per-joint series are ``plots/torque/<joint>`` [N m] and ``plots/torque_ratio/<joint>`` (tau / limit, within
+-1 when the limit holds); per-foot ``plots/contact/<side>/normal_force_N`` and ``plots/contact/<side>/load``.
"""


def torque_entity(actuator: str) -> str:
    """Entity of the torque series of one actuator [N m]."""
    return f"plots/torque/{actuator}"


def torque_ratio_entity(actuator: str) -> str:
    """Entity of the torque / limit series of one actuator [-]."""
    return f"plots/torque_ratio/{actuator}"


def contact_entity(side: str, quantity: str) -> str:
    """Entity of a per-foot contact series (``normal_force_N`` [N] or ``load`` [-]) of ``side``."""
    return f"plots/contact/{side}/{quantity}"
