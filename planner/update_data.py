"""Problem data of one NMPC update: state re-based on the support foot, footstep mapping (15)-(16), references
(6)-(8), DCM-offset bounds (11) and the per-sample CoP region."""

from __future__ import annotations

import numpy as np

from .config import NmpcConfig
from .constraints import dcm_offset_bounds
from .gait import GaitSchedule, HorizonSchedule, horizon_schedule
from .ipf_model import natural_frequency
from .lip_reference import lip_reference
from .prediction import PredictionMatrices
from .problem import DecisionLayout, UpdateData
from .state import NmpcState
from .warm_start import WarmStart

__all__ = ["UpdateDataBuilder"]


class UpdateDataBuilder:
    """Builds the :class:`~planner.problem.UpdateData` of an update from the measured state and the warm start.

    Everything is re-based on the current support foot (as the authors' code does).
    """

    def __init__(
        self, config: NmpcConfig, gait: GaitSchedule, layout: DecisionLayout, prediction: PredictionMatrices
    ) -> None:
        self.config = config
        self.gait = gait
        self.layout = layout
        self.prediction = prediction
        (px_min, px_max), (py_min, py_max) = config.effective_cop_bounds
        #: (4, N_h) the single-support CoP region of every sample (x upper, x lower, y upper, y lower) [m]
        self._single_support_bounds = np.repeat(np.array([[px_max], [px_min], [py_max], [py_min]]),
                                                layout.horizon_steps, axis=1)
        self._single_support_bounds.setflags(write=False)
        self._single_support_corners = (px_max, px_min, py_max, py_min)

    def build(self, state: NmpcState, warm: WarmStart, gait: GaitSchedule | None = None) -> UpdateData:
        """Re-based problem data (references, mapping, bounds) for ``state`` with ``gait`` (default the
        builder's)."""
        cfg = self.config
        gait = self.gait if gait is None else gait
        lay = self.layout
        origin = state.support_foot_pos.copy()
        x_hat = np.empty((5, 2))
        x_hat[:3, 0] = state.com_pos - origin
        x_hat[:3, 1] = state.com_vel
        x_hat[3:, 0] = state.theta
        x_hat[3:, 1] = state.theta_rate
        sched = horizon_schedule(
            gait, state.time, state.step_index, state.support_side, origin[2], cfg.dt,
            cfg.horizon_steps, cfg.num_future_steps, cfg.com_height, z_origin=origin[2],
            handover_s=gait.double_support_duration if cfg.double_support_handover else 0.0,
        )
        h_c = float(gait.com_height(state.time, cfg.com_height))
        omega0 = float(natural_frequency(cfg.gravity, h_c))
        step_ref = gait.reference_step_locations(state.step_index, state.support_side, origin, lay.num_future_steps)
        step_ref -= origin
        steps_prev = warm.shifted_steps(state.step_index, state.support_foot_pos, step_ref)
        footholds = self._footholds(state, sched, steps_prev, gait)
        refs = np.zeros((5, lay.horizon_steps))
        refs[:2] = lip_reference(sched, cfg.dt, omega0, x_hat[:2, 0], footholds).T  # (7)-(8)
        refs[2] = sched.sample_terrain + sched.com_height  # (6)
        support_left = state.support_side == "left"
        return UpdateData(
            origin=origin,
            x_hat=x_hat,
            schedule=sched,
            refs=refs,
            step_ref=step_ref,
            omega0=omega0,
            support_left=support_left,
            prev_next_step=warm.previous_next_step(state.step_index, origin),
            dcm_bounds=dcm_offset_bounds(cfg.limits, gait.step_duration(state.step_index + 1), omega0, support_left),
            prediction=self.prediction,
            warm_steps=steps_prev,
            cop_bounds=self._cop_bounds(state, sched, origin, gait),
        )

    def _footholds(self, state: NmpcState, sched: HorizonSchedule, steps: np.ndarray, gait: GaitSchedule) -> np.ndarray:
        """(M, 2) footholds of the references (7)-(8): current support (origin), the planned steps, then the
        nominal continuation when the horizon spans more steps than the decision vector has."""
        nf = self.layout.num_future_steps
        n_needed = sched.step_durations.size + 1  # max(step_offset) + 2
        footholds = np.zeros((max(n_needed, nf + 1), 2))
        footholds[1 : nf + 1] = steps[:, :2]
        if footholds.shape[0] > nf + 1:
            prev = np.arange(nf, footholds.shape[0] - 1)  # step preceding each extra foothold
            prev_left = (prev % 2 == 0) == (state.support_side == "left")
            deltas = np.column_stack(
                [gait.step_advance(state.step_index + prev + 1), np.where(prev_left, -gait.step_width, gait.step_width)]
            )
            footholds[nf + 1 :] = footholds[nf] + np.cumsum(deltas, axis=0)
        return footholds

    def _cop_bounds(self, state: NmpcState, sched: HorizonSchedule, origin: np.ndarray,
                    gait: GaitSchedule) -> np.ndarray | None:
        """Per-sample CoP region (4, Nh) rows (x upper, x lower, y upper, y lower) about each sample's support.

        None unless the state gives the trailing foot: then the samples of the current step's double support
        (sample time before the step's lift-off) may put the CoP anywhere in the bounding box of both feet's
        regions, as the real support polygon allows.
        """
        if state.trailing_foot_pos is None:
            return None
        single = self._single_support_bounds
        px_max, px_min, py_max, py_min = self._single_support_corners
        liftoff = gait.liftoff_time(gait.step_index(state.time))
        in_double_support = (sched.sample_times < liftoff - 1e-9) & (sched.e_c > 0.0)
        offset_x, offset_y = (state.trailing_foot_pos[:2] - origin[:2]).tolist()
        double = np.array([[max(px_max, offset_x + px_max)], [min(px_min, offset_x + px_min)],
                           [max(py_max, offset_y + py_max)], [min(py_min, offset_y + py_min)]])
        return np.where(in_double_support, double, single)
