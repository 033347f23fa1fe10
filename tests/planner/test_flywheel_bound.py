"""The hip strategy's ceiling (planner.flywheel_bound) against independent computations: quadrature of the
reach-and-hold path, random admissible paths, a linear programme, and the DCM ODE integrated through a push."""

import math

import numpy as np
import pytest

from planner import NmpcConfig
from planner.config import NmpcLimits
from planner.flywheel_bound import Flywheel1D, flywheel_push_bound, lean_flywheel, reach_and_hold_angle

MASS, HEIGHT, GRAVITY, PUSH_S = 30.85, 0.47, 9.81, 0.1
OMEGA = math.sqrt(GRAVITY / HEIGHT)
PITCH = Flywheel1D(inertia=0.321, angle_max=0.773, torque=27.4)


def _gain_by_quadrature(flywheel: Flywheel1D, latency: float) -> float:
    """(omega^3 I / (m g)) int e^{-omega t} theta(t) dt on a fine grid (theta after the latency)."""
    t = np.linspace(0.0, 6.0, 600_001)
    theta = np.where(t >= latency, reach_and_hold_angle(np.maximum(t - latency, 0.0), flywheel), 0.0)
    integrand = np.exp(-OMEGA * t) * theta
    integral = float(np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(t)))
    return OMEGA**3 * flywheel.inertia / (MASS * GRAVITY) * integral


@pytest.mark.parametrize("latency", [0.0, 0.05, 0.1])
def test_closed_form_matches_quadrature_of_the_reach_and_hold_path(latency):
    bound = flywheel_push_bound(PITCH, MASS, HEIGHT, GRAVITY, PUSH_S, latency)
    assert bound.dcm_gain_m == pytest.approx(_gain_by_quadrature(PITCH, latency), rel=1e-6)


def test_reach_and_hold_path_is_admissible_and_ends_at_rest_on_the_bound():
    t = np.linspace(0.0, 1.0, 100_001)
    theta = reach_and_hold_angle(t, PITCH)
    dt = t[1] - t[0]
    acceleration = np.diff(theta, 2) / dt**2
    assert np.max(np.abs(acceleration)) <= PITCH.torque / PITCH.inertia * (1 + 1e-6)
    assert np.max(theta) <= PITCH.angle_max + 1e-12
    assert theta[-1] == pytest.approx(PITCH.angle_max)
    assert theta[0] == 0.0 and (theta[1] - theta[0]) / dt < 1e-2


def test_no_admissible_path_leans_further_at_any_time():
    """Random paths with |theta_ddot| <= tau / I that brake in time to respect theta_max stay under theta*."""
    rng = np.random.default_rng(0)
    dt, n = 1e-3, 800
    a_max = PITCH.torque / PITCH.inertia
    t = np.arange(1, n + 1) * dt
    envelope = reach_and_hold_angle(t, PITCH)
    for _ in range(200):
        theta, rate = 0.0, 0.0
        path = np.empty(n)
        for k, wish in enumerate(rng.uniform(-1.0, 1.0, n) * a_max):
            # brake when the bound could not be kept otherwise (exact for constant acceleration over dt)
            acc = wish
            nxt_rate = rate + acc * dt
            nxt = theta + rate * dt + 0.5 * acc * dt**2
            if nxt_rate > 0 and nxt + nxt_rate**2 / (2 * a_max) > PITCH.angle_max:
                acc = -a_max
            theta, rate = theta + rate * dt + 0.5 * acc * dt**2, rate + acc * dt
            path[k] = theta
        assert np.all(path <= envelope + 1e-9)


def test_closed_form_is_the_optimum_of_the_linear_programme():
    optimize = pytest.importorskip("scipy.optimize")
    dt, n = 0.004, 400
    a_max = PITCH.torque / PITCH.inertia
    t_end = np.arange(1, n + 1) * dt
    # theta(t_k) = sum_j L[k, j] a_j for piecewise-constant accelerations a_j on [j dt, (j + 1) dt]
    start = np.arange(n) * dt
    lever = np.clip(t_end[:, None] - start[None, :], 0.0, None)
    lower = np.clip(t_end[:, None] - start[None, :] - dt, 0.0, None)
    matrix = 0.5 * (lever**2 - lower**2)
    weights = np.exp(-OMEGA * t_end) * dt
    result = optimize.linprog(-(weights @ matrix), A_ub=matrix, b_ub=np.full(n, PITCH.angle_max),
                              bounds=[(-a_max, a_max)] * n, method="highs")
    assert result.status == 0
    lp_gain = OMEGA**3 * PITCH.inertia / (MASS * GRAVITY) * -result.fun
    bound = flywheel_push_bound(PITCH, MASS, HEIGHT, GRAVITY, PUSH_S)
    assert lp_gain == pytest.approx(bound.dcm_gain_m, rel=2e-2)  # the grid's rectangle rule
    assert lp_gain <= bound.dcm_gain_m * (1 + 2e-2)


