"""The planner's fast paths give the same bits as the plain formulas: the CoP rows written through strided views and
cached per-update parts, the cached gait quantities, the Python-float termination value and the CoP of eq. (1)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from planner_testing import walking_state

from planner import GaitSchedule, Nmpc, NmpcConfig, cop
from planner.constraints import CopConstraint
from planner.problem import UpdateData


def _bitwise_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """Same shape and the same bits (signed zeros included)."""
    return a.shape == b.shape and bool(np.all(a.view(np.uint64) == b.view(np.uint64)))


def _reference_cop(fam: CopConstraint, data: UpdateData, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(g(X), dg/dX) of (17) entry by entry, with the operations of the formulas in their written order."""
    lay, p, cfg = fam.layout, fam.prediction, fam.config
    n, nf = lay.horizon_steps, lay.num_future_steps
    ec = data.schedule.E_c
    acc = x[: 5 * n].reshape(5, n)
    steps = x[lay.all_steps].reshape(3, nf)
    rel = (p.pps @ data.x_hat[:3].T + p.ppu @ acc[:3].T - ec @ steps.T).T
    w = cfg.gravity + acc[2]
    e = rel[2]
    (pxmin, pxmax), (pymin, pymax) = cfg.effective_cop_bounds
    bounds = np.array([[pxmax], [pxmin], [pymax], [pymin]]) if data.cop_bounds is None else data.cop_bounds
    slacks = x[lay.slacks]  # xl, xu, yl, yu
    kx, ky = cfg.inertia_x / cfg.mass, cfg.inertia_y / cfg.mass
    value = np.zeros((4, n))
    jac = np.zeros((4 * n, lay.size))
    for block in range(4):
        axis, side = divmod(block, 2)
        s = 1.0 if side == 0 else -1.0
        xi = slacks[2 * axis + (1 - side)]
        u = rel[axis] - xi - bounds[block]
        moment = e * acc[axis] + (ky * acc[4] if axis == 0 else -kx * acc[3])
        value[block] = s * (u * w - moment)
        rows = slice(block * n, (block + 1) * n)
        own = w[:, None] * p.ppu
        own[np.arange(n), np.arange(n)] -= e
        jac[rows, lay.acc(axis)] = s * own
        vert = -s * (acc[axis][:, None] * p.ppu)
        vert[np.arange(n), np.arange(n)] += s * u
        jac[rows, lay.acc(2)] = vert
        jac[rows, lay.step(axis)] = -s * (w[:, None] * ec)
        jac[rows, lay.step(2)] = s * (acc[axis][:, None] * ec)
        jac[rows, lay.slacks.start + 2 * axis + (1 - side)] = -s * w
        angle = lay.acc(4) if axis == 0 else lay.acc(3)
        gain = -ky if axis == 0 else kx
        jac[rows, angle] = s * gain * np.eye(n)
    return value.ravel(), jac


def _nmpc_data(horizon_steps: int, num_future_steps: int) -> tuple[Nmpc, UpdateData, CopConstraint]:
    cfg = NmpcConfig.finite_feet(horizon_steps=horizon_steps, num_future_steps=num_future_steps)
    gait = GaitSchedule(step_period=0.4, terrain_heights=(0.0, 0.05, 0.10))
    nmpc = Nmpc(cfg, gait)
    data = nmpc.build_data(walking_state(cfg, gait, time=0.1, extra_velocity=(0.2, -0.1)))
    fam = next(f for f in nmpc.inequalities if isinstance(f, CopConstraint))
    return nmpc, data, fam


@pytest.mark.parametrize("layout", [(10, 2), (9, 3)])
def test_cop_rows_have_the_bits_of_the_plain_formulas(layout: tuple[int, int]) -> None:
    nmpc, data, fam = _nmpc_data(*layout)
    lay = nmpc.layout
    rng = np.random.default_rng(21)
    n = lay.horizon_steps
    region = np.vstack([0.1 + 0.05 * rng.random(n), -0.1 - 0.05 * rng.random(n),
                        0.05 + 0.05 * rng.random(n), -0.05 - 0.05 * rng.random(n)])
    for update in (data, replace(data, cop_bounds=region), data):  # a new update data refreshes the cached parts
        for _ in range(2):  # the same update data twice: the cached parts are reused
            x = np.zeros(lay.size)
            x[lay.all_acc] = rng.normal(0.0, 2.0, 5 * n)
            x[lay.acc(0)][:2] = 0.0  # zero accelerations: the signs of the zero products must match too
            x[lay.all_steps] = rng.normal(0.0, 0.2, 3 * lay.num_future_steps)
            x[lay.slacks] = rng.normal(0.0, 0.01, 4)
            value, jac = _reference_cop(fam, update, x)
            assert _bitwise_equal(fam.value(update, x), value)
            assert _bitwise_equal(fam.jacobian(update, x), jac)
            _, _, upper = fam.rows(update, x)
            assert _bitwise_equal(upper, jac @ x - value)


