"""Colours, sizes and scales of the recordings (RGBA in [0, 1]) and of the figures (matplotlib colours)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

Rgba = tuple[float, float, float, float]
"""A colour as red, green, blue, alpha in [0, 1]."""


@dataclass(frozen=True)
class RecordingStyle:
    """Colours (RGBA in [0, 1]), sizes and scales of what the recordings draw.

    Attributes:
        point_radius_m: radius of the CoM / CoP / DCM points [m].
        reference_point_radius_m: radius of the reference CoM point [m].
        line_radius_m: radius of footstep outlines, bound regions and the pendulum line [m].
        arrow_m_per_N: length of the push arrow per newton [m/N].
        landed_sole_half_thickness_m: half thickness of the solid boxes of landed footsteps [m].
        point_foot_half_size_m: half side of the square drawn for a point foot [m].
        ipf_body_half_size_m: half extents of the box drawn as the IPF upper body at the CoM [m].
        footstep_lift_m: outlines are drawn this far above the foothold so they do not z-fight the ground [m].
        floor_half_extent_m: half side of the square drawn for an infinite floor plane [m].
        floor_half_thickness_m: half thickness of the box drawn for the floor (its top face is the plane) [m].
    """

    point_radius_m: float = 0.015
    reference_point_radius_m: float = 0.008
    line_radius_m: float = 0.003
    arrow_m_per_N: float = 0.002
    landed_sole_half_thickness_m: float = 0.002
    point_foot_half_size_m: float = 0.015
    ipf_body_half_size_m: tuple[float, float, float] = (0.06, 0.12, 0.15)
    footstep_lift_m: float = 0.003
    floor_half_extent_m: float = 2.0
    floor_half_thickness_m: float = 1e-3
    com: Rgba = (0.1, 0.1, 0.1, 1.0)
    com_ref: Rgba = (0.5, 0.5, 0.5, 1.0)
    cop: Rgba = (0.85, 0.1, 0.1, 1.0)
    cop_planned: Rgba = (1.0, 0.6, 0.0, 1.0)
    dcm: Rgba = (0.1, 0.3, 0.9, 1.0)
    footstep_planned: Rgba = (0.1, 0.7, 0.2, 1.0)
    footstep_reference: Rgba = (0.6, 0.6, 0.6, 1.0)
    footstep_landed: Rgba = (0.3, 0.5, 0.3, 0.6)
    final_dcm: Rgba = (0.5, 0.1, 0.8, 1.0)
    dcm_region: Rgba = (0.5, 0.1, 0.8, 1.0)
    push: Rgba = (1.0, 0.4, 0.0, 1.0)
    terrain: Rgba = (0.55, 0.5, 0.45, 0.8)
    ipf_body: Rgba = (0.4, 0.6, 0.9, 0.7)
    bound: Rgba = (0.4, 0.4, 0.4, 1.0)


DEFAULT_RECORDING_STYLE = RecordingStyle()
"""Recording style used when none is given."""


@dataclass(frozen=True)
class PlotStyle:
    """Figure sizes and colours.

    Attributes:
        panel_width_in: width of one panel column [inch].
        panel_height_in: height of one panel row [inch].
        plane_height_in: height of the x-y plane panel [inch].
        dpi: resolution of raster output [dots per inch].
        push_alpha: opacity of the push-interval shading [-].
        foot_alpha: opacity of the landed-foot rectangles [-].
        line_width: width of the trajectory lines [pt].
        arrow_m_per_N: length of the push arrow in the x-y plane per newton [m/N].
        marker_time_offset_s: x and y markers of the same step are drawn this far apart in time [s].
        bound_linestyle: line style of bounds and references.
        max_push_row_height_in: height of one search row of the max-push figure [inch].
        max_push_legend_height_in: room for the axis label and legend below the max-push rows [inch].
    """

    panel_width_in: float = 4.6
    panel_height_in: float = 2.6
    plane_height_in: float = 4.2
    dpi: int = 110
    push_alpha: float = 0.2
    foot_alpha: float = 0.25
    line_width: float = 1.2
    arrow_m_per_N: float = 0.0005
    marker_time_offset_s: float = 0.02
    bound_linestyle: str = "--"
    max_push_row_height_in: float = 0.35
    max_push_legend_height_in: float = 1.0
    com: str = "black"
    cop: str = "tab:red"
    cop_planned: str = "tab:orange"
    dcm: str = "tab:blue"
    foot: str = "tab:green"
    reference: str = "0.5"
    final_dcm: str = "tab:purple"
    bound: str = "0.35"
    push: str = "tab:orange"
    recovered: str = "tab:green"
    fallen: str = "tab:red"


DEFAULT_PLOT_STYLE = PlotStyle()
"""Plot style used when none is given."""


def rgba8(rgba: Sequence[float]) -> np.ndarray:
    """An RGBA colour in [0, 1] as the 8-bit array rerun takes."""
    return (np.clip(np.asarray(rgba, dtype=float), 0.0, 1.0) * 255).astype(np.uint8)
