"""Cost terms of eq. (4), one small object per term family.

Each term gives its quadratic model (H, g) over the whole decision vector X (5) so that the term
equals 1/2 X^T H X + g^T X + const. The Hessians are constant (they depend on the weights, dt and the
horizon only) and are computed once at construction; only the gradients change with the state and
the references.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .config import NmpcWeights
from .jit import kernel
from .prediction import PredictionMatrices
from .problem import DecisionLayout, UpdateData

__all__ = [
    "CostTerm",
    "PositionTrackingCost",
    "VelocityRegularisationCost",
    "AccelerationRegularisationCost",
    "FootstepTrackingCost",
    "SlackCost",
    "PlanConsistencyCost",
    "default_cost_terms",
]


@kernel
def _weighted_residual(free, reference, weights, weighted, squares):  # pragma: no cover - compiled
    """w r and w r r into ``weighted`` and ``squares``, of the residual r = free - reference^T (N_h, 5) of the five
    channels (``reference`` (5, N_h), or empty for a zero reference), w the channels' weights."""
    for i in range(free.shape[0]):
        for c in range(free.shape[1]):
            residual = free[i, c] - reference[c, i] if reference.size else free[i, c]
            weighted[i, c] = residual * weights[c]
            squares[i, c] = weights[c] * residual * residual


@kernel
def _acceleration_gradient(per_sample, size):  # pragma: no cover - compiled
    """The gradient over X (5) whose acceleration entries are ``per_sample`` (N_h, 5) by channel, zero elsewhere."""
    g = np.zeros(size)
    n = per_sample.shape[0]
    for c in range(per_sample.shape[1]):
        for i in range(n):
            g[c * n + i] = per_sample[i, c]
    return g


@kernel
def _footstep_terms(step_ref, weights, start, size, squares):  # pragma: no cover - compiled
    """The gradient -delta d_ref over X (5) (zero but the footsteps), and delta d_ref d_ref into ``squares``."""
    g = np.zeros(size)
    nf = step_ref.shape[0]
    for k in range(nf):
        for axis in range(3):
            g[start + axis * nf + k] = -(step_ref[k, axis] * weights[axis])
            squares[k, axis] = weights[axis] * step_ref[k, axis] * step_ref[k, axis]
    return g


def _acceleration_diagonal(layout: DecisionLayout, weights: np.ndarray) -> np.ndarray:
    """The diagonal over X (5) of sum_x w_x / 2 ||x_dd||^2: each channel's weight on its N_h accelerations, zero
    elsewhere."""
    diagonal = np.zeros(layout.size)
    diagonal[layout.all_acc] = np.repeat(weights, layout.horizon_steps)
    return diagonal


class CostTerm(ABC):
    """A quadratic cost term 1/2 X^T H X + g^T X."""

    def __init__(self, layout: DecisionLayout) -> None:
        self.layout = layout
        self._hessian = np.zeros((layout.size, layout.size))
        self._build_hessian(self._hessian)
        self._hessian.setflags(write=False)

    @abstractmethod
    def _build_hessian(self, out: np.ndarray) -> None:
        """Fill the constant Hessian."""

    @property
    def hessian(self) -> np.ndarray:
        """Constant Hessian H (Nt, Nt)."""
        return self._hessian

    @abstractmethod
    def gradient(self, data: UpdateData) -> np.ndarray:
        """Linear term g (Nt,) for this update."""

    def constant(self, data: UpdateData) -> float:
        """The term's value at X = 0 (what ``value`` leaves out); zero unless the term tracks a reference."""
        return 0.0

    def gradient_and_constant(self, data: UpdateData) -> tuple[np.ndarray, float]:
        """(:meth:`gradient`, :meth:`constant`) in one call: the tracking terms share their residual. The
        gradient may be a shared read-only array."""
        return self.gradient(data), self.constant(data)

    def value(self, data: UpdateData, x: np.ndarray) -> float:
        """Cost value (up to the constant) at X, for tests and diagnostics."""
        return float(0.5 * x @ self._hessian @ x + self.gradient(data) @ x)


class _PredictedChannelCost(CostTerm):
    """sum_x w_x / 2 ||P_s x_hat + P_u x_dd - r_x||^2 over the five channels: a prediction of the state (P_s, P_u)
    tracking the reference of :meth:`_reference` (zero unless a subclass gives one). Gradient and constant share
    the residual."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, from_state: np.ndarray,
                 from_input: np.ndarray, weights: tuple[float, ...]) -> None:
        self.prediction = prediction
        self.weights = np.asarray(weights, dtype=float)
        self._from_state, self._from_input = from_state, from_input
        self._no_reference = np.zeros((0, 0))
        n = from_input.shape[1]
        self._weighted, self._squares = np.zeros((n, 5)), np.zeros((n, 5))  # w r and w r r of each update
        super().__init__(layout)

    def _build_hessian(self, out: np.ndarray) -> None:
        block = self._from_input.T @ self._from_input
        for c, w in enumerate(self.weights):  # five channels, not horizon samples
            s = self.layout.acc(c)
            out[s, s] = w * block

    def _reference(self, data: UpdateData) -> np.ndarray | None:
        """The tracked reference (5, Nh), None for zero."""
        return None

    def gradient(self, data: UpdateData) -> np.ndarray:
        return self.gradient_and_constant(data)[0]

    def constant(self, data: UpdateData) -> float:
        return self.gradient_and_constant(data)[1]

    def gradient_and_constant(self, data: UpdateData) -> tuple[np.ndarray, float]:
        reference = self._reference(data)
        weighted, squares = self._weighted, self._squares
        _weighted_residual(self._from_state @ data.x_hat.T,  # (Nh, 5) free response
                           self._no_reference if reference is None else reference, self.weights, weighted, squares)
        g = _acceleration_gradient(self._from_input.T @ weighted, self.layout.size)
        return g, float(0.5 * np.add.reduce(squares, axis=None))  # what .sum() calls


class PositionTrackingCost(_PredictedChannelCost):
    """sum_x alpha_x / 2 ||P_ps x_hat + P_pu x_dd - x_ref||^2 over the five channels."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, weights: NmpcWeights) -> None:
        super().__init__(layout, prediction, prediction.pps, prediction.ppu, weights.alpha)

    def _reference(self, data: UpdateData) -> np.ndarray:
        return data.refs