def test_reference_steps_and_terrain_come_fresh_from_the_caches() -> None:
    heights = (0.0, 0.05, 0.10)
    tabulated = GaitSchedule(step_length_pattern=(0.3, 0.0), terrain_heights=heights)
    by_function = replace(tabulated, terrain_heights=lambda j: heights[min(j, 2)])
    for gait in (tabulated, by_function):
        for _ in range(2):  # the second call reads the caches
            steps = gait.reference_step_locations(1, "right", np.array([1.0, -0.1, 0.02]), 3)
            m = np.arange(1, 4)
            np.testing.assert_array_equal(steps[:, 0], 1.0 + np.cumsum(gait.step_advance(1 + m)))
            np.testing.assert_array_equal(steps[:, 1], -0.1 + np.where(m % 2 == 1, gait.step_width, 0.0))
            np.testing.assert_array_equal(steps[:, 2], gait.terrain_height(1 + m))
            np.testing.assert_array_equal(gait.next_terrain_heights(1, 3), gait.terrain_height(1 + m))
            steps[:] = np.nan  # the caller owns the array: the caches stay intact


def test_termination_value_propagates_a_nan() -> None:
    nmpc, _, _ = _nmpc_data(10, 2)
    dx = np.zeros(nmpc.layout.size)
    dx[0] = np.nan
    eps, delta_max = nmpc._termination.values(dx)
    assert np.isnan(eps) and np.isnan(delta_max)


@pytest.mark.parametrize("rule", ["min_block", "max_block"])
def test_termination_values_are_numpys_block_maxima_and_pythons_min_and_max(rule: str) -> None:
    """(12) under both rules, compiled, against numpy's maximum.reduceat and Python's min and max over the free
    blocks (hip off: the body-angle blocks are fixed, and a NaN in them does not count)."""
    from planner import Strategies
    from planner.sqp import Termination

    cfg = NmpcConfig.finite_feet(strategies=Strategies(ankle=True, hip=False, step=True, height=True))
    nmpc = Nmpc(cfg.with_(sqp_termination=rule), GaitSchedule(step_period=0.4))
    termination: Termination = nmpc._termination
    blocks = nmpc.layout.blocks()
    starts = np.array([b.start for b in blocks])
    free = np.flatnonzero(termination.free_mask)
    assert free.size < len(blocks)  # the fixed blocks are left out
    rng = np.random.default_rng(3)
    for trial in range(20):
        dx = rng.normal(0.0, 10.0 ** rng.uniform(-9, 0), nmpc.layout.size)
        if trial % 4 == 1:
            dx[blocks[3].start + 2] = np.nan  # in a fixed block
        maxima = np.maximum.reduceat(np.abs(dx[: blocks[-1].stop]), starts)
        assert _bitwise_equal(termination.block_maxima(dx), maxima)
        per_block = maxima[free].tolist()
        expected = (max(per_block) if rule == "max_block" else min(per_block)), max(per_block)
        assert termination.values(dx) == expected


def test_cop_of_eq1_keeps_the_stacked_shape() -> None:
    args = {"mass": 30.0, "inertia_x": 1.0, "inertia_y": 2.0, "gravity": 9.81}
    point = cop(np.array([0.1, 0.2, 0.8]), np.array([0.5, -0.3, 0.2]), np.array([0.4, -0.6]), 0.05, **args)
    rows = cop(np.tile([0.1, 0.2, 0.8], (4, 1)), np.tile([0.5, -0.3, 0.2], (4, 1)), np.tile([0.4, -0.6], (4, 1)),
               np.full(4, 0.05), **args)
    assert point.shape == (2,) and rows.shape == (4, 2)
    denom = 9.81 + 0.2
    expected_x = 0.1 - (0.8 - 0.05) * 0.5 / denom - 2.0 * -0.6 / (30.0 * denom)
    assert point[0] == expected_x and np.all(rows == point)


