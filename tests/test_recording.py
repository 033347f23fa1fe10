"""Rerun recordings read back without a viewer: CoP / DCM series exist, one sample per period, values match."""

from __future__ import annotations

import time

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader

from sim.recording import (
    E_COP,
    E_DCM,
    E_FINAL_DCM,
    E_PUSH,
    ROBOT_ROOT,
    SCALAR_ENTITIES,
    SLACK_NAMES,
    ipf_context,
    read_points_series,
    read_scalar_series,
    record_closed_loop_result,
    record_ipf_result,
    recording_entities,
    support_bounds,
    terrain_boxes_from_footholds,
)

SERIES_PERIOD_S = 0.01
"""Documented sampling period of the plant / closed-loop series (100 Hz)."""
NMPC_PERIOD_S = 0.1
"""Documented period of the NMPC updates (10 Hz)."""
IPF_DURATION_S = 3.0
"""Simulated time of the real IPF run of these tests (covers the push at 2 s) [s]."""


@pytest.fixture(scope="module")
def ipf_result() -> dict:
    from planner.ipf_scenarios import run_ipf_scenario

    return run_ipf_scenario("ipf-stairs-push", duration_s=IPF_DURATION_S)


def synthetic_closed_loop_result(model: mujoco.MjModel, duration_s: float, *, with_optional: bool = True,
                                 push_window: tuple[float, float] = (0.2, 0.3)) -> dict:
    """A closed-loop result shaped like ``run_wbc_scenario``'s, with the keys the lead adds (100 Hz, 10 Hz NMPC)."""
    rng = np.random.default_rng(0)
    n = int(round(duration_s / SERIES_PERIOD_S))
    t = np.arange(n) * SERIES_PERIOD_S
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "stand")
    q0 = model.key_qpos[key].copy()
    qpos = np.tile(q0, (n, 1))
    qpos[:, 0] += 0.05 * t
    com = np.column_stack([0.05 * t, 0.03 * np.sin(2 * np.pi * t), np.full(n, 0.5)])
    left_contact = (t % 0.8) < 0.5
    right_contact = ((t + 0.4) % 0.8) < 0.5
    soles = np.stack([np.column_stack([0.05 * t, np.full(n, 0.07), np.zeros(n)]),
                      np.column_stack([0.05 * t, np.full(n, -0.07), np.zeros(n)])], axis=1)
    series = {
        "t": t.tolist(),
        "com": com.tolist(),
        "com_ref": com.tolist(),
        "base_rpy": (0.01 * rng.standard_normal((n, 3))).tolist(),
        "body_rpy_ref": np.zeros((n, 3)).tolist(),
        "in_contact": np.column_stack([left_contact, right_contact]).tolist(),
        "load": np.column_stack([left_contact, right_contact]).astype(float).tolist(),
        "measured_normal_force": (300.0 * np.column_stack([left_contact, right_contact])).tolist(),
        "sole_pos": soles.tolist(),
    }
    result = {"scenario": "step-in-place", "planner": "nmpc", "feet": "finite", "fell": False, "series": series,
              "push": {"force_N": 150.0, "start_s": push_window[0], "duration_s": push_window[1] - push_window[0]}}
    if with_optional:
        push = np.zeros((n, 3))
        push[(t >= push_window[0]) & (t < push_window[1]), 0] = 150.0
        series.update({
            "qpos": qpos.tolist(),
            "cop": (com[:, :2] + 0.01 * rng.standard_normal((n, 2))).tolist(),
            "cop_planned": com[:, :2].tolist(),
            "dcm": (com[:, :2] + 0.02).tolist(),
            "tau": rng.uniform(-30.0, 30.0, (n, model.nu)).tolist(),
            "push_force": push.tolist(),
        })
        ut = t[:: int(round(NMPC_PERIOD_S / SERIES_PERIOD_S))]
        m = ut.size
        result["nmpc"] = {
            "t": ut.tolist(),
            "slacks": (0.001 * rng.standard_normal((m, 4))).tolist(),
            "step_location": np.column_stack([ut * 0.05 + 0.1, np.full(m, 0.07), np.zeros(m)]).tolist(),
            "step_location_ref": np.column_stack([ut * 0.05 + 0.12, np.full(m, 0.07), np.zeros(m)]).tolist(),
            "final_dcm_offset": np.tile([0.01, -0.005], (m, 1)).tolist(),
            "dcm_bounds": np.tile([-0.02, 0.03, -0.01, 0.02], (m, 1)).tolist(),
            "planned_cop": com[:: int(round(NMPC_PERIOD_S / SERIES_PERIOD_S)), :2].tolist(),
            "support_location": np.zeros((m, 3)).tolist(),
            "solve_ms": rng.uniform(2.0, 5.0, m).tolist(),
            "iterations": [3] * m,
            "status": ["solved"] * (m - 1) + ["qp_failed_max_iter"],
        }
    return result


