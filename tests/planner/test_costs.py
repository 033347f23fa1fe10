"""Cost terms (planner/costs.py): their quadratic models (H, g) reproduce eq. (4) evaluated directly."""

from __future__ import annotations

import numpy as np

from planner import GaitSchedule, Nmpc, NmpcConfig

from planner_testing import walking_state


def _cost_eq4(nmpc: Nmpc, data, x: np.ndarray) -> float:
    """Eq. (4) at X, with the trajectories integrated sample by sample (not with the prediction matrices)."""
    w = nmpc.config.weights
    lay = nmpc.layout
    dt = nmpc.config.dt
    acc = x[lay.all_acc].reshape(5, -1)
    total = 0.0
    for c in range(5):
        pos, vel = data.x_hat[c]
        for i in range(lay.horizon_steps):
            pos, vel = pos + vel * dt + 0.5 * acc[c, i] * dt * dt, vel + acc[c, i] * dt
            tracking = w.alpha[c] * (pos - data.refs[c, i]) ** 2
            total += 0.5 * (tracking + w.beta[c] * vel**2 + w.gamma[c] * acc[c, i] ** 2)
    steps = x[lay.all_steps].reshape(3, -1).T
    total += 0.5 * float(np.sum(np.asarray(w.delta) * (steps - data.step_ref) ** 2))
    return total + 0.5 * w.slack * float(np.sum(x[lay.slacks] ** 2))


def test_cost_terms_are_eq4_up_to_a_constant() -> None:
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(terrain_heights=(0.0, 0.05))
    nmpc = Nmpc(cfg, gait)
    data = nmpc.build_data(walking_state(cfg, gait, time=0.3, extra_velocity=(0.2, -0.1)))
    rng = np.random.default_rng(1)
    zero = np.zeros(nmpc.layout.size)
    for _ in range(3):
        x = rng.normal(0.0, 1.0, nmpc.layout.size)
        model = sum(term.value(data, x) - term.value(data, zero) for term in nmpc.cost_terms)
        direct = _cost_eq4(nmpc, data, x) - _cost_eq4(nmpc, data, zero)
        assert abs(model - direct) <= 1e-15 * abs(direct)  # measured relative error 2.1e-16 (costs ~1e9)


def test_gradients_and_constants_give_eq4_itself() -> None:
    """The linear terms and constants the NMPC takes in one call per term (gradient_and_constant): with the Hessian
    they are eq. (4) at X, constants included, and they equal the terms' gradient() and constant()."""
    cfg = NmpcConfig.finite_feet()
    gait = GaitSchedule(terrain_heights=(0.0, 0.05))
    nmpc = Nmpc(cfg, gait)
    data = nmpc.build_data(walking_state(cfg, gait, time=0.3, extra_velocity=(0.2, -0.1)))
    rng = np.random.default_rng(3)
    for term in nmpc.cost_terms:
        gradient, constant = term.gradient_and_constant(data)
        np.testing.assert_array_equal(gradient, term.gradient(data))
        assert constant == term.constant(data)
    for _ in range(3):
        x = rng.normal(0.0, 1.0, nmpc.layout.size)
        model = 0.0
        for term in nmpc.cost_terms:
            gradient, constant = term.gradient_and_constant(data)
            model += 0.5 * x @ term.hessian @ x + gradient @ x + constant
        direct = _cost_eq4(nmpc, data, x)
        assert abs(model - direct) <= 1e-14 * abs(direct)  # measured relative error 1.6e-16 (costs ~1e9)