def test_dcm_rows_have_the_bits_of_the_rows_at_tau() -> None:
    """The compiled DCM rows are x + x_dot / omega0 of :meth:`rows_at`, bit for bit, on and between the samples."""
    from planner.prediction import prediction_matrices

    p = prediction_matrices(0.1, 10)
    rng = np.random.default_rng(8)
    for tau in [0.1, 0.04, 1.0, 0.35, *rng.uniform(1e-3, 1.0, 20)]:
        omega0 = float(rng.uniform(2.5, 5.0))
        pps, ppu, pvs, pvu = p.rows_at(float(tau))
        state_row, input_row = p.dcm_rows_at(float(tau), omega0)
        assert _bitwise_equal(state_row, pps + pvs / omega0)
        assert _bitwise_equal(input_row, ppu + pvu / omega0)


def test_the_plan_has_the_bits_of_the_numpy_formulas() -> None:
    """The compiled world-frame plan: the predictions plus the origin, the CoP of eq. (1) by :func:`planner.cop`,
    the supports and footsteps, bit for bit, on a walking update with a push's velocity."""
    nmpc, _, _ = _nmpc_data(10, 2)
    cfg, lay = nmpc.config, nmpc.layout
    plan = nmpc.update(walking_state(cfg, nmpc.gait, time=0.1, extra_velocity=(0.4, -0.2)))
    data, x, p = nmpc.last_data, nmpc.last_solution, nmpc.prediction
    acc = x[lay.all_acc].reshape(5, -1)
    pos = p.pps @ data.x_hat.T + p.ppu @ acc.T
    vel = p.pvs @ data.x_hat.T + p.pvu @ acc.T
    steps_rel = x[lay.all_steps].reshape(3, -1).T
    support = data.schedule.E_c @ steps_rel + data.origin
    com_pos = pos[:, :3] + data.origin
    expected_cop = cop(com_pos, acc[:3].T.copy(), acc[3:].T.copy(), support[:, 2], mass=cfg.mass,
                       inertia_x=cfg.inertia_x, inertia_y=cfg.inertia_y, gravity=cfg.gravity)
    for got, expected in [(plan.com_pos, com_pos), (plan.com_vel, vel[:, :3]), (plan.com_acc, acc[:3].T),
                          (plan.theta, pos[:, 3:]), (plan.theta_rate, vel[:, 3:]), (plan.theta_acc, acc[3:].T),
                          (plan.cop, expected_cop), (plan.support_location, support),
                          (plan.step_locations, steps_rel + data.origin),
                          (plan.step_locations_ref, data.step_ref + data.origin),
                          (plan.com_ref, data.refs[:3].T + data.origin)]:
        assert _bitwise_equal(got, np.ascontiguousarray(expected))


def test_the_predicted_channel_costs_have_the_bits_of_the_numpy_formulas() -> None:
    """Gradient and constant of the position-tracking and velocity terms of (4), compiled, against numpy's products
    and sums (the first term tracks the references, the second a zero reference)."""
    from planner.costs import PositionTrackingCost, VelocityRegularisationCost

    nmpc, data, _ = _nmpc_data(10, 2)
    terms = [t for t in nmpc.cost_terms if isinstance(t, (PositionTrackingCost, VelocityRegularisationCost))]
    assert len(terms) == 2
    for term, reference in zip(terms, (data.refs, None)):
        residual = term._from_state @ data.x_hat.T
        if reference is not None:
            residual = residual - reference.T
        expected = np.zeros(nmpc.layout.size)
        expected[nmpc.layout.all_acc] = (term._from_input.T @ (residual * term.weights)).T.ravel()
        gradient, constant = term.gradient_and_constant(data)
        assert _bitwise_equal(gradient, expected)
        assert constant == float(0.5 * (term.weights * residual * residual).sum())


