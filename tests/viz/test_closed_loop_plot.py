"""The closed-loop figure of a real run: panels of the paper's Fig. 6, drawing the run's series and limits."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.image import imread

from viz.closed_loop_plot import closed_loop_figure, plot_closed_loop

NMPC_PANELS = ["", "CoP x", "CoP y", "DCM and final DCM offset vs bounds", "CoM height", "body angles", "CoP slacks",
               "joint torques vs limits", "contact normal forces and push", "NMPC solve time and iterations",
               "centroidal angular momentum", "CoP - CMP x", "CoP - CMP y"]
"""Titles of the panels of an NMPC run, x-y plane first."""


def _line(ax, label: str):
    lines = [line for line in ax.get_lines() if line.get_label() == label]
    assert lines, f"no line {label!r} in panel {ax.get_title()!r}"
    return lines[0]


def test_panels_draw_the_run(closed_loop_result, mj_model):
    fig = closed_loop_figure(closed_loop_result, mj_model)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == NMPC_PANELS
    s, n = closed_loop_result.loop.series, closed_loop_result.nmpc.series
    np.testing.assert_allclose(_line(axes[0], "CoM").get_xydata(), s.com[:, :2])
    np.testing.assert_allclose(_line(axes[1], "measured").get_ydata(), s.cop[:, 0])
    planned = _line(axes[2], "planned (NMPC)")
    np.testing.assert_allclose(planned.get_ydata(), n.planned_cop[:, 1])
    np.testing.assert_allclose(_line(axes[0], "planned final DCM").get_xydata(),
                               n.step_location[:, :2] + n.final_dcm_offset)
    for k, axis in enumerate("xy"):
        np.testing.assert_array_equal(_line(axes[3], f"DCM {axis}").get_ydata(), s.dcm[:, k])
    np.testing.assert_allclose(_line(axes[3], "final offset x").get_ydata(), n.final_dcm_offset[:, 0])
    for k, axis in enumerate("xy"):
        off_plan = _line(axes[3], f"DCM {axis} minus the plan's, at updates")
        np.testing.assert_array_equal(off_plan.get_xdata(), n.t)
        np.testing.assert_array_equal(off_plan.get_ydata(), n.dcm_error[:, k])
    momentum, cmp_x, cmp_y = axes[10:13]
    for k, axis in enumerate("xy"):
        np.testing.assert_array_equal(_line(momentum, f"L_{axis} measured").get_ydata(), s.angular_momentum[:, k])
        np.testing.assert_array_equal(_line(momentum, f"L_{axis} planned").get_ydata(), s.angular_momentum_ref[:, k])
        panel = (cmp_x, cmp_y)[k]
        np.testing.assert_array_equal(_line(panel, "measured (contact moment)").get_ydata(), s.cmp_offset[:, k])
        np.testing.assert_array_equal(_line(panel, "planned (flywheel)").get_ydata(), s.cmp_offset_ref[:, k])
    ratio = _line(axes[7], "max |tau| / limit").get_ydata()
    np.testing.assert_allclose(ratio, np.max(np.abs(s.tau) / mj_model.actuator_ctrlrange[:, 1], axis=1))
    np.testing.assert_allclose(_line(axes[9], "solve time [ms]").get_ydata(), n.solve_ms)
    push = closed_loop_result.push.push
    k = int(np.argmax(np.linalg.norm(s.push_force, axis=1)))  # the arrow: the push's largest sample, at the CoM
    (arrow,) = axes[0].texts
    np.testing.assert_array_equal(arrow.xy, s.com[k, :2])
    assert _line(axes[0], f"push {push.force_N:.0f} N").get_xydata().size == 0  # its legend entry
    labelled = [ax.get_title() for ax in axes if any(p.get_label() == "push" for p in ax.patches)]
    assert labelled == ["CoP x", "CoP y"]  # every time panel shades the push; the CoP panels name it
    shaded = [p for p in axes[1].patches if p.get_label() == "push"]
    assert len(shaded) == 1 and shaded[0].get_x() == pytest.approx(push.time_s)
    assert fig.get_suptitle().endswith(closed_loop_result.verdict.value)


def test_written_with_a_model_or_with_torque_limits(closed_loop_result, mj_model, tmp_path):
    path = plot_closed_loop(closed_loop_result, tmp_path / "cl.png", mj_model)
    image = imread(path)
    assert min(image.shape[:2]) >= 300 and float(np.std(image[..., :3])) > 0.0
    limits = mj_model.actuator_ctrlrange[:, 1]
    assert plot_closed_loop(closed_loop_result, tmp_path / "cl.svg", limits).stat().st_size > 1000
    with pytest.raises(ValueError, match="torque limits"):
        plot_closed_loop(closed_loop_result, tmp_path / "bad.png", [1.0, 2.0])
    with pytest.raises(ValueError, match="out.txt"):
        plot_closed_loop(closed_loop_result, tmp_path / "out.txt", mj_model)


def test_without_nmpc_the_normal_forces_replace_the_slacks(closed_loop_result, mj_model):
    fig = closed_loop_figure(dataclasses.replace(closed_loop_result, nmpc=None), mj_model)
    titles = [ax.get_title() for ax in fig.axes]
    assert "CoP slacks" not in titles and "normal forces (no NMPC slacks)" in titles
    assert "DCM" in titles and not fig.axes[9].get_lines()