# -- IPF ---------------------------------------------------------------------------------------------------------
def test_ipf_recording_cop_dcm_match_result(ipf_result, tmp_path):
    path = record_ipf_result(ipf_result, tmp_path / "ipf.rrd")
    series = ipf_result["series"]
    t = np.asarray(series["t"])
    cop = np.asarray(series["cop"])
    dcm = np.asarray(series["dcm"])
    for key, values in (("cop_x", cop[:, 0]), ("cop_y", cop[:, 1]), ("dcm_x", dcm[:, 0]), ("dcm_y", dcm[:, 1])):
        times, recorded = read_scalar_series(path, SCALAR_ENTITIES[key])
        assert times.size == t.size, key
        np.testing.assert_allclose(np.diff(times), SERIES_PERIOD_S, atol=1e-6)
        np.testing.assert_allclose(times, t, atol=1e-9)
        np.testing.assert_allclose(recorded, values, rtol=0, atol=1e-12)
    # the run's JSON figures follow from the recorded series: max CoP offset from the support centre in the
    # push window [start, start + duration + settle) s, per axis
    from planner.ipf_scenarios import PUSH_SETTLE_S

    ctx = ipf_context(ipf_result)
    assert ctx.push_start_s == pytest.approx(2.0) and ctx.push_force_N == (180.0, 100.0, 0.0)
    window_end = ctx.push_start_s + ctx.push_duration_s + PUSH_SETTLE_S
    for axis, col in (("x", 0), ("y", 1)):
        times, recorded = read_scalar_series(path, SCALAR_ENTITIES[f"cop_{axis}"])
        _, lo = read_scalar_series(path, SCALAR_ENTITIES[f"cop_{axis}_min"])
        _, hi = read_scalar_series(path, SCALAR_ENTITIES[f"cop_{axis}_max"])
        window = (times >= ctx.push_start_s) & (times < window_end)
        offset = np.abs(recorded - 0.5 * (lo + hi))[window].max()
        assert offset == pytest.approx(ipf_result["max_cop_offset_push_window_m"][col], abs=1e-9)
    # the 3-D points sit on the support height
    times, points = read_points_series(path, E_COP)
    assert times.size == t.size
    support_z = np.asarray(series["support_location"])[:, 2]
    np.testing.assert_allclose(np.vstack(points), np.column_stack([cop, support_z]), atol=1e-6)
    _, dcm_points = read_points_series(path, E_DCM)
    np.testing.assert_allclose(np.vstack(dcm_points)[:, :2], dcm, atol=1e-6)