def _numpy_lip_reference(schedule, dt: float, omega0: float, com_xy: np.ndarray, footholds_xy: np.ndarray) -> np.ndarray:
    """(7)-(8) with numpy's array operations (the implementation before the compiled one)."""
    offsets = schedule.step_offset
    n_steps = schedule.step_durations.size
    f = footholds_xy[: n_steps + 1]
    pivots = f[:-1]
    mids = 0.5 * (pivots + f[1:])
    starts = np.concatenate((com_xy[None, :], mids[:-1]))
    durations = schedule.step_durations[:n_steps].copy()
    durations[0] = max(schedule.time_remaining, dt * 1e-9)
    later = durations[1:-1]
    if not later.size:
        step_start = np.array([0.0, schedule.time_remaining + 0.0])
    else:
        if (later == later[0]).all():
            elapsed = later[0] * np.arange(n_steps - 1)
        else:
            elapsed = np.concatenate([[0.0], np.cumsum(later)])
        step_start = np.concatenate([[0.0], schedule.time_remaining + elapsed])
    a = starts - pivots
    ch = np.cosh(omega0 * durations)[:, None]
    sh = np.sinh(omega0 * durations)[:, None]
    b = (mids - pivots - a * ch) / sh
    phase = omega0 * (np.arange(1, offsets.size + 1) * dt - step_start[offsets])[:, None]
    return pivots[offsets] + a[offsets] * np.cosh(phase) + b[offsets] * np.sinh(phase)


@pytest.mark.parametrize("step_ends", [(), (0.55,), (0.55, 0.9), (0.3, 0.62, 0.95)])
def test_the_lip_reference_has_the_bits_of_numpys_array_formulas(step_ends: tuple[float, ...]) -> None:
    """Over horizons of one to several steps, equal and adapted durations (the two ways the step starts are summed)."""
    from planner import horizon_schedule, lip_reference

    rng = np.random.default_rng(len(step_ends))
    for period, time in [(0.4, 0.05), (0.4, 0.37), (0.25, 0.1), (1.2, 0.2), (0.3, 0.5)]:
        gait = GaitSchedule(step_period=period, step_ends=step_ends)
        sched = horizon_schedule(gait, time, gait.step_index(time), "left", 0.0, 0.1, 10, 2, 0.8)
        footholds = rng.normal(0.0, 0.2, (sched.step_durations.size + 1, 2))
        com_xy = rng.normal(0.0, 0.05, 2)
        omega0 = float(rng.uniform(3.0, 4.0))
        assert _bitwise_equal(lip_reference(sched, 0.1, omega0, com_xy, footholds),
                              _numpy_lip_reference(sched, 0.1, omega0, com_xy, footholds))
        ending = replace(sched, time_remaining=0.0)  # the current step ends at the update: its shortest duration
        reference = lip_reference(ending, 0.1, omega0, com_xy, footholds)
        assert np.isfinite(reference).all()
        assert _bitwise_equal(reference, _numpy_lip_reference(ending, 0.1, omega0, com_xy, footholds))


@pytest.mark.parametrize("step_ends", [(), (0.55,), (0.3, 0.62, 0.95)])
def test_the_compiled_sample_mapping_follows_the_gaits_step_index(step_ends: tuple[float, ...]) -> None:
    """The footstep mapping's steps are :meth:`GaitSchedule.step_index` of the interval midpoints (times on and near
    the step boundaries, before the start and past the adapted steps), e_c and E_c the rows of (15)-(16)."""
    from planner.gait import _sample_steps

    gait = GaitSchedule(step_period=0.25, start_time=0.1, step_ends=step_ends)
    times = np.concatenate([np.linspace(-0.2, 2.0, 97), [0.35, 0.55, 0.62, 0.95, 0.95 - 5e-10, 1.2]])
    for current in (0, 1, 3):
        offset, foot, e_c, big_e_c, in_current, largest = _sample_steps(times, gait._ends_array, gait.step_period,
                                                                      gait.start_time, current, 2)
        expected = np.maximum(gait.step_index(times) - current, 0)
        np.testing.assert_array_equal(offset, expected)
        np.testing.assert_array_equal(foot, np.minimum(expected, 2))
        np.testing.assert_array_equal(e_c, (foot == 0).astype(float))
        np.testing.assert_array_equal(big_e_c, (foot[:, None] == np.arange(1, 3)[None, :]).astype(float))
        assert (in_current, largest) == (int(np.count_nonzero(expected == 0)), int(expected.max()))


