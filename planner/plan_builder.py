"""The NMPC output built from the SQP solution: the plan over the horizon in the world frame."""

from __future__ import annotations

import numpy as np

from .config import NmpcConfig
from .ipf_model import cop as ipf_cop
from .plan import Plan, PlanStats
from .problem import DecisionLayout, UpdateData
from .state import NmpcState

__all__ = ["make_plan"]


def _final_dcm_offset(data: UpdateData, acc: np.ndarray, steps_rel: np.ndarray) -> np.ndarray:
    """(2,) final DCM of the current step minus the next footstep, the quantity bounded by (10) [m]; zeros when
    the step ends beyond the horizon. ``acc``: (5, N_h) accelerations; ``steps_rel``: (N_f, 3) re-based steps."""
    sched = data.schedule
    if not sched.step_end_in_horizon:
        return np.zeros(2)
    state_row, input_row = data.prediction.dcm_rows_at(sched.time_remaining, data.omega0)
    return data.x_hat[:2] @ state_row + acc[:2] @ input_row - steps_rel[0, :2]


def make_plan(
    config: NmpcConfig,
    layout: DecisionLayout,
    state: NmpcState,
    data: UpdateData,
    x: np.ndarray,
    stats: PlanStats,
) -> Plan:
    """The world-frame plan of the decision vector X (re-based on ``data.origin``) of the update from ``state``."""
    p = data.prediction
    n = layout.horizon_steps
    acc = x[layout.all_acc].reshape(5, n)
    pos = p.pps @ data.x_hat.T + p.ppu @ acc.T  # (Nh, 5)
    vel = p.pvs @ data.x_hat.T + p.pvu @ acc.T
    origin = data.origin
    steps_rel = x[layout.all_steps].reshape(3, layout.num_future_steps).T
    sched = data.schedule
    support_rel = sched.E_c @ steps_rel  # e_c * 0 for the current foot (origin)
    com_pos = pos[:, :3] + origin
    com_acc = acc[:3].T.copy()
    theta_acc = acc[3:].T.copy()
    support = support_rel + origin
    cop = ipf_cop(
        com_pos, com_acc, theta_acc, support[:, 2],
        mass=config.mass, inertia_x=config.inertia_x, inertia_y=config.inertia_y, gravity=config.gravity,
    )
    in_horizon = sched.step_end_in_horizon
    com_ref = data.refs[:3].T + origin
    return Plan(
        time=state.time,
        dt=config.dt,
        times=sched.sample_times.copy(),
        com_pos0=state.com_pos.copy(),
        com_vel0=state.com_vel.copy(),
        theta0=state.theta.copy(),
        theta_rate0=state.theta_rate.copy(),
        com_pos=com_pos,
        com_vel=vel[:, :3].copy(),
        com_acc=com_acc,
        theta=pos[:, 3:].copy(),
        theta_rate=vel[:, 3:].copy(),
        theta_acc=theta_acc,
        cop=cop,
        support_location=support,
        step_locations=steps_rel + origin,
        step_locations_ref=data.step_ref + origin,
        com_ref=com_ref,
        slacks=x[layout.slacks].copy(),
        final_dcm_offset=_final_dcm_offset(data, acc, steps_rel),
        dcm_bounds=data.dcm_bounds.copy(),
        final_dcm_in_horizon=bool(in_horizon),
        step_index=state.step_index,
        support_side=state.support_side,
        stats=stats,
    )
