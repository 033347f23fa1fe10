"""Cost terms (planner/costs.py): their quadratic models (H, g) reproduce eq. (4) evaluated directly."""

from __future__ import annotations

import numpy as np
import pytest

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


def _consistency_nmpc(weights: tuple[float, ...]) -> Nmpc:
    from dataclasses import replace

    cfg = NmpcConfig.finite_feet()
    return Nmpc(cfg.with_(weights=replace(cfg.weights, consistency=weights)), GaitSchedule())


def test_plan_consistency_is_the_accelerations_distance_to_the_warm_start() -> None:
    """kappa / 2 ||x_dd - x_dd,0||^2 per channel, X0 the warm start: its model (H, g, constant) is that sum at any X,
    it vanishes at X0, and it is built only where a weight is not zero (the paper's cost (4) has no such term)."""
    from planner.costs import PlanConsistencyCost

    assert not any(isinstance(t, PlanConsistencyCost) for t in Nmpc(NmpcConfig.finite_feet(), GaitSchedule()).cost_terms)
    weights = (0.0, 0.0, 0.0, 300.0, 7.0)
    nmpc = _consistency_nmpc(weights)
    (term,) = [t for t in nmpc.cost_terms if isinstance(t, PlanConsistencyCost)]
    cfg, lay = nmpc.config, nmpc.layout
    data = nmpc.build_data(walking_state(cfg, GaitSchedule(), time=0.3))
    rng = np.random.default_rng(5)
    data.warm_iterate = x0 = rng.normal(0.0, 1.0, lay.size)
    gradient, constant = term.gradient_and_constant(data)
    for x in (rng.normal(0.0, 1.0, lay.size), x0):
        direct = sum(0.5 * w * float(np.sum((x[lay.acc(c)] - x0[lay.acc(c)]) ** 2)) for c, w in enumerate(weights))
        model = 0.5 * x @ term.hessian @ x + gradient @ x + constant
        assert abs(model - direct) <= 1e-12 * max(1.0, direct)
    np.testing.assert_allclose(term.hessian @ x0 + gradient, 0.0, atol=1e-12)  # its minimum is the warm start
    outside = np.ones(lay.size, dtype=bool)
    outside[lay.acc(3)] = outside[lay.acc(4)] = False
    assert not np.any(term.hessian[outside]) and not np.any(gradient[outside])


def test_plan_consistency_holds_the_plan_to_the_previous_one() -> None:
    """The NMPC hands its warm start to the term: with a large weight on the roll, a second update's roll
    accelerations stay at the first plan's shifted ones; the warm start is refused when missing."""
    from planner.costs import PlanConsistencyCost

    gait = GaitSchedule()
    free, held = Nmpc(NmpcConfig.finite_feet(), gait), _consistency_nmpc((0.0, 0.0, 0.0, 1e9, 0.0))
    state = walking_state(NmpcConfig.finite_feet(), gait, time=0.3, extra_velocity=(0.0, 0.3))
    for nmpc in (free, held):
        nmpc.update(state)
    later = walking_state(NmpcConfig.finite_feet(), gait, time=0.4, extra_velocity=(0.0, -0.3))
    roll = held.layout.acc(3)
    x0 = held._warm.initial_iterate(later.time, held.build_data(later))
    moved = {name: float(np.max(np.abs(nmpc.solve(later).x[roll] - x0[roll])))
             for name, nmpc in (("free", free), ("held", held))}
    assert moved["held"] < 1e-3 * moved["free"]
    (term,) = [t for t in held.cost_terms if isinstance(t, PlanConsistencyCost)]
    with pytest.raises(ValueError, match="warm start"):
        term.gradient_and_constant(held.build_data(later))
