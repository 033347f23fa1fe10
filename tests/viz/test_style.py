"""The plot and recording style: colours are RGBA in [0, 1] and reach rerun as their 8-bit values; the push arrow's
scale draws the pushes the searches try at the size of the robot; the floor is drawn under z = 0."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
from matplotlib.colors import is_color_like

from viz.mujoco_geoms import _shape
from viz.style import DEFAULT_PLOT_STYLE, DEFAULT_RECORDING_STYLE, rgba8


def test_rgba8_scales_to_8_bits_and_clips():
    np.testing.assert_array_equal(rgba8((0.0, 0.5, 1.0, 0.2)), [0, 127, 255, 51])
    np.testing.assert_array_equal(rgba8((-0.5, 1.5, 0.999, 1.0)), [0, 255, 254, 255])
    assert rgba8((0.1, 0.2, 0.3, 0.4)).dtype == np.uint8


def test_every_colour_of_the_recording_is_an_rgba_in_0_1_and_of_the_plots_a_matplotlib_colour():
    style = DEFAULT_RECORDING_STYLE
    colours = {field.name: getattr(style, field.name) for field in dataclasses.fields(style)
               if isinstance(getattr(style, field.name), tuple) and len(getattr(style, field.name)) == 4}
    assert len(colours) > 5
    for name, rgba in colours.items():
        assert all(0.0 <= value <= 1.0 for value in rgba), (name, rgba)
    names = [field.name for field in dataclasses.fields(DEFAULT_PLOT_STYLE) if field.type in ("str", str)]
    for name in names:
        if name != "bound_linestyle":
            assert is_color_like(getattr(DEFAULT_PLOT_STYLE, name)), name


def test_the_push_arrow_of_the_largest_searched_push_is_drawn_at_the_scale_of_the_robot():
    """400 N (the max-push search's upper end) is drawn at least 5 cm long and no longer than the robot is tall (about
    1 m), in the plots and in the recording."""
    for style in (DEFAULT_PLOT_STYLE, DEFAULT_RECORDING_STYLE):
        assert 0.05 <= 400.0 * style.arrow_m_per_N <= 1.0, type(style).__name__


def test_the_floor_is_a_slab_whose_top_is_the_ground():
    model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom type="plane" size="1 1 0.1"/></worldbody></mujoco>')
    box = _shape(model, 0, floor_half_extent=5.0, floor_half_thickness=0.02)
    centre = np.asarray(box.centers.as_arrow_array().to_pylist()[0])
    half = np.asarray(box.half_sizes.as_arrow_array().to_pylist()[0])
    assert centre[2] + half[2] == 0.0 and half[2] == np.float32(0.02)


def test_every_size_of_both_styles_is_positive():
    for style in (DEFAULT_PLOT_STYLE, DEFAULT_RECORDING_STYLE):
        sizes = {field.name: getattr(style, field.name) for field in dataclasses.fields(style)
                 if isinstance(getattr(style, field.name), (int, float)) and not isinstance(getattr(style, field.name), bool)}
        assert len(sizes) > 5, type(style).__name__
        for name, value in sizes.items():
            assert value > 0.0, (type(style).__name__, name, value)