class VelocityRegularisationCost(_PredictedChannelCost):
    """sum_x beta_x / 2 ||P_vs x_hat + P_vu x_dd||^2 over the five channels."""

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, weights: NmpcWeights) -> None:
        super().__init__(layout, prediction, prediction.pvs, prediction.pvu, weights.beta)


class _QuadraticOnlyCost(CostTerm):
    """A term without linear part or constant (regularisation of X itself)."""

    def __init__(self, layout: DecisionLayout) -> None:
        super().__init__(layout)
        self._zero_gradient = np.zeros(layout.size)
        self._zero_gradient.setflags(write=False)

    def gradient(self, data: UpdateData) -> np.ndarray:
        return np.zeros(self.layout.size)

    def gradient_and_constant(self, data: UpdateData) -> tuple[np.ndarray, float]:
        return self._zero_gradient, 0.0


class AccelerationRegularisationCost(_QuadraticOnlyCost):
    """sum_x gamma_x / 2 ||x_dd||^2 over the five channels."""

    def __init__(self, layout: DecisionLayout, weights: NmpcWeights) -> None:
        self.weights = np.asarray(weights.gamma, dtype=float)
        super().__init__(layout)

    def _build_hessian(self, out: np.ndarray) -> None:
        np.fill_diagonal(out, _acceleration_diagonal(self.layout, self.weights))


class FootstepTrackingCost(CostTerm):
    """sum_d delta_d / 2 ||d - d_ref||^2 for d in (d_x, d_y, d_z)."""

    def __init__(self, layout: DecisionLayout, weights: NmpcWeights) -> None:
        self.weights = np.asarray(weights.delta, dtype=float)
        self._squares = np.zeros((layout.num_future_steps, 3))  # delta d_ref d_ref of each update
        super().__init__(layout)

    def _build_hessian(self, out: np.ndarray) -> None:
        diag = np.repeat(self.weights, self.layout.num_future_steps)
        idx = np.arange(self.layout.all_steps.start, self.layout.all_steps.stop)
        out[idx, idx] = diag

    def gradient(self, data: UpdateData) -> np.ndarray:
        return self.gradient_and_constant(data)[0]

    def constant(self, data: UpdateData) -> float:
        return self.gradient_and_constant(data)[1]

    def gradient_and_constant(self, data: UpdateData) -> tuple[np.ndarray, float]:
        squares = self._squares
        g = _footstep_terms(data.step_ref, self.weights, self.layout.all_steps.start, self.layout.size, squares)
        return g, float(0.5 * np.add.reduce(squares, axis=None))  # what .sum() calls


class SlackCost(_QuadraticOnlyCost):
    """sum_xi lambda_xi / 2 xi^2 over the four CoP slacks."""

    def __init__(self, layout: DecisionLayout, weights: NmpcWeights) -> None:
        self.weight = float(weights.slack)
        super().__init__(layout)

    def _build_hessian(self, out: np.ndarray) -> None:
        idx = np.arange(self.layout.slacks.start, self.layout.slacks.stop)
        out[idx, idx] = self.weight


class PlanConsistencyCost(CostTerm):
    """sum_x kappa_x / 2 ||x_dd - x_dd,0||^2 over the channels, x_dd,0 the accelerations of the warm start X0 (the
    previous plan shifted to this update; zero before the first): a plan that departs from the last one pays for
    it, which damps the alternation of a channel's plan from one update to the next. Not in (4)."""

    def __init__(self, layout: DecisionLayout, weights: NmpcWeights) -> None:
        self.weights = np.asarray(weights.consistency, dtype=float)
        self._diagonal = _acceleration_diagonal(layout, self.weights)
        self._negative_diagonal = -self._diagonal
        self._gradient = np.zeros(layout.size)  # -kappa x0 of each update
        super().__init__(layout)

    def _build_hessian(self, out: np.ndarray) -> None:
        np.fill_diagonal(out, self._diagonal)

    def gradient(self, data: UpdateData) -> np.ndarray:
        return self.gradient_and_constant(data)[0]

    def constant(self, data: UpdateData) -> float:
        return self.gradient_and_constant(data)[1]

    def gradient_and_constant(self, data: UpdateData) -> tuple[np.ndarray, float]:
        if data.warm_iterate is None:
            raise ValueError("PlanConsistencyCost needs the update's warm start (UpdateData.warm_iterate)")
        gradient = np.multiply(self._negative_diagonal, data.warm_iterate, out=self._gradient)
        return gradient, float(-0.5 * (gradient @ data.warm_iterate))


def default_cost_terms(
    layout: DecisionLayout, prediction: PredictionMatrices, weights: NmpcWeights
) -> list[CostTerm]:
    """The five term families of (4), and the plan-consistency term where its weights are not all zero."""
    terms: list[CostTerm] = [
        PositionTrackingCost(layout, prediction, weights),
        VelocityRegularisationCost(layout, prediction, weights),
        AccelerationRegularisationCost(layout, weights),
        FootstepTrackingCost(layout, weights),
        SlackCost(layout, weights),
    ]
    if any(weights.consistency):
        terms.append(PlanConsistencyCost(layout, weights))
    return terms