def test_ipf_recording_nmpc_steps_push_and_blueprint(ipf_result, tmp_path):
    path = record_ipf_result(ipf_result, tmp_path / "ipf.rrd")
    series = ipf_result["series"]
    ut = np.asarray(series["update_t"])
    for name in SLACK_NAMES:
        times, values = read_scalar_series(path, SCALAR_ENTITIES[f"slack_{name}"])
        np.testing.assert_allclose(np.diff(times), NMPC_PERIOD_S, atol=1e-6)
        assert times.size == ut.size
    slacks = np.asarray(series["slacks"])
    np.testing.assert_allclose(read_scalar_series(path, SCALAR_ENTITIES["slack_xi_xu"])[1], slacks[:, 1], atol=1e-15)
    _, solve = read_scalar_series(path, SCALAR_ENTITIES["solve_ms"])
    np.testing.assert_allclose(solve, series["solve_ms"])
    # the final DCM of every finished step, cumulated
    times, finals = read_points_series(path, E_FINAL_DCM)
    steps = ipf_result["steps"]
    assert times.size == len(steps) and finals[-1].shape == (len(steps), 3)
    last = steps[-1]
    np.testing.assert_allclose(finals[-1][-1, :2], np.add(last["landing"][:2], last["final_dcm_offset"]), atol=1e-6)
    # the push arrow is drawn only while the push acts (2.0-2.1 s)
    from rerun.chunk import RrdReader as Reader

    rows = []
    for chunk in Reader(str(path)).stream().to_chunks():
        if chunk.entity_path == f"/{E_PUSH}":
            batch = chunk.to_record_batch()
            if "sim_time" in batch.schema.names:
                times_ns = batch.column("sim_time").cast("int64").to_numpy(zero_copy_only=False)
                rows += [(tt * 1e-9, len(v or [])) for tt, v in zip(times_ns, batch.column("Arrows3D:vectors").to_pylist())]
    shown = [tt for tt, count in rows if count]
    assert shown and min(shown) >= 2.0 - 1e-9 and max(shown) < 2.1
    # planned footsteps: one sole rectangle (0.20 x 0.10 m) per planned step, per update
    strips = []
    for chunk in RrdReader(str(path)).stream().to_chunks():
        if chunk.entity_path == "/world/footsteps/planned":
            batch = chunk.to_record_batch()
            if "sim_time" in batch.schema.names:
                strips += batch.column("LineStrips3D:strips").to_pylist()
    planned = np.asarray(series["step_locations"])
    assert len(strips) == ut.size and len(strips[0]) == planned.shape[1]
    rect = np.asarray(strips[0][0])
    np.testing.assert_allclose(rect[:4, :2].mean(axis=0), planned[0, 0, :2], atol=1e-6)
    np.testing.assert_allclose(np.ptp(rect[:, :2], axis=0), [0.20, 0.10], atol=1e-6)
    entities = recording_entities(path)
    assert {"world/terrain/stairs", "world/footsteps/planned", "world/footsteps/reference",
            "world/final_dcm/bound_region", "plots/com_height/reference"} <= entities
    assert RrdReader(str(path)).blueprints(), "no default blueprint stored"


def test_terrain_boxes_from_footholds():
    footholds = np.array([[0.0, 0.07, 0.0], [0.15, -0.07, 0.05], [0.3, 0.07, 0.1], [0.45, -0.07, 0.1]])
    centers, halves = terrain_boxes_from_footholds(footholds)
    assert centers.shape == (2, 3)
    np.testing.assert_allclose(centers[:, 2] + halves[:, 2], [0.05, 0.1])  # tops at the foothold heights
    np.testing.assert_allclose(centers[0, 0] - halves[0, 0], 0.075)  # tread starts halfway between footholds


# -- closed loop -------------------------------------------------------------------------------------------------
def test_closed_loop_recording_reads_back(mj_model, tmp_path):
    result = synthetic_closed_loop_result(mj_model, 1.0)
    path = record_closed_loop_result(result, tmp_path / "cl.rrd", mj_model)
    series = result["series"]
    t = np.asarray(series["t"])
    for key, name, col in (("cop_x", "cop", 0), ("cop_y", "cop", 1), ("dcm_x", "dcm", 0), ("dcm_y", "dcm", 1),
                           ("cop_x_planned", "cop_planned", 0)):
        times, values = read_scalar_series(path, SCALAR_ENTITIES[key])
        np.testing.assert_allclose(times, t, atol=1e-9)
        np.testing.assert_allclose(values, np.asarray(series[name])[:, col], atol=1e-12)
    # support bounds: the axis-aligned box of the soles in contact
    bounds = support_bounds(np.asarray(series["sole_pos"]), np.asarray(series["in_contact"]), np.tile([0.1, 0.05], (2, 1)))
    np.testing.assert_allclose(read_scalar_series(path, SCALAR_ENTITIES["cop_y_max"])[1], bounds[:, 3], atol=1e-9)
    # robot body poses: one per qpos sample
    pelvis = f"/{ROBOT_ROOT}/Waist"
    rows = 0
    for chunk in RrdReader(str(path)).stream().to_chunks():
        if chunk.entity_path == pelvis and "Transform3D:translation" in chunk.to_record_batch().schema.names:
            rows += chunk.to_record_batch().num_rows
    assert rows == t.size
    entities = recording_entities(path)
    torque_entities = {e for e in entities if e.startswith("plots/torque_ratio/") and not e.endswith(("max", "min"))}
    assert len(torque_entities) == mj_model.nu
    assert {E_PUSH, "world/final_dcm/bound_region", "world/footsteps/planned", "logs/status"} <= entities
    ut = np.asarray(result["nmpc"]["t"])
    times, ok = read_scalar_series(path, SCALAR_ENTITIES["status_ok"])
    np.testing.assert_allclose(times, ut)
    assert ok[-1] == 0.0 and ok[0] == 1.0


