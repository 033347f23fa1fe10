"""The recording of a real closed-loop run, read back: 100 Hz CoP / DCM, 10 Hz NMPC series and the push match the
result; sizes and limits come from the MuJoCo model (its cost is measured by benchmarks/recording_cost.py)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from sim.scene import RobotFacts, load_model
from viz.closed_loop_recording import record_closed_loop
from viz.closed_loop_view import ClosedLoopView
from viz.entities import (
    E_COP,
    E_COP_PLANNED,
    E_DCM,
    E_FINAL_DCM,
    E_FOOTSTEPS_PLANNED,
    E_PUSH,
    ROBOT_ROOT,
    SCALAR_ENTITIES,
    SLACK_NAMES,
    torque_ratio_entity,
)
from viz.geometry import support_bounds, support_height
from viz.read import (
    count_timed_rows,
    has_blueprint,
    read_arrows_series,
    read_points_series,
    read_scalar_series,
    read_strips_series,
    recording_entities,
)
from viz_testing import CLOSED_LOOP_DURATION_S, NMPC_PERIOD_S, SERIES_PERIOD_S

@pytest.fixture(scope="module")
def recording(closed_loop_result, mj_model, tmp_path_factory):
    return record_closed_loop(closed_loop_result, tmp_path_factory.mktemp("cl") / "cl.rrd", mj_model)


def test_cop_and_dcm_are_the_100_hz_samples(closed_loop_result, recording):
    s = closed_loop_result.loop.series
    np.testing.assert_allclose(np.diff(s.t), SERIES_PERIOD_S, atol=1e-9)
    for key, values in (("cop_x", s.cop[:, 0]), ("cop_y", s.cop[:, 1]), ("dcm_x", s.dcm[:, 0]),
                        ("dcm_y", s.dcm[:, 1])):
        valid = np.isfinite(values)  # no CoP while no foot touches
        assert valid.sum() > 0.9 * s.t.size, key
        times, recorded = read_scalar_series(recording, SCALAR_ENTITIES[key])
        np.testing.assert_allclose(times, s.t[valid], atol=1e-9)
        np.testing.assert_allclose(recorded, values[valid], rtol=0, atol=1e-12)
    times, points = read_points_series(recording, E_COP)
    assert times.size == s.t.size
    np.testing.assert_allclose(np.vstack([p for p in points if len(p)])[:, :2], s.cop[np.isfinite(s.cop[:, 0])],
                               atol=1e-6)
    _, dcm_points = read_points_series(recording, E_DCM)
    np.testing.assert_allclose(np.vstack(dcm_points)[:, :2], s.dcm, atol=1e-6)


def test_nmpc_series_are_the_10_hz_updates(closed_loop_result, recording):
    n = closed_loop_result.nmpc.series
    assert n.t.size == round(CLOSED_LOOP_DURATION_S / NMPC_PERIOD_S)
    for k, name in enumerate(SLACK_NAMES):
        times, values = read_scalar_series(recording, SCALAR_ENTITIES[f"slack_{name}"])
        np.testing.assert_allclose(times, n.t, atol=1e-9)
        np.testing.assert_allclose(values, n.slacks[:, k], atol=1e-15)
    checks = (("solve_ms", n.solve_ms), ("iterations", n.iterations), ("final_dcm_offset_x", n.final_dcm_offset[:, 0]),
              ("final_dcm_offset_y_min", n.dcm_bounds[:, 2]), ("cop_x_planned", n.planned_cop[:, 0]),
              ("footstep_adjustment_y", n.step_location[:, 1] - n.step_location_ref[:, 1]))
    for key, values in checks:
        times, recorded = read_scalar_series(recording, SCALAR_ENTITIES[key])
        np.testing.assert_allclose(times, n.t, atol=1e-9)
        np.testing.assert_allclose(recorded, values, atol=1e-12, err_msg=key)
    for k, axis in enumerate("xy"):  # NaN at the first update, which no plan foresaw: not recorded
        times, recorded = read_scalar_series(recording, SCALAR_ENTITIES[f"dcm_error_{axis}"])
        assert np.isnan(n.dcm_error[0, k]) and np.isfinite(n.dcm_error[1:, k]).all()
        np.testing.assert_allclose(times, n.t[1:], atol=1e-9)
        np.testing.assert_allclose(recorded, n.dcm_error[1:, k], atol=1e-12, err_msg=axis)
    _, ok = read_scalar_series(recording, SCALAR_ENTITIES["status_ok"])
    np.testing.assert_array_equal(ok, [status == "solved" for status in n.status])
    _, finals = read_points_series(recording, E_FINAL_DCM)
    np.testing.assert_allclose(np.vstack(finals)[:, :2], n.step_location[:, :2] + n.final_dcm_offset, atol=1e-6)
    _, planned = read_points_series(recording, E_COP_PLANNED)
    np.testing.assert_allclose(np.vstack(planned)[:, :2], n.planned_cop, atol=1e-6)


def test_push_force_and_arrow_cover_the_applied_push(closed_loop_result, recording):
    push = closed_loop_result.push.push
    times, force = read_scalar_series(recording, SCALAR_ENTITIES["push_force"])
    acting = times[force > 0.0]
    np.testing.assert_allclose(acting, push.time_s + SERIES_PERIOD_S * np.arange(10), atol=1e-9)
    np.testing.assert_allclose(force[force > 0.0], push.force_N)
    times, vectors = read_arrows_series(recording, E_PUSH)
    shown = [v for v in vectors if len(v)]
    np.testing.assert_allclose(times[[len(v) > 0 for v in vectors]], acting, atol=1e-9)
    np.testing.assert_allclose(shown[0][0] / np.linalg.norm(shown[0][0]), push.force / push.force_N, atol=1e-12)


def test_robot_torques_and_support_come_from_the_model(closed_loop_result, recording, mj_model):
    s = closed_loop_result.loop.series
    assert count_timed_rows(recording, f"{ROBOT_ROOT}/Waist", "Transform3D:translation") == s.t.size
    entities = recording_entities(recording)
    ratios = {e for e in entities if e.startswith("plots/torque_ratio/") and not e.endswith(("max", "min"))}
    assert len(ratios) == mj_model.nu
    name = mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_ACTUATOR, 3)
    _, ratio = read_scalar_series(recording, torque_ratio_entity(name))
    np.testing.assert_allclose(ratio, s.tau[:, 3] / mj_model.actuator_ctrlrange[3, 1], atol=1e-12)
    bounds = support_bounds(s.sole_pos, s.in_contact, RobotFacts.from_model(mj_model).sole_half_sizes)
    times, y_max = read_scalar_series(recording, SCALAR_ENTITIES["cop_y_max"])
    np.testing.assert_allclose(y_max, bounds[np.isfinite(bounds[:, 3]), 3], atol=1e-9)
    _, strips = read_strips_series(recording, E_FOOTSTEPS_PLANNED)
    np.testing.assert_allclose(np.ptp(strips[0][0][:, :2], axis=0), 2 * RobotFacts.from_model(mj_model).sole_half_sizes[0])
    assert has_blueprint(recording)


def test_point_feet_model_gives_a_point_support_region(closed_loop_result, tmp_path):
    path = record_closed_loop(closed_loop_result, tmp_path / "pf.rrd", load_model(feet="point"))
    s = closed_loop_result.loop.series
    single = s.in_contact.sum(axis=1) == 1
    _, lo = read_scalar_series(path, SCALAR_ENTITIES["cop_x_min"])
    _, hi = read_scalar_series(path, SCALAR_ENTITIES["cop_x_max"])
    in_contact = s.in_contact.any(axis=1)
    np.testing.assert_allclose(lo[single[in_contact]], hi[single[in_contact]])  # one point foot: zero width


def test_bad_results_are_refused(closed_loop_result, mj_model, tmp_path):
    series = closed_loop_result.loop.series
    narrow = dataclasses.replace(closed_loop_result, loop=dataclasses.replace(
        closed_loop_result.loop, series=dataclasses.replace(series, tau=series.tau[:, :3])))
    with pytest.raises(ValueError, match="tau"):
        record_closed_loop(narrow, tmp_path / "bad.rrd", mj_model)
    without = dataclasses.replace(closed_loop_result, loop=dataclasses.replace(closed_loop_result.loop, series=None))
    with pytest.raises(ValueError, match="record_series"):
        record_closed_loop(without, tmp_path / "none.rrd", mj_model)


def test_whole_body_qp_failures_are_marked(closed_loop_result, mj_model, tmp_path):
    loop = closed_loop_result.loop
    failing = dataclasses.replace(closed_loop_result, loop=dataclasses.replace(
        loop, solver=dataclasses.replace(loop.solver, qp_failures=2, qp_failure_times_s=(0.5, 1.25))))
    path = record_closed_loop(failing, tmp_path / "failing.rrd", mj_model)
    times, flags = read_scalar_series(path, SCALAR_ENTITIES["wbc_qp_failed"])
    np.testing.assert_allclose(times, [0.5, 1.25], atol=1e-9)
    np.testing.assert_array_equal(flags, [1.0, 1.0])
    assert "logs/status/wbc" in recording_entities(path)


def test_the_angular_momentum_chain_and_the_torque_limits_are_recorded(closed_loop_result, recording):
    """The hip strategy's chain, planned against measured, at every 100 Hz sample (issue 15's recording), and the
    torque ratio's limits as lines over the whole run."""
    s = closed_loop_result.loop.series
    assert s.angular_momentum.shape[0] == s.t.size
    for k, axis in enumerate("xy"):
        for key, values in ((f"angular_momentum_{axis}", s.angular_momentum[:, k]),
                            (f"angular_momentum_{axis}_ref", s.angular_momentum_ref[:, k]),
                            (f"angular_momentum_rate_{axis}_ref", s.angular_momentum_rate_ref[:, k]),
                            (f"angular_momentum_rate_{axis}_qp", s.angular_momentum_rate_qp[:, k]),
                            (f"angular_momentum_rate_{axis}_contact", s.angular_momentum_rate_contact[:, k]),
                            (f"cmp_offset_{axis}", s.cmp_offset[:, k]), (f"cmp_offset_{axis}_ref", s.cmp_offset_ref[:, k])):
            times, recorded = read_scalar_series(recording, SCALAR_ENTITIES[key])
            valid = np.isfinite(values)
            assert valid.any(), key
            np.testing.assert_allclose(times, s.t[valid], atol=1e-9, err_msg=key)
            np.testing.assert_allclose(recorded, values[valid], rtol=0, atol=1e-12, err_msg=key)
    for key, value in (("torque_ratio_limit_max", 1.0), ("torque_ratio_limit_min", -1.0)):
        times, recorded = read_scalar_series(recording, SCALAR_ENTITIES[key])
        np.testing.assert_allclose(times, s.t[[0, -1]], atol=1e-9)
        np.testing.assert_array_equal(recorded, [value, value])