def test_the_state_bound_rows_and_the_footstep_cost_have_the_bits_of_numpys_formulas() -> None:
    """The compiled bounds of the CoM height band and the body angles, the DCM rows (10) and the footstep-tracking
    term of (4), against the numpy expressions they replace, on an update with a measured body rotation."""
    from planner.constraints import BodyAngleConstraint, ComHeightBandConstraint, DcmOffsetConstraint
    from planner.costs import FootstepTrackingCost

    nmpc, _, _ = _nmpc_data(10, 2)
    state = walking_state(nmpc.config, nmpc.gait, time=0.1, extra_velocity=(0.2, -0.1))
    data = nmpc.build_data(replace(state, theta=np.array([0.03, -0.05]), theta_rate=np.array([0.4, -0.7])))
    p, x0 = nmpc.prediction, np.zeros(nmpc.layout.size)
    families = {type(f): f for f in nmpc.inequalities}
    band = families[ComHeightBandConstraint]
    _, lower, upper = band.rows(data, x0)
    centre = data.schedule.sample_terrain + data.schedule.com_height - p.pps @ data.x_hat[2]
    h = nmpc.config.limits.com_height_band
    assert _bitwise_equal(lower, centre - h) and _bitwise_equal(upper, centre + h)
    angles = families[BodyAngleConstraint]
    _, lower, upper = angles.rows(data, x0)
    fixed_lower, fixed_upper = angles._bounds(data.schedule.sample_left)
    free = np.concatenate([angles._pps_all @ data.x_hat[3], angles._pps_all @ data.x_hat[4]])
    assert _bitwise_equal(lower, fixed_lower - free) and _bitwise_equal(upper, fixed_upper - free)
    assert data.schedule.step_end_in_horizon
    c, lower, upper = families[DcmOffsetConstraint].rows(data, x0)
    state_row, input_row = p.dcm_rows_at(data.schedule.time_remaining, data.omega0)
    lay = nmpc.layout
    for axis in (0, 1):
        expected = np.zeros(lay.size)
        expected[lay.acc(axis)] = input_row
        expected[lay.step(axis).start] = -1.0
        assert _bitwise_equal(c[axis], expected)
        offset = state_row @ data.x_hat[axis]
        assert lower[axis] == data.dcm_bounds[2 * axis] - offset and upper[axis] == data.dcm_bounds[2 * axis + 1] - offset
    term = next(t for t in nmpc.cost_terms if isinstance(t, FootstepTrackingCost))
    gradient, constant = term.gradient_and_constant(data)
    expected = np.zeros(lay.size)
    expected[lay.all_steps] = -(data.step_ref * term.weights).T.ravel()
    assert _bitwise_equal(gradient, expected)
    assert constant == float(0.5 * (term.weights * data.step_ref * data.step_ref).sum())


def test_the_rows_scaling_has_the_bits_of_numpys_and_scales_a_zero_row_by_one() -> None:
    """Each row times D, divided by its infinity norm (a zero row by 1, a row with a NaN made all NaN), as numpy's
    formulas give it; the rows and their bounds copied at their place in the buffers."""
    from planner.qp_assembly import _copy_scaled_rows

    rng = np.random.default_rng(12)
    rows = rng.normal(size=(5, 4))
    rows[1] = 0.0
    rows[3, 2] = np.nan
    lower, upper = rng.normal(size=5) - 1.0, rng.normal(size=5) + 1.0
    var_scale = rng.uniform(0.5, 2.0, 4)
    c, c_scaled = np.full((7, 4), 9.0), np.full((7, 4), 9.0)
    l, u, inv_norm = np.full(7, 9.0), np.full(7, 9.0), np.full(7, 9.0)
    _copy_scaled_rows(rows, lower, upper, 2, c, l, u, c_scaled, inv_norm, var_scale)
    scaled = rows * var_scale
    norm = np.maximum.reduce(np.abs(scaled), axis=1)
    norm[norm == 0.0] = 1.0
    assert _bitwise_equal(inv_norm[2:], 1.0 / norm) and inv_norm[3] == 1.0
    assert _bitwise_equal(c_scaled[2:], scaled * (1.0 / norm)[:, None])
    assert _bitwise_equal(c[2:], rows) and _bitwise_equal(l[2:], lower) and _bitwise_equal(u[2:], upper)
    assert (c[:2] == 9.0).all() and (c_scaled[:2] == 9.0).all() and (inv_norm[:2] == 9.0).all()
