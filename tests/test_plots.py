"""Figures are written as non-empty PNGs from real IPF results and synthetic closed-loop / max-push results."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from sim.plots import plot_closed_loop_result, plot_ipf_result, plot_max_push

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
"""First bytes of every PNG file."""
MIN_SIDE_PX = 300
"""A multi-panel figure is at least this many pixels on each side."""
PERIOD_S = 0.01
"""Sampling period of the synthetic closed-loop series (100 Hz)."""


def _assert_png(path: Path) -> None:
    assert path.is_file() and path.stat().st_size > 0
    assert path.read_bytes()[: len(PNG_SIGNATURE)] == PNG_SIGNATURE
    image = imread(path)
    assert min(image.shape[:2]) >= MIN_SIDE_PX
    assert float(np.std(image[..., :3])) > 0.0, "blank figure"


@pytest.fixture(scope="module")
def ipf_result() -> dict:
    from planner.ipf_scenarios import run_ipf_scenario

    return run_ipf_scenario("ipf-stairs-push", duration_s=3.0)


def _closed_loop(n: int, *, optional: bool) -> dict:
    t = np.arange(n) * PERIOD_S
    com = np.column_stack([0.02 * t, 0.03 * np.sin(2 * np.pi * t), np.full(n, 0.5)])
    contact = np.column_stack([(t % 0.8) < 0.5, ((t + 0.4) % 0.8) < 0.5])
    soles = np.stack([np.column_stack([0.02 * t, np.full(n, y), np.zeros(n)]) for y in (0.07, -0.07)], axis=1)
    series = {"t": t.tolist(), "com": com.tolist(), "com_ref": com.tolist(), "base_rpy": np.zeros((n, 3)).tolist(),
              "body_rpy_ref": np.zeros((n, 3)).tolist(), "in_contact": contact.tolist(), "sole_pos": soles.tolist(),
              "measured_normal_force": (300.0 * contact).tolist(), "load": contact.astype(float).tolist()}
    result = {"scenario": "step-in-place", "planner": "nmpc", "feet": "finite", "fell": False, "series": series}
    if optional:
        push = np.zeros((n, 3))
        push[(t >= 0.5) & (t < 0.6)] = [150.0, 0.0, 0.0]
        series.update({"cop": com[:, :2].tolist(), "cop_planned": com[:, :2].tolist(), "dcm": com[:, :2].tolist(),
                       "tau": np.ones((n, 23)).tolist(), "push_force": push.tolist()})
        m = n // 10
        result["nmpc"] = {"t": t[::10][:m].tolist(), "slacks": np.zeros((m, 4)).tolist(),
                          "step_location": np.tile([0.1, 0.07, 0.0], (m, 1)).tolist(),
                          "step_location_ref": np.tile([0.1, 0.07, 0.0], (m, 1)).tolist(),
                          "final_dcm_offset": np.zeros((m, 2)).tolist(),
                          "dcm_bounds": np.tile([-0.02, 0.02, -0.01, 0.01], (m, 1)).tolist(),
                          "planned_cop": np.zeros((m, 2)).tolist(), "solve_ms": [3.0] * m, "iterations": [3] * m,
                          "status": ["solved"] * m}
    return result


def test_plot_ipf_result_writes_png(ipf_result, tmp_path):
    _assert_png(plot_ipf_result(ipf_result, tmp_path / "ipf.png"))


def test_plot_closed_loop_result_with_and_without_optional_keys(tmp_path):
    _assert_png(plot_closed_loop_result(_closed_loop(200, optional=True), tmp_path / "full.png",
                                        torque_limits=[55.0] * 23))
    _assert_png(plot_closed_loop_result(_closed_loop(200, optional=False), tmp_path / "plain.png"))
    with pytest.raises(ValueError, match="torque_limits"):
        plot_closed_loop_result(_closed_loop(50, optional=True), tmp_path / "bad.png", torque_limits=[1.0, 2.0])


def test_plot_rejects_a_result_without_series(tmp_path):
    with pytest.raises(ValueError, match="series"):
        plot_ipf_result({"scenario": "ipf-stairs-push"}, tmp_path / "x.png")


def _max_push_row(direction: float, strategies: str, max_push: float) -> dict:
    return {"direction_deg": direction, "strategies": strategies, "feet": "finite", "max_push_N": max_push,
            "tried": [[0.0, True], [400.0, False], [max_push, True], [max_push + 5.0, False]]}


def test_plot_max_push_one_and_several_directions(tmp_path):
    _assert_png(plot_max_push([_max_push_row(0.0, "ankle,hip,step,height", 180.0)], tmp_path / "one.png"))
    rows = [_max_push_row(d, s, m * (1.0 + 0.2 * (d % 180 == 0)))
            for s, m in (("ankle,hip,step,height", 150.0), ("ankle", 60.0)) for d in (0.0, 90.0, 180.0, 270.0)]
    _assert_png(plot_max_push(rows, tmp_path / "polar.png"))
    with pytest.raises(ValueError, match="empty"):
        plot_max_push([], tmp_path / "none.png")
    with pytest.raises(ValueError, match="max_push_N"):
        plot_max_push([{"tried": []}], tmp_path / "bad.png")


def test_point_feet_ipf_run_records_and_plots(tmp_path):
    from planner.ipf_scenarios import run_ipf_scenario

    from sim.recording import SCALAR_ENTITIES, read_scalar_series, record_ipf_result

    result = run_ipf_scenario("ipf-point-feet", duration_s=1.0, hard_cop=False)
    _assert_png(plot_ipf_result(result, tmp_path / "pf.png"))
    path = record_ipf_result(result, tmp_path / "pf.rrd")
    _, lo = read_scalar_series(path, SCALAR_ENTITIES["cop_x_min"])
    _, hi = read_scalar_series(path, SCALAR_ENTITIES["cop_x_max"])
    np.testing.assert_allclose(lo, hi)  # point feet: a zero CoP region