def test_a_series_without_momentum_samples_records_no_momentum(closed_loop_result, mj_model, tmp_path):
    s = closed_loop_result.loop.series
    empty = np.zeros((0, 3))
    fields = {name: empty for name in ("angular_momentum", "angular_momentum_ref", "angular_momentum_rate_ref",
                                       "angular_momentum_rate_qp", "angular_momentum_rate_contact", "cmp_offset",
                                       "cmp_offset_ref")}
    without = dataclasses.replace(closed_loop_result, loop=dataclasses.replace(
        closed_loop_result.loop, series=dataclasses.replace(s, **fields)))
    path = record_closed_loop(without, tmp_path / "no_momentum.rrd", mj_model)
    entities = recording_entities(path)
    assert not any(entity.startswith(("plots/angular_momentum", "plots/cmp_offset")) for entity in entities)
    assert SCALAR_ENTITIES["cop_x"] in entities


def test_the_com_height_is_recorded_above_the_supporting_soles(closed_loop_result, recording):
    s = closed_loop_result.loop.series
    ground = support_height(s.sole_pos, s.in_contact)
    for key, values in (("com_height", s.com[:, 2] - ground), ("com_height_ref", s.com_ref[:, 2] - ground)):
        times, recorded = read_scalar_series(recording, SCALAR_ENTITIES[key])
        np.testing.assert_allclose(times, s.t, atol=1e-9)
        np.testing.assert_allclose(recorded, values, rtol=0, atol=1e-12, err_msg=key)


def test_each_planned_footstep_has_the_size_of_the_swing_foot(closed_loop_result, mj_model):
    """With soles of two sizes, each update's footstep is drawn with the sole of the foot it is planned for (the
    swing foot, opposite the update's support side)."""
    view = ClosedLoopView.of(closed_loop_result, RobotFacts.from_model(mj_model))
    sizes = np.array([[0.10, 0.05], [0.12, 0.06]])  # left, right
    halves = dataclasses.replace(view, sole_half_sizes=sizes).swing_half_sizes()
    support = view.nmpc.support_side
    assert {"left", "right"} <= set(support)
    np.testing.assert_array_equal(halves, [sizes[1] if side == "left" else sizes[0] for side in support])