def _final_dcm(force: float, latency: float) -> float:
    """xi(t) e^{-omega t} at 4 s: RK4 on xi_dot = omega xi - omega r + F / (m omega), p = 0, xi(0) = 0."""
    dt = 2e-4
    theta_ddot = np.diff(reach_and_hold_angle(np.arange(0.0, 4.0 + 3 * dt, dt), PITCH), 2) / dt**2

    def rate(xi: float, k: int, half: bool) -> float:
        t = (k + (0.5 if half else 0.0)) * dt
        r = PITCH.inertia * theta_ddot[int(round((t - latency) / dt))] / (MASS * GRAVITY) if t >= latency else 0.0
        push = force / (MASS * OMEGA) if t < PUSH_S else 0.0
        return OMEGA * xi - OMEGA * r + push

    xi = 0.0
    steps = int(round(4.0 / dt))
    for k in range(steps):
        k1 = rate(xi, k, False)
        k2 = rate(xi + 0.5 * dt * k1, k, True)
        k3 = rate(xi + 0.5 * dt * k2, k, True)
        k4 = rate(xi + dt * k3, k + 1, False)
        xi += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return xi * math.exp(-OMEGA * 4.0)


@pytest.mark.parametrize("latency", [0.0, 0.1])
def test_the_push_it_cancels_leaves_the_dcm_at_the_edge(latency):
    force = flywheel_push_bound(PITCH, MASS, HEIGHT, GRAVITY, PUSH_S, latency).push_force_N
    assert _final_dcm(force * 1.02, latency) > 0.0  # a larger push escapes forward
    assert _final_dcm(force * 0.98, latency) < 0.0  # a smaller one is caught


def test_limits_unlimited_torque_holds_the_bound_and_latency_discounts():
    strong = Flywheel1D(PITCH.inertia, PITCH.angle_max, 1e9)
    held = flywheel_push_bound(strong, MASS, HEIGHT, GRAVITY, PUSH_S)
    assert held.dcm_gain_m == pytest.approx(PITCH.inertia * PITCH.angle_max / (MASS * HEIGHT), rel=1e-3)
    early = flywheel_push_bound(PITCH, MASS, HEIGHT, GRAVITY, PUSH_S, 0.0)
    late = flywheel_push_bound(PITCH, MASS, HEIGHT, GRAVITY, PUSH_S, 0.1)
    assert late.dcm_gain_m / early.dcm_gain_m == pytest.approx(math.exp(-OMEGA * 0.1))
    assert early.reach_time_s == pytest.approx(2 * math.sqrt(PITCH.inertia * PITCH.angle_max / PITCH.torque))


@pytest.mark.parametrize("field, value", [("inertia", 0.0), ("angle_max", -0.1), ("torque", math.nan)])
def test_bad_flywheel_is_refused_by_name(field, value):
    kwargs = {"inertia": 0.3, "angle_max": 0.5, "torque": 20.0, field: value}
    with pytest.raises(ValueError, match=f"Flywheel1D.{field}"):
        Flywheel1D(**kwargs)


@pytest.mark.parametrize("name, args", [("mass", (0.0, HEIGHT, GRAVITY, PUSH_S, 0.0)),
                                        ("push_duration_s", (MASS, HEIGHT, GRAVITY, -1.0, 0.0)),
                                        ("latency_s", (MASS, HEIGHT, GRAVITY, PUSH_S, -0.01))])
def test_bad_arguments_are_refused_by_name(name, args):
    with pytest.raises(ValueError, match=name):
        flywheel_push_bound(PITCH, *args)


def test_lean_flywheel_leans_the_way_of_the_push_within_its_bounds_in_the_push_s_favour() -> None:
    """Pitch forward for 0 deg and backward for 180 deg; a lateral push takes the larger roll bound of the two
    stance feet (the left foot's bounds are mirrored on the right one); other directions are refused."""
    limits = NmpcLimits(pitch_range=(-0.2, 0.7), pitch_torque_range=(-20.0, 30.0), roll_range=(-0.1, 0.3),
                        roll_torque_range=(-50.0, 40.0))
    nmpc = NmpcConfig(limits=limits, inertia_x=0.5, inertia_y=0.3)
    forward, backward = lean_flywheel(nmpc, 0.0), lean_flywheel(nmpc, 180.0)
    assert (forward.inertia, forward.angle_max, forward.torque) == (0.3, 0.7, 30.0)
    assert (backward.angle_max, backward.torque) == (0.2, 20.0)
    for direction in (90.0, 270.0):
        lateral = lean_flywheel(nmpc, direction)
        assert (lateral.inertia, lateral.angle_max, lateral.torque) == (0.5, 0.3, 50.0)
    with pytest.raises(ValueError, match="45"):
        lean_flywheel(nmpc, 45.0)
