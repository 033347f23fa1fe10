"""The figure of an IPF simulation, like the paper's Fig. 3."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from scenarios.ipf_result import IpfResult
from viz import plot_common as pc
from viz.style import DEFAULT_PLOT_STYLE, PlotStyle

def references_at_steps(result: IpfResult) -> np.ndarray:
    """(k, 3) the reference location of each finished step's landing: ``step_locations_ref[0]`` of the last
    update before the step ended [m]."""
    u = result.updates
    rows = []
    for step in result.steps:
        index = int(np.searchsorted(u.t, step.t_end, side="left")) - 1
        if index >= 0:
            rows.append(u.step_locations_ref[index, 0])
    return np.array(rows).reshape(-1, 3)


def _push_interval(result: IpfResult) -> pc.Interval | None:
    return None if result.push is None else (result.push.time_s, result.push.end_s)


def _plane(fig: Figure, grid, result: IpfResult, style: PlotStyle) -> None:
    """x-y plane: paths, landed and reference feet, final DCM of every step with its bound region, push."""
    ax = fig.add_subplot(grid[0, :])
    half, p = result.sole_half_size, result.plant
    pc.feet(ax, result.footholds, half, style, "feet" if min(half) > 0.0 else "point feet")
    pc.feet(ax, references_at_steps(result), half, style, "reference footholds", fill=False, color=style.reference)
    ax.plot(p.com_pos[:, 0], p.com_pos[:, 1], color=style.com, lw=style.line_width, label="CoM")
    ax.plot(p.cop[:, 0], p.cop[:, 1], color=style.cop, lw=style.line_width, label="CoP")
    ax.plot(p.dcm[:, 0], p.dcm[:, 1], color=style.dcm, lw=style.line_width, alpha=0.7, label="DCM")
    for i, step in enumerate(result.steps):
        final = step.landing[:2] + step.final_dcm_offset
        first = i == 0
        ax.plot(final[0], final[1], "x", color=style.final_dcm, ms=7, label="final DCM of a step" if first else None)
        pc.region(ax, step.landing, step.bounds, style.final_dcm, style.bound_linestyle,
                  label="bound region (10)" if first else None)
    if result.push is not None:
        k = int(np.clip(np.searchsorted(p.t, result.push.time_s), 0, p.t.size - 1))
        pc.push_arrow(ax, p.com_pos[k, :2], result.push.force, style)
    pc.finish_plane_axis(ax)


def _cop_panels(fig: Figure, grid, result: IpfResult, style: PlotStyle) -> None:
    """CoP x and y against the support region, with the DCM."""
    p, push = result.plant, _push_interval(result)
    for col, (axis, bounds) in enumerate(zip("xy", result.cop_bounds)):
        ax = fig.add_subplot(grid[1, col])
        pc.shade(ax, push, style, label=True)
        ax.plot(p.t, p.cop[:, col], color=style.cop, lw=style.line_width, label=f"CoP {axis}")
        ax.plot(p.t, p.support_location[:, col] + bounds[0], color=style.bound, ls=style.bound_linestyle,
                label="support bounds")
        ax.plot(p.t, p.support_location[:, col] + bounds[1], color=style.bound, ls=style.bound_linestyle)
        ax.plot(p.t, p.dcm[:, col], color=style.dcm, lw=style.line_width, alpha=0.6, label=f"DCM {axis}")
        pc.finish_time_axis(ax, f"{axis} [m]", f"CoP {axis} vs support region")


def _final_dcm_panel(fig: Figure, grid, result: IpfResult, style: PlotStyle) -> None:
    """The final DCM offset of every step at its landing against the bounds (11)."""
    ax = fig.add_subplot(grid[1, 2])
    pc.shade(ax, _push_interval(result), style)
    if result.steps:
        t_end = np.array([step.t_end for step in result.steps])
        offset = np.array([step.final_dcm_offset for step in result.steps])
        bounds = np.array([step.bounds for step in result.steps])
        for k, (axis, color) in enumerate((("x", style.dcm), ("y", style.cop))):
            ts = t_end + (k - 0.5) * style.marker_time_offset_s
            ax.vlines(ts, bounds[:, 2 * k], bounds[:, 2 * k + 1], color=color, alpha=0.4, lw=4,
                      label=f"bounds {axis} (10)")
            ax.plot(ts, offset[:, k], "o", color=color, label=f"offset {axis}")
    pc.finish_time_axis(ax, "offset [m]", "final DCM offset at each landing")


def ipf_figure(result: IpfResult, style: PlotStyle = DEFAULT_PLOT_STYLE) -> Figure:
    """The figure of ``plot_ipf``, not yet saved."""
    p, push = result.plant, _push_interval(result)
    fig, grid = pc.new_figure(2, style)
    fig.suptitle(f"{result.name}: CoP, DCM and footsteps" + (" (diverged)" if result.diverged else ""))
    _plane(fig, grid, result, style)
    _cop_panels(fig, grid, result, style)
    _final_dcm_panel(fig, grid, result, style)
    panels = [fig.add_subplot(grid[2, col]) for col in range(3)]
    for ax in panels:
        pc.shade(ax, push, style)
    pc.height_panel(panels[0], p.t, p.com_pos[:, 2] - p.support_location[:, 2], p.com_height_ref, "reference h_c",
                    style)
    pc.angles_panel(panels[1], p.t, p.theta, None, style)
    pc.slacks_panel(panels[2], result.updates.t, result.updates.slacks, style)
    return fig


def plot_ipf(result: IpfResult, path: Path | str, *, style: PlotStyle = DEFAULT_PLOT_STYLE) -> Path:
    """Write the figure of an IPF simulation to ``path``; returns the path written.

    Panels: the x-y plane (CoM, CoP and DCM paths, landed feet, reference footholds dashed, final DCM of every
    step with its bound region (10) around the new support, push arrow); CoP x and y against the support region;
    the final DCM offset at every landing against its bounds; CoM height against h_c; body roll / pitch; the four
    CoP slacks. The push interval is shaded.

    Raises:
        ValueError: ``path`` has an unsupported suffix (checked before drawing).
    """
    pc.check_plot_path(path)
    return pc.save(ipf_figure(result, style), path)
