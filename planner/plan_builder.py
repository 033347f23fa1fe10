"""The NMPC output built from the SQP solution: the plan over the horizon in the world frame."""

from __future__ import annotations

import numpy as np

from .config import NmpcConfig
from .jit import kernel
from .plan import Plan, PlanStats
from .problem import DecisionLayout, UpdateData
from .state import NmpcState

__all__ = ["make_plan"]


@kernel
def _world_plan(origin, free_pos, driven_pos, free_vel, driven_vel, acc, support_rel, steps_rel, step_ref, refs,
                mass, inertia_x, inertia_y, gravity, three, two, steps):  # pragma: no cover - compiled
    """The plan's world-frame arrays from the predictions (P_s x_hat and P_u x_dd of position and velocity, (N_h, 5)
    each), the accelerations (5, N_h) and the re-based supports and footsteps, written into ``three`` (5, N_h, 3):
    CoM position, velocity, acceleration, the supports, the CoM reference; ``two`` (4, N_h, 2): body angle, rate,
    acceleration, the CoP of (1) at each sample; ``steps`` (2, N_f, 3): the footsteps and their references. Element
    by element in the order of :func:`planner.ipf_model.cop`."""
    com_pos, com_vel, com_acc, support, com_ref = three[0], three[1], three[2], three[3], three[4]
    theta, theta_rate, theta_acc, cop = two[0], two[1], two[2], two[3]
    for i in range(acc.shape[1]):
        for c in range(3):
            com_pos[i, c] = (free_pos[i, c] + driven_pos[i, c]) + origin[c]
            com_vel[i, c] = free_vel[i, c] + driven_vel[i, c]
            com_acc[i, c] = acc[c, i]
            support[i, c] = support_rel[i, c] + origin[c]
            com_ref[i, c] = refs[c, i] + origin[c]
        for c in range(2):
            theta[i, c] = free_pos[i, 3 + c] + driven_pos[i, 3 + c]
            theta_rate[i, c] = free_vel[i, 3 + c] + driven_vel[i, 3 + c]
            theta_acc[i, c] = acc[3 + c, i]
        denom = gravity + acc[2, i]  # eq. (1)
        height = com_pos[i, 2] - support[i, 2]
        mass_denom = mass * denom
        cop[i, 0] = (com_pos[i, 0] - height * acc[0, i] / denom) - inertia_y * acc[4, i] / mass_denom
        cop[i, 1] = (com_pos[i, 1] - height * acc[1, i] / denom) + inertia_x * acc[3, i] / mass_denom
    for k in range(steps_rel.shape[0]):
        for c in range(3):
            steps[0, k, c] = steps_rel[k, c] + origin[c]
            steps[1, k, c] = step_ref[k, c] + origin[c]


def _final_dcm_offset(data: UpdateData, acc: np.ndarray, steps_rel: np.ndarray) -> np.ndarray:
    """(2,) final DCM of the current step minus the next footstep, the quantity bounded by (10) [m]; zeros when
    the step ends beyond the horizon. ``acc``: (5, N_h) accelerations; ``steps_rel``: (N_f, 3) re-based steps."""
    sched = data.schedule
    if not sched.step_end_in_horizon:
        return np.zeros(2)
    state_row, input_row = data.prediction.dcm_rows_at(sched.time_remaining, data.omega0)
    return data.x_hat[:2].dot(state_row) + acc[:2].dot(input_row) - steps_rel[0, :2]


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
    steps_rel = x[layout.all_steps].reshape(3, layout.num_future_steps).T
    sched = data.schedule
    three, two, footsteps = np.empty((5, n, 3)), np.empty((4, n, 2)), np.empty((2, layout.num_future_steps, 3))
    _world_plan(data.origin, p.pps @ data.x_hat.T, p.ppu @ acc.T, p.pvs @ data.x_hat.T, p.pvu @ acc.T, acc,
                sched.E_c @ steps_rel,  # e_c * 0 for the current foot (origin)
                steps_rel, data.step_ref, data.refs, config.mass, config.inertia_x, config.inertia_y, config.gravity,
                three, two, footsteps)
    com_pos, com_vel, com_acc, support, com_ref = three
    theta, theta_rate, theta_acc, cop = two
    steps, steps_ref = footsteps
    return Plan(
        time=state.time,
        dt=config.dt,
        times=sched.sample_times.copy(),
        com_pos0=state.com_pos.copy(),
        com_vel0=state.com_vel.copy(),
        theta0=state.theta.copy(),
        theta_rate0=state.theta_rate.copy(),
        com_pos=com_pos,
        com_vel=com_vel,
        com_acc=com_acc,
        theta=theta,
        theta_rate=theta_rate,
        theta_acc=theta_acc,
        cop=cop,
        support_location=support,
        step_locations=steps,
        step_locations_ref=steps_ref,
        com_ref=com_ref,
        slacks=x[layout.slacks].copy(),
        final_dcm_offset=_final_dcm_offset(data, acc, steps_rel),
        dcm_bounds=data.dcm_bounds.copy(),
        final_dcm_in_horizon=bool(sched.step_end_in_horizon),
        step_index=state.step_index,
        support_side=state.support_side,
        stats=stats,
    )
