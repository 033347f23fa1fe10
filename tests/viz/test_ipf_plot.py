"""The IPF figure: written in every supported format, with the panels of the paper's Fig. 3 drawing the run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.image import imread

from viz.ipf_plot import ipf_figure, plot_ipf, references_at_steps
from viz.plot_formats import SUPPORTED_PLOT_FORMATS
from viz.style import DEFAULT_PLOT_STYLE

IPF_PANELS = ["", "CoP x vs support region", "CoP y vs support region", "final DCM offset at each landing",
              "CoM height", "body angles", "CoP slacks"]
"""Titles of the panels, x-y plane first."""
MIN_SIDE_PX = 300
"""A multi-panel figure is at least this many pixels on each side."""


def _line(ax, label: str):
    lines = [line for line in ax.get_lines() if line.get_label() == label]
    assert lines, f"no line {label!r} in panel {ax.get_title()!r}"
    return lines[0]


def test_panels_draw_the_run(ipf_result):
    fig = ipf_figure(ipf_result)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == IPF_PANELS
    plane = axes[0]
    np.testing.assert_allclose(_line(plane, "CoP").get_xydata(), ipf_result.plant.cop)
    np.testing.assert_allclose(_line(plane, "DCM").get_xydata(), ipf_result.plant.dcm)
    # the landed feet: one sole rectangle (0.2 x 0.1 m) per foothold
    feet = [p for p in plane.patches if p.get_facecolor()[3] > 0.0]
    assert len(feet) == len(ipf_result.steps) + 1
    assert (feet[0].get_width(), feet[0].get_height()) == pytest.approx((0.20, 0.10))
    np.testing.assert_allclose(_line(axes[1], "CoP x").get_ydata(), ipf_result.plant.cop[:, 0])
    for col in range(2):  # the support region's bounds about the support foot, lower then upper
        lower, upper = [line for line in axes[1 + col].get_lines() if line.get_linestyle() == "--"][:2]
        bounds = ipf_result.cop_bounds[col]
        np.testing.assert_allclose(lower.get_ydata(), ipf_result.plant.support_location[:, col] + bounds[0])
        np.testing.assert_allclose(upper.get_ydata(), ipf_result.plant.support_location[:, col] + bounds[1])
    np.testing.assert_allclose(_line(axes[3], "offset y").get_ydata(), [s.final_dcm_offset[1] for s in ipf_result.steps])
    assert len(axes[6].get_lines()) == 4  # the four slacks
    assert any("push" in text.get_text() for text in plane.get_legend().get_texts())


@pytest.mark.parametrize("suffix", SUPPORTED_PLOT_FORMATS)
def test_written_in_every_supported_format(ipf_result, tmp_path, suffix):
    path = plot_ipf(ipf_result, tmp_path / f"ipf{suffix}")
    assert path.is_file() and path.stat().st_size > 1000
    if suffix == ".png":
        image = imread(path)
        assert min(image.shape[:2]) >= MIN_SIDE_PX and float(np.std(image[..., :3])) > 0.0


def test_unsupported_suffix_is_refused_before_drawing(ipf_result, tmp_path):
    with pytest.raises(ValueError, match="out.txt"):
        plot_ipf(ipf_result, tmp_path / "out.txt")
    assert not (tmp_path / "out.txt").exists()


def test_point_feet_are_drawn_as_markers(point_feet_ipf_result):
    plane = ipf_figure(point_feet_ipf_result).axes[0]
    feet = _line(plane, "point feet")
    assert feet.get_marker() == "s" and len(feet.get_xdata()) == len(point_feet_ipf_result.steps) + 1


def test_the_final_dcm_of_every_step_and_the_push_are_drawn_where_they_are(ipf_result):
    """The plane: each step's final DCM at its landing plus its offset, the push's arrow ending at the CoM when
    the push starts; the offsets panel: each step's x and y offsets and bounds at its end, x drawn half the
    marker offset before and y half after."""
    fig = ipf_figure(ipf_result)
    plane, offsets = fig.axes[0], fig.axes[3]
    finals = np.array([line.get_xydata()[0] for line in plane.get_lines() if line.get_marker() == "x"])
    np.testing.assert_allclose(finals, [s.landing[:2] + s.final_dcm_offset for s in ipf_result.steps])
    p, push = ipf_result.plant, ipf_result.push
    (arrow,) = plane.texts
    np.testing.assert_array_equal(arrow.xy, p.com_pos[int(np.searchsorted(p.t, push.time_s)), :2])
    t_end = np.array([s.t_end for s in ipf_result.steps])
    half = 0.5 * DEFAULT_PLOT_STYLE.marker_time_offset_s
    bounds = np.array([s.bounds for s in ipf_result.steps])
    for k, (axis, shift) in enumerate((("x", -half), ("y", half))):
        np.testing.assert_allclose(_line(offsets, f"offset {axis}").get_xdata(), t_end + shift)
        (lines,) = [c for c in offsets.collections if c.get_label() == f"bounds {axis} (10)"]
        segments = np.array(lines.get_segments())
        np.testing.assert_allclose(segments[:, :, 0], np.column_stack([t_end + shift] * 2))
        np.testing.assert_allclose(segments[:, :, 1], bounds[:, 2 * k: 2 * k + 2])


def test_a_run_that_ends_before_its_push_draws_the_arrow_at_its_last_sample(ipf_result):
    """A diverged run can stop before its push: the arrow is drawn at the last CoM sample, not refused."""
    late = dataclasses.replace(ipf_result.push, time_s=float(ipf_result.plant.t[-1]) + 1.0)
    result = dataclasses.replace(ipf_result, scenario=dataclasses.replace(ipf_result.scenario, push=late))
    (arrow,) = ipf_figure(result).axes[0].texts
    np.testing.assert_array_equal(arrow.xy, ipf_result.plant.com_pos[-1, :2])


def test_each_steps_reference_is_the_last_update_before_it_ended_and_the_legend_names_them(ipf_result):
    u = ipf_result.updates
    expected = [u.step_locations_ref[np.flatnonzero(u.t < step.t_end)[-1], 0] for step in ipf_result.steps
                if (u.t < step.t_end).any()]
    assert len(expected) >= 2
    np.testing.assert_array_equal(references_at_steps(ipf_result), expected)
    legend = [text.get_text() for text in ipf_figure(ipf_result).axes[0].get_legend().get_texts()]
    assert "final DCM of a step" in legend and "bound region (10)" in legend and "reference footholds" in legend


def test_each_steps_bound_region_is_drawn_about_its_landing(ipf_result):
    plane = ipf_figure(ipf_result).axes[0]
    outlines = [p for p in plane.patches if p.get_facecolor()[3] == 0.0 and p.get_edgecolor()[:3] != (0.0, 0.0, 0.0)]
    regions = [(p.get_x(), p.get_y(), p.get_width(), p.get_height()) for p in outlines]
    for step in ipf_result.steps:
        b = step.bounds
        expected = (step.landing[0] + b[0], step.landing[1] + b[2], b[1] - b[0], b[3] - b[2])
        assert any(np.allclose(found, expected, atol=1e-12) for found in regions), expected