def test_closed_loop_recording_without_optional_keys(mj_model, tmp_path):
    result = synthetic_closed_loop_result(mj_model, 0.5, with_optional=False)
    path = record_closed_loop_result(result, tmp_path / "plain.rrd", mj_model)
    entities = recording_entities(path)
    assert SCALAR_ENTITIES["com_height"] in entities
    assert SCALAR_ENTITIES["cop_x"] not in entities and E_PUSH not in entities
    assert any(e.startswith(ROBOT_ROOT) for e in entities)  # the robot is drawn in its keyframe


def test_closed_loop_recording_rejects_bad_input(mj_model, tmp_path):
    result = synthetic_closed_loop_result(mj_model, 0.2)
    result["series"]["tau"] = np.zeros((len(result["series"]["t"]), 3)).tolist()
    with pytest.raises(ValueError, match="tau"):
        record_closed_loop_result(result, tmp_path / "bad.rrd", mj_model)
    with pytest.raises(ValueError, match="series"):
        record_closed_loop_result({"scenario": "stand"}, tmp_path / "bad2.rrd", mj_model)
    result = synthetic_closed_loop_result(mj_model, 0.2)
    result["series"]["cop"] = result["series"]["cop"][:-1]
    with pytest.raises(ValueError, match="'cop'"):
        record_closed_loop_result(result, tmp_path / "bad3.rrd", mj_model)


def test_recording_cost_of_a_10_s_run_is_small(mj_model, tmp_path):
    """Recording a 10 s closed-loop run (1000 samples, robot poses, 23 torques) must cost < 10 % of 10 s."""
    duration = 10.0
    result = synthetic_closed_loop_result(mj_model, duration)
    start = time.perf_counter()
    record_closed_loop_result(result, tmp_path / "ten.rrd", mj_model)
    elapsed = time.perf_counter() - start
    assert elapsed < 0.1 * duration, f"recording took {elapsed:.2f} s"


def test_closed_loop_cop_without_contact_is_skipped(mj_model, tmp_path):
    """``cop`` is null while no foot touches: those samples are left out of the series and draw no point."""
    result = synthetic_closed_loop_result(mj_model, 0.3)
    cop = result["series"]["cop"]
    for i in (5, 6, 7):
        cop[i] = None
    path = record_closed_loop_result(result, tmp_path / "gap.rrd", mj_model)
    t = np.asarray(result["series"]["t"])
    valid = np.array([row is not None for row in cop])
    times, values = read_scalar_series(path, SCALAR_ENTITIES["cop_x"])
    np.testing.assert_allclose(times, t[valid])
    np.testing.assert_allclose(values, [row[0] for row in cop if row is not None])
    point_times, points = read_points_series(path, E_COP)
    assert point_times.size == t.size and [len(p) for p in points[5:8]] == [0, 0, 0]


def test_real_closed_loop_run_recording(mj_model, tmp_path):
    """A short real MuJoCo run: the recorded CoP / DCM are the run's 100 Hz samples (where a CoP exists)."""
    from sim.loop import run_wbc_scenario

    result = run_wbc_scenario("step-in-place", duration_s=1.0)
    series = result["series"]
    if not series.get("cop") or not series.get("dcm"):
        pytest.skip("this closed-loop runner does not record 'cop' / 'dcm' yet")
    path = record_closed_loop_result(result, tmp_path / "real.rrd", mj_model)
    t = np.asarray(series["t"])
    np.testing.assert_allclose(np.diff(t), SERIES_PERIOD_S, atol=1e-9)
    for key, name, col in (("cop_x", "cop", 0), ("dcm_y", "dcm", 1)):
        rows = series[name]
        valid = np.array([row is not None for row in rows])
        times, values = read_scalar_series(path, SCALAR_ENTITIES[key])
        np.testing.assert_allclose(times, t[valid], atol=1e-9)
        np.testing.assert_allclose(values, [row[col] for row in rows if row is not None], atol=1e-12)
