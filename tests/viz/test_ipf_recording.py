"""The recording of a real IPF run, read back: 100 Hz CoP / DCM, 10 Hz NMPC series, steps and push match the result."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.ipf import PUSH_SETTLE_S
from viz.entities import (
    E_COP,
    E_DCM,
    E_DCM_REGION,
    E_FINAL_DCM,
    E_FOOTSTEPS_LANDED,
    E_FOOTSTEPS_PLANNED,
    E_PUSH,
    SCALAR_ENTITIES,
    SLACK_NAMES,
)
from viz.ipf_recording import record_ipf
from viz.style import DEFAULT_RECORDING_STYLE
from viz.read import (
    has_blueprint,
    read_arrows_series,
    read_points_series,
    read_scalar_series,
    read_strips_series,
    recording_entities,
)

from viz_testing import NMPC_PERIOD_S, SERIES_PERIOD_S


@pytest.fixture(scope="module")
def ipf_recording(ipf_result, tmp_path_factory):
    return record_ipf(ipf_result, tmp_path_factory.mktemp("ipf") / "ipf.rrd")


def test_cop_and_dcm_are_the_100_hz_plant_samples(ipf_result, ipf_recording):
    plant = ipf_result.plant
    for key, values in (("cop_x", plant.cop[:, 0]), ("cop_y", plant.cop[:, 1]), ("dcm_x", plant.dcm[:, 0]),
                        ("dcm_y", plant.dcm[:, 1])):
        times, recorded = read_scalar_series(ipf_recording, SCALAR_ENTITIES[key])
        np.testing.assert_allclose(np.diff(times), SERIES_PERIOD_S, atol=1e-6)
        np.testing.assert_allclose(times, plant.t, atol=1e-9)
        np.testing.assert_allclose(recorded, values, rtol=0, atol=1e-12)
    # the 3-D points sit on the support height
    times, points = read_points_series(ipf_recording, E_COP)
    assert times.size == plant.t.size
    np.testing.assert_allclose(np.vstack(points), np.column_stack([plant.cop, plant.support_location[:, 2]]), atol=1e-6)
    _, dcm_points = read_points_series(ipf_recording, E_DCM)
    np.testing.assert_allclose(np.vstack(dcm_points)[:, :2], plant.dcm, atol=1e-6)


def test_support_bounds_reproduce_the_runs_cop_offset_figure(ipf_result, ipf_recording):
    """Max CoP offset from the support centre in the push window, per axis, from the recorded series."""
    push = ipf_result.push
    for col, axis in enumerate("xy"):
        times, cop = read_scalar_series(ipf_recording, SCALAR_ENTITIES[f"cop_{axis}"])
        _, lo = read_scalar_series(ipf_recording, SCALAR_ENTITIES[f"cop_{axis}_min"])
        _, hi = read_scalar_series(ipf_recording, SCALAR_ENTITIES[f"cop_{axis}_max"])
        np.testing.assert_allclose(hi - lo, 2 * ipf_result.sole_half_size[col])
        window = (times >= push.time_s) & (times < push.end_s + PUSH_SETTLE_S)
        offset = np.abs(cop - 0.5 * (lo + hi))[window].max()
        assert offset == pytest.approx(ipf_result.figures.max_cop_offset_push_window_m[col], abs=1e-9)


def test_nmpc_series_are_the_10_hz_updates(ipf_result, ipf_recording):
    u = ipf_result.updates
    for k, name in enumerate(SLACK_NAMES):
        times, values = read_scalar_series(ipf_recording, SCALAR_ENTITIES[f"slack_{name}"])
        np.testing.assert_allclose(times, u.t, atol=1e-9)
        np.testing.assert_allclose(np.diff(times), NMPC_PERIOD_S, atol=1e-6)
        np.testing.assert_allclose(values, u.slacks[:, k], atol=1e-15)
    np.testing.assert_allclose(read_scalar_series(ipf_recording, SCALAR_ENTITIES["solve_ms"])[1], u.solve_ms)
    np.testing.assert_allclose(read_scalar_series(ipf_recording, SCALAR_ENTITIES["iterations"])[1], u.iterations)
    np.testing.assert_allclose(read_scalar_series(ipf_recording, SCALAR_ENTITIES["final_dcm_offset_y"])[1],
                               u.final_dcm_offset[:, 1], atol=1e-15)
    np.testing.assert_allclose(read_scalar_series(ipf_recording, SCALAR_ENTITIES["final_dcm_offset_x_max"])[1],
                               u.dcm_bounds[:, 1], atol=1e-15)


def test_planned_footsteps_are_sole_rectangles_of_the_runs_foot(ipf_result, ipf_recording):
    u = ipf_result.updates
    times, strips = read_strips_series(ipf_recording, E_FOOTSTEPS_PLANNED)
    assert times.size == u.t.size and len(strips[0]) == u.step_locations.shape[1]
    rect = strips[0][0]
    np.testing.assert_allclose(rect[:4, :2].mean(axis=0), u.step_locations[0, 0, :2], atol=1e-6)
    np.testing.assert_allclose(np.ptp(rect[:, :2], axis=0), [0.20, 0.10], atol=1e-6)  # the IPF's 0.2 x 0.1 m sole


def test_steps_final_dcm_and_landed_feet(ipf_result, ipf_recording):
    steps = ipf_result.steps
    times, finals = read_points_series(ipf_recording, E_FINAL_DCM)
    np.testing.assert_allclose(times, [s.t_end for s in steps], atol=1e-9)
    assert finals[-1].shape == (len(steps), 3)  # every finished step's final DCM stays visible
    np.testing.assert_allclose(finals[-1][:, :2], [s.landing[:2] + s.final_dcm_offset for s in steps], atol=1e-6)
    _, regions = read_strips_series(ipf_recording, E_DCM_REGION)
    np.testing.assert_allclose(regions[-1][0][:, 0].min(), steps[-1].landing[0] + steps[-1].bounds[0], atol=1e-6)
    lift = DEFAULT_RECORDING_STYLE.footstep_lift_m
    for step, (region,) in zip(steps, regions):  # each region drawn just above its landing, as the footsteps
        np.testing.assert_allclose(region[:, 2], step.landing[2] + lift, atol=1e-6)
    assert any(step.landing[2] > 0.0 for step in steps)  # the stairs: a lift added to a height, not multiplied
    _, landed_offset = read_scalar_series(ipf_recording, SCALAR_ENTITIES["final_dcm_offset_x_landed"])
    np.testing.assert_allclose(landed_offset, [s.final_dcm_offset[0] for s in steps], atol=1e-12)
    entities = recording_entities(ipf_recording)
    assert {"world/terrain/stairs", E_FOOTSTEPS_LANDED, "world/footsteps/reference",
            SCALAR_ENTITIES["com_height_ref"]} <= entities


def test_push_is_drawn_only_while_it_acts(ipf_result, ipf_recording):
    push = ipf_result.push
    times, vectors = read_arrows_series(ipf_recording, E_PUSH)
    shown = times[[len(v) > 0 for v in vectors]]
    np.testing.assert_allclose(shown, push.time_s + SERIES_PERIOD_S * np.arange(10), atol=1e-9)
    times, force = read_scalar_series(ipf_recording, SCALAR_ENTITIES["push_force"])
    np.testing.assert_allclose(force[(times >= push.time_s) & (times < push.end_s - 1e-9)], push.force_N)
    assert np.all(force[(times < push.time_s) | (times >= push.end_s)] == 0.0)
    assert has_blueprint(ipf_recording)


def test_point_feet_have_a_zero_cop_region(point_feet_ipf_result, tmp_path):
    path = record_ipf(point_feet_ipf_result, tmp_path / "pf.rrd")
    _, lo = read_scalar_series(path, SCALAR_ENTITIES["cop_x_min"])
    _, hi = read_scalar_series(path, SCALAR_ENTITIES["cop_x_max"])
    np.testing.assert_allclose(lo, hi)
    _, strips = read_strips_series(path, E_FOOTSTEPS_PLANNED)
    assert np.ptp(strips[0][0][:, 0]) > 0.0  # a point foot is drawn as a small square, not a degenerate outline
